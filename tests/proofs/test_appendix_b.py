"""Appendix B identities, checked numerically (one section per test group).

Seeded hypothesis properties for the lemmas; reference identities from the proofs.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolbox.attitude.dynamics import RigidBody, Te, lemma_3_2_G
from toolbox.attitude.quaternion import skew
from toolbox.conditions import Bounds
from toolbox.conditions.chapter3 import pd_lyapunov_bounds

J = np.diag([4.35, 4.33, 3.664])
vec = st.lists(st.floats(-1, 1), min_size=3, max_size=3)


def _quat(v4):
    q = np.asarray(v4, float)
    n = np.linalg.norm(q)
    return q / n if n > 1e-3 else np.array([1.0, 0, 0, 0])


quat = st.lists(st.floats(-1, 1), min_size=4, max_size=4).map(_quat)


# ---- B.1 Lemma 3.1 -------------------------------------------------------------
@settings(max_examples=200, deadline=None, derandomize=True)
@given(quat)
def test_lemma_3_1(q):
    for s in (1, -1):
        if s * q[0] < 0:
            continue  # the lemma needs s eta >= 0 (B.5)
        e = np.array([1 - s * q[0], *q[1:]])
        T = Te(q, s)
        lhs = e @ T @ T.T @ e
        assert lhs >= e @ e / 8 - 1e-12
        assert lhs == pytest.approx((1 + s * q[0]) / 8 * (e @ e), abs=1e-12)  # exact ratio (1 + s eta)/8


# ---- B.2 Lemma 3.2 ----------------------------------------------------------
@settings(max_examples=100, deadline=None, derandomize=True)
@given(quat, vec)
def test_lemma_3_2(q, w):
    w = np.asarray(w)
    h = 1e-6
    for s in (1, -1):
        e = np.array([1 - s * q[0], *q[1:]])
        T = Te(q, s)
        qdot = 0.5 * np.concatenate(([-q[1:] @ w], q[0] * w + np.cross(q[1:], w)))
        qp, qm = q + h * qdot, q - h * qdot
        Tdot = (Te(qp / np.linalg.norm(qp), s) - Te(qm / np.linalg.norm(qm), s)) / (2 * h)
        assert np.allclose(Tdot.T @ e, lemma_3_2_G(q, s) @ w, atol=1e-7)
        assert np.allclose(T.T @ T, np.eye(3) / 4, atol=1e-12)  # T_e^T T_e = I/4 (B.8)


# ---- B.14 Lemma 4.1 (with the caveat) --------------------------------------------
def test_lemma_4_1_needs_h_eta_nonnegative():
    h = 1
    for eta in np.linspace(-1, 0.95, 40):  # eta = 1 is e = 0
        q = np.array([eta, math.sqrt(1 - eta * eta), 0, 0])
        e = np.array([1 - h * eta, *q[1:]])
        T = 0.5 * np.vstack((h * q[1:], eta * np.eye(3) + skew(q[1:])))
        ratio = (e @ T @ T.T @ e) / (e @ e)
        assert ratio == pytest.approx((1 + h * eta) / 8, abs=1e-12)
        # the printed claim "for all q in S^3" fails where h eta < 0
        assert (ratio >= 1 / 8 - 1e-12) == (h * eta >= -1e-12)


# ---- B.15 Lemma 4.2 ---------------------------------------------------------
@settings(max_examples=60, deadline=None, derandomize=True)
@given(quat, vec, st.floats(0.1, 3))
def test_lemma_4_2(q, s_vec, gamma):
    s_vec = np.asarray(s_vec)
    for h in (1, -1):
        e = np.array([1 - h * q[0], *q[1:]])
        w = s_vec - gamma * h * q[1:] / 2  # e_w = s - gamma T^T e  (T^T e = h eps/2)
        G = 0.25 * (h * (q[0] * np.eye(3) + skew(q[1:])) - np.eye(3))
        H = 0.25 * (h * (q[0] * np.eye(3) + skew(q[1:])) - np.eye(3)) @ (s_vec - 0.5 * gamma * h * q[1:])
        assert np.allclose(G @ w, H, atol=1e-12)


# ---- skew symmetry of C_r = S(J w) and C_t = 2 m S(w) ; (B.134) ---------------
@settings(max_examples=100, deadline=None, derandomize=True)
@given(vec, vec)
def test_skew_and_B134(a, b):
    a, b = np.asarray(a), np.asarray(b)
    for C in (skew(J @ a), 2 * 100.0 * skew(a)):
        assert np.allclose(C, -C.T)
        assert abs(b @ C @ b) < 1e-12
    assert np.linalg.norm(skew(J @ a) @ b) <= np.linalg.eigvalsh(J)[-1] * np.linalg.norm(a) * np.linalg.norm(b) + 1e-12


# ---- B.24 idempotence of J_r -------------------------------------------------
@pytest.mark.parametrize("n", range(1, 9))
def test_Jr_idempotent(n):
    A = np.eye(n) - np.ones((n, n)) / n  # (B.294)-(B.296)
    Jr = np.kron(A, np.eye(3))
    assert np.allclose(Jr @ Jr, Jr, atol=1e-14)


# ---- jump-decrease equalities (B.176)-(B.177), (B.199), (B.231) ---------------
@settings(max_examples=100, deadline=None, derandomize=True)
@given(quat, vec, st.floats(0.1, 5), st.floats(0.1, 3), st.floats(0.0, 0.5))
def test_jump_equalities(q, w, kp, gamma, lam):
    w = np.asarray(w)
    eta, eps = q[0], q[1:]
    for h in (1, -1):
        V = lambda hh: 0.5 * (kp * 2 * (1 - hh * eta) + w @ J @ w)
        assert V(-h) - V(h) == pytest.approx(2 * h * kp * eta, abs=1e-12)  # (B.176)
        s = lambda hh: w + gamma * hh * eps / 2
        Vs = lambda hh: 0.5 * (s(hh) @ J @ s(hh) + kp * 2 * (1 - hh * eta))
        assert Vs(-h) - Vs(h) == pytest.approx(2 * h * (kp * eta - gamma * eps @ J @ w / 2), abs=1e-10)  # (B.199): the factor is 1/2 (OCR unreadable)
        Y = lambda hh: V(hh) + lam * (hh * eps / 2) @ J @ w
        assert Y(-h) - Y(h) == pytest.approx(2 * h * kp * (eta - lam * eps @ J @ w / (2 * kp)), abs=1e-10)  # (B.231)


# ---- closed-loop V_dot vs numerical derivative along simulated trajectories -----
@pytest.mark.parametrize("law,gains", [("pd+", None), ("sliding", None)])
def test_Vdot_matches_numerical_derivative(law, gains):
    from toolbox.control.gains import PDPlusGains, SlidingGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop, simulate

    g = PDPlusGains(1.0, 2.0) if law == "pd+" else SlidingGains(1.0, 2.0, 1.0)
    loop = ClosedLoop(controller=Controller(law=law, gains=g, equilibrium="+"))
    t = np.linspace(0, 10, 2001)
    tr = simulate(loop, [0.6, 0.48, -0.64, 0.0], [0.05, -0.02, 0.03], 10.0, t_eval=t, solver="DOP853", rtol=1e-11,
                  atol=1e-11)
    V, Vd = loop.lyapunov(tr)
    num = np.gradient(V, tr.t)
    # (B.12) / (B.35), central differences of order dt^2
    assert np.max(np.abs(num[5:-5] - Vd[5:-5])) < 1e-5 * max(1.0, np.max(np.abs(Vd)))
    assert np.all(Vd <= 1e-14)


def test_lyapunov_sandwich_B132():
    b = Bounds()
    lo, hi = pd_lyapunov_bounds(1.0, 1.0, 0.5, b)
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q[0] = abs(q[0])
        w = rng.normal(size=3)
        e = np.array([1 - q[0], *q[1:]])
        V = 0.5 * (e @ e + w @ b.inertia @ w) + 0.5 * (q[1:] / 2) @ b.inertia @ w
        x2 = e @ e + w @ w
        assert lo * x2 - 1e-12 <= V <= hi * x2 + 1e-12


# ---- B.7 (Theorem 3.6, density function): divergences (B.49), (B.52)-(B.55) ----------------
def _div(fun, x, h=1e-6):
    """Divergence by central differences."""
    x = np.asarray(x, float)
    return sum((fun(x + h * e)[i] - fun(x - h * e)[i]) / (2 * h) for i, e in enumerate(np.eye(len(x))))


def _spd(m):
    A = np.asarray(m, float).reshape(3, 3)
    return A @ A.T + 0.5 * np.eye(3)  # any SPD inertia, principal axes not aligned with the body frame


mat = st.lists(st.floats(-2, 2), min_size=9, max_size=9)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(mat, vec, vec, st.floats(0.1, 5), st.floats(0.1, 5), st.floats(0.1, 3), quat)
def test_divergence_identities_B52_B55(m, s_vec, wd, kq, kw, gamma, q):
    Jg = _spd(m)
    Ji = np.linalg.inv(Jg)
    s_vec, wd = np.asarray(s_vec), np.asarray(wd)
    # (B.52): div_s J^-1 S(J s) s = 0 and (B.53): div_s J^-1 S(J w_d) s = 0 (tr(J^-1 S(a)) = 0: sym x skew)
    assert abs(_div(lambda s: Ji @ skew(Jg @ s) @ s, s_vec)) < 1e-8
    assert abs(_div(lambda s: Ji @ skew(Jg @ wd) @ s, s_vec)) < 1e-8
    # (B.54): along (B.30), with w = s + w_r, w_r = w_d - gamma T^T e_q (independent of s):
    # div_s s_dot = -kw tr(J^-1)  (= -c kw, c = 1/J_x + 1/J_y + 1/J_z in principal axes)
    eta, eps = q[0], q[1:]
    Tq = eps / 2
    w_r = wd - gamma * Tq

    def s_dot(s):
        return Ji @ (skew(Jg @ (s + w_r)) @ s - kw * s - kq * Tq)

    c = float(np.sum(1.0 / np.linalg.eigvalsh(Jg)))
    assert _div(s_dot, s_vec) == pytest.approx(-kw * c, rel=1e-7, abs=1e-8)
    # (B.48)-(B.49): in the chart e_q = [1 - eta, eps], e_q_dot = T_e (s - gamma T_e^T e_q) has
    # divergence -3 gamma eta/4 (the T_e s part is divergence-free)
    def eq_dot(e):
        et, ep = 1.0 - e[0], e[1:]
        T = 0.5 * np.vstack((ep, et * np.eye(3) + skew(ep)))
        return T @ (s_vec - gamma * T.T @ e)

    e0 = np.array([1 - eta, *eps])
    assert _div(eq_dot, e0) == pytest.approx(-0.75 * gamma * eta, abs=1e-8)
    # (B.55): the total divergence -(3 gamma eta/4 + c kw)
    assert _div(eq_dot, e0) + _div(s_dot, s_vec) == pytest.approx(-(0.75 * gamma * eta + c * kw), abs=1e-7)


# ---- B.19 (Theorem 6.1): growth bound (B.248) of the interconnection (B.239) ---------------
@settings(max_examples=60, deadline=None, derandomize=True)
@given(quat, quat, st.floats(0.1, 5), st.floats(0.1, 5))
def test_growth_bound_B248(ql, qr, kfp, kfd):
    from toolbox.core.quaternion import rotation_matrix as _rotation_matrix
    from toolbox.conditions.chapter6 import growth_bound_B248

    Ji = np.linalg.inv(J)
    T = Te(ql, 1)  # ||T_le|| = 1/2
    R = _rotation_matrix(qr)
    # g(x) x2 enters e_fw_dot as J_f^-1 (kfp T_le^T e_lq + kfd R e_lw): operator norm of [kfp J^-1 T^T, kfd J^-1 R]
    G = np.hstack((kfp * Ji @ T.T, kfd * Ji @ R))
    assert np.linalg.norm(G, 2) <= growth_bound_B248(kfp, kfd, J) * (1 + 1e-12)
