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
