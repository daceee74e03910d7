"""Future work 9.2.2: output-feedback synchronization (attitude measured only), a demonstration."""

import numpy as np
import pytest

from toolbox.control.observer import OutputFeedbackGains
from toolbox.errors import ToolboxInputError
from toolbox.formation.output_feedback import (OutputFeedbackSyncLoop, simulate_output_feedback_sync,
                                               state_feedback_pair)
from toolbox.formation.sync import simulate_sync
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference

QL = np.array([-0.3772, -0.4329, 0.6645, 0.4783]) / np.linalg.norm([-0.3772, -0.4329, 0.6645, 0.4783])
QF = 0.5 * np.ones(4)
WL, WF = [0.1, -0.3, 0.2], [0.2, -0.3, 0.1]


def _rand_q(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


@pytest.mark.parametrize("seed", [0, 1])
def test_sync_and_estimation_errors_converge(seed):
    """Seeded states, time-varying reference: sync errors (6.1)-(6.2) and both observer errors -> 0."""
    rng = np.random.default_rng(seed)
    ref = Reference(q_d0=_rand_q(rng), amplitude=[0.01, 0.02, -0.01], frequency=[0.05, 0.1, 0.02], phase=[0, 1, 2])
    loop = OutputFeedbackSyncLoop(reference=ref)
    tr = simulate_output_feedback_sync(loop, _rand_q(rng), rng.normal(size=3) * 0.2, _rand_q(rng),
                                       rng.normal(size=3) * 0.2, 80.0, n_samples=401)
    qe, we = tr.sync_error()
    assert np.linalg.norm(qe[0, 1:4]) > 1e-2  # starts out of sync
    assert np.linalg.norm(qe[-1, 1:4]) < 1e-4 and np.linalg.norm(we[-1]) < 1e-4
    for body in ("leader", "follower"):
        eta, e = tr.estimation_errors(body)
        assert np.linalg.norm(e[0]) > 0.05  # z(0) = 0: the observer starts wrong by |omega(t0)|
        assert np.linalg.norm(e[-1]) < 1e-5
        assert eta.min() > 0.9  # Assumption 3.5 held along the run (measured, not assumed)


def test_synchronizing_beats_tracking_follower():
    """Table 6.1 comparison without gyros: the (6.6)-coupled follower has the smaller J_q (6.29)."""
    base = dict(q_l0=QL, w_l0=WL, q_f0=QF, w_f0=WF, t_final=100.0, n_samples=201)
    sync = simulate_output_feedback_sync(OutputFeedbackSyncLoop(), **base).functionals()
    track = simulate_output_feedback_sync(OutputFeedbackSyncLoop(follower_mode="track"), **base).functionals()
    # measured: sync 9.839, track 10.263 (state feedback: 9.675 vs 10.156)
    assert sync["J_q"] < track["J_q"]


def test_J_q_close_to_state_feedback_pair():
    """Table 6.1 states, kp = 1, kd = 2: no gyros costs little in J_q (6.29).

    Measured: output feedback J_q = 9.839, J_p = 2.023; state-feedback (6.6) pair J_q = 9.675,
    J_p = 1.979 (tolerance: within 5% on J_q, 10% on J_p)."""
    loop = OutputFeedbackSyncLoop()
    of = simulate_output_feedback_sync(loop, QL, WL, QF, WF, 100.0, n_samples=201).functionals()
    sf = simulate_sync(state_feedback_pair(loop), QL, WL, QF, WF, 100.0, n_samples=201).functionals()
    assert of["J_q"] == pytest.approx(9.839, rel=2e-3)
    assert abs(of["J_q"] / sf["J_q"] - 1.0) < 0.05
    assert abs(of["J_p"] / sf["J_p"] - 1.0) < 0.10


def test_attitude_noise_only_bounded():
    """Section 2.8.1 noise on q only (no rate is measured): the errors stay bounded near zero."""
    loop = OutputFeedbackSyncLoop(noise=MeasurementNoise(sigma_q=0.05, sigma_w=0.0, seed=4))
    tr = simulate_output_feedback_sync(loop, QL, WL, QF, WF, 60.0, record_every=10)
    assert tr.solver == "RK4"
    qe, we = tr.sync_error()
    late = tr.t > 30.0
    # measured: max |eps| ~ 0.01, max |omega~| ~ 0.02 rad/s after 30 s
    assert np.abs(qe[late, 1:4]).max() < 0.05
    assert np.abs(we[late]).max() < 0.1
    _, e = tr.estimation_errors("follower")
    assert np.abs(e[late]).max() < 0.1
    assert np.isfinite(tr.x).all()


def test_state_feedback_leader_variant():
    loop = OutputFeedbackSyncLoop(leader_feedback="state")
    tr = simulate_output_feedback_sync(loop, QL, WL, QF, WF, 80.0, n_samples=201)
    s = tr.summary()
    assert s["equations"].startswith("leader (3.15)")
    assert "J_eq_leader" not in s and s["final_sync_attitude_error"] < 1e-4
    with pytest.raises(ValueError):
        tr.estimation_errors("leader")


def test_bad_inputs():
    from toolbox.control.gains import PDPlusGains

    with pytest.raises(ToolboxInputError, match="follower_gains"):
        OutputFeedbackSyncLoop(follower_gains=PDPlusGains())
    with pytest.raises(ToolboxInputError, match="leader.feedback"):
        OutputFeedbackSyncLoop(leader_feedback="gyro")
    with pytest.raises(ToolboxInputError, match="solver"):
        simulate_output_feedback_sync(OutputFeedbackSyncLoop(noise=MeasurementNoise()), QL, WL, QF, WF, 1.0,
                                      solver="DOP853")
    assert OutputFeedbackGains(1.0, 2.0, 40.0, 25.0) == OutputFeedbackSyncLoop().leader_gains
