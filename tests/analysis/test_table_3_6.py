"""Table 3.6: the Table 3.5 laws over one orbital period (5896 s), listed by ``toolbox reproduce``."""

import numpy as np
import pytest

from analysis import table_3_6
from toolbox.reproduce import STUDIES


def _rows(result):
    return {r["label"]: r for r in result["rows"]}


def test_table_3_6_is_registered():
    assert STUDIES["table-3.6"][0] == "analysis.table_3_6"


@pytest.mark.slow
@pytest.mark.xdist_group("study-table-3.6")
def test_table_3_6_noise_free_rows_and_noise_increments(quick_study):
    res = quick_study("table-3.6")  # table_3_6.run(quick=True), shared with the reproduce baseline
    rows = _rows(res)
    # Table 3.6 noise-free J_q, J_w: within 1.1 % of the printed 4.149/0.469 (static) and 4.152/0.822
    # (variable) from the Section 3.5.3 state (eta(0) = +0.3772), as Table 3.5 is
    for law in ("Static PD+", "Variable PD+"):
        for key in ("J_q", "J_w"):
            assert abs(rows[f"{law} {key} (noise-free)"]["rel_diff"]) < 0.011, (law, key)
    # static PD+ without noise: dV/dt = -kd |w|^2, so J_w = V(0)/kd exactly (kp = 1.8, kd = 3),
    # V(0) = 1/2 w0^T J w0 + kp (1 - |eta0|)
    from analysis._section_3_5 import Q0_352, W0

    w0 = np.asarray(W0)
    V0 = 0.5 * w0 @ np.diag([4.35, 4.33, 3.664]) @ w0 + 1.8 * (1.0 - abs(Q0_352[0]))
    assert rows["Static PD+ J_w (noise-free)"]["measured"] == pytest.approx(V0 / 3.0, rel=1e-6)
    # noise-free, the orbit adds nothing after the 50 s manoeuvre: J_p equals Table 3.5's noise-free
    # static J_p (0.833, README table), to the 3 printed digits
    assert rows["Static PD+ J_p (noise-free)"]["measured"] == pytest.approx(0.833, abs=1e-3)
    # with the Section 2.8.1 noise the orbit adds far more J_p than the thesis's increments
    # (+0.166 static, +0.017 variable): more than 20x for both laws (README: 26x and 72x with the default box)
    for law, inc in table_3_6.INCREMENT.items():
        clean = res["raw"][law]["noise_free"]["J_p"]
        noisy = res["raw"][law]["noisy"][0]["J_p"]
        assert noisy - clean > 20 * inc, law
    # every row off by more than 5 % says why
    for r in res["rows"]:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
            assert "thesis" in r["note"] and "increment" in r["note"], r["label"]
