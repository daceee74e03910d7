"""Rigid-body model (Section 2.6) and the error-function lemmas (Section 3.1, Appendix B.1-B.2).

* (2.82)-(2.83) against an independent NumPy formula and against its invariants:
  |q| = 1, kinetic energy 1/2 w^T J w and inertial angular momentum R(q) J w.
* (2.84)-(2.85) against a finite difference along an integrated trajectory.
* (3.5)-(3.6): T_e^T e_q+- = +-eps~/2, T_e^T T_e = I/4, d/dt e_q = T_e e_w.
* Lemma 3.1 (3.10) over the half-spheres, and its failure off them.
* Lemma 3.2 (3.12)-(3.13) against central differences along the error kinematics.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, strategies as st
from scipy.integrate import solve_ivp

from toolbox.attitude.dynamics import (
    DEFAULT_INERTIA,
    RigidBody,
    Te,
    _rigid_body_rhs,
    error_function,
    lemma_3_2_G,
    orbit_relative_acceleration,
    orbit_relative_rate,
    rigid_body_rhs,
)
from toolbox.attitude.quaternion import qconj, qmul, rotation_matrix
from toolbox.core.quaternion import kinematics as _kinematics, rotation_matrix as _rotation_matrix
from toolbox.control.gains import PDPlusGains
from toolbox.control.law import Controller
from toolbox.sim.simulate import ClosedLoop, simulate

coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(coord, coord, coord).map(np.array)
signs = st.sampled_from([1, -1])


@st.composite
def unit_quaternions(draw, eta_sign=0):
    """Unit quaternions; eta_sign=+1 / -1 restricts to the closed half-sphere eta >= 0 / eta <= 0."""
    q = np.array([draw(coord) for _ in range(4)])
    n = np.linalg.norm(q)
    assume(n > 1e-3)
    q = q / n
    if eta_sign:
        q[0] = eta_sign * abs(q[0])
    return q


# ---------------------------------------------------------------------------
# RigidBody and (2.82)-(2.83)
# ---------------------------------------------------------------------------
def test_default_body_section_2_8_1():
    # Section 2.8.1: J = diag(4.35, 4.33, 3.664) kg m^2, m = 100 kg
    b = RigidBody()
    np.testing.assert_array_equal(b.J_B, np.diag([4.35, 4.33, 3.664]))
    assert b.mass == 100.0
    assert b.beta_J == pytest.approx((3.664, 4.35), rel=1e-15)  # (3.9) bounds
    np.testing.assert_allclose(b.J_inv @ b.J_B, np.eye(3), atol=1e-15)
    assert DEFAULT_INERTIA == (4.35, 4.33, 3.664)


def test_inertia_is_read_only():
    b = RigidBody()
    with pytest.raises(ValueError):
        b.J_B[0, 0] = 1.0
    assert b.J_B[0, 0] == 4.35


@given(unit_quaternions(), vec3, vec3)
def test_rigid_body_rhs_matches_euler_equation(q, w, tau):
    J = np.array([[4.0, 0.1, -0.2], [0.1, 5.0, 0.3], [-0.2, 0.3, 3.0]])
    b = RigidBody(J_B=J)
    dx = rigid_body_rhs(b, np.r_[q, w], tau)
    # (2.82): q_dot = 1/2 [-eps^T w ; eta w + eps x w];  (2.83): J w_dot = -w x J w + tau
    eta, eps = q[0], q[1:]
    np.testing.assert_allclose(dx[:4], 0.5 * np.r_[-eps @ w, eta * w + np.cross(eps, w)], atol=1e-15)
    np.testing.assert_allclose(J @ dx[4:], tau - np.cross(w, J @ w), atol=1e-14)


def _invariant_errors(X, J):
    """max | |q| - 1 |, max rel. error of E = 1/2 w^T J w and of H_I = R(q) J w, over samples X (n, 7)."""
    q, w = X[:, :4], X[:, 4:7]
    E = 0.5 * np.einsum("ni,ij,nj->n", w, J, w)
    # The attitude a quaternion represents is R(q/|q|): the norm drift is measured on its own (dn),
    # and R of a non-unit q (not a rotation) would count it a second time in H.
    H = np.array([_rotation_matrix(np.ascontiguousarray(qi / np.linalg.norm(qi))) @ (J @ wi)
                  for qi, wi in zip(q, w)])
    dn = np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0))
    dE = np.max(np.abs(E - E[0])) / E[0]
    dH = np.max(np.linalg.norm(H - H[0], axis=1)) / np.linalg.norm(H[0])
    return dn, dE, dH


Q0_FREE = np.array([0.3, -0.5, 0.7, 0.4]) / np.linalg.norm([0.3, -0.5, 0.7, 0.4])
W0_FREE = np.array([0.05, -0.1, 0.08])  # rad/s: ~15 tumbling periods in 1000 s


def _free_solve(method, tol):
    b = RigidBody()
    J, Ji, z = b.J_B, b.J_inv, np.zeros(3)
    sol = solve_ivp(
        lambda t, x: _rigid_body_rhs(J, Ji, x, z), (0.0, 1000.0), np.r_[Q0_FREE, W0_FREE],
        method=method, rtol=tol, atol=tol,
    )
    assert sol.success
    return _invariant_errors(sol.y.T, J)


def test_torque_free_plant_conserves_invariants():
    # The compiled plant RHS itself: at a tight tolerance (DOP853, 1e-12) every invariant holds
    # to <= 1e-9 over 1000 s (measured: |q| 1e-11, E 1e-15, H 5e-11).
    dn, dE, dH = _free_solve("DOP853", 1e-12)
    assert dn <= 1e-9
    assert dE <= 1e-9
    assert dH <= 1e-9


def test_torque_free_plant_rk45_drift_is_integration_error():
    # RK45 at rtol = atol = 1e-9 over 1000 s (measured: |q| 4.95e-8, E 2.5e-12, H 1.83e-7):
    # energy is kept to 1e-8, and the norm / momentum drift is the integrator's, not the model's:
    # it shrinks in proportion to the tolerance (1e-9 -> 1e-10 divides it by ~10; band [5, 20]).
    dn9, dE9, dH9 = _free_solve("RK45", 1e-9)
    dn10, dE10, dH10 = _free_solve("RK45", 1e-10)
    assert dE9 <= 1e-8
    assert dn9 <= 1e-6 and dH9 <= 1e-6
    assert 5.0 <= dn9 / dn10 <= 20.0
    assert 5.0 <= dH9 / dH10 <= 20.0


def test_torque_free_simulate_default_settings_conserves_invariants():
    # The user-facing default path: simulate(...) with its defaults (DOP853, rtol = atol = 1e-9)
    # and an actuator saturated at 1e-300 N m, i.e. zero torque (asserted below).  The stated
    # bound: each invariant to 1e-8 over 1000 s.
    loop = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0), torque_limit=1e-300))
    tr = simulate(loop, Q0_FREE, W0_FREE, 1000.0)
    assert tr.solver["solver"] == "DOP853" and tr.solver["rtol"] == 1e-9 and tr.solver["atol"] == 1e-9
    assert np.max(np.abs(tr.tau)) <= 1e-300
    dn, dE, dH = _invariant_errors(tr.x[:, :7], loop.body.J_B)
    msg = f"drift over 1000 s: |q| {dn:.3e}, energy {dE:.3e}, inertial momentum {dH:.3e} (bound 1e-8 each)"
    assert dE <= 1e-8 and dn <= 1e-8 and dH <= 1e-8, msg


# ---------------------------------------------------------------------------
# orbit-relative form (2.84)-(2.85)
# ---------------------------------------------------------------------------
def test_orbit_relative_rate_and_acceleration_finite_difference():
    # Integrate body (constant torque) and an orbit frame with a time-varying rate w_IO^O(t)
    # together; w_OB^B(t) = w_IB^B - R(q_OB)^T w_IO^O (2.84) must have derivative (2.85).
    J = np.diag(DEFAULT_INERTIA)
    b = RigidBody()
    tau = np.array([0.01, -0.02, 0.005])

    def w_io(t):
        return np.array([1e-3 * math.sin(0.3 * t), 1.1e-3, 2e-3 * math.cos(0.2 * t)])

    def w_io_dot(t):
        return np.array([3e-4 * math.cos(0.3 * t), 0.0, -4e-4 * math.sin(0.2 * t)])

    def f(t, x):
        return np.r_[_rigid_body_rhs(J, b.J_inv, x[:7], tau), _kinematics(x[7:11], w_io(t))]

    q_ib0 = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    x0 = np.r_[q_ib0, 0.02, -0.03, 0.01, 1.0, 0.0, 0.0, 0.0]
    sol = solve_ivp(f, (0, 10), x0, method="DOP853", rtol=1e-13, atol=1e-13, dense_output=True)

    def w_ob(t):
        x = sol.sol(t)
        q_ob = qmul(qconj(x[7:11]), x[0:4])
        return q_ob, orbit_relative_rate(q_ob / np.linalg.norm(q_ob), x[4:7], w_io(t))

    t, h = 5.0, 1e-3
    q_ob, w = w_ob(t)
    fd = (w_ob(t + h)[1] - w_ob(t - h)[1]) / (2 * h)
    an = orbit_relative_acceleration(b, q_ob / np.linalg.norm(q_ob), w, w_io(t), w_io_dot(t), tau)
    np.testing.assert_allclose(fd, an, rtol=0, atol=1e-9)  # h^2 truncation ~1e-10, interpolant ~1e-12
    # and (2.84) itself: the body rate is the relative plus the (rotated) orbit rate
    x = sol.sol(t)
    np.testing.assert_allclose(w + rotation_matrix(q_ob / np.linalg.norm(q_ob)).T @ w_io(t), x[4:7], atol=1e-15)


# ---------------------------------------------------------------------------
# error functions (3.5)-(3.6)
# ---------------------------------------------------------------------------
@given(unit_quaternions(), signs)
def test_error_function_and_Te_identities(qe, s):
    eq = error_function(qe, s)
    T = Te(qe, s)
    np.testing.assert_allclose(eq, np.r_[1 - s * qe[0], qe[1:]], atol=0)  # (3.5)
    np.testing.assert_allclose(T.T @ eq, s * qe[1:] / 2, atol=1e-15)  # (3.6): T_e^T e_q+- = +-eps~/2
    np.testing.assert_allclose(T.T @ T, np.eye(3) / 4, atol=1e-15)  # used in (B.8)
    assert eq @ eq == pytest.approx(2 * (1 - s * qe[0]), abs=1e-14)  # |e_q|^2 = 2 (1 -+ eta~)


@given(unit_quaternions(), vec3, signs)
def test_error_function_derivative_is_Te_ew(qe, e_w, s):
    # along the error kinematics q~_dot = T(q~) e_w (3.2), d/dt e_q = T_e e_w (3.5)
    n = np.linalg.norm(e_w)
    assume(n > 1e-3)
    h = 1e-5

    def qt(t):
        return qmul(qe, np.r_[math.cos(n * t / 2), e_w / n * math.sin(n * t / 2)])

    fd = (error_function(qt(h), s) - error_function(qt(-h), s)) / (2 * h)
    np.testing.assert_allclose(fd, Te(qe, s) @ e_w, atol=1e-9)


# ---------------------------------------------------------------------------
# Lemma 3.1 (3.10), proof (B.1)-(B.5)
# ---------------------------------------------------------------------------
def _lemma_3_1_margin(qe, s):
    """e^T T_e T_e^T e - 1/8 e^T e for e = e_q+- (3.10): must be >= 0 on the lemma's half-sphere."""
    eq = error_function(qe, s)
    v = Te(qe, s).T @ eq
    return v @ v - eq @ eq / 8


@given(unit_quaternions(eta_sign=+1))
def test_lemma_3_1_positive_half_sphere(qe):
    # e_q+ with eta~ in [0, 1]
    m = _lemma_3_1_margin(qe, +1)
    assert m >= -1e-16
    # closed form of the margin: |eps|^2/4 - (1 - eta)/4 = eta (1 - eta)/4
    assert m == pytest.approx(qe[0] * (1 - qe[0]) / 4, abs=1e-15)


@given(unit_quaternions(eta_sign=-1))
def test_lemma_3_1_negative_half_sphere(qe):
    # e_q- with eta~ in [-1, 0]; margin = -eta (1 + eta)/4 >= 0
    m = _lemma_3_1_margin(qe, -1)
    assert m >= -1e-16
    assert m == pytest.approx(-qe[0] * (1 + qe[0]) / 4, abs=1e-15)


@given(unit_quaternions(eta_sign=-1))
def test_lemma_3_1_fails_off_its_half_sphere(qe):
    # The condition matters: e_q+ with eta~ < 0 violates (3.10) by eta (1 - eta)/4 < 0.
    assume(qe[0] < -1e-3)
    m = _lemma_3_1_margin(qe, +1)
    assert m < 0
    assert m == pytest.approx(qe[0] * (1 - qe[0]) / 4, abs=1e-15)


def test_lemma_3_1_counterexample_value():
    # eta~ = -1/2 about x: |T_e^T e_q+|^2 = |eps|^2/4 = 0.1875 < 1/8 |e_q+|^2 = 3/8 = 0.375
    qe = np.array([-0.5, math.sqrt(0.75), 0.0, 0.0])
    eq = error_function(qe, +1)
    v = Te(qe, +1).T @ eq
    assert v @ v == pytest.approx(0.1875, abs=1e-15)
    assert eq @ eq / 8 == pytest.approx(0.375, abs=1e-15)


# ---------------------------------------------------------------------------
# Lemma 3.2 (3.12)-(3.13), proof (B.6)-(B.8)
# ---------------------------------------------------------------------------
@given(unit_quaternions(), vec3, signs)
def test_lemma_3_2_G_against_central_difference(qe, e_w, s):
    # q~(t) solves (3.2) for a constant e_w exactly: q~(t) = q~0 (x) exp([0, e_w] t/2).
    # (d/dt T_e)^T e_q by central difference (h = 1e-5: truncation ~1e-11, round-off ~1e-11)
    # must equal G+- e_w with G+- = 1/4 (+-[eta~ I + S(eps~)] - I) (3.13).
    n = np.linalg.norm(e_w)
    assume(n > 1e-3)
    h = 1e-5

    def qt(t):
        return qmul(qe, np.r_[math.cos(n * t / 2), e_w / n * math.sin(n * t / 2)])

    dTe = (Te(qt(h), s) - Te(qt(-h), s)) / (2 * h)
    lhs = dTe.T @ error_function(qe, s)
    np.testing.assert_allclose(lhs, lemma_3_2_G(qe, s) @ e_w, atol=1e-8)
    # explicit form of (3.13), independent of the kernel
    S = np.array([[0, -qe[3], qe[2]], [qe[3], 0, -qe[1]], [-qe[2], qe[1], 0]])
    np.testing.assert_allclose(lemma_3_2_G(qe, s), 0.25 * (s * (qe[0] * np.eye(3) + S) - np.eye(3)), atol=1e-16)
