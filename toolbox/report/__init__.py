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

import json
from pathlib import Path

from ._doc import Report, _jsonable, figure_samples, format_table
from .attitude import DEFAULT_COMPARISON, HYBRID_EQUATIONS, _attitude_report, _default_report
from .kinds import (_formation_report, _pointing_report, _reconfiguration_report, _relative_orbit_report,
                    _synchronization_report)

__all__ = ["format_table", "write_report", "build_report", "figure_samples", "Report", "DEFAULT_COMPARISON",
           "HYBRID_EQUATIONS"]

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
    from ..errors import ToolboxInputError
    from ..scenario import KINDS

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

    from ..io import atomic_write, check_out_dir
    from ..plots.style import DPI
    from ..scenario import parse_toml

    out = check_out_dir(out_dir, "--out")
    raw = parse_toml(file) if file else None
    rep = build_report(raw, source=str(file) if file else "embedded default")
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    for name, fig in rep.figures:  # every file through atomic_write: an interrupted report leaves no half file
        atomic_write(out / name, lambda tmp, fig=fig: fig.savefig(tmp, dpi=DPI, bbox_inches="tight", format="png"))
        plt.close(fig)
        figures.append(out / name)
    md = atomic_write(out / "report.md", lambda tmp: tmp.write_text(rep.doc.markdown()))
    page = atomic_write(out / "report.html", lambda tmp: tmp.write_text(rep.doc.html()))
    written = [page, md]
    if rep.summary is not None:
        text = json.dumps(_jsonable(rep.summary), indent=2)
        written.append(atomic_write(out / "summary.json", lambda tmp: tmp.write_text(text)))
    return written + figures

