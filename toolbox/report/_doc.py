"""The report's document model and the labels every report section shares.

:class:`Report` collects the sections of ``report.md`` / ``report.html`` and the figures in
memory; nothing is written until the whole scenario has been validated and simulated.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import html
import math

import numpy as np

from ..jsonable import jsonable as _jsonable


def figure_samples(t_final: float) -> int:
    """Number of output samples for the figures of a run.

    Parameters
    ----------
    t_final : float
        Simulated time [s].

    Returns
    -------
    int
        At least 20 per simulated second and at least 1,001, at most 20,001 so that a long run
        stays drawable; ``linspace(0, t_final, n)`` always contains t_final.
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


def _gain_text(obj) -> str:
    """'kp=1 kd=2': the scalar gains of a gains dataclass, for figure titles."""
    return " ".join(f"{k}={v}" for k, v in _gain_rows(obj) if "[" not in v and v not in ("inf", "False", "True"))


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




def _header(rep: Report, raw: dict, source: str, kind: str) -> None:
    from .. import __version__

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


