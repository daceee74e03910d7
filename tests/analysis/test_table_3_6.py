"""Table 3.6: the Table 3.5 laws over one orbital period (5896 s), listed by ``toolbox reproduce``."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


def test_the_variable_law_at_the_equilibrium_is_pd_plus_with_kp_0_7_kd_2_3():
    # (3.21) with alpha = cosh, nu = 1 - tanh: alpha(0) = nu(0) = 1, so near the equilibrium its torque is
    # PD+'s with kp = 0.7, kd = 2.3, to first order in the (measurement) error
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.core.laws import law_torque

    from analysis.table_3_5 import CONTROLLERS

    J = np.diag([4.35, 4.33, 3.664])
    d = 1e-7
    q = np.array([1.0, 2 * d, -d, 3 * d])
    q /= np.linalg.norm(q)
    w = np.array([d, 2 * d, -d])
    zero = np.zeros(3)
    qd = np.array([1.0, 0.0, 0.0, 0.0])

    def tau(ctrl):
        law, p, c = ctrl.packed()
        return law_torque(law, p, c, 1.0, J, q, w, qd, zero, zero, zero)

    assert tau(CONTROLLERS["Variable PD+"]) == pytest.approx(tau(Controller("pd+", PDPlusGains(0.7, 2.3))), rel=1e-6)


@given(sigma_q=st.floats(1e-4, 1.0), sigma_w=st.floats(0.0, 1.0))
@settings(max_examples=50, deadline=None)
def test_no_white_measurement_noise_gives_the_printed_increment_ratio(sigma_q, sigma_w):
    # what noise adds to J_p once settled is sum_i (a^2 var_eps + b^2 var_w) (a = kp/2, b = kd): static
    # (1.8, 3) over variable (0.7, 2.3 at the equilibrium) is at most max((1.8/0.7)^2, (3/2.3)^2) = 6.61 for any
    # noise levels; the printed increments (+0.166, +0.017) have the ratio 9.8
    from toolbox.control.gains import PDPlusGains
    from toolbox.sim.noise import MeasurementNoise

    from analysis.table_4_2 import feedthrough_jp_rate

    noise = MeasurementNoise(sigma_q=sigma_q, sigma_w=sigma_w)
    ratio = feedthrough_jp_rate("pd+", PDPlusGains(1.8, 3.0), noise) / feedthrough_jp_rate("pd+", PDPlusGains(0.7, 2.3),
                                                                                             noise)
    assert (3.0 / 2.3) ** 2 * (1 - 1e-12) <= ratio <= (1.8 / 0.7) ** 2 * (1 + 1e-12)
    printed = table_3_6.INCREMENT["Static PD+"] / table_3_6.INCREMENT["Variable PD+"]
    assert printed == pytest.approx(9.76, abs=0.01) and printed > 1.4 * (1.8 / 0.7) ** 2
