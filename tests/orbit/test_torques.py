"""Section 2.7.2 perturbing torques (2.121)-(2.123)."""

import numpy as np
import pytest

from toolbox.attitude.quaternion import from_euler, rotation_matrix
from toolbox.errors import ToolboxInputError
from toolbox.orbit import (
    DEFAULT_CM_OFFSET_B,
    MU_EARTH,
    PerturbationModel,
    Spacecraft,
    disturbance_torque_B,
    elements_from_altitudes,
    elements_to_state,
    gravity_gradient_torque,
    offset_torque,
)

J_THESIS = np.diag([4.35, 4.33, 3.664])  # Section 2.8.1


def _expm_skew(w):
    th = np.linalg.norm(w)
    if th == 0:
        return np.eye(3)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _point_mass_body(J):
    """Three pairs of point masses (10 kg each pair) with principal inertia J."""
    Jd = np.diag(J)
    s = 0.5 * (Jd.sum() - 2 * Jd)  # second moments s_k = sum m x_k^2
    pts, ms = [], []
    for k in range(3):
        d = np.zeros(3)
        d[k] = np.sqrt(s[k] / 10.0)
        pts += [d, -d]
        ms += [5.0, 5.0]
    return np.array(pts), np.array(ms)


def _potential(r_I, R_I_B, pts, ms):
    """Exact point-mass potential energy minus the monopole, computed without cancellation."""
    U = 0.0
    rn = np.linalg.norm(r_I)
    for p, m in zip(pts, ms):
        d = R_I_B @ p
        rk = np.linalg.norm(r_I + d)
        U += -MU_EARTH * m * (-(2 * r_I @ d + d @ d) / (rn + rk)) / (rn * rk)
    return U


def test_gravity_gradient_zero_cases():
    r = np.array([3e6, -4e6, 5e6])
    assert np.allclose(gravity_gradient_torque(r, 2.5 * np.eye(3)), 0, atol=1e-20)
    for k in range(3):
        e = np.zeros(3)
        e[k] = 7e6
        assert np.allclose(gravity_gradient_torque(e, J_THESIS), 0, atol=1e-20)
    assert np.linalg.norm(gravity_gradient_torque(r, J_THESIS)) > 1e-8


def test_gravity_gradient_matches_finite_difference_of_potential():
    pts, ms = _point_mass_body(J_THESIS)
    J_pm = sum(m * ((p @ p) * np.eye(3) - np.outer(p, p)) for p, m in zip(pts, ms))
    np.testing.assert_allclose(J_pm, J_THESIS, atol=1e-12)
    rng = np.random.default_rng(6)
    for _ in range(5):
        R_I_B = rotation_matrix(from_euler(*rng.uniform(-3, 3, 3)))
        r_I = rng.normal(size=3)
        r_I *= 7.0e6 / np.linalg.norm(r_I)
        h = 1e-2
        tau_fd = np.zeros(3)
        for j in range(3):
            e = np.zeros(3)
            e[j] = 1.0
            U = lambda th: _potential(r_I, R_I_B @ _expm_skew(th * e), pts, ms)  # noqa: E731
            # torque = -dU/d(theta) about body axis j (fourth-order central difference)
            tau_fd[j] = -(-U(2 * h) + 8 * U(h) - 8 * U(-h) + U(-2 * h)) / (12 * h)
        tau = gravity_gradient_torque(R_I_B.T @ r_I, J_THESIS)
        # agreement to 1e-5 of |tau| (roundoff of the differenced potential ~ 1e-12 N m)
        assert np.linalg.norm(tau - tau_fd) < 1e-5 * np.linalg.norm(tau)
        assert np.linalg.norm(tau) > 1e-8


def test_offset_torque_default_2_122():
    assert DEFAULT_CM_OFFSET_B == (0.1, 0.0, 0.0)
    np.testing.assert_allclose(offset_torque(DEFAULT_CM_OFFSET_B, [0.0, 2.0, 0.0]), [0, 0, 0.2])


def test_disturbance_torque_for_attitude_simulator_2_123():
    el = elements_from_altitudes(600e3, 750e3, 71.0)
    r, v = elements_to_state(el)
    q = from_euler(0.3, -0.2, 1.1)
    sc = Spacecraft(mass=100.0)
    none = PerturbationModel()
    tau0 = disturbance_torque_B(0.0, q, r, v, J_B=J_THESIS, spacecraft=sc, perturbations=none)
    R_B_I = rotation_matrix(q).T
    np.testing.assert_allclose(tau0, gravity_gradient_torque(R_B_I @ r, J_THESIS), rtol=1e-14)
    pm = PerturbationModel(["drag", "j2"])
    tau = disturbance_torque_B(0.0, q, r, v, J_B=J_THESIS, spacecraft=sc, perturbations=pm)
    f_B = 100.0 * R_B_I @ pm.acceleration(0.0, r, v, sc)
    np.testing.assert_allclose(tau - tau0, np.cross([0.1, 0, 0], f_B), rtol=1e-10)
    with pytest.raises(ToolboxInputError) as ei:
        disturbance_torque_B(0.0, [1, 0, 0, 0.5], r, v, J_B=J_THESIS, spacecraft=sc, perturbations=pm)
    assert ei.value.field == "q_IB"
