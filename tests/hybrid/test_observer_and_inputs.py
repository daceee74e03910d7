"""Output-feedback controller-observers (3.27)-(3.32), hybrid (4.29)-(4.38), and input validation."""

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import HybridLawSpec, HybridPDGains, HybridSlidingGains, SupervisorGains, law_spec
from toolbox.control.observer import (
    ExpOutputFeedbackGains,
    HybridOutputFeedbackGains,
    OutputFeedbackGains,
    observer_lyapunov,
    observer_reset_lp_bound,
)
from toolbox.errors import ToolboxInputError
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference

from hyb_helpers import checked_traj

BODY = RigidBody()
REF = Reference.sinusoid()
Q_353 = np.array([0.3772, -0.4329, 0.6645, 0.4783]) / np.linalg.norm([0.3772, -0.4329, 0.6645, 0.4783])


@pytest.mark.parametrize(
    "name, thesis",
    [
        # Table 3.8 (Jp | Jq | Jeq), Section 3.5.3; our noise-free values agree to < 1 % / 3 % / 4 %
        ("output-feedback", (96.3, 0.778, 0.013)),
        ("output-feedback-exp", (96.1, 0.800, 0.013)),
    ],
)
def test_table_3_8_output_feedback_noise_free(name, thesis):
    tr = checked_traj(simulate_hybrid_attitude(BODY, law_spec(name), Q_353, [0.1, 0.2, -0.3], 15.0, reference=REF))
    assert tr.jumps == 0
    assert tr.J_p == pytest.approx(thesis[0], rel=0.02)
    assert tr.J_q == pytest.approx(thesis[1], rel=0.02)
    assert tr.J_eq == pytest.approx(thesis[2], rel=0.06)
    # the observer converges: omega_hat -> omega
    x = tr.x[-1]
    qeb_eta = tr.q_e[-1] @ tr.q[-1]
    assert qeb_eta > 1 - 1e-6


def test_hybrid_output_feedback_fig_4_9_jump_times():
    # Section 4.4.3: the h switch "after about 1 s" (noise-free: 1.05 s)
    tr = checked_traj(simulate_hybrid_attitude(BODY, law_spec("hybrid-output-feedback"), [1, 0, 0, 0],
                                               [4, 0.2, -0.3], 5.0, reference=REF))
    th = tr.jump_times_of("h")
    assert len(th) == 1 and th[0] == pytest.approx(1.0, abs=0.1) and tr.final_h == -1
    # with the Section 2.8.1 noise the observer also resets (thesis: about 0.4 s)
    noisy = checked_traj(simulate_hybrid_attitude(BODY, law_spec("hybrid-output-feedback"), [1, 0, 0, 0],
                                                  [4, 0.2, -0.3], 5.0, reference=REF, noise=MeasurementNoise(seed=0)))
    assert len(noisy.jump_times_of("h")) >= 1
    assert len(noisy.jump_times_of("reset")) >= 1
    assert 0.2 < noisy.jump_times_of("reset")[0] < 0.8


def test_observer_lyapunov_decreases_over_jumps_when_gains_satisfy_b235():
    # weak observer (ld = 0.5) so that eta_eb reaches delta = 0.5 and the estimate is reset often
    g = HybridOutputFeedbackGains(kp=1, kd=3, lp=10, ld=0.5, sigma=0.1, delta=0.5)
    tr = checked_traj(simulate_hybrid_attitude(BODY, HybridLawSpec("hybrid-output-feedback", g), [1, 0, 0, 0],
                                               [3, 0.2, -0.3], 10.0, reference=REF))
    resets = [i for i, k in zip(tr.solution.jump_index, tr.jump_kinds) if k == "reset"]
    switches = [i for i, k in zip(tr.solution.jump_index, tr.jump_kinds) if k == "h"]
    assert len(resets) >= 3 and len(switches) >= 1
    rate = max(np.linalg.norm(tr.x[i - 1, 4:7] - tr.x[i - 1, 20:23]) for i in resets)
    assert g.lp > observer_reset_lp_bound(g.ld, g.delta, rate, BODY.beta_J[0])  # (B.235), our reading
    ref = REF.packed()
    for i in resets + switches:
        dV = observer_lyapunov(tr.x[i], tr.t[i], g, BODY.J_B, ref) - observer_lyapunov(tr.x[i - 1], tr.t[i - 1], g,
                                                                                     BODY.J_B, ref)
        if i in switches:  # (B.231) with lambda = 0: -2 sigma kp exactly at a located jump
            assert dV == pytest.approx(-2 * g.sigma * g.kp, abs=1e-8)
        else:  # (B.230)
            assert dV < 0
    # the reset map (4.38): q_IE := q_IB, z kept
    for i in resets:
        np.testing.assert_allclose(tr.x[i, 16:20], tr.x[i - 1, 0:4], atol=1e-15)
        np.testing.assert_array_equal(tr.x[i, 20:23], tr.x[i - 1, 20:23])


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: HybridPDGains(sigma=1.0), "sigma"),
        (lambda: HybridPDGains(sigma=0.0), "sigma"),
        (lambda: HybridPDGains(sigma=-0.1, sign_feedback=True), "sigma"),
        (lambda: HybridPDGains(kp=0.0), "kp"),
        (lambda: HybridSlidingGains(sigma=0.0), "sigma"),
        (lambda: HybridSlidingGains(gamma=-1), "gamma"),
        (lambda: HybridOutputFeedbackGains(sigma=1.5), "sigma"),
        (lambda: HybridOutputFeedbackGains(delta=1.0), "delta"),
        (lambda: HybridOutputFeedbackGains(lp=0.0), "lp"),
        (lambda: HybridOutputFeedbackGains(ld=-2.0), "ld"),
        (lambda: OutputFeedbackGains(kd=-1.0), "kd"),
        (lambda: ExpOutputFeedbackGains(k3=-0.1), "k3"),  # k = 0 is the constant gain (3.30)-(3.32)
        (lambda: SupervisorGains(partition=(0.1, 0.05, 0.85)), "partition"),
        (lambda: SupervisorGains(hysteresis=(-0.85, 0.1, 0.8)), "hysteresis"),
        (lambda: law_spec("hybrid-pd+", {"kq": 1.0}), "gains"),
        (lambda: law_spec("no-such-law"), "law"),
        (lambda: HybridLawSpec("hybrid-pd+", HybridSlidingGains()), "gains"),
    ],
)
def test_bad_gains_name_the_field(make, field):
    with pytest.raises(ToolboxInputError) as e:
        make()
    assert e.value.field == field


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(q_e0=[1.0, 1.0, 0.0, 0.0]), "q_e0"),
        (dict(z0=[0.0, 0.0]), "z0"),
        (dict(h0=0), "h0"),
        (dict(solver="RK45", noise=MeasurementNoise()), "solver"),
    ],
)
def test_bad_run_inputs_name_the_field(kwargs, field):
    with pytest.raises(ToolboxInputError) as e:
        simulate_hybrid_attitude(BODY, law_spec("hybrid-output-feedback"), [1, 0, 0, 0], [0.1, 0, 0], 1.0, **kwargs)
    assert e.value.field == field
    with pytest.raises(ToolboxInputError) as e:
        simulate_hybrid_attitude(BODY, law_spec("hybrid-pd+"), [1, 0.1, 0, 0], [0.1, 0, 0], 1.0)
    assert e.value.field == "q0"
    with pytest.raises(ToolboxInputError) as e:
        simulate_hybrid_attitude(BODY, law_spec("hybrid-pd+"), [1, 0, 0, 0], [0.1, 0, 0], 1.0, q_e0=[1, 0, 0, 0])
    assert e.value.field == "q_e0"
