"""Section 2.8.2 study (analysis/section_2_8_2.py) and its notebook."""

import math
from pathlib import Path

import pytest

from toolbox.orbit import R_EARTH

ROOT = Path(__file__).resolve().parents[2]


#: the reproduce baseline's run of the study, shared (tests/conftest.py): these tests run on its worker
pytestmark = pytest.mark.xdist_group("study-section-2.8.2")


@pytest.fixture(scope="module")
def result(quick_study):
    return quick_study("section-2.8.2")  # section_2_8_2.run(), as toolbox reproduce runs it


@pytest.mark.slow
def test_rows_and_numbers(result):
    rows = result["rows"]
    assert all(set(r) == {"label", "thesis", "measured", "rel_diff", "note"} for r in rows)
    # unperturbed: closed-form along-track drift 4 * 3 pi * 2 (100/r)^2 r (see test_relative)
    r = R_EARTH + 250e3
    drift = result["cases"]["unperturbed"]["max_drift_m"]
    assert drift == pytest.approx(12 * math.pi * 2 * 100.0**2 / r, rel=0.02)
    # drag: follower sinks and moves ahead (the thesis's sign, opposite to Kristiansen et al. 2007)
    x, y, _ = result["cases"]["drag"]["final_rho_L"]
    assert x < -100.0 and y > 1000.0
    signs = [r for r in rows if r["label"].startswith("drag: sign")]
    assert len(signs) == 2 and all(r["measured"] == r["thesis"] for r in signs)
    assert result["checks"]["truth_rel_error"] < 1e-6
    assert result["checks"]["body_rel_difference"] < 1e-6


@pytest.mark.slow
def test_figures(result):
    import matplotlib

    matplotlib.use("Agg")
    from analysis import section_2_8_2

    figs = section_2_8_2.figures(result)
    assert set(figs) == {"figure_2.8", "figure_2.9", "figure_2.10", "figure_2.11", "figure_2.12"}
    for fig in figs.values():
        for ax in fig.axes:
            assert "[" in ax.get_ylabel() and ax.get_legend() is not None
        assert "[" in fig.axes[-1].get_xlabel()
    import matplotlib.pyplot as plt

    plt.close("all")
