"""Registry of the thesis studies behind ``toolbox reproduce``.

Each ID maps to an ``analysis`` module whose ``run(quick=...)`` returns rows of
thesis value, measured value and relative difference.  A study is listed only
once its module exists.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import math

from .errors import ToolboxInputError

_ALL_STUDIES = {
    "table-3.2": ("analysis.table_3_2", "Static vs exponential PD+, 30 s (Section 3.5.1)"),
    "table-3.3": ("analysis.table_3_3", "Static vs exponential PD+, one orbit (Section 3.5.1)"),
    "table-3.4": ("analysis.table_3_4", "Static vs exponential PD+, 10,000 random runs"),
    "table-3.5": ("analysis.table_3_5", "Static vs variable-gain PD+, 50 s (Section 3.5.2)"),
    "table-3.6": ("analysis.table_3_6", "Static vs variable-gain PD+, one orbit (Section 3.5.2)"),
    "table-3.7": ("analysis.table_3_7", "Static vs variable-gain PD+, 10,000 random runs"),
    "table-3.8": ("analysis.table_3_8", "Output feedback, static vs variable gains (Tables 3.8-3.9)"),
    "section-4.4.1": ("analysis.section_4_4_1", "Continuous vs hybrid sliding surface (Table 4.1)"),
    "table-4.2": ("analysis.table_4_2", "Hybrid vs supervisory control (Tables 4.2-4.3)"),
    "section-4.4.3": ("analysis.section_4_4_3", "Hybrid output feedback jump times (Figure 4.9)"),
    "cart-5.1": ("analysis.cart_5_1", "Cart example: exact terminal-cost solution vs printed values"),
    "table-5.1": ("analysis.table_5_1", "Equilibrium-selection rules over random campaigns"),
    "table-5.1-baseline": ("analysis.table_5_1_baseline", "Shortest-rotation rule hit rate (Table 5.1 protocol)"),
    "table-5.2": ("analysis.table_5_2", "P+- of PD+ toward both equilibria, three manoeuvres"),
    "section-2.8.2": ("analysis.section_2_8_2", "Relative orbit models, Figures 2.8-2.12"),
    "section-6.5.1": ("analysis.section_6_5_1", "Two rigid bodies: Tables 6.1-6.2, Figures 6.1-6.3"),
    "section-6.5.2": ("analysis.section_6_5_2", "Hybrid formation attitude, Figures 6.4-6.5"),
    "table-6.3": ("analysis.table_6_3", "Translational control with I^2 action (Table 6.3)"),
    "table-6.4": ("analysis.table_6_4", "Per-axis exponential gains, random manoeuvres (Table 6.4)"),
    "section-7.3.1": ("analysis.section_7_3_1", "Nadir-pointing leader, Figures 7.2-7.5"),
    "section-7.3.2": ("analysis.section_7_3_2", "Target-pointing leader and follower, Figures 7.6-7.8"),
    "section-8.5.1": ("analysis.section_8_5_1", "Formation shaping with collision avoidance (Table 8.1)"),
    "section-8.5.2": ("analysis.section_8_5_2", "Drifting spacecraft through an arrowhead formation (Figure 8.9)"),
}


def _available() -> dict:
    out = {}
    for sid, (module, title) in _ALL_STUDIES.items():
        if importlib.util.find_spec(module) is not None:
            out[sid] = (module, title)
    return out


STUDIES = _available()


def run_study(study_id: str, quick: bool = False) -> dict:
    if study_id not in STUDIES:
        raise ToolboxInputError("study", f"unknown study {study_id!r}; see `toolbox reproduce --list`")
    module = importlib.import_module(STUDIES[study_id][0])
    kwargs = {"quick": quick} if "quick" in inspect.signature(module.run).parameters else {}
    result = module.run(**kwargs)
    result.setdefault("id", study_id)
    return {k: v for k, v in result.items() if k in ("id", "title", "rows", "provenance")}


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.4g}"


ROW_HEADERS = ["quantity", "thesis", "measured", "rel. diff", "note"]


def table_rows(result: dict) -> list[tuple]:
    """The study's rows as printable tuples (columns :data:`ROW_HEADERS`)."""
    rows = []
    for r in result["rows"]:
        rel = "-" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.2f}%"
        rows.append((r["label"], _fmt(r["thesis"]), _fmt(r["measured"]), rel, r.get("note", "")))
    return rows


def format_rows(result: dict) -> str:
    from .report import format_table

    head = f"{result['id']}: {result.get('title', '')}"
    return head + "\n" + format_table(ROW_HEADERS, table_rows(result))
