"""Relative attitude model (2.86)-(2.92) against two independently integrated rigid bodies (2.82)-(2.83)."""

import numpy as np
from scipy.integrate import solve_ivp

from toolbox.attitude.dynamics import RigidBody, rigid_body_rhs
from toolbox.attitude.quaternion import qconj, qmul, rotation_matrix
from toolbox.attitude.relative import (absolute_follower_state, coriolis_matrix, leader_relative_rhs,
                                       nonlinear_term, relative_acceleration, relative_attitude, relative_rate,
                                       relative_rhs, relative_state, relative_torque)

LEADER = RigidBody([4.35, 4.33, 3.664])  # Section 2.8.1 spacecraft
# a follower with products of inertia, so that no term of (2.91)-(2.92) vanishes by symmetry
FOLLOWER = RigidBody([[6.0, 0.3, -0.2], [0.3, 5.0, 0.1], [-0.2, 0.1, 4.0]])
QL0 = np.array([0.5, 0.5, 0.5, 0.5])
WL0 = np.array([0.3, -0.2, 0.25])
QF0 = np.array([0.2, -0.4, 0.7, 0.3]) / np.linalg.norm([0.2, -0.4, 0.7, 0.3])
WF0 = np.array([-0.1, 0.4, 0.15])


def tau_l(t):
    """Leader torque in its body frame [N m] (open loop, smooth)."""
    return np.array([0.02 * np.sin(0.3 * t), -0.01 * np.cos(0.2 * t), 0.015])


def tau_f(t):
    """Follower torque in its body frame [N m]."""
    return np.array([-0.01, 0.03 * np.sin(0.5 * t + 1.0), 0.02 * np.cos(0.1 * t)])


TOL = dict(method="DOP853", rtol=1e-12, atol=1e-12)


def _absolute_runs(T, t_eval):
    a = solve_ivp(lambda t, x: rigid_body_rhs(LEADER, x, tau_l(t)), (0, T), np.r_[QL0, WL0], t_eval=t_eval, **TOL)
    b = solve_ivp(lambda t, x: rigid_body_rhs(FOLLOWER, x, tau_f(t)), (0, T), np.r_[QF0, WF0], t_eval=t_eval, **TOL)
    assert a.success and b.success
    return a.y.T, b.y.T


def test_relative_model_integrates_to_the_relative_state_of_two_absolute_runs():
    T = 60.0
    t_eval = np.linspace(0.0, T, 61)
    XL, XF = _absolute_runs(T, t_eval)
    x0 = np.r_[relative_state(XL[0], XF[0]), WL0]
    rel = solve_ivp(lambda t, x: leader_relative_rhs(x, tau_l(t), tau_f(t), LEADER, FOLLOWER), (0, T), x0,
                    t_eval=t_eval, **TOL)
    assert rel.success
    expected = np.array([relative_state(a, b) for a, b in zip(XL, XF)])
    # both sides integrated at rtol = atol = 1e-12 over 60 s (about 3 relative revolutions): agreement
    # to 1e-9 in q and omega; the leader rate carried by the relative model matches the leader run too
    np.testing.assert_allclose(rel.y[0:7].T, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rel.y[7:10].T, XL[:, 4:7], rtol=0, atol=1e-9)
    # the run is not trivial: the relative attitude turns by more than 90 deg and the rate changes by O(0.1) rad/s
    assert np.min(expected[:, 0] * expected[0, 0]) < 0.75
    assert np.ptp(expected[:, 4:7], axis=0).max() > 0.1


def test_rhs_is_the_derivative_of_the_relative_state_pointwise():
    """d/dt of (2.86), (2.88) along the absolute RHS (2.82)-(2.83) equals (2.82) + (2.90), to rounding."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        xl = np.r_[rng.normal(size=4), rng.normal(size=3)]
        xf = np.r_[rng.normal(size=4), rng.normal(size=3)]
        xl[0:4] /= np.linalg.norm(xl[0:4])
        xf[0:4] /= np.linalg.norm(xf[0:4])
        tl, tf = rng.normal(size=3), rng.normal(size=3)
        dl, df = rigid_body_rhs(LEADER, xl, tl), rigid_body_rhs(FOLLOWER, xf, tf)
        # central difference of the relative state along the absolute flow, h = 1e-5:
        # truncation O(h^2) ~ 1e-10, rounding ~ 1e-11
        h = 1e-5
        fd = (relative_state(xl + h * dl, xf + h * df) - relative_state(xl - h * dl, xf - h * df)) / (2 * h)
        q = relative_attitude(xl[0:4], xf[0:4])
        ups = relative_torque(q, tl, tf, LEADER, FOLLOWER)
        rhs = relative_rhs(relative_state(xl, xf), xl[4:7], ups, LEADER, FOLLOWER)
        np.testing.assert_allclose(rhs, fd, rtol=0, atol=1e-8)


def test_compact_form_2_90_equals_2_87_and_C_r_is_skew():
    rng = np.random.default_rng(2)
    Jl, Jf = LEADER.J_B, FOLLOWER.J_B
    S = lambda v: np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    for _ in range(10):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, wl, ups = rng.normal(size=(3, 3))
        R = rotation_matrix(q).T  # R^fb_lb
        W = R @ wl
        # (2.87) solved for omega_dot, written out independently of the module
        lhs_rest = Jf @ S(W) @ w - Jf @ R @ np.linalg.solve(Jl, S(wl) @ Jl @ wl) + S(w + W) @ Jf @ (w + W)
        wdot_287 = np.linalg.solve(Jf, ups - lhs_rest)
        np.testing.assert_allclose(relative_acceleration(q, w, wl, ups, LEADER, FOLLOWER), wdot_287, atol=1e-12)
        Cr = coriolis_matrix(q, w, wl, FOLLOWER)
        np.testing.assert_allclose(Cr + Cr.T, 0.0, atol=1e-13)  # (2.91) "is a skew-symmetric matrix"
        assert abs(w @ Cr @ w) < 1e-13
        # n_r (2.92) does not depend on omega
        np.testing.assert_allclose(nonlinear_term(q, wl, LEADER, FOLLOWER),
                                   S(W) @ Jf @ W - Jf @ R @ np.linalg.solve(Jl, S(wl) @ Jl @ wl), atol=1e-13)


def test_leader_at_rest_reduces_to_euler_equation():
    """omega_l = 0, tau_l = 0: (2.90) is the follower's own (2.83) and q obeys (2.82)."""
    x = np.r_[QF0, WF0]
    tf = np.array([0.1, -0.2, 0.05])
    out = relative_rhs(x, np.zeros(3), relative_torque(QF0, np.zeros(3), tf, LEADER, FOLLOWER), LEADER, FOLLOWER)
    np.testing.assert_allclose(out, rigid_body_rhs(FOLLOWER, x, tf), atol=1e-15)


def test_relative_state_round_trip_and_known_values():
    xl, xf = np.r_[QL0, WL0], np.r_[QF0, WF0]
    xr = relative_state(xl, xf)
    np.testing.assert_allclose(absolute_follower_state(xl, xr), xf, atol=1e-15)
    # equal bodies: identity attitude, zero relative rate
    np.testing.assert_allclose(relative_state(xl, xl), [1, 0, 0, 0, 0, 0, 0], atol=1e-15)
    # follower yawed 90 deg from an identity leader spinning about x at 1 rad/s: in the follower
    # frame the leader's x axis is -y, so omega = omega_f - [0, -1, 0]
    c = np.sqrt(0.5)
    np.testing.assert_allclose(relative_rate([1, 0, 0, 0], [1, 0, 0], [c, 0, 0, c], [0, 0, 0]), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(relative_attitude(QL0, QF0), qmul(qconj(QL0), QF0), atol=0)


def test_relative_torque_2_89():
    # tau_l = 0: Upsilon = tau_f; tau_f = J_f R J_l^-1 tau_l: Upsilon = 0 (linear map)
    tl = np.array([0.1, 0.2, -0.3])
    q = relative_attitude(QL0, QF0)
    R = rotation_matrix(q).T
    np.testing.assert_allclose(relative_torque(q, np.zeros(3), tl, LEADER, FOLLOWER), tl, atol=0)
    tf = FOLLOWER.J_B @ R @ np.linalg.solve(LEADER.J_B, tl)
    np.testing.assert_allclose(relative_torque(q, tl, tf, LEADER, FOLLOWER), 0.0, atol=1e-15)
