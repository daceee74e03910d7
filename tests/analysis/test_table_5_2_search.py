"""The Table 5.2 ||e_f+-|| search: readings of (5.33)-(5.34) and weights (analysis/table_5_2_search.py)."""

import numpy as np
import pytest

from analysis.table_5_2 import CASES
from analysis.table_5_2_search import READINGS, search, terminal_norms
from toolbox.attitude.quaternion import from_euler
from toolbox.selection import optimal_rule


@pytest.mark.parametrize("er", ["eps", "angle"])
def test_rederived_identity_weights_equal_the_rule(er):
    n = terminal_norms("re-derived", er, 1.0)
    k = 0
    for c in CASES.values():
        ev = optimal_rule(from_euler(*c["euler"], degrees=True), c["w0"], error_reading=er).evidence
        assert n[k] == pytest.approx(ev["e_f_plus_norm"], rel=1e-10)
        assert n[k + 1] == pytest.approx(ev["e_f_minus_norm"], rel=1e-10)
        k += 2


def test_only_ratio_ch_q_matters():
    # mixed-H (c_h = 1/6) with Q = rho I equals re-derived (1/12) with 2 rho I
    assert np.allclose(terminal_norms("mixed-H", "eps", 0.7), terminal_norms("re-derived", "eps", 1.4), rtol=1e-13)


@pytest.mark.slow
def test_no_reading_reproduces_the_printed_norms():
    rows = search()
    assert len(rows) == len(READINGS) * 2 * 4
    fixed = [r for r in rows if r["t_final"] == 30.0]
    best = min(fixed, key=lambda r: r["max_rel_err"])
    # closest at the table's 30 s: eps reading (re-derived, or mixed-H with half the weight), diagonal Q, 3.7 %
    assert best["error_reading"] == "eps" and best["max_rel_err"] == pytest.approx(0.037, abs=0.001)
    # a free horizon makes c_w t_f and c_h t_f^3 rho two free parameters: every reading then gives 3.0 % (eps)
    free = [r["max_rel_err"] for r in rows if r["t_final"] != 30.0 and r["error_reading"] == "eps"]
    assert free == pytest.approx([0.0298] * 4, abs=0.0005)
    assert all(r["max_rel_err"] > 0.029 for r in rows)
    # the eps reading ties sim 2 for every diagonal Q: |e_f+| = |e_f-| (printed 5.10e-3 / 5.18e-3)
    assert all(abs(r["norms"][2] - r["norms"][3]) < 1e-15 for r in rows if r["error_reading"] == "eps")
    ident = [r for r in rows if r["weights"] == "Q = R = I" and r["reading"] == "re-derived"]
    assert [round(r["max_rel_err"], 3) for r in ident] == [0.181, 2.767]  # eps, angle (the table's 18 % / 277 %)
    assert min(r["max_rel_err"] for r in fixed if r["error_reading"] == "angle") == pytest.approx(0.471, abs=0.001)
    assert min(r["max_rel_err"] for r in rows if r["error_reading"] == "angle") == pytest.approx(0.439, abs=0.001)
