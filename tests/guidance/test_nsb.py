"""NSB core (Sections 8.2-8.4): Jacobians, projectors, CLIK merge and task convergence."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from toolbox.errors import ToolboxInputError
from toolbox.guidance import nsb
from toolbox.guidance.nsb import (
    AvoidanceMode,
    BarycenterFormationTask,
    CollisionAvoidanceTask,
    LeaderFormationTask,
    Supervisor,
    barycenter_jacobian,
    barycenter_matrix,
    leader_jacobian,
    null_projector,
    nsb_merge,
    pinv,
)


# ---------------------------------------------------------------- analytic identities
@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
@pytest.mark.parametrize("stacking", ["follower", "coordinate"])
def test_barycenter_jacobian_symmetric_idempotent_rank(n, stacking):
    # (B.24): J_r symmetric and idempotent, so J_r^+ = J_r; rank 3(n - 1) (thesis prints "2n", true for n = 3)
    J = barycenter_jacobian(n, stacking)
    assert np.allclose(J, J.T, atol=1e-15)
    assert np.allclose(J @ J, J, atol=1e-14)
    assert np.linalg.matrix_rank(J) == 3 * (n - 1)
    assert np.allclose(pinv(J), J, atol=1e-10)
    lam = np.sort(np.linalg.eigvalsh(barycenter_matrix(n)))
    assert lam[0] == pytest.approx(0.0, abs=1e-12) and np.allclose(lam[1:], 1.0)  # one 0, n-1 ones (8.29)


def test_barycenter_stackings_are_a_permutation():
    n = 4
    perm = np.array([3 * i + c for c in range(3) for i in range(n)])  # coordinate order -> follower order
    Jf, Jc = barycenter_jacobian(n, "follower"), barycenter_jacobian(n, "coordinate")
    assert np.allclose(Jf[np.ix_(perm, perm)], Jc)


def test_leader_task_projector_is_zero():
    # (8.30): I - J_r^+ J_r = 0, so any lower-priority task is removed -> leader task must be lowest priority
    assert np.allclose(null_projector(leader_jacobian(4)), 0.0)
    v_low = np.arange(12.0)
    v_leader = -np.ones(12)
    assert np.allclose(nsb_merge([v_leader, v_low], [leader_jacobian(4), np.eye(12)[:3]]), v_leader)


@given(st.integers(1, 6), st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_projector_annihilates_task(m, cols, seed):
    # J (I - J^+ J) = 0 and J J^+ = I for full row rank (8.10), (8.14)
    rng = np.random.default_rng(seed)
    m = min(m, cols)
    J = rng.standard_normal((m, cols))
    N = null_projector(J)
    assert np.abs(J @ N).max() < 1e-10 * max(1.0, np.abs(J).max())
    assert np.allclose(J @ pinv(J), np.eye(m), atol=1e-9)
    assert np.allclose(N @ N, N, atol=1e-9)


@given(st.integers(0, 2**31 - 1))
def test_merge_keeps_primary_task_exact(seed):
    # (8.30): J_1 pdot_d = J_1 v_1-part, whatever the lower tasks ask for
    rng = np.random.default_rng(seed)
    J1, J2, J3 = rng.standard_normal((2, 9)), rng.standard_normal((3, 9)), rng.standard_normal((4, 9))
    s1, s2, s3 = rng.standard_normal(2), rng.standard_normal(3), rng.standard_normal(4)
    v = [pinv(J) @ s for J, s in ((J1, s1), (J2, s2), (J3, s3))]
    pd = nsb_merge(v, [J1, J2, J3])
    assert np.allclose(J1 @ pd, s1, atol=1e-9)
    # (8.15) written out
    P1, P2 = null_projector(J1), null_projector(J2)
    assert np.allclose(pd, v[0] + P1 @ (v[1] + P2 @ v[2]), atol=1e-10)


def test_pinv_is_minimum_norm():
    J = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0]])
    x = pinv(J) @ np.array([1.0, 1.0])
    assert np.allclose(J @ x, [1.0, 1.0])
    # any other solution x + null vector is longer
    nvec = np.linalg.svd(J)[2][-1]
    assert np.linalg.norm(x + 0.1 * nvec) > np.linalg.norm(x)


# ---------------------------------------------------------------- collision-avoidance helpers
def test_dynamic_sphere_radius_grows_only_on_collision_course():
    rho, d, k = np.array([20.0, 0.0, 0.0]), 10.0, 0.15
    assert nsb.dynamic_sphere_radius(rho, np.array([-2.0, 0, 0]), d, k) == pytest.approx(10.0 + 0.15 * 40.0)
    assert nsb.dynamic_sphere_radius(rho, np.array([2.0, 0, 0]), d, k) == d  # moving apart: minimum radius
    assert nsb.dynamic_sphere_radius(rho, np.array([0.0, 3.0, 0]), d, k) == d  # perpendicular


def test_threat_selection_ratio_values():
    obs = [[8.0, 0, 0], [0.0, 12.0, 0], [30.0, 0, 0]]
    vel = [[0.0, 0, 0], [0.0, -2.0, 0], [0.0, 0, 0]]
    k, r = nsb.select_threat(np.zeros(3), np.zeros(3), obs, vel, 10.0, 0.15)
    assert (k, r) == (0, 10.0)  # 8/10 = 0.80 < 12/13.6 = 0.88; the third is outside its sphere
    k2, r2 = nsb.select_threat(np.zeros(3), np.zeros(3), obs[1:], vel[1:], 10.0, 0.15)
    assert k2 == 0 and r2 == pytest.approx(13.6)
    assert nsb.select_threat(np.zeros(3), np.zeros(3), obs[2:], vel[2:], 10.0, 0.15)[0] == -1


def test_variable_gain_is_largest_root_plus_delta():
    args = (0.7, 3.0, 2.0, 1.0, 1.0, 0.8, 1.0)  # sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma
    lam = nsb.variable_gain(*args, delta=1.0)
    lam_star = lam - 1.0
    assert nsb.gain_condition_margin(lam_star, *args) == pytest.approx(0.0, abs=1e-9)  # root of (8.59)
    assert nsb.gain_condition_margin(lam, *args) > 0.0  # (8.58) holds with the margin
    assert nsb.gain_condition_margin(0.5 * lam_star, *args) < 0.0
    with pytest.raises(ToolboxInputError):
        nsb.variable_gain(0.0, 1.0, 1.0, 1.0, 1.0, 0.8, 1.0, 1.0)


# ---------------------------------------------------------------- kinematic convergence (8.31)-(8.49)
def test_primary_task_converges_exponentially():
    # leader formation task alone: sigma_tilde' = -Lambda sigma_tilde (8.31) -> V = |s|^2/2 decays as exp(-2 Lambda t) (8.33)
    sd = np.array([[10.0, 0, 0], [0.0, 20.0, 0], [-15.0, 5.0, 3.0]])
    task = LeaderFormationTask(sd, gain=0.3)
    res = nsb.simulate_kinematic({"formation": task}, np.zeros((3, 3)) + [[0, -30.0, 0]], 20.0, dt=0.001)
    V = 0.5 * (res.sigma_tilde["formation"] ** 2).sum(axis=1)
    rate = -np.diff(np.log(V[::1000])) / 1.0  # per second
    # forward Euler at dt: exact discrete rate = -2 ln(1 - Lambda dt)/dt
    assert np.allclose(rate, -2.0 * math.log(1.0 - 0.3 * 0.001) / 0.001, rtol=1e-9)
    assert np.all(np.diff(V) < 0)


def test_non_conflicting_tasks_both_converge():
    # task 1: barycenter at a fixed point (J_1 = (1/n)[I I ... I]); task 2: barycenter formation shape (J_2 = J_b).
    # J_2 J_1^+ = 0 (8.35): the shape task lives in the null space of the barycenter task, so both converge (8.46)-(8.49).
    n = 4

    class Centroid:
        name = "centroid"

        def __init__(self, target, gain):
            self.target, self.gain = np.asarray(target, float), gain

        def evaluate(self, P, V=None, controlled=None):
            J = np.kron(np.ones((1, n)) / n, np.eye(3))
            st_ = self.target - P.mean(axis=0)
            return nsb.TaskOutput(self.name, st_, J, nsb.clik_velocity(J, st_, self.gain))

    shape = np.array([[10.0, 0, 0], [-10.0, 0, 0], [0, 10.0, 0], [0, -10.0, 5.0]])
    t1, t2 = Centroid([5.0, -5.0, 2.0], 0.5), BarycenterFormationTask(shape, gain=0.2)
    J1 = t1.evaluate(np.zeros((n, 3))).J
    assert np.allclose(barycenter_jacobian(n) @ pinv(J1), 0.0)  # (8.35)
    P0 = np.random.default_rng(1).uniform(-30, 30, (n, 3))
    res = nsb.simulate_kinematic({"centroid": t1, "shape": t2}, P0, 40.0, dt=0.01)
    for name, lam in (("centroid", 0.5), ("shape", 0.2)):
        V = 0.5 * (res.sigma_tilde[name] ** 2).sum(axis=1)
        k = int(10.0 / 0.01)
        measured = -math.log(V[2 * k] / V[k]) / 10.0
        assert measured == pytest.approx(-2.0 * math.log(1.0 - lam * 0.01) / 0.01, rel=1e-6)


def test_conflicting_secondary_task_is_sacrificed_primary_kept():
    # one follower, avoidance (primary) vs formation slot behind the obstacle: the follower stops at the sphere
    task_o = CollisionAvoidanceTask(AvoidanceMode.STATIC, d=10.0, lambda_o=0.5)
    sd = np.array([[0.0, -3.0, 0.0]])  # 3 m from the leader: inside its sphere (violates Remark 8.1 on purpose)
    task_f = LeaderFormationTask(sd, gain=0.2)
    res = nsb.simulate_kinematic({"avoidance": task_o, "formation": task_f}, np.array([[0.0, -40.0, 0.0]]), 120.0, dt=0.01)
    dist = np.linalg.norm(res.P[:, 0], axis=1)
    # the formation's radial pull is projected out (I - r r^T), so the primary task is met: r -> d,
    # sigma_tilde_o = d - r decays like exp(-lambda_o t) once inside (8.31); the slot error stays 7 m
    assert dist.min() > 9.5  # enters the sphere only by the first-order transient
    assert dist[-1] == pytest.approx(10.0, abs=1e-6)
    assert np.linalg.norm(res.P[-1, 0] - sd[0]) == pytest.approx(7.0, abs=1e-6)


def test_supervisor_reorders_tasks():
    sup = Supervisor(((0.0, ("avoidance", "formation")), (50.0, ("formation", "avoidance"))))
    assert sup.order(10.0) == ("avoidance", "formation")
    assert sup.order(50.0) == ("formation", "avoidance")
    with pytest.raises(ToolboxInputError, match="supervisor.schedule"):
        Supervisor(((5.0, ("a",)),))
    # reversed priority with the full-rank leader task kills avoidance (null-space property)
    task_o = CollisionAvoidanceTask(AvoidanceMode.STATIC, d=10.0)
    task_f = LeaderFormationTask(np.array([[0.0, 30.0, 0.0]]), gain=0.1)
    P = np.array([[0.0, -5.0, 0.0]])
    v_first, _ = nsb.nsb_velocity({"avoidance": task_o, "formation": task_f}, ("formation", "avoidance"), P)
    assert np.allclose(v_first, task_f.evaluate(P).velocity.reshape(1, 3))
    v_ok, _ = nsb.nsb_velocity({"avoidance": task_o, "formation": task_f}, ("avoidance", "formation"), P)
    assert v_ok[0, 1] == pytest.approx(-0.5 * 5.0)  # radial (away from the leader) = lambda_o (d - r)


def test_unknown_task_name_raises():
    with pytest.raises(ToolboxInputError, match="avoidance.task"):
        CollisionAvoidanceTask("sphere")
    with pytest.raises(ToolboxInputError, match="avoidance.d"):
        CollisionAvoidanceTask("static", d=0.0)
