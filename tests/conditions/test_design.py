"""design(): pinned gains honoured, bad keywords rejected, never an infeasible answer, well damped by default."""

import math

import pytest

from toolbox.conditions import design
from toolbox.conditions.design import ZETA_MIN, damping_ratio
from toolbox.conditions.params import Bounds
from toolbox.control.gains import PDPlusGains
from toolbox.errors import ToolboxInputError

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)


def test_damping_ratio_is_the_pd_linearization():
    """j theta'' + kd theta' + kp/4 theta = 0 per principal axis (theta = 2 eps): zeta = kd / sqrt(j kp), capped at 1."""
    for kp, kd in ((1.0, 2.0), (9.37, 0.57), (4.0, 1.0), (1.0, 4.0)):
        z = min(min(kd / math.sqrt(j * kp), 1.0) for j in (4.35, 4.33, 3.664))
        assert damping_ratio(PDPlusGains(kp, kd), B) == pytest.approx(z, rel=1e-9, abs=1e-12)


def test_pinned_gain_is_returned_exactly():
    g, v = design("C3.1", B, kd=3.0)
    assert g.kd == 3.0 and v.feasible
    g, v = design("C3.1", B, kp=1.0)
    assert g.kp == 1.0 and v.feasible


@pytest.mark.parametrize("theorem", ["C3.1", "3.9", "4.1"])
def test_default_design_is_well_damped(theorem):
    g, v = design(theorem, B)
    assert v.feasible
    assert damping_ratio(g, B) >= ZETA_MIN - 1e-12


def test_min_gains_is_lightly_damped_and_damped_is_not():
    g_min, _ = design("C3.1", B, objective="min-gains")
    g_def, _ = design("C3.1", B)
    assert damping_ratio(g_min, B) < 0.1 < ZETA_MIN <= damping_ratio(g_def, B)
    # the numbers the README quotes
    assert (g_def.kp, g_def.kd) == (pytest.approx(0.9714, rel=1e-3), pytest.approx(2.0749, rel=1e-3))
    assert (g_min.kp, g_min.kd) == (pytest.approx(14.573, rel=1e-3), pytest.approx(0.015172, rel=1e-3))


@pytest.mark.parametrize("kwargs, field", [
    ({"foo": 1.0}, "foo"),
    ({"objective": "fast"}, "objective"),
    ({"objective": "lmi"}, "objective"),
    ({"margin": -0.1}, "margin"),
    ({"kd": -1.0}, "kd"),
])
def test_bad_keywords_are_rejected(kwargs, field):
    with pytest.raises(ToolboxInputError) as e:
        design("C3.1", B, **kwargs)
    assert e.value.field.endswith(field)


def test_an_infeasible_answer_is_an_error():
    """4.3 with kp pinned at 1 is below kp* = 4 (2 kd + j_M A + 2 j_M beta_w) (B.223) for every kd."""
    with pytest.raises(ToolboxInputError, match="no feasible gains for Theorem 4.3"):
        design("4.3", B, kp=1.0)


@pytest.mark.parametrize("theorem", ["3.5", "4.3", "3.11"])
def test_design_meets_the_conditions(theorem):
    b = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0, residual=0.01 if theorem == "3.5" else None)
    g, v = design(theorem, b)
    assert v.feasible, str(v)


def test_more_than_two_free_gains_must_be_pinned():
    """The Chapter 6 cascade gains (kp, kd, kpt, kdt): design names the free gains instead of searching 4-D."""
    with pytest.raises(ToolboxInputError, match="at most two gains"):
        design("6.4", B)
