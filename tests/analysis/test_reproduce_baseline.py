"""Every `toolbox reproduce` study, quick mode, against its recorded values.

``tests/data/reproduce_quick.json`` holds each study's measured values as they
were before the toolbox's internals (schema, symbolic layer, integrators) were
reorganised. A reorganisation must not move a result: each value is held to
1e-9 relative. A bug fix that changes a value updates the file in the same
commit, and the README says which value moved and why.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from toolbox.reproduce import STUDIES, run_study

BASELINE = json.loads((Path(__file__).parents[1] / "data" / "reproduce_quick.json").read_text())["studies"]

#: studies whose quick mode takes more than about 20 s on 2 cores
SLOW = {"table-3.4", "table-3.7", "table-4.2", "table-6.4", "section-7.3.1"}

REL = 1e-9


def _close(a: float, b: float) -> bool:
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b))


def test_every_study_has_a_recorded_baseline():
    assert sorted(BASELINE) == sorted(STUDIES)


@pytest.mark.parametrize(
    "study", [pytest.param(s, marks=pytest.mark.slow) if s in SLOW else s for s in sorted(BASELINE)]
)
def test_quick_mode_values_unchanged(study):
    rows = run_study(study, quick=True)["rows"]
    recorded = BASELINE[study]
    assert len(rows) == len(recorded), f"{study}: {len(rows)} rows, {len(recorded)} recorded"
    moved = [(r["label"], old, r["measured"]) for old, r in zip(recorded, rows) if not _close(old, r["measured"])]
    assert moved == [], f"{study}: values moved (row, recorded, now): {moved}"


def test_the_comparison_can_fail():
    assert _close(1.0, 1.0 + 1e-10)
    assert not _close(1.0, 1.0 + 1e-8)
    assert not _close(0.0, 1e-300)
