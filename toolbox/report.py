"""The design report: ``toolbox report [FILE] --out DIR`` (the ``make demo`` job).

With no FILE, the embedded default: the Section 2.8.1 spacecraft from the
Table 3.2 initial state under PD+ (3.15) against the sliding-surface law (3.17),
and the three Table 5.2 manoeuvres toward both equilibria.

With a FILE, any scenario kind and any law:

* ``attitude`` with a Chapter 3 law: the law toward the equilibrium it selects and toward
  the other one, with the proofs' Lyapunov functions;
* ``attitude`` with a hybrid or output-feedback law (Chapter 4, Sections 3.4 and 4.3): the
  hybrid run, its jumps and its discrete states, lines broken at the jumps;
* ``relative-orbit``, ``synchronization``, ``formation``, ``pointing`` and
  ``reconfiguration``: the run of the kind's own module and its figures.

Every report carries the run's summary, the same numbers ``toolbox simulate --json``
prints (also written as ``summary.json``), and the law, its equations and its gains.
The scenario is validated and simulated before anything is written, so a bad file
leaves no output directory behind.

Figures sample the trajectory densely (:func:`figure_samples` points at least): the
adaptive solvers are asked for output on a uniform grid (``t_eval``), which does not change
their steps, so the functionals are those of the summary.  Writes ``report.md``,
``report.html``, ``summary.json`` and PNG figures.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import html
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["format_table", "write_report", "build_report", "figure_samples", "Report", "DEFAULT_COMPARISON"]

#: The second law of the default report: sliding surface (3.17) with the
#: Section 4.4.1 gains kq = 1, kw = 2, gamma = 1.
DEFAULT_COMPARISON = {"law": "sliding", "kq": 1.0, "kw": 2.0, "gamma": 1.0, "equilibrium": "shortest"}

#: Equations of the hybrid and output-feedback laws, by scenario-file name.
HYBRID_EQUATIONS = {
    "hybrid-pd+": "(4.9)/(4.14), sets (4.10), jump (4.11)",
    "hybrid-sliding": "(4.15)/(4.19), sets (4.17), jump (4.16)",
    "supervisor": "(4.21)-(4.28)",
    "output-feedback": "Corollary 3.2, (3.30)-(3.32)",
    "output-feedback-exp": "Theorem 3.11, (3.27)-(3.29)",
    "hybrid-output-feedback": "(4.29)-(4.38)",
}
_RELATIVE_MODELS = {"true-anomaly": "(2.52)", "leader-orbit": "(2.62)", "follower-body": "(2.73)"}
_TRANSLATION_EQUATIONS = {"sliding": "(6.19)-(6.21)", "i2-exp": "(6.23)", "scalar-exp": "(6.31)"}


def figure_samples(t_final: float) -> int:
    """Number of output samples for the figures of a run of ``t_final`` seconds.

    At least 20 per simulated second and at least 1,000, at most 20,001 (so a long run
    stays drawable); the uniform grid ``linspace(0, t_final, n)`` always contains t_final.
    """
    return int(min(max(1001, math.ceil(20.0 * t_final) + 1), 20001))


def format_table(headers, rows) -> str:
    """A plain-text table with aligned columns."""
    rows = [[str(c) for c in r] for r in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in rows)) if rows else len(str(h)) for i, h in enumerate(headers)]
    line = "  ".join(str(h).ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join([line, sep, *body])


def _md_table(headers, rows) -> str:
    def cell(c):
        return str(c).replace("|", "\\|")

    out = ["| " + " | ".join(cell(h) for h in headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _html_table(headers, rows) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


class _Doc:
    """Collects sections once and renders them as Markdown and HTML."""

    def __init__(self, title: str):
        self.title = title
        self.blocks: list[tuple] = []

    def heading(self, text):
        self.blocks.append(("h", text))

    def para(self, text):
        self.blocks.append(("p", text))

    def table(self, headers, rows):
        self.blocks.append(("t", headers, rows))

    def figure(self, filename, caption):
        self.blocks.append(("f", filename, caption))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b[0] == "h":
                out += [f"## {b[1]}", ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "t":
                out += [_md_table(b[1], b[2]), ""]
            else:
                alt = b[2].replace("[", "(").replace("]", ")")
                out += [f"![{alt}]({b[1]})", "", f"*{b[2]}*", ""]
        return "\n".join(out)

    def html(self) -> str:
        parts = [
            "<!doctype html><html><head><meta charset='utf-8'>",
            f"<title>{html.escape(self.title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;}"
            "table{border-collapse:collapse;margin:1em 0;}td,th{border:1px solid #bbb;padding:3px 8px;}"
            "th{background:#eee;}img{max-width:100%;}figcaption{font-style:italic;}</style></head><body>",
            f"<h1>{html.escape(self.title)}</h1>",
        ]
        for b in self.blocks:
            if b[0] == "h":
                parts.append(f"<h2>{html.escape(b[1])}</h2>")
            elif b[0] == "p":
                parts.append(f"<p>{html.escape(b[1])}</p>")
            elif b[0] == "t":
                parts.append(_html_table(b[1], b[2]))
            else:
                parts.append(
                    f"<figure><img src='{html.escape(b[1])}' alt='{html.escape(b[2])}'>"
                    f"<figcaption>{html.escape(b[2])}</figcaption></figure>"
                )
        parts.append("</body></html>")
        return "\n".join(parts)


@dataclasses.dataclass
class Report:
    """A report built in memory, before anything is written.

    Attributes
    ----------
    doc : _Doc
        Sections of report.md / report.html.
    figures : list of tuple
        ``(filename, matplotlib Figure)`` in the order they appear.
    summary : dict or None
        The run's summary, as ``toolbox simulate --json`` prints it (None for the default report).
    trajectories : dict
        Label -> the trajectory object each figure was drawn from.
    """

    doc: _Doc
    figures: list = dataclasses.field(default_factory=list)
    summary: dict | None = None
    trajectories: dict = dataclasses.field(default_factory=dict)

    def add_figure(self, filename: str, fig, caption: str) -> None:
        self.figures.append((filename, fig))
        self.doc.figure(filename, caption)


# --------------------------------------------------------------------------- labels
def _label(ctrl) -> str:
    """'pd+ (3.15) kp=2 kd=2': law, equation and the scalar gains."""
    gains = " ".join(f"{f.name}={getattr(ctrl.gains, f.name):g}" for f in dataclasses.fields(ctrl.gains)
                     if isinstance(getattr(ctrl.gains, f.name), float))
    return f"{ctrl.law.value} {ctrl.equation} {gains}"


def _value_text(v) -> str:
    if isinstance(v, enum.Enum):
        return str(v.value)
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        return f"{float(v):g}" if isinstance(v, (float, np.floating)) else str(v)
    if isinstance(v, np.ndarray):
        if v.ndim == 2 and v.shape[0] == v.shape[1] and np.allclose(v, v[0, 0] * np.eye(len(v))):
            return f"{v[0, 0]:g} I"
        return np.array2string(v, precision=4, separator=", ").replace("\n", "")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value_text(x) for x in v) + "]"
    return str(v)


def _gain_rows(obj, prefix: str = "") -> list:
    """(name, value) rows of a gains dataclass, nested dataclasses flattened as ``outer.inner``."""
    rows = []
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if callable(v) and not dataclasses.is_dataclass(v):
            continue
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            rows += _gain_rows(v, prefix + f.name + ".")
        else:
            rows.append((prefix + f.name, _value_text(v)))
    return rows


def _summary_value(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        if len(v) > 12:
            return "[" + ", ".join(_summary_value(x) for x in v[:12]) + f", ... ({len(v)} values)]"
        return "[" + ", ".join(_summary_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return ", ".join(f"{k}={_summary_value(x)}" for k, x in v.items())
    return str(v)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _header(rep: Report, raw: dict, source: str, kind: str) -> None:
    from . import __version__

    rep.doc.para(f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by spacecraft-formation-toolbox "
                 f"{__version__} from {source} (kind {kind}).")
    if raw.get("description"):
        rep.doc.para(str(raw["description"]))


def _summary_section(rep: Report, summary: dict) -> None:
    rep.summary = summary
    rep.doc.heading("Summary")
    rep.doc.para("The numbers toolbox simulate --json prints for this file (also in summary.json).")
    rep.doc.table(["quantity", "value"], [(k, _summary_value(v)) for k, v in _jsonable(summary).items()])


def _law_section(rep: Report, rows: list) -> None:
    rep.doc.heading("Law, equations and gains")
    rep.doc.table(["item", "value"], rows)


# --------------------------------------------------------------------------- attitude
def _adaptive(sc) -> bool:
    return sc.solver in ("DOP853", "RK45") or (sc.solver == "auto" and sc.loop.noise is None)


def _attitude_report(raw: dict, source: str) -> Report:
    from .plots import plot_comparison, plot_hybrid_states, plot_response
    from .scenario import scenario_from_dict, simulate_any

    sc = scenario_from_dict(raw, source=source)
    summary = simulate_any(raw, source=source)
    dense = {"t_eval": np.linspace(0.0, sc.t_final, figure_samples(sc.t_final))} if _adaptive(sc) else {}
    rep = Report(_Doc(f"Design report: {sc.name}"))
    _header(rep, raw, source, "attitude")
    J = sc.loop.body.J_B
    rep.doc.heading("Spacecraft and manoeuvre")
    rep.doc.table(["quantity", "value"], [
        ("inertia J [kg m^2]", "; ".join("[" + ", ".join(f"{v:g}" for v in r) + "]" for r in J)),
        ("q0 (scalar first)", "[" + ", ".join(f"{v:+.4f}" for v in sc.q0) + "]"),
        ("w0 [rad/s]", "[" + ", ".join(f"{v:+.4f}" for v in sc.w0) + "]"),
        ("t_final [s]", f"{sc.t_final:g}"),
        ("reference", sc.loop.reference.name),
        ("measurement noise", "none" if sc.loop.noise is None else str(sc.loop.noise)),
        ("disturbance", "none" if sc.loop.disturbance is None else "see [disturbance] / [perturbations]"),
        ("solver", f"{sc.solver} (rtol={sc.rtol:g}, atol={sc.atol:g}; RK4 dt={sc.dt:g} s when noise is on)"),
    ])
    _summary_section(rep, summary)
    if sc.hybrid is not None:
        spec, state = sc.hybrid
        rows = [("law", spec.law.value), ("equations", HYBRID_EQUATIONS.get(spec.law.value, "")),
                ("disturbance known", str(spec.disturbance_known)), ("torque limit [N m]", _value_text(spec.torque_limit))]
        rows += [(f"gain {k}", v) for k, v in _gain_rows(spec.gains)]
        rows += [(f"initial {k}", _value_text(v)) for k, v in state.items()]
        _law_section(rep, rows)
        tr = sc.simulate(**dense)
        scalars = " ".join(f"{k}={v}" for k, v in _gain_rows(spec.gains) if "[" not in v)
        label = f"{spec.law.value} {HYBRID_EQUATIONS.get(spec.law.value, '')}; {scalars}"
        rep.trajectories[label] = tr
        rep.doc.heading("Jumps")
        if tr.jumps:
            shown = list(zip(tr.jump_times, tr.jump_kinds))[:50]
            rep.doc.table(["#", "t [s]", "kind"], [(i + 1, f"{t:.6g}", k) for i, (t, k) in enumerate(shown)])
            if tr.jumps > 50:
                rep.doc.para(f"... {tr.jumps - 50} more jumps (all in summary.json).")
        else:
            rep.doc.para("No jump: the run flows throughout.")
        rep.add_figure("response.png", plot_response(tr, title=label),
                       f"{label}: error quaternion, e_w, torque and power; lines break at the jumps (open circle "
                       "before, filled after, dashed grey lines at the jump times).")
        rep.add_figure("hybrid_states.png", plot_hybrid_states(tr, title=label),
                       f"{label}: the discrete state h" + (" and the supervisor's mode" if spec.law.value == "supervisor"
                                                           else "") +
                       (" and the observer's estimate error" if spec.is_output_feedback else "") + ".")
        return rep

    ctrl = sc.loop.controller
    _law_section(rep, [("law", ctrl.law.value), ("equation", ctrl.equation),
                       ("equilibrium rule", str(ctrl.equilibrium)),
                       ("disturbance known", str(ctrl.disturbance_known)),
                       ("torque limit [N m]", _value_text(ctrl.torque_limit)),
                       *((f"gain {k}", v) for k, v in _gain_rows(ctrl.gains))])
    tr = sc.simulate(**dense)
    other = sc.simulate(sign=-tr.sign, **dense)
    runs = {f"{_label(ctrl)}, eq. {tr.sign:+d} (chosen)": tr,
            f"{_label(ctrl)}, eq. {other.sign:+d} (other equilibrium)": other}
    rep.trajectories.update(runs)
    _attitude_runs(rep, {k: (ctrl, t, sc.loop) for k, t in runs.items()}, plot_comparison, plot_response)
    return rep


def _functional_rows(runs: dict) -> list:
    rows = []
    for label, (ctrl, tr) in runs.items():
        f = tr.functionals
        rows.append((label, f"{ctrl.law.value} {ctrl.equation}", f"{tr.sign:+d}", f"{f['J_q']:.4f}", f"{f['J_w']:.4f}",
                     f"{f['J_p']:.4f}"))
    return rows


def _lyapunov_figure(runs: dict):
    from .plots._style import figure, finish, legend

    fig, ax = figure(1, height=3.0)
    for label, (loop, tr) in runs.items():
        V, _ = loop.lyapunov(tr)
        ax[0].semilogy(tr.t, np.maximum(V, 1e-16), label=label)
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("proof's V [J]")
    ax[0].set_title("Lyapunov functions (B.10) / (B.31) along the runs: never increasing", fontsize=9)
    legend(ax[0])
    return finish(fig)


def _attitude_runs(rep: Report, runs: dict, plot_comparison, plot_response) -> None:
    rep.doc.heading("Performance functionals (2.124)")
    rep.doc.para("J_q = int eps~^T eps~ dt, J_w = int e_w^T e_w dt, J_p = int tau^T tau dt, integrated as states.")
    rep.doc.table(["run", "law", "equilibrium", "J_q", "J_w", "J_p"],
                  _functional_rows({k: (c, t) for k, (c, t, _) in runs.items()}))
    rep.add_figure("comparison.png", plot_comparison({k: t for k, (_, t, _) in runs.items()}, title="Closed-loop comparison"),
                   "Attitude error, angular-velocity error, torque and running J_p (cf. Figure 3.1).")
    for i, (label, (_, t, _)) in enumerate(runs.items()):
        rep.add_figure(f"response_{i + 1}.png", plot_response(t, title=label),
                       f"{label}: error quaternion, e_w, torque and power (cf. Figures 3.1-3.2).")
    rep.add_figure("lyapunov.png", _lyapunov_figure({k: (loop, t) for k, (_, t, loop) in runs.items()}),
                   "The proofs' Lyapunov functions along the runs.")


def _default_report() -> Report:
    from analysis import table_5_2

    from .plots import plot_comparison, plot_response
    from .reproduce import ROW_HEADERS, table_rows
    from .scenario import DEFAULT_SCENARIO, controller_from_dict, scenario_from_dict
    from .sim.simulate import simulate

    sc = scenario_from_dict(DEFAULT_SCENARIO, source="embedded default")
    rep = Report(_Doc(f"Design report: {sc.name}"))
    from . import __version__

    rep.doc.para(
        f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by spacecraft-formation-toolbox "
        f"{__version__}. Solver: {sc.solver} (rtol={sc.rtol:g}, atol={sc.atol:g}; "
        f"RK4 dt={sc.dt:g} s when noise is on)."
    )
    J = sc.loop.body.J_B
    rep.doc.heading("Spacecraft and manoeuvre")
    rep.doc.table(["quantity", "value"], [
        ("inertia J [kg m^2]", "; ".join("[" + ", ".join(f"{v:g}" for v in r) + "]" for r in J)),
        ("q0 (scalar first)", "[" + ", ".join(f"{v:+.4f}" for v in sc.q0) + "]"),
        ("w0 [rad/s]", "[" + ", ".join(f"{v:+.4f}" for v in sc.w0) + "]"),
        ("t_final [s]", f"{sc.t_final:g}"),
        ("reference", sc.loop.reference.name),
        ("measurement noise", "none" if sc.loop.noise is None else str(sc.loop.noise)),
    ])
    grid = np.linspace(0.0, sc.t_final, figure_samples(sc.t_final))
    base = sc.loop.controller
    tr = sc.simulate(t_eval=grid)
    ctrl2 = controller_from_dict(DEFAULT_COMPARISON)
    loop2 = dataclasses.replace(sc.loop, controller=ctrl2)
    tr2 = simulate(loop2, sc.q0, sc.w0, sc.t_final, solver=sc.solver, dt=sc.dt, rtol=sc.rtol, atol=sc.atol, t_eval=grid)
    runs = {f"{_label(base)}, eq. {tr.sign:+d} (chosen)": (base, tr, sc.loop),
            f"{_label(ctrl2)}, eq. {tr2.sign:+d}": (ctrl2, tr2, loop2)}
    rep.trajectories.update({k: t for k, (_, t, _) in runs.items()})
    _attitude_runs(rep, runs, plot_comparison, plot_response)
    res = table_5_2.run()
    rep.doc.heading("Equilibrium choice: Table 5.2")
    rep.doc.para(
        "PD+ (3.15), kp = 1, kd = 2, 30 s, simulated toward both equilibria. The cheaper equilibrium is not "
        "always the nearer one: sim 1 starts at eta~ = 0 with a rate that favours -1."
    )
    rep.doc.table(ROW_HEADERS, table_rows(res))
    return rep


# --------------------------------------------------------------------------- other kinds
def _relative_orbit_report(raw: dict, source: str) -> Report:
    from .orbit.scenario import relative_orbit_run
    from .plots import plot_relative_orbit

    traj, summary = relative_orbit_run(raw, n_samples=2001)
    model = summary["model"]
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "relative-orbit")
    _summary_section(rep, summary)
    rows = [("relative model", f"{model} {_RELATIVE_MODELS.get(model, '')}"),
            ("perturbations", ", ".join(summary["perturbations"]) or "none")]
    c = raw.get("controller")
    if c is not None:
        rows += [("law", "pd: F = -kp (rho - rho_d) - kd rho_dot, leader orbit frame"),
                 ("gain kp [N/m]", _value_text(float(c.get("kp", 0.1)))),
                 ("gain kd [N s/m]", _value_text(float(c.get("kd", 1.0)))),
                 ("rho_desired [m]", _value_text(list(c.get("rho_desired", traj.rho_L[0]))))]
    else:
        rows.append(("law", "none: free relative motion"))
    _law_section(rep, rows)
    rep.trajectories["relative orbit"] = traj
    rep.add_figure("relative_orbit.png", plot_relative_orbit(traj, c is not None, title=f"{model} model {_RELATIVE_MODELS.get(model, '')}"),
                   "Follower relative to the leader in the leader orbit frame (e_r, e_theta, e_h)"
                   + ("; running J_pos, J_vel, J_pow (2.125)." if c is not None else "."))
    return rep


def _synchronization_report(raw: dict, source: str) -> Report:
    from .formation.scenario import synchronization_run
    from .plots import plot_synchronization

    tr, summary = synchronization_run(raw)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "synchronization")
    _summary_section(rep, summary)
    loop = tr.loop
    rows = [("law", summary["law"]), ("equations", str(summary.get("equations", "")))]
    for who in ("leader", "follower"):
        g = getattr(loop, f"{who}_gains", None)
        if g is not None:
            rows += [(f"{who} gain {k}", v) for k, v in _gain_rows(g)]
    rows.append(("follower mode", str(getattr(loop, "follower_mode", ""))))
    _law_section(rep, rows)
    rep.trajectories["synchronization"] = tr
    rep.add_figure("synchronization.png", plot_synchronization(tr, title=f"{summary['law']}: {summary.get('equations', '')}"),
                   "Synchronization errors (6.1)-(6.4), the leader's tracking error and both torques (cf. Figures 6.2-6.3).")
    return rep


def _formation_report(raw: dict, source: str) -> Report:
    from .formation.scenario import formation_run
    from .plots import plot_formation_rotation, plot_formation_translation

    runs, summary = formation_run(raw)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, f"formation, mode {summary['mode']}")
    _summary_section(rep, summary)
    rows = []
    if "rotation" in runs:
        run = runs["rotation"]
        rows.append(("rotation equations", "leader (4.15)-(4.17), follower (6.13)-(6.15), Theorem 6.3"))
        rows += [(f"leader gain {k}", v) for k, v in _gain_rows(run.system.gl)]
        rows += [(f"follower gain {k}", v) for k, v in _gain_rows(run.system.gf)]
    if "translation" in runs:
        tr = runs["translation"]
        law = tr.gains.law.value
        rows.append(("translation law", f"{law} {_TRANSLATION_EQUATIONS.get(law, '')} on (2.62)"))
        rows += [(f"translation gain {k}", v) for k, v in _gain_rows(tr.gains) if k != "law"]
    _law_section(rep, rows)
    if "rotation" in runs:
        run = runs["rotation"]
        rep.trajectories["rotation"] = run
        rep.add_figure("formation_rotation.png", plot_formation_rotation(run, title="leader (4.15)-(4.17), follower (6.13)-(6.15)"),
                       "Leader and relative attitude errors, rate errors, h_l and h_f, running J_p; lines break at the "
                       "jumps (open circle before, filled after).")
    if "translation" in runs:
        tr = runs["translation"]
        law = tr.gains.law.value
        rep.trajectories["translation"] = tr
        rep.add_figure("formation_translation.png",
                       plot_formation_translation(tr, title=f"{law} {_TRANSLATION_EQUATIONS.get(law, '')}"),
                       "Position error, relative velocity, control force and running J_pow (2.125) in the leader orbit frame.")
    return rep


def _pointing_report(raw: dict, source: str) -> Report:
    from .guidance.pointing import case_from_dict, simulate_pointing, simulate_scenario
    from .plots import plot_pointing

    case, opts = case_from_dict(raw)
    t_final = opts.pop("t_final")
    needed = t_final / (figure_samples(t_final) - 1)
    if opts["sample"] <= needed:
        traj = simulate_pointing(case, t_final, **opts)
        summary = traj.summary()
        if "name" in raw:
            summary["name"] = str(raw["name"])
    else:  # the summary reads the scenario's own samples; the figures get a finer grid
        summary = simulate_scenario(raw)
        dense = dict(opts, sample=needed)
        if case.noise is not None or dense.get("solver") == "RK4":
            dense["sample"] = max(needed, dense["dt"])
        traj = simulate_pointing(case, t_final, **dense)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, f"pointing, {case.reference.value} reference")
    _summary_section(rep, summary)
    att = case.attitude
    ref_eq = "Section 7.1, (7.1)-(7.8)" if case.reference.value == "nadir" else "Section 7.2, (7.10)-(7.37)"
    rows = [("reference", f"{case.reference.value} ({ref_eq})")]
    if hasattr(att, "law"):
        rows += [("attitude law", f"{att.law.value} {att.equation}, equilibrium {att.equilibrium}"),
                 *((f"attitude gain {k}", v) for k, v in _gain_rows(att.gains)),
                 ("torque limit [N m]", _value_text(att.torque_limit))]
    else:
        rows += [("attitude law", "hybrid-formation: leader (4.15)-(4.17), follower (6.13)-(6.15)"),
                 *((f"attitude gain {k}", v) for k, v in _gain_rows(att))]
    rows += [("translation law", "(6.19)-(6.21) with constant p_d (gamma = 0: PD+ of Section 7.3.1)"),
             *((f"translation gain {k}", v) for k, v in _gain_rows(case.translation))]
    _law_section(rep, rows)
    rep.trajectories["pointing"] = traj
    rep.add_figure("pointing.png", plot_pointing(traj, title=f"{case.reference.value} pointing"),
                   "Leader and follower attitude and rate errors, footprint distance, relative position error and "
                   "force (cf. Figures 7.4-7.9).")
    return rep


def _reconfiguration_report(raw: dict, source: str) -> Report:
    from .guidance.reconfiguration import case_from_dict, simulate_reconfiguration
    from .plots import plot_reconfiguration

    case = case_from_dict(raw)
    result = simulate_reconfiguration(case)
    summary = result.summary()
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "reconfiguration")
    _summary_section(rep, summary)
    rows = [("control law", "(8.6)-(8.7), the sliding law (6.19)-(6.21) tracking the NSB reference"),
            ("avoidance task", f"{case.avoidance.value}, d = {case.d:g} m, k_o = {case.k_o:g} s/m (8.19)-(8.26)"),
            ("formation task", f"{case.rigid.value}"),
            ("task priority", " > ".join(case.priority)),
            ("saturation", f"{case.saturation.value}" + (f", f_max = {case.f_max:g} N" if case.saturation.value != "none" else "")),
            *((f"gain {k}", v) for k, v in _gain_rows(case.gains))]
    _law_section(rep, rows)
    rep.trajectories["reconfiguration"] = result
    rep.add_figure("reconfiguration.png", plot_reconfiguration(result),
                   "Paths in the leader orbit frame (start o, slot x), distances to the leader and of the closest pair "
                   "against d, and the followers' force norms (cf. Figures 8.3-8.9).")
    return rep


_BUILDERS = {
    "attitude": _attitude_report,
    "relative-orbit": _relative_orbit_report,
    "synchronization": _synchronization_report,
    "formation": _formation_report,
    "pointing": _pointing_report,
    "reconfiguration": _reconfiguration_report,
}


def build_report(raw: dict | None, source: str = "<dict>") -> Report:
    """Validate and simulate a scenario and build its report in memory; nothing is written.

    Parameters
    ----------
    raw : dict or None
        The parsed scenario file; None for the embedded default report.
    source : str
        Where the scenario came from (shown in the report).

    Returns
    -------
    Report

    Raises
    ------
    ToolboxInputError
        The scenario is not valid (unknown kind, key or value).
    """
    from .errors import ToolboxInputError
    from .scenario import KINDS

    if raw is None:
        return _default_report()
    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a TOML table")
    kind = raw.get("kind", "attitude")
    if kind not in _BUILDERS:
        raise ToolboxInputError("kind", f"unknown scenario kind {kind!r}; expected one of {sorted(KINDS)}")
    return _BUILDERS[kind](raw, source)


def write_report(file, out_dir) -> list[Path]:
    """Simulate, plot, and write report.md / report.html / figures into ``out_dir``.

    Parameters
    ----------
    file : str or Path or None
        Scenario file; None for the embedded default.
    out_dir : str or Path
        Output directory, created only once the scenario is valid and simulated.

    Returns
    -------
    list of Path
        report.html, report.md (and summary.json with a FILE), then the figures.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots._style import DPI
    from .scenario import parse_toml

    raw = parse_toml(file) if file else None
    rep = build_report(raw, source=str(file) if file else "embedded default")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    for name, fig in rep.figures:
        fig.savefig(out / name, dpi=DPI)
        plt.close(fig)
        figures.append(out / name)
    md = out / "report.md"
    md.write_text(rep.doc.markdown())
    page = out / "report.html"
    page.write_text(rep.doc.html())
    written = [page, md]
    if rep.summary is not None:
        js = out / "summary.json"
        js.write_text(json.dumps(_jsonable(rep.summary), indent=2))
        written.append(js)
    return written + figures
