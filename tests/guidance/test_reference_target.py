"""Section 7.2 target-pointing references: derivatives, no boresight spin, continuity, (7.27)-(7.37).

Reference values: central finite differences of the generated quantities (analytic identity
checks); the scenario is the one of Section 7.3.2 (600 x 750 km, i = 79 deg, target at
0 deg lat/lon, follower moving from [0, -100, 0] to [0, -1000, 500] m).
"""

import numpy as np
import pytest

from toolbox.attitude.quaternion import from_angle_axis, kinematics_matrix, qmul, rotation_matrix
from toolbox.guidance.footprint import Earth
from toolbox.guidance.target import (
    KeplerLeader,
    QuinticTransfer,
    Target,
    continuous_quaternions,
    follower_pointing_vector,
    generate_target_reference,
    leader_orbit_frame,
    leader_pointing_vector,
    min_norm_rate,
    pointing_frame,
    rate_in_body,
    relative_rate_in_body,
)
from toolbox.orbit import elements_from_altitudes

ORBIT = elements_from_altitudes(600e3, 750e3, 79.0, 0.0, 0.0, 0.0)
LEADER = KeplerLeader(ORBIT)
PATH = QuinticTransfer(np.array([0.0, -100.0, 0.0]), np.array([0.0, -1000.0, 500.0]), 500.0)
TIMES = np.array([3.0, 60.0, 150.0, 250.0, 400.0, 600.0, 1500.0, 3000.0, 5000.0])
H = 0.01  # s, central-difference step


def _pv(who, target, t):
    r, v, a = LEADER(t)
    if who == "leader":
        return leader_pointing_vector(target, t, r, v, a)
    R, w, wd = leader_orbit_frame(r, v, a)
    return follower_pointing_vector(target, t, r, v, a, R, w, wd, *PATH(t))


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


@pytest.mark.parametrize("who", ["leader", "follower"])
@pytest.mark.parametrize("earth", [Earth.sphere(), Earth.wgs84()], ids=["sphere", "wgs84"])
def test_rates_match_finite_differences(who, earth):
    target = Target(0.0, 0.0, earth)
    for t in TIMES:
        pv = _pv(who, target, t)
        w, wd = pv.rates()
        pp, pm = _pv(who, target, t + H), _pv(who, target, t - H)
        # l_dot, l_ddot of (7.13)-(7.14) / (7.32)-(7.33)
        assert _rel((pp.l - pm.l) / (2 * H), pv.l_dot) < 1e-6
        assert _rel((pp.l_dot - pm.l_dot) / (2 * H), pv.l_ddot) < 1e-6
        # (7.17): b_dot = S(omega) b, and (7.26) = d/dt (7.25)
        assert _rel((pp.boresight - pm.boresight) / (2 * H), np.cross(w, pv.boresight)) < 1e-6
        assert _rel((pp.rates()[0] - pm.rates()[0]) / (2 * H), wd) < 1e-6
        # (7.23): omega orthogonal to the pointing direction
        assert abs(w @ pv.boresight) <= 1e-12 * np.linalg.norm(w)


def test_generated_attitude_has_the_generated_rate():
    """FD of the propagated q_ID gives w_D (via T(q)^T) and FD of w_D gives w_dot_D, to 1e-6 relative."""
    target = Target(0.0, 0.0)
    grid = np.sort(np.concatenate([TIMES[:6] - H, TIMES[:6], TIMES[:6] + H, [0.0]]))
    lead, foll = generate_target_reference(target, LEADER, grid, PATH)
    for ref in (lead, foll):
        for t in TIMES[:6]:
            k = int(np.argmin(abs(ref.t - t)))
            q_dot = (ref.q_ID[k + 1] - ref.q_ID[k - 1]) / (2 * H)
            w_fd = 4.0 * kinematics_matrix(ref.q_ID[k]).T @ q_dot  # T^T T = I/4
            assert _rel(w_fd, ref.w_D[k]) < 1e-6
            wd_fd = (ref.w_D[k + 1] - ref.w_D[k - 1]) / (2 * H)
            assert _rel(wd_fd, ref.w_dot_D[k]) < 1e-6
        # boresight component zero (7.23) and z of the propagated frame on l/|l|
        assert np.abs(ref.w_D[:, 2]).max() <= 1e-12
        z = np.array([rotation_matrix(q)[:, 2] for q in ref.q_ID])
        assert np.abs(z - ref.boresight_I).max() < 1e-9
        # continuity: no sign flips between samples
        assert np.all(np.einsum("ij,ij->i", ref.q_ID[1:], ref.q_ID[:-1]) > 0)


def test_constructed_frames_are_continuous_and_right_handed():
    target = Target(10.0, 5.0)
    ts = np.linspace(0.0, 900.0, 181)
    Rs = []
    for t in ts:
        r, v, a = LEADER(t)
        R = pointing_frame(_pv("leader", target, t).l, -np.cross(r, v))
        assert R is not None
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) > 0
        Rs.append(R)
    q = continuous_quaternions(Rs)
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0.9)
    assert np.allclose([rotation_matrix(qk) for qk in q], Rs, atol=1e-12)


def test_min_norm_rate_is_the_least_norm_solution_of_7_17():
    rng = np.random.default_rng(3)
    for _ in range(20):
        l, ld, ldd = rng.normal(size=(3, 3))
        w, _ = min_norm_rate(l, ld, ldd)
        b = l / np.linalg.norm(l)
        b_dot = ld / np.linalg.norm(l) - b * (b @ ld) / np.linalg.norm(l)
        assert np.allclose(np.cross(w, b), b_dot, atol=1e-12)
        # any other solution w + c b has a larger norm
        assert np.linalg.norm(w) <= np.linalg.norm(w + 0.1 * b)


def _body(t, q0, w_b):
    """A body turning at constant body rate w_b: q(t) = q0 (x) exp(w_b t)."""
    n = np.linalg.norm(w_b)
    return qmul(q0, from_angle_axis(n * t, w_b / n))


def test_body_frame_forms_7_27_7_28_and_7_36_7_37():
    target = Target(0.0, 0.0)
    q0 = np.array([0.9437, 0.1277, 0.1449, -0.2685])
    q0 /= np.linalg.norm(q0)
    wb_f = np.array([0.01, -0.02, 0.005])
    wb_l = np.array([-0.003, 0.01, 0.02])

    def lead_b(t):
        pv = _pv("leader", target, t)
        w, wd = pv.rates()
        R_BI = rotation_matrix(_body(t, q0, wb_l)).T
        return rate_in_body(R_BI, w, wd, wb_l)

    def foll_b(t):
        pv = _pv("follower", target, t)
        w, wd = pv.rates()
        R_FI = rotation_matrix(_body(t, q0, wb_f)).T
        R_LI = rotation_matrix(_body(t, q0, wb_l)).T
        return relative_rate_in_body(R_FI, R_FI @ R_LI.T, w, wd, wb_f, wb_l, np.zeros(3))

    for f in (lead_b, foll_b):
        for t in (50.0, 300.0):
            _, wd = f(t)
            fd = (f(t + H)[0] - f(t - H)[0]) / (2 * H)
            assert _rel(fd, wd) < 1e-6
