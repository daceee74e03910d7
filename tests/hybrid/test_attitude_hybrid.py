"""Chapter 4 hybrid laws: event location, Lyapunov functions (B.173)-(B.199), supervisor, noise.

Every run goes through check_solution (hyb_helpers.checked_traj).
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import (
    HybridLaw,
    HybridLawSpec,
    HybridPDGains,
    HybridSlidingGains,
    SupervisorGains,
    hybrid_sliding_lyapunov,
    law_spec,
    sliding_switching_criterion,
)
from toolbox.sim.hybrid import Termination
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference

from hyb_helpers import V_DIR, assert_lyapunov, checked_traj

BODY = RigidBody()
Q_442 = np.array([-0.3772, -0.4329, 0.6645, 0.4783]) / np.linalg.norm([-0.3772, -0.4329, 0.6645, 0.4783])
W_442 = np.array([0.1, -0.3, 0.2])


def test_free_rotation_crosses_eta_minus_sigma_at_analytic_times():
    # torque saturated to ~0: free rotation theta = w t about a principal axis, eta~ = cos(theta/2).
    # (4.10): jumps where h eta~ = -sigma, i.e. theta/2 = acos(-sigma) + k pi  (closed form, 1e-9 s)
    sigma, w = 0.1, 2.0
    spec = HybridLawSpec(HybridLaw.HYBRID_PD, HybridPDGains(kp=1, kd=2, sigma=sigma), torque_limit=1e-300)
    tr = checked_traj(simulate_hybrid_attitude(BODY, spec, [1, 0, 0, 0], [w, 0, 0], 20.0, solver="DOP853",
                                               rtol=1e-12, atol=1e-12))
    k = np.arange(tr.jumps)
    ref = 2.0 * (math.acos(-sigma) + k * math.pi) / w
    assert tr.jumps == 6
    np.testing.assert_allclose(tr.jump_times, ref, atol=1e-9, rtol=0)
    assert np.all(tr.h[tr.solution.jump_index] == (-1.0) ** (k + 1))


def test_hybrid_pd_lyapunov_and_jumps():
    g = HybridPDGains(kp=1.0, kd=2.0, sigma=0.1)
    tr = checked_traj(simulate_hybrid_attitude(BODY, HybridLawSpec("hybrid-pd+", g), [1, 0, 0, 0], 3.5 * V_DIR, 40.0))
    assert tr.jumps >= 1
    V = assert_lyapunov(tr, "pd", g)
    # (B.177): V(G(x)) - V(x) = 2 k_p h eta~, = -2 sigma k_p at a located jump
    dV = V[tr.solution.jump_index] - V[tr.solution.jump_index - 1]
    np.testing.assert_allclose(dV, -2 * g.sigma * g.kp, atol=1e-8)


def test_section_4_4_1_no_jump_at_1_5v_and_switch_at_3_5v():
    g = HybridSlidingGains(kq=1, kw=2, gamma=1, sigma=0.1)
    spec = HybridLawSpec("hybrid-sliding", g)
    slow = checked_traj(simulate_hybrid_attitude(BODY, spec, [1, 0, 0, 0], 1.5 * V_DIR, 30.0))
    assert slow.jumps == 0 and slow.final_h == 1
    c = [sliding_switching_criterion(x, t, 1, 1, BODY.J_B, slow.system.ref) for t, x in zip(slow.t, slow.x)]
    assert min(c) > -g.sigma  # Figure 4.3: the criterion (4.40) never reaches -sigma
    assert_lyapunov(slow, "sliding", g)
    fast = checked_traj(simulate_hybrid_attitude(BODY, spec, [1, 0, 0, 0], 3.5 * V_DIR, 30.0))
    assert fast.jumps >= 1 and fast.final_h == -1  # settles at the negative equilibrium
    assert fast.q_err[-1][0] == pytest.approx(-1.0, abs=1e-4)
    assert_lyapunov(fast, "sliding", g)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(
    q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1),
    w=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    sigma=st.floats(0.05, 0.5),
    which=st.sampled_from(["pd", "sliding"]),
)
def test_lyapunov_properties_random_initial_states(q, w, sigma, which):
    q0 = np.array(q) / np.linalg.norm(q)
    if which == "pd":
        g = HybridPDGains(kp=1.0, kd=2.0, sigma=sigma)
        spec = HybridLawSpec("hybrid-pd+", g)
    else:
        g = HybridSlidingGains(kq=1.0, kw=2.0, gamma=1.0, sigma=sigma)
        spec = HybridLawSpec("hybrid-sliding", g)
    tr = checked_traj(simulate_hybrid_attitude(BODY, spec, q0, w, 15.0, reference=Reference.sinusoid()))
    assert_lyapunov(tr, which, g)


def test_supervisor_modes_follow_the_partition():
    sup = SupervisorGains()
    tr = checked_traj(simulate_hybrid_attitude(BODY, law_spec("supervisor"), Q_442, W_442, 30.0))
    eta = tr.q_err[:, 0]
    assert tr.mode[0] == sup.initial_mode(eta[0]) == 1  # (4.24): eta~(t0) = -0.377 in [-0.8, 0.05)
    for i in tr.solution.jump_index:
        step = tr.mode[i] - tr.mode[i - 1]
        assert abs(step) == 1
        assert tr.h[i] == sup.signs[tr.mode[i]]
        if step > 0:  # (4.25)-(4.27): up at Lambda_{p+1}, down at chi(Lambda_p)
            assert eta[i] == pytest.approx(sup.partition[tr.mode[i - 1]], abs=1e-8)
        else:
            assert eta[i] == pytest.approx(sup.hysteresis[tr.mode[i - 1] - 1], abs=1e-8)
    assert tr.mode[-1] == 0 and eta[-1] == pytest.approx(-1.0, abs=1e-4)
    # the Table 4.2 PD+ run, for which our functionals reproduce the thesis (3.861 | 0.556 | 4.439)
    pd = checked_traj(simulate_hybrid_attitude(BODY, law_spec("hybrid-pd+", dict(kp=4, kd=5, sigma=0.1)), Q_442,
                                               W_442, 30.0))
    assert_lyapunov(pd, "pd", HybridPDGains(kp=4, kd=5, sigma=0.1))
    assert pd.J_q == pytest.approx(3.861, rel=0.01)
    assert pd.J_w == pytest.approx(0.556, rel=0.01)
    assert pd.J_p == pytest.approx(4.439, rel=0.01)


def _station_keeping(sigma, seed, t_final, sign_feedback=False):
    # Theorem 3.1 / below (4.10): start on the switching surface eta~ = 0 at rest, keep station for
    # t_final under the Section 2.8.1 noise (|noise on q| <= 0.05).
    spec = law_spec("hybrid-pd+", dict(kp=1, kd=2, sigma=sigma, sign_feedback=sign_feedback))
    return checked_traj(simulate_hybrid_attitude(BODY, spec, [0, 1, 0, 0], [0, 0, 0], t_final,
                                                 noise=MeasurementNoise(seed=seed), record_every=20))


def test_noise_robustness_hysteresis_vs_sign_feedback():
    counts = []
    for seed in (0, 1, 2):
        robust = _station_keeping(0.1, seed, 300.0)  # sigma = 2 x 0.05
        assert robust.jumps == 0
        assert robust.q_err[-1][0] * robust.final_h > 0.99  # reached the equilibrium it started towards
        chatter = _station_keeping(0.0, seed, 300.0, sign_feedback=True)
        counts.append(chatter.jumps)
    # measured: 113, 165, ... switches, all within the first seconds, where |eta~| < noise
    assert min(counts) >= 20, counts


HOF_GAINS = dict(kp=38.77, kd=2.3751, lp=61.2155, ld=19.4758, sigma=0.1, delta=0.5)


@pytest.mark.parametrize("name,gains,start,kinds", [
    # at rest at eta~ = 0 with sigma below the noise: h switches again and again
    ("hybrid-pd+", dict(kp=1.0, kd=3.0, sigma=0.01), dict(q0=[0, 1, 0, 0], w0=[0, 0, 0]), {"h"}),
    ("hybrid-sliding", dict(kq=1.0, kw=2.0, gamma=1.0, sigma=0.1), dict(q0=Q_442, w0=W_442, h0=1), set()),
    ("supervisor", {}, dict(q0=Q_442, w0=W_442), {"mode-down"}),
    # the observer starts 112 degrees off: eta_eb < delta, a reset at t = 0
    ("hybrid-output-feedback", HOF_GAINS, dict(q0=Q_442, w0=W_442, q_e0=[1, 0, 0, 0]), {"reset"}),
])
def test_batched_jump_distances_equal_the_per_sample_ones(name, gains, start, kinds):
    # check_solution reads every sample's distances from one compiled loop; they must be the values
    # jump_distance gives sample by sample, the step's noise sample included
    start = dict(start)
    tr = simulate_hybrid_attitude(BODY, law_spec(name, gains), start.pop("q0"), start.pop("w0"), 20.0,
                                  noise=MeasurementNoise(seed=4), record_every=7, **start)
    sys, sol = tr.system, tr.solution
    c, d = sys.distances(sol.t, sol.x)
    one = np.array([sys.jump_distance(t, x) for t, x in zip(sol.t, sol.x)])
    assert np.array_equal(d, one) and np.array_equal(c, one)
    assert kinds <= set(tr.jump_kinds)


@pytest.mark.slow
def test_noise_robustness_full_orbit():
    robust = _station_keeping(0.1, 3, 5896.0)
    chatter = _station_keeping(0.0, 3, 5896.0, sign_feedback=True)
    assert robust.jumps == 0 and robust.termination is Termination.TSPAN
    assert chatter.jumps >= 20


def test_zeno_guard_on_sign_feedback_at_the_surface():
    # sigma = 0 and eta~ = 0 exactly: G maps D into D at the same t -> Zeno, stopped by the guard
    spec = law_spec("hybrid-pd+", dict(kp=1, kd=2, sigma=0.0, sign_feedback=True))
    for solver in ("RK45", "RK4"):
        tr = checked_traj(simulate_hybrid_attitude(BODY, spec, [0, 1, 0, 0], [0, 0, 0], 5.0, solver=solver))
        assert tr.termination is Termination.ZENO and tr.t[-1] == 0.0
        assert "Zeno" in tr.summary()["message"]


def test_summary_keys_and_default_h0():
    tr = checked_traj(simulate_hybrid_attitude(BODY, law_spec("hybrid-sliding"), Q_442, W_442, 5.0))
    assert_lyapunov(tr, "sliding", HybridSlidingGains())
    s = tr.summary()
    for key in ("J_q", "J_w", "J_p", "jumps", "jump_times", "jump_kinds", "h", "h0", "termination"):
        assert key in s
    assert s["h0"] == -1  # sign of eta~(t0) = -0.377
    tr0 = checked_traj(simulate_hybrid_attitude(BODY, law_spec("hybrid-pd+"), [0, 1, 0, 0], [0, 0, 0.1], 1.0))
    assert tr0.summary()["h0"] == 1  # eta~(t0) = 0 -> +1
