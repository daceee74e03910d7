"""Section 5.2 statistical rules (5.13)-(5.19)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from toolbox.attitude.quaternion import qmul, from_angle_axis
from toolbox.errors import ToolboxInputError
from toolbox.selection import (
    SelectionResult,
    StatisticalCase,
    attitude_error_functional,
    control_functional,
    statistical_rule,
    weighted_choice,
)


def _unit(q):
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q)


def test_section_5_4_1_worked_example():
    # thesis Section 5.4.1: 1(-0.3772) - 70 * 0.5 * eps^T w = 0.0096 > 0 -> e_q+ (Case 1, |w| = 0.05)
    q0 = _unit([-0.3772, -0.4329, 0.6645, 0.4783])  # printed to 4 digits; |q| = 1 + 7e-6
    w0 = [0.0212, -0.0283, 0.0354]
    res = statistical_rule(q0, w0)
    assert res.method == "statistical/case1"
    assert res.evidence["w_norm"] == pytest.approx(0.05, abs=1e-4)
    assert res.evidence["score"] == pytest.approx(0.0096, abs=1e-4)
    assert res.choice == 1


def test_cutoffs_choose_case():
    q0 = from_angle_axis(1.0, [0, 0, 1])
    for wn, case in ((0.05, 1), (0.1, 2), (0.2, 2), (0.4, 3), (1.0, 3)):
        assert statistical_rule(q0, [wn, 0, 0]).evidence["case"] == case


def test_case_formulas():
    # eta = cos(0.5) > 0, rotation about z; w about z with sign controlling eta_dot = -1/2 eps^T w
    q0 = from_angle_axis(1.0, [0, 0, 1])
    eps3 = np.sin(0.5)
    # Case 2 (5.14): the sign of eta_dot decides, regardless of eta
    assert statistical_rule(q0, [0, 0, 0.2]).choice == -1  # eta_dot < 0
    assert statistical_rule(q0, [0, 0, -0.2]).choice == 1
    # (5.15): eta_dot = 0 -> sign of eta
    assert statistical_rule(q0, [0.2, 0, 0]).choice == 1
    assert statistical_rule(-q0, [0.2, 0, 0]).choice == -1
    # Case 3 (5.16): opposite of eta regardless of eta_dot
    assert statistical_rule(q0, [0, 0, 1.0]).choice == -1
    assert statistical_rule(q0, [0, 0, -1.0]).choice == -1
    assert statistical_rule(-q0, [0, 0, 1.0]).choice == 1
    # (5.17): eta = 0 -> sign of eta_dot
    q90 = np.array([0.0, 1.0, 0.0, 0.0])
    assert statistical_rule(q90, [-1.0, 0, 0]).choice == 1  # eta_dot = +0.5
    assert statistical_rule(q90, [1.0, 0, 0]).choice == -1
    # Case 1 (5.13): score = k_eta eta + k_eta_dot eta_dot
    r = statistical_rule(q0, [0, 0, 0.05], k_eta=2.0, k_eta_dot=10.0)
    assert r.evidence["score"] == pytest.approx(2 * np.cos(0.5) - 10 * 0.5 * eps3 * 0.05, rel=1e-14)


def test_forced_case_and_desired_attitude():
    q_d = from_angle_axis(0.3, [1, 0, 0])
    q = qmul(q_d, from_angle_axis(2.5, [0, 1, 0]))
    r = statistical_rule(q, [0, 0.2, 0], q_d=q_d, case=StatisticalCase.CASE1)
    assert r.evidence["eta"] == pytest.approx(np.cos(1.25), abs=1e-12)
    assert r.evidence["case"] == 1


@settings(max_examples=80, deadline=None)
@given(v=st.lists(st.floats(-1, 1), min_size=4, max_size=4), w=st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_antisymmetry(v, w):
    # q and -q are the same attitude; eta and eta_dot flip sign, so every case flips the choice
    n = np.linalg.norm(v)
    if n < 1e-3:
        return
    q = np.asarray(v) / n
    a, b = statistical_rule(q, w), statistical_rule(-q, w)
    eta, etad = a.evidence["eta"], a.evidence["eta_dot"]
    ties = {1: a.evidence.get("score", 1.0) == 0.0, 2: etad == 0.0 and eta == 0.0, 3: eta == 0.0 and etad == 0.0}
    if not ties[a.evidence["case"]]:
        assert a.choice == -b.choice


def test_weighted_criterion():
    # (5.19): theta = 1 -> energy only, theta = 0 -> attitude error only
    assert weighted_choice(1.0, 2.0, 5.0, 1.0, theta=1.0).choice == 1
    assert weighted_choice(1.0, 2.0, 5.0, 1.0, theta=0.0).choice == -1
    r = weighted_choice(1.0, 2.0, 5.0, 1.0, theta=0.25)
    assert r.evidence["J_plus"] == pytest.approx(0.25 * 1 + 0.75 * 5)
    assert r.evidence["J_minus"] == pytest.approx(0.25 * 2 + 0.75 * 1)
    with pytest.raises(ToolboxInputError, match="theta"):
        weighted_choice(1, 1, 1, 1, theta=1.5)


def test_functionals():
    # (5.12)/(5.18) on tau = [t, 0, 0]: int_0^2 t^2 dt = 8/3 (trapezoid error O(h^2))
    t = np.linspace(0, 2, 2001)
    tau = np.column_stack((t, 0 * t, 0 * t))
    assert control_functional(t, tau) == pytest.approx(8 / 3, rel=1e-6)
    assert attitude_error_functional(t, np.ones((t.size, 3))) == pytest.approx(6.0, rel=1e-12)


def test_input_validation():
    with pytest.raises(ToolboxInputError) as ei:
        statistical_rule([1.0, 0.1, 0, 0], [0, 0, 0])
    assert ei.value.field == "q0"
    with pytest.raises(ToolboxInputError) as ei:
        statistical_rule([1.0, 0, 0, 0], [0, 0])
    assert ei.value.field == "w0"
    with pytest.raises(ToolboxInputError, match="w_c2"):
        statistical_rule([1.0, 0, 0, 0], [0, 0, 0], w_c1=0.5, w_c2=0.4)
    with pytest.raises(ToolboxInputError, match="case"):
        statistical_rule([1.0, 0, 0, 0], [0, 0, 0], case=4)
    with pytest.raises(TypeError):
        statistical_rule([1.0, 0, 0, 0], [0, 0, 0], k_etadot=1.0)


def test_result_is_frozen():
    r = statistical_rule([1.0, 0, 0, 0], [0, 0, 0])
    assert isinstance(r, SelectionResult) and r.choice == 1
    with pytest.raises(Exception):
        r.choice = -1
    with pytest.raises(TypeError):
        r.evidence["eta"] = 3.0
    with pytest.raises(ValueError):
        SelectionResult(0, "x", {})
