"""The CasADi torques of the Chapter 3 laws against the compiled kernels, and the quaternion primitives
against their NumPy counterparts, at seeded random states, references and gains."""

import math

import casadi as ca
import numpy as np
import pytest

from toolbox import symbolic as S
from toolbox.attitude.dynamics import Te, error_function
from toolbox.attitude.quaternion import error_quaternion, kinematics_matrix, qmul, rotation_matrix, skew
from toolbox.core.laws import law_torque as _law_torque, tracking_errors as _tracking_errors
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.law import Controller

INCREASING = ["exp", "power", "cosh", "1+sinh", "log", "constant"]
DECREASING = ["exp", "power", "cos-tanh", "1-tanh", "1-atan", "constant"]


def _unit(rng, n=4):
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def _spd(rng):
    M = rng.normal(size=(3, 3))
    return M @ M.T + 3 * np.eye(3)


def _gains(law, rng):
    u = lambda: float(rng.uniform(0.3, 3.0))
    if law == "pd+":
        return PDPlusGains(u(), u())
    if law == "sliding":
        return SlidingGains(u(), u(), u())
    if law == "pd+exp":
        return ExpGains(u(), u(), float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.05, 1.0)))
    a = GainFunction(INCREASING[rng.integers(6)], float(rng.uniform(0.05, 1.0)), float(rng.uniform(1.5, 4.0)))
    b = GainFunction(INCREASING[rng.integers(6)], float(rng.uniform(0.05, 1.0)), float(rng.uniform(1.5, 4.0)))
    n = DecayFunction(DECREASING[rng.integers(6)], float(rng.uniform(0.05, 1.0)), float(rng.uniform(1.5, 4.0)))
    return NonlinearGains(u(), u(), a, b, n)


@pytest.mark.parametrize("law", ["pd+", "sliding", "pd+exp", "pd+nonlinear"])
@pytest.mark.parametrize("known", [False, True])
def test_casadi_torque_equals_kernel(law, known):
    # (3.14)-(3.21): the symbolic torque is the compiled one, tracking, known disturbance and saturation included
    rng = np.random.default_rng(20 + 2 * ["pd+", "sliding", "pd+exp", "pd+nonlinear"].index(law) + known)
    n_active = 0
    for trial in range(25):
        limit = math.inf if trial % 3 else float(rng.uniform(0.05, 1.0))
        ctrl = Controller(law, _gains(law, rng), equilibrium="+", disturbance_known=known, torque_limit=limit)
        lc, p, c = ctrl.packed()
        f = S.torque_model(int(lc), tuple(int(k) for k in c))
        s = float(rng.choice([-1.0, 1.0]))
        J = _spd(rng)
        q, q_d = _unit(rng), _unit(rng)
        w, w_d, wdot_d = rng.normal(size=3), 0.3 * rng.normal(size=3), 0.1 * rng.normal(size=3)
        tk = 0.05 * rng.normal(size=3) if known else np.zeros(3)
        ref = _law_torque(lc, p, c, s, J, q, w, q_d, w_d, wdot_d, tk)
        out = f.call({"q": q, "w": w, "q_d": q_d, "w_d": w_d, "wdot_d": wdot_d, "tau_known": tk, "p": p, "s": s,
                      "J": J})
        tau = np.array(out["tau"]).ravel()
        free = np.array(out["tau_unsaturated"]).ravel()
        n_active += int(np.any(np.abs(free) > limit))
        assert np.max(np.abs(tau - ref)) <= 1e-12 * max(1.0, np.max(np.abs(ref))), (law, trial, tau, ref)
    assert n_active > 0  # the saturation branch was exercised


def test_torque_model_is_built_once_with_named_io():
    f = S.torque_model(0, (5, 5, 5))
    assert f is S.torque_model(0, (5, 5, 5))
    assert f.name_in() == ["q", "w", "q_d", "w_d", "wdot_d", "tau_known", "p", "s", "J"]
    assert f.name_out() == ["tau", "tau_unsaturated"]
    assert S.torque_model(1, (5, 5, 5)) is not f


def test_tracking_errors_equal_kernel():
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, q_d = _unit(rng), _unit(rng)
        w, w_d, wdot_d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        sym = S.tracking_errors(ca.DM(q), ca.DM(w), ca.DM(q_d), ca.DM(w_d), ca.DM(wdot_d))
        for a, b in zip(sym, _tracking_errors(q, w, q_d, w_d, wdot_d)):
            assert np.allclose(np.array(a).ravel(), b, rtol=0, atol=1e-14)


def test_quaternion_primitives_equal_numpy():
    rng = np.random.default_rng(9)
    for _ in range(10):
        q1, q2 = _unit(rng), _unit(rng)
        v, w = rng.normal(size=3), rng.normal(size=3)
        s = float(rng.choice([-1.0, 1.0]))
        num = lambda e: np.array(ca.evalf(e)).squeeze()
        assert np.allclose(num(S.skew(ca.DM(v))), skew(v), atol=1e-15)
        assert np.allclose(num(S.skew(ca.DM(v))) @ w, np.cross(v, w), atol=1e-14)
        assert np.allclose(num(S.quat_product(ca.DM(q1), ca.DM(q2))), qmul(q1, q2), atol=1e-15)
        assert np.allclose(num(S.rotation_matrix(ca.DM(q1))), rotation_matrix(q1), atol=1e-15)
        assert np.allclose(num(S.kinematics_matrix(ca.DM(q1))), kinematics_matrix(q1), atol=1e-15)
        assert np.allclose(num(S.quat_kinematics(ca.DM(q1), ca.DM(w))), kinematics_matrix(q1) @ w, atol=1e-15)
        assert np.allclose(num(S.error_quaternion(ca.DM(q2), ca.DM(q1))), error_quaternion(q2, q1), atol=1e-15)
        assert np.allclose(num(S.error_function(ca.DM(q1), s)), error_function(q1, s), atol=1e-15)
        T = num(S.error_kinematics_matrix(ca.DM(q1), s))
        assert np.allclose(T, Te(q1, s), atol=1e-15)
        # (3.5)-(3.6): T_e^T e_q = s eps/2, the identity the laws use
        assert np.allclose(T.T @ error_function(q1, s), num(S.te_eq(ca.DM(q1), s)), atol=1e-15)


@pytest.mark.parametrize("kind", INCREASING)
def test_gain_functions_match_gain_objects(kind):
    # Table 3.1: alpha and its primitive xi (xi' = alpha), and the decreasing nu, as GainFunction evaluates them
    g = GainFunction(kind, 0.7, 2.5)
    r = ca.SX.sym("r")
    a = ca.Function("a", [r], [S.alpha(g.code, g.k, g.a, r)])
    x = ca.Function("x", [r], [S.xi(g.code, g.k, g.a, r)])
    dx = ca.Function("dx", [r], [ca.gradient(S.xi(g.code, g.k, g.a, r), r)])
    for rv in (0.0, 0.3, 1.7, 4.0):
        assert float(a(rv)) == pytest.approx(float(g(rv)), rel=1e-14)
        assert float(x(rv)) == pytest.approx(float(g.xi(rv)), rel=1e-13, abs=1e-15)
        assert float(dx(rv)) == pytest.approx(float(g(rv)), rel=1e-13)
    dk = DECREASING[INCREASING.index(kind)]
    n = DecayFunction(dk, 0.7, 2.5)
    nf = ca.Function("n", [r], [S.nu(n.code, n.k, n.a, r)])
    for rv in (0.0, 0.3, 1.7, 4.0):
        assert float(nf(rv)) == pytest.approx(float(n(rv)), rel=1e-14)
