"""The Appendix B Lyapunov functions in CasADi: V along a simulated PD+ trajectory, and the chain-rule
derivative against the proofs' closed forms (B.12), (B.35), (B.73)."""

import math

import numpy as np
import pytest

from toolbox import symbolic as S
from toolbox.attitude.dynamics import RigidBody
from toolbox.attitude.quaternion import from_euler
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.sim.simulate import ClosedLoop, simulate

J_SC = np.diag([4.35, 4.33, 3.664])
NL = NonlinearGains(2.0, 3.0, GainFunction("1+sinh", 0.3), GainFunction("log", 0.5), DecayFunction("cos-tanh", 0.2))
GAINS = [("pd+", PDPlusGains(1.0, 2.0)), ("sliding", SlidingGains(1.0, 2.0, 1.0)),
         ("pd+exp", ExpGains(1.0, 1.6, 0.5, 0.5)), ("pd+nonlinear", NL)]


def _unit(rng):
    v = rng.normal(size=4)
    return v / np.linalg.norm(v)


def _model(ctrl):
    lc, p, c = ctrl.packed()
    return int(lc), p, S.lyapunov_model(int(lc), tuple(int(k) for k in c))


@pytest.mark.parametrize("sign", [1, -1])
def test_V_decreases_along_simulated_pd_plus(sign):
    ctrl = Controller("pd+", PDPlusGains(1.0, 2.0), equilibrium="+" if sign > 0 else "-")
    loop = ClosedLoop(RigidBody(J_SC), ctrl)
    t = np.linspace(0.0, 40.0, 401)
    tr = simulate(loop, from_euler(150, -40, 60, degrees=True), [0.05, -0.02, 0.03], 40.0, t_eval=t,
                  rtol=1e-11, atol=1e-11)
    assert tr.sign == sign
    _, p, m = _model(ctrl)
    x = tr.x[:, 0:7]  # regulation: q~ = q, e_w = w
    V = np.array(m["V"].map(len(t))(x.T, p, float(sign), J_SC, 0.0)).ravel()
    Vdot = np.array(m["Vdot"].map(len(t))(x.T, np.zeros(3), np.zeros(3), np.zeros(3), p, float(sign), J_SC,
                                            0.0)).ravel()
    # the symbolic V is the kernels' (B.10) (|e_q|^2 against 2 (1 - s eta): equal on the sphere, so up to the
    # integrator's drift of |q|), and its chain-rule derivative is (B.12)
    V_k, Vd_k = loop.lyapunov(tr)
    assert np.max(np.abs(np.linalg.norm(x[:, :4], axis=1) - 1.0)) < 1e-9
    assert np.allclose(V, V_k, rtol=1e-12, atol=1e-9)
    assert np.allclose(Vdot, -2.0 * np.sum(x[:, 4:7] ** 2, axis=1), rtol=1e-10, atol=1e-15)
    assert np.allclose(Vdot, Vd_k, rtol=1e-10, atol=1e-15)
    # nonincreasing along the solution (to the integration tolerance), and a real decrease
    assert np.all(np.diff(V) <= 1e-9)
    assert V[-1] < 0.05 * V[0]
    # and the decrease is the integral of Vdot (trapezoid on the samples)
    assert V[-1] - V[0] == pytest.approx(np.trapezoid(Vdot, t), rel=2e-3)


@pytest.mark.parametrize("seed", range(4))
def test_Vdot_is_minus_kd_w_squared_at_random_points(seed):
    # (B.12): dV/dt = -kd |e_w|^2 for PD+ in regulation, at random states, gains and equilibria
    rng = np.random.default_rng(seed)
    for _ in range(20):
        kp, kd = rng.uniform(0.2, 5.0, size=2)
        ctrl = Controller("pd+", PDPlusGains(kp, kd), equilibrium="+")
        _, p, m = _model(ctrl)
        M = rng.normal(size=(3, 3))
        J = M @ M.T + 2 * np.eye(3)
        s = float(rng.choice([-1.0, 1.0]))
        x = np.concatenate((_unit(rng), rng.normal(size=3)))
        z3 = np.zeros(3)
        vd = float(m["Vdot"](x, z3, z3, z3, p, s, J, 0.0))
        assert vd == pytest.approx(-kd * x[4:] @ x[4:], rel=1e-12, abs=1e-15)
        assert float(m["Vdot_proof"](x, p, s, J)) == pytest.approx(vd, rel=1e-12, abs=1e-15)
        # a disturbance adds e_w^T tau_d: the derivative really is taken along the closed loop
        tau_d = rng.normal(size=3)
        assert float(m["Vdot"](x, z3, z3, tau_d, p, s, J, 0.0)) == pytest.approx(vd + x[4:] @ tau_d, rel=1e-10)


@pytest.mark.parametrize("law,gains", GAINS)
def test_chain_rule_derivative_equals_proof_closed_form_when_tracking(law, gains):
    # (B.12)/(B.73) for the PD family, (B.35) for the sliding surface, with a moving reference
    rng = np.random.default_rng(17)
    _, p, m = _model(Controller(law, gains, equilibrium="+"))
    for _ in range(20):
        s = float(rng.choice([-1.0, 1.0]))
        x = np.concatenate((_unit(rng), 0.5 * rng.normal(size=3)))
        w_d, wdot_d = 0.2 * rng.normal(size=3), 0.05 * rng.normal(size=3)
        vd = float(m["Vdot"](x, w_d, wdot_d, np.zeros(3), p, s, J_SC, 0.0))
        ref = float(m["Vdot_proof"](x, p, s, J_SC))
        assert vd == pytest.approx(ref, rel=1e-10, abs=1e-13)
        assert ref < 0


def test_strict_function_has_the_cross_term():
    # Y = V + lambda W (B.83), W = e_q^T T_e J e_w = s eps^T J e_w / 2 (B.13)
    rng = np.random.default_rng(2)
    _, p, m = _model(Controller("pd+", PDPlusGains(1.0, 2.0), equilibrium="+"))
    for _ in range(10):
        s = float(rng.choice([-1.0, 1.0]))
        x = np.concatenate((_unit(rng), rng.normal(size=3)))
        lam = float(rng.uniform(0.0, 1.0))
        V0 = float(m["V"](x, p, s, J_SC, 0.0))
        W = 0.5 * s * x[1:4] @ J_SC @ x[4:]
        assert float(m["V"](x, p, s, J_SC, lam)) == pytest.approx(V0 + lam * W, rel=1e-12, abs=1e-15)
        # (B.10): V = 1/2 w^T J w + kp (1 - s eta) on the sphere
        assert V0 == pytest.approx(0.5 * x[4:] @ J_SC @ x[4:] + (1 - s * x[0]), rel=1e-12)


def test_lyapunov_model_is_built_once_with_named_io():
    m = S.lyapunov_model(0, (5, 5, 5))
    assert m is S.lyapunov_model(0, (5, 5, 5))
    assert m["V"].name_in() == ["x", "p", "s", "J", "lam"] and m["V"].name_out() == ["V"]
    assert m["Vdot"].name_in() == ["x", "w_d", "wdot_d", "tau_d", "p", "s", "J", "lam"]
    assert math.isclose(float(m["V"](np.r_[1.0, np.zeros(6)], np.r_[1.0, 2.0, np.zeros(8)], 1.0, J_SC, 0.3)), 0.0,
                        abs_tol=0.0)
