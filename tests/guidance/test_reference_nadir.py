"""Section 7.1 nadir-pointing references: (7.4)/(7.7) against finite differences, the line-up fallback.

Scenario of Section 7.3.1: circular 600 km orbit, i = 79 deg, follower moving from
[200, 100, -300] m to [-200, 1000, -300] m (here along a smooth quintic path).
"""

import numpy as np
import pytest

from toolbox.attitude.quaternion import kinematics_matrix, rotation_matrix
from toolbox.guidance.nadir import (
    R_L_NADIR,
    generate_nadir_reference,
    nadir_desired_frame,
    nadir_pointing_vector,
    nadir_rates,
    rates_component_form,
)
from toolbox.guidance.target import KeplerLeader, QuinticTransfer, min_norm_rate
from toolbox.orbit import elements_from_altitudes

LEADER = KeplerLeader(elements_from_altitudes(600e3, 600e3, 79.0))
LEADER_E = KeplerLeader(elements_from_altitudes(600e3, 750e3, 71.0))  # Section 2.8.1 orbit: w_dot != 0
PATH = QuinticTransfer(np.array([200.0, 100.0, -300.0]), np.array([-200.0, 1000.0, -300.0]), 3000.0)
H = 0.01
H5 = 0.5  # five-point stencil step: l ~ 6e5 m while l_dot ~ 1e-2 m/s, so roundoff needs a longer step


def _d5(f, t, h=H5):
    """Five-point central difference (error O(h^4))."""
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def _pv(leader, t):
    r, v, a = leader(t)
    return nadir_pointing_vector(r, v, a, *PATH(t))


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


@pytest.mark.parametrize("leader", [LEADER, LEADER_E], ids=["circular", "elliptic"])
def test_pointing_vector_and_rates_match_finite_differences(leader):
    for t in (200.0, 500.0, 1000.0, 2500.0):  # away from p_dot = 0 (t = 0) and p_ddot = 0 (t = 1500)
        l, ld, ldd = _pv(leader, t)
        assert _rel(_d5(lambda s: _pv(leader, s)[0], t), ld) < 1e-6  # (7.6)
        assert _rel(_d5(lambda s: _pv(leader, s)[1], t), ldd) < 1e-6  # (7.8)
        w, wd = min_norm_rate(l, ld, ldd)
        assert _rel(_d5(lambda s: min_norm_rate(*_pv(leader, s))[0], t), wd) < 1e-6
        # (7.4)/(7.7) in components equal R^d_l (7.25)/(7.26)
        R_LD, degenerate = nadir_desired_frame(l, PATH(t)[0])
        assert not degenerate
        a, b = nadir_rates(l, ld, ldd, R_LD), rates_component_form(l, ld, ldd, R_LD)
        assert np.allclose(a[0], b[0], rtol=0, atol=1e-15) and np.allclose(a[1], b[1], rtol=0, atol=1e-18)
        assert a[0][2] == 0.0 or abs(a[0][2]) < 1e-18


def test_generated_relative_attitude_has_the_generated_rate():
    ts = np.array([300.0, 700.0, 1500.0, 2900.0])
    grid = np.sort(np.concatenate([[0.0], ts - H, ts, ts + H]))
    ref = generate_nadir_reference(LEADER, PATH, grid)
    for t in ts:
        k = int(np.argmin(abs(ref.t - t)))
        w_fd = 4.0 * kinematics_matrix(ref.q_ID[k]).T @ (ref.q_ID[k + 1] - ref.q_ID[k - 1]) / (2 * H)
        assert _rel(w_fd, ref.w_D[k]) < 1e-6
        assert _rel((ref.w_D[k + 1] - ref.w_D[k - 1]) / (2 * H), ref.w_dot_D[k]) < 1e-6
    assert np.abs(ref.w_D[:, 2]).max() <= 1e-12  # no spin about the boresight (7.4)
    z = np.array([rotation_matrix(q)[:, 2] for q in ref.q_ID])
    assert np.abs(z - ref.boresight_I).max() < 1e-9


@pytest.mark.parametrize("p", [[150.0, 0.0, 0.0], [-80.0, 0.0, 0.0], [0.0, 0.0, 0.0], [100.0, 1e-12, 0.0]])
def test_line_up_falls_back_to_nadir_without_nan(p):
    r, v, a = LEADER(0.0)
    l, ld, ldd = nadir_pointing_vector(r, v, a, p, np.zeros(3), np.zeros(3))
    R, degenerate = nadir_desired_frame(l, p)
    assert degenerate
    assert np.array_equal(R, R_L_NADIR)
    assert np.allclose(R[:, 2], l / np.linalg.norm(l), atol=1e-12)  # the nadir frame points along l
    w, wd = nadir_rates(l, ld, ldd, R)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(wd))
    # generated along a constant line-up position: finite and constant (circular orbit)
    path = QuinticTransfer(np.array(p), np.array(p), 100.0)
    ref = generate_nadir_reference(LEADER, path, np.linspace(0.0, 200.0, 5))
    assert ref.degenerate0
    assert np.all(np.isfinite(ref.q_ID)) and np.abs(ref.w_D).max() < 1e-12
    assert np.allclose(ref.q_ID, ref.q_ID[0], atol=1e-12)


def test_nadir_frame_is_proper_and_points_down():
    assert np.allclose(R_L_NADIR.T @ R_L_NADIR, np.eye(3)) and np.isclose(np.linalg.det(R_L_NADIR), 1.0)
    assert np.array_equal(R_L_NADIR[:, 2], [-1.0, 0.0, 0.0])
