"""Sections 2.3-2.4 frames and (2.67)-(2.68) orbit-frame rates."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolbox.attitude.quaternion import from_angle_axis, rotation_matrix
from toolbox.orbit import (
    MU_EARTH,
    OMEGA_EARTH,
    OrbitalElements,
    R_ecef_ned,
    R_eci_ecef,
    R_eci_orbit,
    R_eci_orbit_from_state,
    R_orbit_aux,
    R_orbit_aux_from_state,
    R_orbit_eci,
    elements_to_state,
    j2_acceleration,
    orbit_frame_rates,
    orbit_frame_rates_exact,
)


def _is_rotation(R):
    return np.allclose(R.T @ R, np.eye(3), atol=1e-13) and abs(np.linalg.det(R) - 1) < 1e-13


def test_ecef_to_eci_is_rotation_by_we_t_plus_alpha():
    t, alpha = 5432.1, 0.37
    R = R_eci_ecef(t, alpha)
    ref = rotation_matrix(from_angle_axis(OMEGA_EARTH * t + alpha, [0.0, 0.0, 1.0]))
    np.testing.assert_allclose(R, ref, atol=1e-14)
    assert _is_rotation(R)
    # composition: R(t1, a1) R(t2, a2) = R(t1 + t2, a1 + a2)
    np.testing.assert_allclose(R_eci_ecef(100.0, 0.1) @ R_eci_ecef(250.0, 0.2), R_eci_ecef(350.0, 0.3), atol=1e-14)
    # coincides with ECI once per sidereal day
    np.testing.assert_allclose(R_eci_ecef(2 * math.pi / OMEGA_EARTH), np.eye(3), atol=1e-12)


def test_ned_2_20():
    R = R_ecef_ned(0.0, 0.0)
    np.testing.assert_allclose(R[:, 0], [0, 0, 1], atol=1e-15)  # north
    np.testing.assert_allclose(R[:, 1], [0, 1, 0], atol=1e-15)  # east
    np.testing.assert_allclose(R[:, 2], [-1, 0, 0], atol=1e-15)  # down
    rng = np.random.default_rng(2)
    for _ in range(20):
        lat, lon = rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        R = R_ecef_ned(lat, lon)
        assert _is_rotation(R)
        up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
        np.testing.assert_allclose(R[:, 2], -up, atol=1e-15)


def test_eci_to_orbit_2_23_matches_state_frame_2_17():
    rng = np.random.default_rng(3)
    for _ in range(30):
        el = OrbitalElements(a=7.5e6, e=rng.uniform(0, 0.1), i=rng.uniform(0.01, 3.1),
                             raan=rng.uniform(0, 6.28), argp=rng.uniform(0, 6.28), nu=rng.uniform(-3, 3))
        r, v = elements_to_state(el)
        R_o_i = R_orbit_eci(el.raan, el.i, el.argp, el.nu)
        assert _is_rotation(R_o_i)
        np.testing.assert_allclose(R_o_i, R_eci_orbit_from_state(r, v).T, atol=1e-12)
        np.testing.assert_allclose(R_eci_orbit(el.raan, el.i, el.argp, el.nu), R_o_i.T, atol=1e-15)  # (2.25)
        # third row = orbit normal [s i s O, -s i c O, c i] of (2.23)
        np.testing.assert_allclose(R_o_i[2], [math.sin(el.i) * math.sin(el.raan),
                                              -math.sin(el.i) * math.cos(el.raan), math.cos(el.i)], atol=1e-14)


def test_auxiliary_frame_2_30():
    el = OrbitalElements(a=9e6, e=0.2, i=0.5, raan=0.2, argp=0.9, nu=0.0)
    for nu in np.linspace(-3, 3, 11):
        r, v = elements_to_state(el.with_true_anomaly(nu))
        C = R_orbit_aux(el.e, nu)
        assert _is_rotation(C)
        np.testing.assert_allclose(C, R_orbit_aux_from_state(r, v), atol=1e-12)
        v_L = R_eci_orbit_from_state(r, v).T @ v
        np.testing.assert_allclose(C[:, 1], v_L / np.linalg.norm(v_L), atol=1e-12)
        # (2.31) is the determinant of the un-normalised bracket
        B = C[:2, :2] / C[0, 0] * (1 + el.e * math.cos(nu))
        assert np.linalg.det(B) == pytest.approx(1 + el.e**2 + 2 * el.e * math.cos(nu), rel=1e-12)


def _propagate(r0, v0, t, accel):
    f = lambda t, x: np.r_[x[3:], -MU_EARTH * x[:3] / np.linalg.norm(x[:3]) ** 3 + accel(x[:3])]
    return solve_ivp(f, (0, t[-1]), np.r_[r0, v0], method="DOP853", t_eval=t, rtol=1e-13, atol=1e-7).y.T


@pytest.mark.parametrize("with_j2", [False, True])
def test_orbit_frame_rates_against_finite_differences(with_j2):
    el = OrbitalElements(a=7.0e6, e=0.05, i=1.0, raan=0.4, argp=0.3, nu=0.5)
    r0, v0 = elements_to_state(el)
    accel = j2_acceleration if with_j2 else (lambda r: np.zeros(3))
    h = 0.5
    t = np.array([0.0, 1000.0 - h, 1000.0, 1000.0 + h, 1000.0 + 2 * h, 1000.0 - 2 * h])
    X = _propagate(r0, v0, np.sort(t), accel)
    ts = np.sort(t)
    R = [R_eci_orbit_from_state(x[:3], x[3:]) for x in X]
    k = int(np.where(ts == 1000.0)[0][0])
    R_dot = (R[k + 1] - R[k - 1]) / (2 * h)
    W = R_dot @ R[k].T  # = S(omega^i_il)
    w_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    r, v = X[k, :3], X[k, 3:]
    a_p = accel(r)
    a = -MU_EARTH * r / np.linalg.norm(r) ** 3 + a_p
    w_thesis, _ = orbit_frame_rates(r, v, a)
    # a_p_dot along the flow by finite differences of the propagated states
    apd = (accel(X[k + 1, :3]) - accel(X[k - 1, :3])) / (2 * h)
    w_exact, wd_exact = orbit_frame_rates_exact(r, v, a, a_p if with_j2 else None, apd)
    # central-difference truncation ~ (n h)^2 / 6 ~ 5e-8 relative for h = 0.5 s
    assert np.linalg.norm(w_exact - w_fd) < 2e-7 * np.linalg.norm(w_fd)
    if with_j2:
        # (2.67) alone misses the rotation about e_r caused by out-of-plane J2
        assert np.linalg.norm(w_thesis - w_fd) > 100 * np.linalg.norm(w_exact - w_fd)
    # angular acceleration: central difference of omega
    ws = []
    for j in (k - 1, k + 1):
        rj, vj = X[j, :3], X[j, 3:]
        apj = accel(rj)
        aj = -MU_EARTH * rj / np.linalg.norm(rj) ** 3 + apj
        ws.append(orbit_frame_rates_exact(rj, vj, aj, apj if with_j2 else None, apd)[0])
    wd_fd = (ws[1] - ws[0]) / (2 * h)
    np.testing.assert_allclose(wd_exact, wd_fd, rtol=0, atol=1e-6 * np.linalg.norm(wd_fd) + 1e-16)


def test_cross3_is_np_cross_bit_for_bit():
    # the frames and the relative conversions use cross3 for speed; it must give np.cross's values exactly
    from toolbox.orbit.frames import cross3

    rng = np.random.default_rng(7)
    for scale in (1.0, 7e6, 1e-9):
        for _ in range(200):
            a, b = rng.normal(size=3) * scale, rng.normal(size=3)
            c = cross3(a, b)
            assert c.dtype == np.float64 and c.shape == (3,)
            assert np.array_equal(c, np.cross(a, b))
    assert np.array_equal(cross3((0.0, 0.0, 7.29e-5), np.array([7e6, 1.0, 2.0])), np.cross([0.0, 0.0, 7.29e-5], [7e6, 1.0, 2.0]))
