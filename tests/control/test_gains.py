"""Gains and the Table 3.1 gain functions (toolbox.control.gains).

Table 3.1 (OCR, thesis line ~2637) lists alpha, its primitive xi and the decay nu.  The
OCR garbles the xi column for 1 + sinh (it prints "(1/k) cosh(k x^T x) + |x| - 1", which is
not 0 at 0); the tests check the defining property xi(r) = int_0^r alpha(s) ds instead of a
transcription, so they hold whatever the printed column says.
"""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.integrate import quad

from toolbox.core.laws import LAW_PD, LAW_SLIDING, P_SIZE
from toolbox.control.gains import (
    DecayFunction,
    ExpGains,
    GainFunction,
    Law,
    NonlinearGains,
    PDPlusGains,
    SlidingGains,
    gains_for_law,
)
from toolbox.control.law import Controller

INCREASING = ["exp", "power", "cosh", "1+sinh", "log", "constant"]
DECREASING = ["exp", "power", "cos-tanh", "1-tanh", "1-atan", "constant"]
RATES = [0.3, 1.0, 2.5]
R_GRID = np.linspace(0.0, 4.0, 401)  # |e_q|^2 is in [0, 4]; |e_w|^2 small -> same range covers both


def _fn(cls, kind, k):
    return cls(kind, k, 2.0) if kind == "power" else cls(kind, k)


@pytest.mark.parametrize("k", RATES)
@pytest.mark.parametrize("kind", INCREASING)
def test_alpha_and_xi(kind, k):
    f = _fn(GainFunction, kind, k)
    assert float(f(0.0)) == 1.0  # alpha(0) = 1 exactly
    assert float(f.xi(0.0)) == 0.0  # xi(0) = 0 exactly
    a = f(R_GRID)
    if kind == "constant":
        np.testing.assert_array_equal(a, 1.0)
        np.testing.assert_array_equal(f.xi(R_GRID), R_GRID)
    else:
        assert np.all(np.diff(a) > 0)  # strictly increasing on [0, 4]
        assert float(f(30.0)) > float(f(4.0)) > 1.0  # keeps growing past [0, 4] (Theorem 3.10: alpha -> inf)
    # xi' = alpha: central difference, h = 1e-6 (truncation ~ h^2 alpha'' ~ 1e-9 relative)
    r = R_GRID[1:-1]
    h = 1e-6
    dxi = (f.xi(r + h) - f.xi(r - h)) / (2 * h)
    np.testing.assert_allclose(dxi, f(r), rtol=1e-7)
    # and xi(r) = int_0^r alpha by quadrature at a few points
    for rr in (0.5, 1.7, 4.0):
        val, _ = quad(lambda s: float(f(s)), 0.0, rr, epsabs=1e-13, epsrel=1e-13)
        assert float(f.xi(rr)) == pytest.approx(val, rel=1e-11)


@pytest.mark.parametrize("k", RATES)
@pytest.mark.parametrize("kind", DECREASING)
def test_nu(kind, k):
    f = _fn(DecayFunction, kind, k)
    assert float(f(0.0)) == 1.0  # nu(0) = 1
    v = f(R_GRID)
    assert np.all(v > 0) and np.all(v <= 1.0)  # nu : [0, inf) -> (0, 1]
    if kind == "constant":
        np.testing.assert_array_equal(v, 1.0)
    else:
        assert np.all(np.diff(v) < 0)  # strictly decreasing
        assert float(f(1e4)) < 1e-3  # nu -> 0 (slowest: 1 - 2/pi atan(0.3e4) = 2.1e-4)


def test_table_3_1_reference_values():
    # closed forms of Table 3.1 at r = 0.5, k = 2, a = 3 (hand-evaluated)
    r, k = 0.5, 2.0
    assert float(GainFunction("exp", k)(r)) == pytest.approx(math.e, rel=1e-15)
    assert float(GainFunction("exp", k).xi(r)) == pytest.approx((math.e - 1) / 2, rel=1e-15)
    assert float(GainFunction("power", k, 3.0)(r)) == pytest.approx(3.0, rel=1e-15)
    assert float(GainFunction("power", k, 3.0).xi(r)) == pytest.approx(2 / (2 * math.log(3)), rel=1e-15)
    assert float(GainFunction("cosh", k)(r)) == pytest.approx(math.cosh(1), rel=1e-15)
    assert float(GainFunction("cosh", k).xi(r)) == pytest.approx(math.sinh(1) / 2, rel=1e-15)
    assert float(GainFunction("1+sinh", k)(r)) == pytest.approx(1 + math.sinh(1), rel=1e-15)
    assert float(GainFunction("1+sinh", k).xi(r)) == pytest.approx((math.cosh(1) - 1) / 2 + 0.5, rel=1e-15)
    assert float(GainFunction("log", k)(r)) == pytest.approx(math.log(math.e + 1), rel=1e-15)
    u = math.e + 1
    assert float(GainFunction("log", k).xi(r)) == pytest.approx((u * math.log(u) - u) / 2, rel=1e-14)
    assert float(DecayFunction("exp", k)(r)) == pytest.approx(math.exp(-1), rel=1e-15)
    assert float(DecayFunction("power", k, 3.0)(r)) == pytest.approx(1 / 3, rel=1e-15)
    assert float(DecayFunction("cos-tanh", k)(r)) == pytest.approx(math.cos(math.pi / 2 * math.tanh(1)), rel=1e-15)
    assert float(DecayFunction("1-tanh", k)(r)) == pytest.approx(1 - math.tanh(1), rel=1e-15)
    assert float(DecayFunction("1-atan", k)(r)) == pytest.approx(1 - 2 / math.pi * math.atan(1), rel=1e-15)


@given(st.floats(1.0001, 50.0), st.floats(0.01, 10.0), st.floats(0.0, 4.0))
def test_power_base_property(a, k, r):
    # a^(k r) = exp(k r ln a): alpha(r) >= 1, nu(r) = 1/alpha(r)
    al = float(GainFunction("power", k, a)(r))
    nu = float(DecayFunction("power", k, a)(r))
    assert al >= 1.0
    assert al * nu == pytest.approx(1.0, rel=1e-13)


def test_vectorised_evaluation_shape():
    f = GainFunction("cosh", 1.0)
    out = f(np.zeros((2, 3)))
    assert out.shape == (2, 3)
    np.testing.assert_array_equal(out, 1.0)


# ---------------------------------------------------------------------------
# gain dataclasses and packing
# ---------------------------------------------------------------------------
def test_defaults_and_coercion():
    g = PDPlusGains(kp=1, kd=2)
    assert (g.kp, g.kd) == (1.0, 2.0) and isinstance(g.kp, float)
    s = SlidingGains()
    assert (s.kq, s.kw, s.gamma) == (1.0, 2.0, 1.0)
    e = ExpGains()
    assert (e.kp, e.kd, e.k1, e.k2) == (1.0, 1.6, 1.0, 1.0)
    n = NonlinearGains()
    assert (n.kp, n.kd, n.alpha.kind, n.nu.kind) == (0.7, 2.3, "cosh", "1-tanh")


def test_gains_are_frozen():
    g = PDPlusGains()
    with pytest.raises(AttributeError):
        g.kp = 5.0
    assert g.kp == 1.0


@pytest.mark.parametrize(
    "law, cls",
    [("pd+", PDPlusGains), ("sliding", SlidingGains), ("pd+exp", ExpGains), ("pd+nonlinear", NonlinearGains)],
)
def test_gains_for_law(law, cls):
    assert gains_for_law(law) is cls
    assert Law.parse(law).value == law


def test_packed_parameters():
    law, p, c = Controller(gains=PDPlusGains(1.5, 2.5), torque_limit=0.3).packed()
    assert law == LAW_PD and p.shape == (P_SIZE,)
    assert (p[0], p[1], p[9]) == (1.5, 2.5, 0.3)
    np.testing.assert_array_equal(c, [5, 5, 5])  # constant alpha, beta, nu
    law, p, c = Controller(law="sliding", gains=SlidingGains(0.5, 3.0, 0.7)).packed()
    assert law == LAW_SLIDING
    assert (p[0], p[1], p[8], p[9]) == (0.5, 3.0, 0.7, math.inf)
    law, p, c = Controller(law="pd+exp", gains=ExpGains(1.0, 1.6, 0.4, 0.9)).packed()
    assert law == LAW_PD and (p[2], p[4]) == (0.4, 0.9)
    np.testing.assert_array_equal(c, [0, 0, 5])
    g = NonlinearGains(alpha=GainFunction("power", 0.5, 3.0), beta=GainFunction("log", 2.0), nu=DecayFunction("1-atan", 4.0))
    law, p, c = Controller(law="pd+nonlinear", gains=g).packed()
    np.testing.assert_array_equal(p[2:8], [0.5, 3.0, 2.0, math.e, 4.0, math.e])
    np.testing.assert_array_equal(c, [1, 4, 4])


def test_controller_equation_numbers():
    assert Controller().equation == "(3.15)"
    assert Controller(disturbance_known=True).equation == "(3.14)"
    assert Controller(law="sliding", gains=SlidingGains()).equation == "(3.17)"
    assert Controller(law="pd+exp", gains=ExpGains(), disturbance_known=True).equation == "(3.18)"
    assert Controller(law="pd+nonlinear", gains=NonlinearGains()).equation == "(3.21)"
