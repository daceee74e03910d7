"""The Chapter 3 laws (3.14)-(3.21) and the Lyapunov functions of their proofs (Appendix B).

* Torque formulas of the compiled kernel against independent NumPy transcriptions.
* Along simulated closed loops (seeded random initial states, regulation and the sinusoidal
  reference, both equilibria) the proofs' V never increases, and its numerical derivative
  matches the closed-form dV/dt: (B.10)/(B.12) for PD+, (B.31)/(B.35) for the sliding law,
  and V = 1/2 e_w^T J e_w + kp/2 xi(|e_q|^2) for the exponential / nonlinear-gain laws.
* A known disturbance is cancelled exactly; an unknown constant one shifts the equilibrium
  to kp (+-eps~/2) = tau_d, the residual set of (3.15).
"""

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from toolbox.attitude.quaternion import from_euler, qconj, qmul, rotation_matrix, skew
from toolbox.core.laws import law_torque as _law_torque
from toolbox.control.equilibrium import select_sign
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

J = np.diag([4.35, 4.33, 3.664])
Z3 = np.zeros(3)


def _rand_state(rng):
    q = rng.standard_normal(4)
    return q / np.linalg.norm(q), rng.uniform(-0.05, 0.05, 3)


def _torque(ctrl, s, q, w, q_d=(1.0, 0, 0, 0), w_d=Z3, wdot_d=Z3, tau_known=Z3):
    law, p, c = ctrl.packed()
    return _law_torque(law, p, c, float(s), J, np.asarray(q, float), np.asarray(w, float),
                       np.asarray(q_d, float), np.asarray(w_d, float), np.asarray(wdot_d, float),
                       np.asarray(tau_known, float))


def _errors(q, w, q_d, w_d_D, wdot_d_D):
    """Independent (3.2)-(3.4): q~, omega_d^B, e_w, d/dt omega_d^B."""
    qe = qmul(qconj(q_d), q)
    R = rotation_matrix(qe)
    wdB = R.T @ w_d_D
    e_w = w - wdB
    wddB = R.T @ wdot_d_D - np.cross(e_w, wdB)
    return qe, wdB, e_w, wddB


# ---------------------------------------------------------------------------
# torque formulas
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("s", [1, -1])
def test_pd_plus_torque_formula(seed, s):
    rng = np.random.default_rng(seed)
    q, w = _rand_state(rng)
    q_d, _ = _rand_state(rng)
    w_d, a_d = rng.normal(0, 0.01, 3), rng.normal(0, 0.001, 3)
    tau_d = rng.normal(0, 0.01, 3)
    kp, kd = 1.3, 2.1
    ctrl = Controller(gains=PDPlusGains(kp, kd))
    qe, wdB, e_w, wddB = _errors(q, w, q_d, w_d, a_d)
    # (3.14): tau = J wd_dot - S(J w) w_d - tau_d - kp T_e^T e_q - kd e_w, T_e^T e_q = s eps~/2
    ref = J @ wddB - np.cross(J @ w, wdB) - tau_d - kp * s * qe[1:] / 2 - kd * e_w
    np.testing.assert_allclose(_torque(ctrl, s, q, w, q_d, w_d, a_d, tau_d), ref, atol=1e-15)
    # regulation to the identity: feed-forward vanishes, tau = -kp s eps/2 - kd w (docs/findings.md)
    np.testing.assert_allclose(_torque(ctrl, s, q, w), -kp * s * q[1:] / 2 - kd * w, atol=1e-16)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("s", [1, -1])
def test_sliding_torque_formula(seed, s):
    rng = np.random.default_rng(10 + seed)
    q, w = _rand_state(rng)
    q_d, _ = _rand_state(rng)
    w_d, a_d = rng.normal(0, 0.01, 3), rng.normal(0, 0.001, 3)
    kq, kw, gamma = 0.8, 2.5, 0.6
    ctrl = Controller(law="sliding", gains=SlidingGains(kq, kw, gamma))
    qe, wdB, e_w, wddB = _errors(q, w, q_d, w_d, a_d)
    eta, eps = qe[0], qe[1:]
    Tq = s * eps / 2
    # (3.16): w_r = w_d - gamma T_e^T e_q, s = e_w + gamma T_e^T e_q,
    # w_r_dot = w_d_dot - gamma d/dt(s eps/2) = w_d_dot - gamma s/4 (eta I + S(eps)) e_w
    w_r = wdB - gamma * Tq
    sv = e_w + gamma * Tq
    wr_dot = wddB - gamma * s / 4 * (eta * np.eye(3) + skew(eps)) @ e_w
    ref = J @ wr_dot - np.cross(J @ w, w_r) - kq * Tq - kw * sv
    np.testing.assert_allclose(_torque(ctrl, s, q, w, q_d, w_d, a_d), ref, atol=1e-15)


@pytest.mark.parametrize("seed", range(3))
def test_nonlinear_torque_formula(seed):
    rng = np.random.default_rng(20 + seed)
    q, w = _rand_state(rng)
    al, be, nu = GainFunction("power", 0.7, 3.0), GainFunction("1+sinh", 1.5), DecayFunction("cos-tanh", 0.8)
    ctrl = Controller(law="pd+nonlinear", gains=NonlinearGains(0.9, 1.7, al, be, nu))
    for s in (1, -1):
        rq = 2 * (1 - s * q[0])
        # (3.19) for regulation: tau = -kp alpha(|e_q|^2) s eps/2 - kd beta(|e_w|^2) nu(|e_q|^2) e_w
        ref = -0.9 * float(al(rq)) * s * q[1:] / 2 - 1.7 * float(be(w @ w)) * float(nu(rq)) * w
        np.testing.assert_allclose(_torque(ctrl, s, q, w), ref, atol=1e-15)
    e = Controller(law="pd+exp", gains=ExpGains(1.0, 1.6, 0.5, 2.0))
    rq = 2 * (1 - q[0])
    # (3.18)/(3.20): alpha = exp(k1 |e_q|^2), beta = exp(k2 |e_w|^2)
    ref = -math.exp(0.5 * rq) * q[1:] / 2 - 1.6 * math.exp(2.0 * (w @ w)) * w
    np.testing.assert_allclose(_torque(e, 1, q, w), ref, atol=1e-15)


def test_torque_saturation_and_known_disturbance():
    q = from_euler(30, -130, 150, degrees=True)
    w = np.array([-0.01, 0.04, 0.02])
    free = _torque(Controller(), -1, q, w)
    sat = _torque(Controller(torque_limit=0.05), -1, q, w)
    np.testing.assert_allclose(sat, np.clip(free, -0.05, 0.05), atol=0)
    assert np.any(np.abs(free) > 0.05)  # the limit is active in this example
    tau_d = np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(_torque(Controller(), -1, q, w, tau_known=tau_d), free - tau_d, atol=1e-16)


def test_shortest_selector():
    # Kristiansen (2008): s = sgn(eta~(t0)), +1 at eta~ = 0
    assert select_sign("shortest", np.array([0.3, 0.5, 0.5, 0.64]), Z3) == 1
    assert select_sign("shortest", np.array([-0.3, 0.5, 0.5, 0.64]), Z3) == -1
    assert select_sign("shortest", np.array([0.0, 1.0, 0.0, 0.0]), Z3) == 1
    assert select_sign("+", np.array([-1.0, 0, 0, 0]), Z3) == 1
    assert select_sign("-", np.array([1.0, 0, 0, 0]), Z3) == -1


# ---------------------------------------------------------------------------
# Lyapunov functions along closed loops
# ---------------------------------------------------------------------------
LAWS = {
    "pd+": Controller(gains=PDPlusGains(1.0, 2.0)),
    "sliding": Controller(law="sliding", gains=SlidingGains(1.0, 2.0, 1.0)),
    "pd+exp": Controller(law="pd+exp", gains=ExpGains(1.0, 1.6, 1.0, 1.0)),
    "pd+nonlinear": Controller(law="pd+nonlinear", gains=NonlinearGains()),
}
REFS = {"regulation": Reference.regulation(), "sinusoid": Reference.sinusoid()}
T_EVAL = np.linspace(0.0, 30.0, 3001)  # dt = 0.01 s, dense RK45 output


def _check_lyapunov(loop, tr, label):
    V, Vd = loop.lyapunov(tr)
    t = tr.t
    V0 = V[0]
    # (a) never increases: largest step-to-step increase <= 1e-9 V0 (measured: V strictly
    #     decreases on every 0.01 s interval, max "increase" about -6e-12 V0)
    inc = np.max(np.diff(V)) / V0
    assert inc <= 1e-9, f"{label}: V increased by {inc:.3e} V0"
    assert np.all(Vd <= 0.0)
    # (b) derivative: 2nd-order central differences of V vs the closed form, relative to max|dV/dt|.
    #     Truncation ~ dt^2 V'''/6; measured <= 4.3e-5; bound 2e-4.
    g = np.gradient(V, t, edge_order=2)
    err_d = np.max(np.abs(g - Vd)) / np.max(np.abs(Vd))
    assert err_d <= 2e-4, f"{label}: dV/dt mismatch {err_d:.3e}"
    # (c) integral form V(t) - V(0) = int_0^t dV/dt (cumulative Simpson, error ~ dt^4), to 2e-7 V0
    I = cumulative_simpson(Vd, x=t, initial=0.0)
    err_i = np.max(np.abs(V - V0 - I)) / V0
    assert err_i <= 2e-7, f"{label}: integral mismatch {err_i:.3e}"
    return inc, err_d, err_i


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("ref", list(REFS))
@pytest.mark.parametrize("law", list(LAWS))
def test_lyapunov_nonincreasing_and_derivative(law, ref, s, seed):
    loop = ClosedLoop(controller=LAWS[law], reference=REFS[ref])
    q0, w0 = _rand_state(np.random.default_rng(100 * seed + (s > 0)))
    tr = simulate(loop, q0, w0, 30.0, t_eval=T_EVAL, sign=s)
    assert tr.sign == s
    _check_lyapunov(loop, tr, f"{law}/{ref}/{s}")


def test_lyapunov_formulas_independent():
    # (B.10): V = 1/2 (e_w^T J e_w + kp e_q^T e_q);  (B.31): V = 1/2 s^T J s + kq/2 e_q^T e_q
    q0, w0 = from_euler(30, -130, 150, degrees=True), np.array([-0.01, 0.04, 0.02])
    te = np.linspace(0, 10, 11)
    for law in ("pd+", "sliding"):
        loop = ClosedLoop(controller=LAWS[law], reference=REFS["sinusoid"])
        tr = simulate(loop, q0, w0, 10.0, t_eval=te)
        V, Vd = loop.lyapunov(tr)
        for i, t in enumerate(tr.t):
            wd, wdd = loop.reference.rate(t)
            qe, wdB, e_w, _ = _errors(tr.q[i], tr.w[i], tr.q_d[i], wd, wdd)
            eq = np.r_[1 - tr.sign * qe[0], qe[1:]]
            if law == "pd+":
                ref_V = 0.5 * (e_w @ J @ e_w + 1.0 * eq @ eq)
                ref_Vd = -2.0 * e_w @ e_w  # (B.12), kd = 2
            else:
                sv = e_w + 1.0 * tr.sign * qe[1:] / 2
                ref_V = 0.5 * sv @ J @ sv + 0.5 * eq @ eq
                ref_Vd = -2.0 * sv @ sv - (qe[1:] @ qe[1:]) / 4  # (B.35), kw = 2, gamma = kq = 1
            # the kernel uses |e_q|^2 = 2 (1 - s eta~), equal to e_q^T e_q on S^3 only; they differ
            # by 2 (|q~| - 1) (~1e-9 here, the solver's norm drift), which bounds the V mismatch
            drift = abs(np.linalg.norm(qe) - 1.0)
            assert abs(V[i] - ref_V) <= 1.0 * drift + 1e-14
            assert abs(Vd[i] - ref_Vd) <= 1e-13 + 1e-12 * abs(ref_Vd)
            assert abs(eq @ eq - 2 * (1 - tr.sign * qe[0])) <= 2 * drift + 1e-15


DIST = Disturbance(constant=[2e-3, -1e-3, 5e-4], amplitude=[1e-3, 1e-3, 0.0], frequency=[0.2, 0.5, 0.0])


@pytest.mark.parametrize("s", [1, -1])
def test_known_disturbance_is_cancelled(s):
    # (3.14) with tau_d known: the closed loop is disturbance-free, V follows (B.12) exactly
    loop = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0), disturbance_known=True), disturbance=DIST)
    q0, w0 = from_euler(30, -130, 150, degrees=True), np.array([-0.01, 0.04, 0.02])
    tr = simulate(loop, q0, w0, 30.0, t_eval=T_EVAL, sign=s)
    _check_lyapunov(loop, tr, f"known disturbance {s}")
    # the same loop without the disturbance gives the same attitude (cancellation is exact)
    free = simulate(ClosedLoop(controller=loop.controller), q0, w0, 30.0, t_eval=T_EVAL, sign=s)
    np.testing.assert_allclose(tr.x[:, :7], free.x[:, :7], atol=1e-8)


def test_unknown_disturbance_breaks_B12():
    # The check above can fail: with the same disturbance unknown to (3.15) the measured dV/dt
    # equals -kd |e_w|^2 + e_w^T tau_d, not (B.12); the mismatch is > 1e-3 of max|dV/dt|.
    loop = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)), disturbance=DIST)
    q0, w0 = from_euler(30, -130, 150, degrees=True), np.array([-0.01, 0.04, 0.02])
    tr = simulate(loop, q0, w0, 30.0, t_eval=T_EVAL)
    V, Vd = loop.lyapunov(tr)
    g = np.gradient(V, tr.t, edge_order=2)
    assert np.max(np.abs(g - Vd)) / np.max(np.abs(Vd)) > 1e-3
    # but it matches the disturbed derivative: dV/dt = -kd |w|^2 + w^T tau_d(t) (regulation)
    tau_d = np.array([DIST(t) for t in tr.t])
    Vd_dist = -2.0 * np.sum(tr.w**2, axis=1) + np.sum(tr.w * tau_d, axis=1)
    assert np.max(np.abs(g - Vd_dist)) / np.max(np.abs(Vd)) <= 2e-4


@pytest.mark.parametrize("s", [1, -1])
def test_unknown_constant_disturbance_residual_set(s):
    # (3.15), tau_d = c constant and unknown: the loop settles where -kp s eps/2 + c = 0,
    # w = 0, i.e. eps_ss = 2 c / (s kp).  c = [1e-3, -2e-3, 5e-4] N m, kp = 1:
    # |eps_ss| = 2 |c| = 4.583e-3 -- small but nonzero; with the cancelling law (3.14) it is 0.
    c = np.array([1e-3, -2e-3, 5e-4])
    q0, w0 = from_euler(30, -130, 150, degrees=True), np.array([-0.01, 0.04, 0.02])
    unknown = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)), disturbance=Disturbance(constant=c))
    tr = simulate(unknown, q0, w0, 120.0, sign=s)
    eps = tr.q_err[-1, 1:]
    np.testing.assert_allclose(eps, 2 * c / s, rtol=1e-6)  # 120 s = 30 time constants of the double pole at -1/4
    assert np.linalg.norm(eps) == pytest.approx(4.5826e-3, rel=1e-4)
    assert np.abs(tr.w[-1]).max() <= 1e-9
    known = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0), disturbance_known=True),
                       disturbance=Disturbance(constant=c))
    tk = simulate(known, q0, w0, 120.0, sign=s)
    assert np.linalg.norm(tk.q_err[-1, 1:]) <= 1e-8
