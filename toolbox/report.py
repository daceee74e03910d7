"""The design report: ``toolbox report [FILE] --out DIR`` (the ``make demo`` job).

With no FILE, the embedded default: the Section 2.8.1 spacecraft from the
Table 3.2 initial state under PD+ (3.15) against the sliding-surface law (3.17),
and the three Table 5.2 manoeuvres toward both equilibria.  With a FILE, its
law toward the equilibrium it selects and toward the other one.  Writes
``report.md``, ``report.html`` and PNG figures.
"""

from __future__ import annotations

import datetime as _dt
import html
from pathlib import Path

__all__ = ["format_table", "write_report", "DEFAULT_COMPARISON"]

#: The second law of the default report: sliding surface (3.17) with the
#: Section 4.4.1 gains kq = 1, kw = 2, gamma = 1.
DEFAULT_COMPARISON = {"law": "sliding", "kq": 1.0, "kw": 2.0, "gamma": 1.0, "equilibrium": "shortest"}


def format_table(headers, rows) -> str:
    """A plain-text table with aligned columns."""
    rows = [[str(c) for c in r] for r in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in rows)) if rows else len(str(h)) for i, h in enumerate(headers)]
    line = "  ".join(str(h).ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join([line, sep, *body])


def _md_table(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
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
                out += [f"![{b[2]}]({b[1]})", "", f"*{b[2]}*", ""]
        return "\n".join(out)

    def html(self) -> str:
        parts = [
            "<!doctype html><html><head><meta charset='utf-8'>",
            f"<title>{html.escape(self.title)}</title>",
            "<style>body{font-family:sans-serif;max-width:960px;margin:2em auto;}"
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


def _label(ctrl) -> str:
    """'pd+ (3.15) kp=2 kd=2': law, equation and the scalar gains."""
    import dataclasses

    gains = " ".join(f"{f.name}={getattr(ctrl.gains, f.name):g}" for f in dataclasses.fields(ctrl.gains)
                     if isinstance(getattr(ctrl.gains, f.name), float))
    return f"{ctrl.law.value} {ctrl.equation} {gains}"


def _functional_rows(runs: dict) -> list:
    rows = []
    for label, (ctrl, tr) in runs.items():
        f = tr.functionals
        rows.append((label, f"{ctrl.law.value} {ctrl.equation}", f"{tr.sign:+d}", f"{f['J_q']:.4f}", f"{f['J_w']:.4f}",
                     f"{f['J_p']:.4f}"))
    return rows


def _lyapunov_figure(runs: dict, path):
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(1, 1, figsize=(7.5, 3.0))
    for label, (loop, tr) in runs.items():
        V, _ = loop.lyapunov(tr)
        ax.semilogy(tr.t, np.maximum(V, 1e-16), label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("proof's V [-]")
    ax.set_title("Lyapunov functions (B.10) / (B.31) along the runs: never increasing")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(file, out_dir) -> list[Path]:
    """Simulate, plot, and write report.md / report.html into out_dir; returns the paths written."""
    import dataclasses

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import __version__
    from .plots import plot_comparison, plot_response
    from .scenario import DEFAULT_SCENARIO, controller_from_dict, load_scenario, scenario_from_dict

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(file) if file else scenario_from_dict(DEFAULT_SCENARIO, source="embedded default")
    doc = _Doc(f"Design report: {scenario.name}")
    doc.para(
        f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by spacecraft-formation-toolbox "
        f"{__version__}. Solver: {scenario.solver} (rtol={scenario.rtol:g}, atol={scenario.atol:g}; "
        f"RK4 dt={scenario.dt:g} s when noise is on)."
    )
    J = scenario.loop.body.J_B
    doc.heading("Spacecraft and manoeuvre")
    doc.table(
        ["quantity", "value"],
        [
            ("inertia J [kg m^2]", "; ".join("[" + ", ".join(f"{v:g}" for v in r) + "]" for r in J)),
            ("q0 (scalar first)", "[" + ", ".join(f"{v:+.4f}" for v in scenario.q0) + "]"),
            ("w0 [rad/s]", "[" + ", ".join(f"{v:+.4f}" for v in scenario.w0) + "]"),
            ("t_final [s]", f"{scenario.t_final:g}"),
            ("reference", scenario.loop.reference.name),
            ("measurement noise", "none" if scenario.loop.noise is None else str(scenario.loop.noise)),
        ],
    )

    runs = {}
    base = scenario.loop.controller
    tr = scenario.simulate()
    runs[f"{_label(base)}, eq. {tr.sign:+d} (chosen)"] = (base, tr, scenario.loop)
    if file:
        other = scenario.simulate(sign=-tr.sign)
        runs[f"{_label(base)}, eq. {other.sign:+d} (other equilibrium)"] = (base, other, scenario.loop)
    else:
        ctrl2 = controller_from_dict(DEFAULT_COMPARISON)
        loop2 = dataclasses.replace(scenario.loop, controller=ctrl2)
        from .sim.simulate import simulate

        tr2 = simulate(loop2, scenario.q0, scenario.w0, scenario.t_final, solver=scenario.solver, dt=scenario.dt,
                       rtol=scenario.rtol, atol=scenario.atol)
        runs[f"{_label(ctrl2)}, eq. {tr2.sign:+d}"] = (ctrl2, tr2, loop2)

    doc.heading("Performance functionals (2.124)")
    doc.para("J_q = int eps~^T eps~ dt, J_w = int e_w^T e_w dt, J_p = int tau^T tau dt, integrated as states.")
    doc.table(["run", "law", "equilibrium", "J_q", "J_w", "J_p"],
              _functional_rows({k: (c, t) for k, (c, t, _) in runs.items()}))

    written = []
    fig = plot_comparison({k: t for k, (_, t, _) in runs.items()}, title="Closed-loop comparison",
                          path=out / "comparison.png")
    plt.close(fig)
    doc.figure("comparison.png", "Attitude error, angular-velocity error, torque and running J_p (cf. Figure 3.1).")
    for i, (label, (ctrl, t, _)) in enumerate(runs.items()):
        name = f"response_{i + 1}.png"
        fig = plot_response(t, title=label, path=out / name)
        plt.close(fig)
        doc.figure(name, f"{label}: error quaternion, e_w, torque and power (cf. Figures 3.1-3.2).")
    _lyapunov_figure({k: (loop, t) for k, (_, t, loop) in runs.items()}, out / "lyapunov.png")
    doc.figure("lyapunov.png", "The proofs' Lyapunov functions along the runs.")

    if not file:
        from analysis import table_5_2

        from .reproduce import ROW_HEADERS, table_rows

        res = table_5_2.run()
        doc.heading("Equilibrium choice: Table 5.2")
        doc.para(
            "PD+ (3.15), kp = 1, kd = 2, 30 s, simulated toward both equilibria. The cheaper equilibrium is not "
            "always the nearer one: sim 1 starts at eta~ = 0 with a rate that favours -1."
        )
        doc.table(ROW_HEADERS, table_rows(res))

    md = out / "report.md"
    md.write_text(doc.markdown())
    page = out / "report.html"
    page.write_text(doc.html())
    written += [page, md]
    return written
