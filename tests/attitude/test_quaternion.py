"""Quaternion algebra of Sections 2.4.4 and 2.6.1 (toolbox.attitude.quaternion).

Three kinds of test, each asserting a number: analytic identities checked as
seeded hypothesis properties over the unit sphere S^3, closed-form references
built independently here with NumPy (Rodrigues, elementary rotations), and the
thesis's Table 5.2 sim 3 quaternion (docs/findings.md).
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, strategies as st

from toolbox.attitude.quaternion import (
    error_quaternion,
    from_angle_axis,
    from_euler,
    from_rotation_matrix,
    kinematics_matrix,
    qconj,
    qmul,
    rotation_matrix,
    skew,
    to_angle_axis,
    to_euler,
)
from toolbox.core.quaternion import kinematics as _kinematics

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(coord, coord, coord).map(np.array)


@st.composite
def unit_quaternions(draw):
    q = np.array([draw(coord) for _ in range(4)])
    n = np.linalg.norm(q)
    assume(n > 1e-3)
    return q / n


@st.composite
def unit_axes(draw):
    k = draw(vec3)
    n = np.linalg.norm(k)
    assume(n > 1e-3)
    return k / n


angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _same_rotation(p, q):
    """Distance between two unit quaternions modulo the double cover q ~ -q."""
    return min(np.abs(p - q).max(), np.abs(p + q).max())


# ---------------------------------------------------------------------------
# product, conjugate, skew
# ---------------------------------------------------------------------------
@given(vec3, vec3)
def test_skew_is_cross_product(a, b):
    S = skew(a)
    np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(S.T, -S, atol=0)  # skew-symmetric exactly


@given(unit_quaternions())
def test_q_times_conj_is_identity(q):
    np.testing.assert_allclose(qmul(q, qconj(q)), IDENTITY, atol=1e-15)
    np.testing.assert_allclose(qmul(qconj(q), q), IDENTITY, atol=1e-15)


@given(unit_quaternions(), unit_quaternions(), unit_quaternions())
def test_product_is_associative(a, b, c):
    np.testing.assert_allclose(qmul(qmul(a, b), c), qmul(a, qmul(b, c)), atol=1e-15)


@given(unit_quaternions(), unit_quaternions())
def test_product_preserves_norm_and_conj_reverses_order(a, b):
    ab = qmul(a, b)
    assert abs(np.linalg.norm(ab) - 1.0) <= 1e-15 * 4
    np.testing.assert_allclose(qconj(ab), qmul(qconj(b), qconj(a)), atol=1e-15)


def test_product_reference_value():
    # (2.28) by hand: i (x) j = k, j (x) i = -k (Hamilton convention)
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_array_equal(qmul(i, j), k)
    np.testing.assert_array_equal(qmul(j, i), -k)
    np.testing.assert_array_equal(qmul(i, i), -IDENTITY)


# ---------------------------------------------------------------------------
# rotation matrix (2.27)
# ---------------------------------------------------------------------------
@given(unit_quaternions())
def test_rotation_matrix_in_SO3(q):
    R = rotation_matrix(q)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


@given(unit_quaternions(), unit_quaternions())
def test_rotation_composition_order(q1, q2):
    # quaternion.py docstring: R(q_ab (x) q_bc) = R(q_ab) R(q_bc)  (2.29)
    np.testing.assert_allclose(rotation_matrix(qmul(q1, q2)), rotation_matrix(q1) @ rotation_matrix(q2), atol=1e-14)


@given(unit_quaternions())
def test_rotation_of_conjugate_is_transpose_and_double_cover(q):
    np.testing.assert_allclose(rotation_matrix(qconj(q)), rotation_matrix(q).T, atol=1e-15)
    np.testing.assert_allclose(rotation_matrix(-q), rotation_matrix(q), atol=1e-15)


@given(angles, unit_axes())
def test_rotation_matrix_equals_angle_axis_2_26(theta, k):
    # (2.26), Rodrigues: R = cos(theta) I + sin(theta) S(k) + (1 - cos(theta)) k k^T
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R_ref = math.cos(theta) * np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * np.outer(k, k)
    np.testing.assert_allclose(rotation_matrix(from_angle_axis(theta, k)), R_ref, atol=1e-14)
    # the rotation axis is the fixed vector and R maps body coordinates to the reference frame
    np.testing.assert_allclose(rotation_matrix(from_angle_axis(theta, k)) @ k, k, atol=1e-14)


@given(unit_quaternions())
def test_rotation_matrix_entries_are_the_matrix_form_2_27(q):
    # the kernel writes R out entry by entry; (2.27) as matrix products must agree to rounding
    from toolbox.core.quaternion import rotation_matrix as _rotation_matrix, skew as _skew

    S = _skew(q[1:4])
    np.testing.assert_allclose(_rotation_matrix(q), np.eye(3) + 2.0 * q[0] * S + 2.0 * (S @ S), rtol=0, atol=5e-16)


@given(st.tuples(*[coord] * 9).map(lambda a: np.array(a).reshape(3, 3)), vec3, vec3)
def test_written_out_3x3_products_equal_numpy(A, u, v):
    from toolbox.core.vec3 import dot3, mtv3, mv3

    for got, want in ((mv3(A, v), A @ v), (mtv3(A, v), A.T @ v)):
        assert got.shape == (3,)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    assert dot3(u, v) == pytest.approx(float(u @ v), rel=0, abs=1e-15)
    # the sums run left to right, as the docstring says
    assert mv3(A, v)[1] == (A[1, 0] * v[0] + A[1, 1] * v[1]) + A[1, 2] * v[2]


def test_rotation_about_z_maps_x_to_y():
    # r^a = R(q_ab) r^b: frame b rotated +90 deg about z; b's x axis is a's y axis
    R = rotation_matrix(from_angle_axis(math.pi / 2, [0, 0, 1]))
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


@given(unit_quaternions())
def test_angle_axis_round_trip(q):
    theta, k = to_angle_axis(q)
    assume(abs(math.sin(theta / 2)) > 1e-6)
    assert 0.0 <= theta <= 2 * math.pi
    np.testing.assert_allclose(from_angle_axis(theta, k), q, atol=1e-12)


# ---------------------------------------------------------------------------
# Euler angles, roll-pitch-yaw, z-y-x
# ---------------------------------------------------------------------------
def test_from_euler_table_5_2_sim3():
    # docs/findings.md / Table 5.2 sim 3: (30, -130, 150) deg -> [-0.1209, 0.8739, -0.1209, 0.4550]
    # to 4 printed digits (tolerance 1e-4); the sign (eta < 0) matters for equilibrium choice.
    q = from_euler(30, -130, 150, degrees=True)
    np.testing.assert_allclose(q, [-0.1209, 0.8739, -0.1209, 0.4550], atol=1e-4)


@given(
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
    st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3),
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
)
def test_euler_round_trip_and_matrix(roll, pitch, yaw):
    q = from_euler(roll, pitch, yaw)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-15 * 4
    # R = Rz(yaw) Ry(pitch) Rx(roll), built independently
    np.testing.assert_allclose(rotation_matrix(q), _rz(yaw) @ _ry(pitch) @ _rx(roll), atol=1e-14)
    # pitch bounded away from +-90 deg (gimbal lock), so the angles are recovered to ~1e-10
    np.testing.assert_allclose(to_euler(q), [roll, pitch, yaw], atol=1e-9)


def test_euler_degrees_flag():
    np.testing.assert_allclose(
        from_euler(30, -130, 150, degrees=True), from_euler(*np.deg2rad([30, -130, 150])), atol=1e-15
    )
    np.testing.assert_allclose(to_euler(from_euler(10, 20, 30, degrees=True), degrees=True), [10, 20, 30], atol=1e-12)


# ---------------------------------------------------------------------------
# from_rotation_matrix (Shepperd)
# ---------------------------------------------------------------------------
@given(unit_quaternions())
def test_from_rotation_matrix_round_trip(q):
    p = from_rotation_matrix(rotation_matrix(q))
    assert p[0] >= 0.0  # documented branch: eta >= 0
    assert _same_rotation(p, q) <= 1e-13


@pytest.mark.parametrize(
    "q",
    [
        IDENTITY,  # trace branch
        [0.0, 1.0, 0.0, 0.0],  # R00 branch, 180 deg about x
        [0.0, 0.0, 1.0, 0.0],  # R11 branch
        [0.0, 0.0, 0.0, 1.0],  # R22 branch
        [0.1, 0.3, -0.9, 0.3],
        [-0.2, 0.1, 0.2, -0.95],
    ],
)
def test_from_rotation_matrix_every_shepperd_branch(q):
    q = np.asarray(q, float) / np.linalg.norm(q)
    p = from_rotation_matrix(rotation_matrix(q))
    assert _same_rotation(p, q) <= 1e-14
    np.testing.assert_allclose(rotation_matrix(p), rotation_matrix(q), atol=1e-14)


# ---------------------------------------------------------------------------
# kinematics (2.82)
# ---------------------------------------------------------------------------
@given(unit_quaternions())
def test_T_orthogonality(q):
    T = kinematics_matrix(q)
    np.testing.assert_allclose(T.T @ T, np.eye(3) / 4, atol=1e-15)
    np.testing.assert_allclose(q @ T, np.zeros(3), atol=1e-15)  # q^T T(q) = 0


@given(unit_quaternions(), vec3)
def test_kinematics_preserve_norm_and_equal_half_q_times_w(q, w):
    qd = _kinematics(q, w)
    np.testing.assert_allclose(qd, kinematics_matrix(q) @ w, atol=1e-15)
    assert abs(q @ qd) <= 1e-15  # d/dt |q|^2 = 2 q^T T(q) w = 0
    # T(q) w = 1/2 q (x) [0, w] for the body-frame rate
    np.testing.assert_allclose(qd, 0.5 * qmul(q, np.r_[0.0, w]), atol=1e-15)


@given(unit_quaternions(), vec3)
def test_kinematics_finite_difference_of_exact_flow(q, w):
    # for constant body rate, q(t) = q0 (x) [cos(|w| t/2), w/|w| sin(|w| t/2)];
    # its central difference at t = 0 must be T(q0) w (error ~ h^2 |w|^3 ~ 1e-10)
    n = np.linalg.norm(w)
    assume(n > 1e-3)
    h = 1e-5

    def flow(t):
        return qmul(q, np.r_[math.cos(n * t / 2), w / n * math.sin(n * t / 2)])

    fd = (flow(h) - flow(-h)) / (2 * h)
    np.testing.assert_allclose(fd, kinematics_matrix(q) @ w, atol=1e-9)


@given(unit_quaternions(), unit_quaternions())
def test_error_quaternion_definition(q_d, q):
    # q~ = conj(q_d) (x) q, so q_d (x) q~ = q and q~ = identity iff q = q_d
    qe = error_quaternion(q_d, q)
    np.testing.assert_allclose(qmul(q_d, qe), q, atol=1e-15)
    np.testing.assert_allclose(error_quaternion(q, q), IDENTITY, atol=1e-15)


def test_measured_quaternion_normalises_only_a_perturbed_measurement():
    # Section 2.8.1: q_m = (q + n_q)/|q + n_q|; without noise the integrated state itself
    from toolbox.core.quaternion import measured_q as _measured_q

    q = np.array([0.6, 0.48, 0.64, 0.0]) * (1.0 + 3e-9)  # slightly off S^3, as after integration
    np.testing.assert_array_equal(_measured_q(q, np.zeros(4)), q)
    n = np.array([0.0, 0.01, 0.0, -0.02])
    m = _measured_q(q, n)
    np.testing.assert_allclose(m, (q + n) / np.linalg.norm(q + n), rtol=0, atol=4e-16)
    assert abs(np.linalg.norm(m) - 1.0) < 1e-15
