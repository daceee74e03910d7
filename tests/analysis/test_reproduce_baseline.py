"""Every `toolbox reproduce` study, quick mode: its recorded values, and a reason for every gap.

``tests/data/reproduce_quick.json`` holds each study's measured values as they
were before the toolbox's internals (schema, symbolic layer, integrators) were
reorganised. A reorganisation must not move a result: each value is held to
1e-9 relative. A bug fix that changes a value updates the file in the same
commit, and the README says which value moved and why.

Every row more than 5 % from the thesis carries a note saying why, or "cause
not found" with the search that was made. Both checks share one run per study.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from toolbox.reproduce import STUDIES

from analysis import table_4_2

BASELINE = json.loads((Path(__file__).parents[1] / "data" / "reproduce_quick.json").read_text())["studies"]

#: studies whose quick mode takes more than about 20 s on 2 cores
SLOW = {"table-4.2", "table-6.4", "section-7.3.1"}

#: studies run as independent parts, one test each (so that the two workers of ``make test`` share
#: the longest study): study -> (keyword of its ``run``, the parts).  Every part gives the same
#: number of rows, in the study's row order.
SPLIT = {"table-4.2": ("laws", tuple(table_4_2.LAWS))}

#: studies whose quick result other tests read too (tests/conftest.py shares it; all of
#: them carry xdist_group study-<id>, so they run on one worker)
SHARED = ("section-2.8.2", "section-4.4.1", "table-3.3", "table-3.6")

REL = 1e-9
LIMIT = 0.05  # |rel_diff| above which a row must say why


def unexplained(result: dict) -> list[str]:
    """Labels of rows with |rel_diff| > 5 % and an empty note."""
    return [r["label"] for r in result["rows"]
            if r["rel_diff"] is not None and abs(r["rel_diff"]) > LIMIT and not str(r.get("note", "")).strip()]


def _close(a: float, b: float) -> bool:
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b))


def test_every_study_has_a_recorded_baseline():
    assert sorted(BASELINE) == sorted(STUDIES)


def _cases():
    for s in sorted(BASELINE):
        marks = [pytest.mark.slow] if s in SLOW else []
        if s in SHARED:
            marks.append(pytest.mark.xdist_group(f"study-{s}"))
        if s in SPLIT:
            for i, part in enumerate(SPLIT[s][1]):
                yield pytest.param(s, i, marks=marks, id=f"{s}-{part}")
        else:
            yield pytest.param(s, None, marks=marks, id=s)


def _quick_run(study: str, part, quick_study) -> dict:
    """``run_study(study, quick=True)`` (the session's shared result), or the rows of one part of a split study."""
    if part is None:
        return quick_study(study)
    import importlib

    key, parts = SPLIT[study]
    return importlib.import_module(STUDIES[study][0]).run(quick=True, **{key: (parts[part],)})


@pytest.mark.parametrize("study, part", list(_cases()))
def test_quick_mode_values_unchanged_and_explained(study, part, quick_study):
    res = _quick_run(study, part, quick_study)
    rows = res["rows"]
    assert rows
    assert unexplained(res) == [], f"{study}: rows more than {LIMIT:.0%} off without a note"
    recorded = BASELINE[study]
    if part is not None:
        n_parts = len(SPLIT[study][1])
        assert len(recorded) == n_parts * len(rows), f"{study}: {n_parts} x {len(rows)} rows, {len(recorded)} recorded"
        recorded = recorded[part * len(rows):(part + 1) * len(rows)]
    assert len(rows) == len(recorded), f"{study}: {len(rows)} rows, {len(recorded)} recorded"
    moved = [(r["label"], old, r["measured"]) for old, r in zip(recorded, rows) if not _close(old, r["measured"])]
    assert moved == [], f"{study}: values moved (row, recorded, now): {moved}"


def test_the_comparison_can_fail():
    assert _close(1.0, 1.0 + 1e-10)
    assert not _close(1.0, 1.0 + 1e-8)
    assert not _close(0.0, 1e-300)


def test_unexplained_finds_an_empty_note():
    rows = [{"label": "a", "rel_diff": 0.2, "note": ""}, {"label": "b", "rel_diff": 0.2, "note": "why"},
            {"label": "c", "rel_diff": 0.01, "note": ""}, {"label": "d", "rel_diff": None, "note": ""},
            {"label": "e", "rel_diff": -0.06, "note": "  "}]
    assert unexplained({"rows": rows}) == ["a", "e"]
