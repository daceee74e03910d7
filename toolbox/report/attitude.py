"""Reports of ``kind = "attitude"``: the Chapter 3 laws, the hybrid and output-feedback laws, the default."""

from __future__ import annotations

import dataclasses
import datetime as _dt

import numpy as np

from ._doc import (Report, _Doc, _gain_rows, _header, _label, _law_section, _summary_section, _value_text,
                   figure_samples)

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

def _adaptive(sc) -> bool:
    return sc.solver in ("DOP853", "RK45") or (sc.solver == "auto" and sc.loop.noise is None)


def _output_options(sc) -> dict:
    """Options that sample a run of ``sc`` for the figures without changing its integration.

    Adaptive solvers get a uniform ``t_eval`` grid of :func:`figure_samples` points (their steps
    do not depend on it); the fixed-step RK4 records every step, decimated by ``record_every``
    only beyond :func:`figure_samples` steps.
    """
    n = figure_samples(sc.t_final)
    if _adaptive(sc):
        return {"t_eval": np.linspace(0.0, sc.t_final, n)}
    steps = int(round(sc.t_final / sc.dt))
    return {"record_every": max(1, steps // (n - 1))}


def _manoeuvre_rows(sc) -> list:
    """(quantity, value) rows of an attitude scenario: inertia, initial state, horizon, reference, noise."""
    return [
        ("inertia J [kg m^2]", "; ".join("[" + ", ".join(f"{v:g}" for v in r) + "]" for r in sc.loop.body.J_B)),
        ("q0 (scalar first)", "[" + ", ".join(f"{v:+.4f}" for v in sc.q0) + "]"),
        ("w0 [rad/s]", "[" + ", ".join(f"{v:+.4f}" for v in sc.w0) + "]"),
        ("t_final [s]", f"{sc.t_final:g}"),
        ("reference", sc.loop.reference.name),
        ("measurement noise", "none" if sc.loop.noise is None else str(sc.loop.noise)),
    ]


def _attitude_report(raw: dict, source: str) -> Report:
    from ..plots import plot_comparison, plot_hybrid_states, plot_response
    from ..scenario import scenario_from_dict, simulate_any

    sc = scenario_from_dict(raw, source=source)
    summary = simulate_any(raw, source=source)
    dense = _output_options(sc)
    rep = Report(_Doc(f"Design report: {sc.name}"))
    _header(rep, raw, source, "attitude")
    rep.doc.heading("Spacecraft and manoeuvre")
    rep.doc.table(["quantity", "value"], _manoeuvre_rows(sc) + [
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
    from ..plots.style import figure, finish, legend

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
    from ..plots import plot_comparison, plot_response
    from ..reproduce import ROW_HEADERS, run_study, table_rows
    from ..scenario import DEFAULT_SCENARIO, controller_from_dict, scenario_from_dict
    from ..sim.simulate import simulate

    sc = scenario_from_dict(DEFAULT_SCENARIO, source="embedded default")
    rep = Report(_Doc(f"Design report: {sc.name}"))
    from .. import __version__

    rep.doc.para(
        f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by spacecraft-formation-toolbox "
        f"{__version__}. Solver: {sc.solver} (rtol={sc.rtol:g}, atol={sc.atol:g}; "
        f"RK4 dt={sc.dt:g} s when noise is on)."
    )
    rep.doc.heading("Spacecraft and manoeuvre")
    rep.doc.table(["quantity", "value"], _manoeuvre_rows(sc))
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
    res = run_study("table-5.2")
    rep.doc.heading("Equilibrium choice: Table 5.2")
    rep.doc.para(
        "PD+ (3.15), kp = 1, kd = 2, 30 s, simulated toward both equilibria. The cheaper equilibrium is not "
        "always the nearer one: sim 1 starts at eta~ = 0 with a rate that favours -1."
    )
    rep.doc.table(ROW_HEADERS, table_rows(res))
    return rep


