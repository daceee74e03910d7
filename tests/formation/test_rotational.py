"""Section 6.3.1: hybrid cascade (4.15)-(4.17) + (6.13)-(6.15) on the HyEQ engine."""

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.formation.rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude
from toolbox.formation.sync import chapter6_reference

QR = np.array([-0.866, 0.5, 0.0, 0.0]) / np.linalg.norm([-0.866, 0.5, 0.0, 0.0])


def _run(ff, T=40.0):
    b = RigidBody()
    sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference(), leader_torque_feedforward=ff)
    return simulate_formation_attitude(sysm, 0.5 * np.ones(4), [0.8, -0.2, 0.05], QR, [0.8, -0.2, 1.0], T,
                                       n_samples=2001)


def test_cascade_lyapunov_flows_and_jumps():
    """V_l (B.191) + V_f (B.270): nonincreasing on flows (feed-forward variant), decreasing at jumps (B.274)."""
    run = _run(True)
    V = run.lyapunov().sum(axis=1)
    j = run.solution.j
    flow = np.diff(j) == 0
    assert np.max(np.diff(V)[flow]) <= 1e-9
    jumps = ~flow
    assert jumps.sum() >= 1  # the Section 6.5.2 initial rates provoke a switch of the leader
    assert np.all(np.diff(V)[jumps] <= -2 * 0.1 + 1e-9)
    s = run.summary()
    assert s["final_relative_attitude_error"] < 1e-4 and s["final_leader_attitude_error"] < 1e-4


def test_without_feedforward_practical():
    """Proof's law (no leader torque): practical convergence; the leader's V_l still never increases."""
    run = _run(False)
    V = run.lyapunov()
    flow = np.diff(run.solution.j) == 0
    assert np.max(np.diff(V[:, 0])[flow]) <= 1e-9
    assert run.summary()["final_relative_attitude_error"] < 1e-2


def test_rk4_path_matches_event_located_engine():
    """Noise-free, the fixed-step (t, j) path reproduces the RK45 engine (same jumps, J to 1e-6)."""
    b = RigidBody()
    sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference())
    args = (sysm, 0.5 * np.ones(4), [0.8, -0.2, 0.05], QR, [0.8, -0.2, 1.0], 30.0)
    a = simulate_formation_attitude(*args, n_samples=301).summary()
    r = simulate_formation_attitude(*args, solver="RK4", record_every=10).summary()
    assert r["solver"] == "RK4" and not r["noise"]
    assert (r["jumps_leader"], r["jumps_follower"]) == (a["jumps_leader"], a["jumps_follower"])
    assert r["J_q_follower"] == pytest.approx(a["J_q_follower"], rel=1e-6)


def test_noisy_hybrid_formation_bounded_and_semantics():
    """Figure 6.4 with the Section 2.8.1 noise on both bodies (RK4 at 0.01 s): the solution satisfies its
    (t, j) semantics (check_solution inside), jumps happen on the sampling grid, errors stay bounded."""
    from toolbox.sim.hybrid import check_solution
    from toolbox.sim.noise import MeasurementNoise

    b = RigidBody()
    sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference())
    run = simulate_formation_attitude(sysm, 0.5 * np.ones(4), [0.8, -0.2, 0.05], QR, [0.8, -0.2, 1.0], 60.0,
                                      noise=MeasurementNoise(seed=0), record_every=5)
    assert check_solution(run.system, run.solution).ok
    jt = run.solution.jump_times
    assert len(jt) >= 1 and np.allclose(jt / 0.01, np.round(jt / 0.01), atol=1e-9)
    s = run.summary()
    assert s["noise"] and s["termination"] == "tspan"
    # measured (seed 0): final |eps~_f| = 2.2e-3, leader 1 switch, follower 0 switches
    assert s["final_relative_attitude_error"] < 0.02 and s["final_leader_attitude_error"] < 0.02
    assert s["jumps_leader"] >= 1
    with pytest.raises(Exception, match="RK4"):
        simulate_formation_attitude(sysm, 0.5 * np.ones(4), [0.8, -0.2, 0.05], QR, [0.8, -0.2, 1.0], 1.0,
                                    noise=MeasurementNoise(), solver="RK45")
