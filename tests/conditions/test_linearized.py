"""Linearized near-equilibrium certificate: CasADi model vs the compiled engine, python-control
poles/lyap/lqr, the proofs' V as quadratic forms, and the simulated local decay rate."""

import json
import math

import numpy as np
import pytest

from toolbox.conditions import Bounds, certify
from toolbox.conditions.linearized import closed_loop_model, law_setup, linearized_certificate
from toolbox.core.laws import lyapunov as _lyapunov
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.symbolic import pd_plus_model
from toolbox.sim.engine import NX, rhs as _rhs
from toolbox.sim.simulate import ClosedLoop, simulate

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)
NL = NonlinearGains(40.0, 3.0, GainFunction("cosh", 0.1), GainFunction("cosh", 0.1), DecayFunction("1-tanh", 0.1))
NL2 = NonlinearGains(2.0, 3.0, GainFunction("1+sinh", 0.3), GainFunction("log", 0.5), DecayFunction("cos-tanh", 0.2))
LAWS = [
    ("C3.1", PDPlusGains(1.0, 2.0)),
    ("3.5", SlidingGains(1.0, 2.0, 1.0)),
    ("3.9", ExpGains(1.0, 3.0, 0.1, 0.1)),
    ("3.10", NL),
    ("3.10", NL2),
]
J = np.asarray(B.inertia)


def _engine_f(loop, s, x7):
    args = loop.kernel_args(s)
    z4, z3 = np.zeros(4), np.zeros(3)
    x = np.zeros(NX)
    x[:7] = x7
    x[7] = 1.0  # q_d = identity, regulation
    return _rhs(0.0, x, *args[:8], z3, args[8], z4, z3)[:7]


@pytest.mark.parametrize("theorem,gains", LAWS)
@pytest.mark.parametrize("sign", [1, -1])
def test_casadi_jacobian_matches_engine_fd(theorem, gains, sign):
    # CONVENTIONS item 8: CasADi Jacobian vs central differences of the compiled RHS, seeded points
    law, _, ctrl = law_setup(theorem, gains)
    loop = ClosedLoop(controller=ctrl)
    lc, p, c = ctrl.packed()
    m = closed_loop_model(int(lc), tuple(int(k) for k in c))
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(5):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q[0] = sign * abs(q[0])
        x = np.concatenate((q, 0.3 * rng.normal(size=3)))
        f_np = _engine_f(loop, sign, x)
        assert np.allclose(np.array(m["f"](x, p, float(sign), J)).ravel(), f_np, atol=1e-12)
        A = np.array(m["A"](x, p, float(sign), J))
        fd = np.column_stack([(_engine_f(loop, sign, x + h * e) - _engine_f(loop, sign, x - h * e)) / (2 * h)
                              for e in np.eye(7)])
        assert np.max(np.abs(A - fd)) < 1e-7 * max(1.0, np.max(np.abs(A)))


@pytest.mark.parametrize("theorem,gains", LAWS)
def test_poles_lyap_and_proof_rate(theorem, gains):
    import control

    c = linearized_certificate(theorem, gains, B)
    assert c.certified and c.feasible, c.to_dict()["info"]
    # eigenvalues of A_cl are the poles of the python-control StateSpace
    poles = np.sort_complex(control.poles(control.ss(c.A, np.zeros((6, 1)), np.eye(6), np.zeros((6, 1)))))
    assert np.allclose(poles, np.sort_complex(c.eigenvalues), atol=1e-10)
    assert c.decay_rate == pytest.approx(-np.max(poles.real), rel=1e-12)
    # P from lyap: A^T P + P A = -Q to 1e-9
    assert np.max(np.abs(c.A.T @ c.P + c.P @ c.A + c.Q)) < 1e-9
    assert np.linalg.eigvalsh(c.P)[0] > 0
    # no quadratic Lyapunov function certifies more than the spectral abscissa
    assert 0 < c.P_decay_rate <= c.decay_rate * (1 + 1e-12)
    assert c.proof_decay_rate <= c.decay_rate * (1 + 1e-9)
    assert np.allclose(c.proof_Vdot_hessian, c.A.T @ c.proof_V_hessian + c.proof_V_hessian @ c.A, atol=1e-10)
    if c.law != "sliding":
        assert abs(c.info["V_decay_rate"]) < 1e-12  # (B.10): V_dot = -kd|e_w|^2, semidefinite: no rate
        assert 0 < c.proof_decay_rate <= c.info["proof_decay_rate_best_lambda"] + 1e-12
    json.dumps(c.to_dict())


def test_pd_plus_closed_forms():
    kp, kd = 1.0, 2.0
    c = linearized_certificate("C3.1", PDPlusGains(kp, kd), B)
    # the same linearization as the Section 5.3 PD+ model (toolbox.symbolic.pd_plus_model), eta row/col dropped
    A7 = np.array(pd_plus_model()["A"](np.array([1.0, 0, 0, 0, 0, 0, 0]), J, kp, kd, 1.0))
    assert np.allclose(c.A, A7[1:, 1:], atol=1e-14)
    # per axis lambda^2 + (kd/j) lambda + kp/(4 j) = 0 (e_dot = w/2, j w_dot = -kp e/2 - kd w)
    rates = []
    for j in np.diag(J):
        r = np.roots([1.0, kd / j, kp / (4 * j)])
        rates.append(-np.max(r.real))
    assert c.decay_rate == pytest.approx(min(rates), rel=1e-12)
    # Hessian of Y = V + lambda W at the equilibrium: [[kp I, lambda J/2], [lambda J/2, J]] (B.10), (B.83)
    lam = c.proof_lambda
    H = np.block([[kp * np.eye(3), lam * J / 2], [lam * J / 2, J]])
    assert np.allclose(c.proof_V_hessian, H, atol=1e-12)
    assert np.allclose(c.law_gain, np.hstack((kp / 2 * np.eye(3), kd * np.eye(3))), atol=1e-14)


def test_sliding_hessian_closed_form():
    kq, kw, g = 1.0, 2.0, 1.0
    c = linearized_certificate("3.5", SlidingGains(kq, kw, g), B)
    # (B.31) with s = e_w + gamma eps/2: [[kq I + gamma^2 J/4, gamma J/2], [gamma J/2, J]]
    H = np.block([[kq * np.eye(3) + g * g * J / 4, g * J / 2], [g * J / 2, J]])
    assert np.allclose(c.proof_V_hessian, H, atol=1e-12)
    # (B.35): V_dot = -kw |s|^2 - gamma kq |eps/2|^2
    S = np.hstack((g / 2 * np.eye(3), np.eye(3)))
    Hd = -2 * (kw * S.T @ S + g * kq / 4 * np.diag([1, 1, 1, 0, 0, 0]))
    assert np.allclose(c.proof_Vdot_hessian, Hd, atol=1e-12)


@pytest.mark.parametrize("theorem,gains", [LAWS[0], LAWS[1], LAWS[3]])
def test_proof_V_matches_kernel_lyapunov(theorem, gains):
    # the CasADi proof function at lambda = 0 is the kernels' V ((B.10)/(B.31)), and its derivative too
    law, _, ctrl = law_setup(theorem, gains)
    lc, p, cc = ctrl.packed()
    m = closed_loop_model(int(lc), tuple(int(k) for k in cc))
    rng = np.random.default_rng(3)
    for _ in range(5):
        eps = rng.normal(size=3)
        eps *= 0.8 * rng.random() / np.linalg.norm(eps)
        w = 0.2 * rng.normal(size=3)
        q = np.concatenate(([math.sqrt(1 - eps @ eps)], eps))
        V, Vd = _lyapunov(lc, p, cc, 1.0, J, q, w, np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3))
        z = np.concatenate((eps, w))
        assert float(m["V"](z, p, 1.0, J, 0.0)) == pytest.approx(V, rel=1e-12, abs=1e-14)
        assert float(m["Vdot"](z, p, 1.0, J, 0.0)) == pytest.approx(Vd, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("theorem,gains,window", [(LAWS[0][0], LAWS[0][1], (110.0, 160.0)),
                                                   (LAWS[1][0], LAWS[1][1], (40.0, 100.0))])
def test_simulated_decay_matches_linearization(theorem, gains, window):
    c = linearized_certificate(theorem, gains, B)
    law, _, _ = law_setup(theorem, gains)
    loop = ClosedLoop(controller=Controller(law=law, gains=gains, equilibrium="+"))
    rng = np.random.default_rng(11)
    eps0 = 1e-3 * rng.normal(size=3)
    q0 = np.concatenate(([math.sqrt(1 - eps0 @ eps0)], eps0))
    w0 = 1e-3 * rng.normal(size=3)
    t = np.linspace(window[0], window[1], 601)
    tr = simulate(loop, q0, w0, window[1], t_eval=t, solver="DOP853", rtol=1e-12, atol=1e-30)
    sel = tr.t >= window[0]
    z = np.hstack((tr.x[sel, 1:4], tr.x[sel, 4:7]))
    slope = np.polyfit(tr.t[sel], np.log(np.linalg.norm(z, axis=1)), 1)[0]
    # the slowest mode dominates late: the log|x| slope is the linearized decay rate (few percent)
    assert -slope == pytest.approx(c.decay_rate, rel=0.03)


def test_lqr_comparison_is_optimal():
    import control

    c = linearized_certificate("C3.1", PDPlusGains(1.0, 2.0), B)
    A_ol = c.A + np.vstack((np.zeros((3, 6)), np.linalg.solve(J, c.law_gain)))  # A_cl = A_ol - B K_law
    Bm = np.vstack((np.zeros((3, 3)), np.linalg.inv(J)))
    assert np.allclose(A_ol[:3, 3:], 0.5 * np.eye(3)) and np.allclose(A_ol[3:], 0.0)  # (5.22)-(5.24), reduced

    def cost(K):
        X = control.lyap((A_ol - Bm @ K).T, c.lqr_Q + K.T @ c.lqr_R @ K)
        return X

    Xl, Xk = cost(c.lqr_gain), cost(c.law_gain)
    # LQR minimises z0^T X z0 for every z0: X_law - X_lqr >= 0
    assert np.linalg.eigvalsh(0.5 * (Xk - Xl + (Xk - Xl).T))[0] >= -1e-9
    assert c.lqr_decay_rate > 0


def test_certify_carries_linearized():
    v = certify("C3.1", PDPlusGains(1.0, 2.0), B, seed=1, n_samples=800, n_starts=3)
    assert v.linearized is not None and v.linearized.certified
    d = v.to_dict()
    json.dumps(d)
    assert d["linearized"]["decay_rate"] == pytest.approx(v.linearized.decay_rate)
    assert "linearized" in str(v)
