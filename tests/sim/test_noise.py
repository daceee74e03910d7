"""Section 2.8.1 measurement noise: inside sigma B^n (box by default, or the ball), seeded, held over each RK4 step."""

import numpy as np
import pytest
from scipy.stats import kstest

from toolbox.attitude.quaternion import from_euler
from toolbox.control.gains import PDPlusGains
from toolbox.control.law import Controller
from toolbox.sim.engine import rhs_tau as _rhs_tau
from toolbox.sim.noise import MeasurementNoise, uniform_ball
from toolbox.sim.simulate import ClosedLoop, simulate

Q0 = from_euler(30, -130, 150, degrees=True)
W0 = np.array([-0.01, 0.04, 0.02])
KP, KD = 1.0, 2.0


def _loop(noise):
    return ClosedLoop(controller=Controller(gains=PDPlusGains(KP, KD)), noise=noise)


def test_section_2_8_1_defaults():
    n = MeasurementNoise()
    assert (n.sigma_q, n.sigma_w, n.seed, n.distribution) == (0.05, 0.01, 0, "box")


def test_default_is_the_box_in_every_single_run_parser():
    """MeasurementNoise, [noise] of a simulate scenario and of a formation scenario: box unless "ball" is named."""
    import copy

    from toolbox.formation.scenario import synchronization_run
    from toolbox.scenario import DEFAULT_SCENARIO, scenario_from_dict

    np.testing.assert_array_equal(MeasurementNoise(seed=5).samples(100),
                                  MeasurementNoise(seed=5, distribution="box").samples(100))
    # per component U(-sigma/2, sigma/2): bounded by sigma/2, variance sigma^2/12 (ball: sigma^2/(n + 2))
    z = MeasurementNoise(seed=5).samples(100_000)
    assert np.abs(z[:, 0:4]).max() <= 0.025 and np.abs(z[:, 4:7]).max() <= 0.005
    np.testing.assert_allclose(z[:, 0:4].var(axis=0), 0.05**2 / 12, rtol=0.03)
    d = copy.deepcopy(DEFAULT_SCENARIO)
    d["noise"] = {"seed": 3}
    assert scenario_from_dict(d).loop.noise.distribution == "box"
    d["noise"]["distribution"] = "ball"
    assert scenario_from_dict(d).loop.noise.distribution == "ball"
    for dist in (None, "ball"):
        n = {"seed": 1} if dist is None else {"seed": 1, "distribution": dist}
        tr, _ = synchronization_run({"kind": "synchronization", "noise": n, "simulation": {"t_final": 0.05}})
        assert tr.loop.noise.distribution == (dist or "box")


def test_ball_still_selectable_and_noisier_than_the_box():
    # the ball has twice the quaternion-noise variance of the box (sigma^2/6 against sigma^2/12), so a
    # station-keeping PD+ run accrues more J_p with it; both are seeded and repeat exactly
    box = simulate(_loop(MeasurementNoise(seed=2)), [1, 0, 0, 0], [0, 0, 0], 20.0, solver="RK4", dt=0.01)
    ball = simulate(_loop(MeasurementNoise(seed=2, distribution="ball")), [1, 0, 0, 0], [0, 0, 0], 20.0,
                    solver="RK4", dt=0.01)
    assert 1.3 < ball.J_p / box.J_p < 3.0


@pytest.mark.parametrize("distribution", ["box", "ball"])
def test_variances_are_the_samples_per_component_variance(distribution):
    # sigma^2/12 in the box, sigma^2/(n + 2) in the ball sigma B^n; components uncorrelated
    noise = MeasurementNoise(sigma_q=0.04, sigma_w=0.02, seed=11, distribution=distribution)
    vq, vw = noise.variances()
    assert (vq, vw) == ((0.04**2 / 12, 0.02**2 / 12) if distribution == "box" else (0.04**2 / 6, 0.02**2 / 5))
    z = noise.samples(200_000)
    np.testing.assert_allclose(z[:, 0:4].var(axis=0), vq, rtol=0.02)
    np.testing.assert_allclose(z[:, 4:7].var(axis=0), vw, rtol=0.02)
    c = np.corrcoef(z.T)
    assert np.abs(c - np.eye(7)).max() < 0.01


def test_samples_repeat_exactly_and_depend_on_seed():
    a = MeasurementNoise(seed=7).samples(1000)
    b = MeasurementNoise(seed=7).samples(1000)
    c = MeasurementNoise(seed=8).samples(1000)
    assert a.shape == (1000, 7)
    np.testing.assert_array_equal(a, b)  # bit-identical
    assert np.abs(a - c).max() > 1e-3


def test_samples_inside_their_balls():
    s = MeasurementNoise(sigma_q=0.05, sigma_w=0.01, seed=3, distribution="ball").samples(20000)
    rq = np.linalg.norm(s[:, :4], axis=1)
    rw = np.linalg.norm(s[:, 4:], axis=1)
    assert rq.max() <= 0.05 and rw.max() <= 0.01
    # and they fill it: the largest of 20000 radii is within 0.1 % of sigma (P[r < 0.999 s]^n ~ 0)
    assert rq.max() >= 0.999 * 0.05 and rw.max() >= 0.999 * 0.01


@pytest.mark.parametrize("dim", [1, 2, 3, 4, 7])
def test_uniform_ball_radius_distribution(dim):
    # uniform in the ball <=> P(|x| <= r) = (r/R)^dim.  Kolmogorov-Smirnov statistic against that
    # CDF, fixed seed, n = 20000: the 99 % critical value is 1.63/sqrt(n) = 0.0115.
    n, R = 20000, 2.5
    x = uniform_ball(np.random.default_rng(dim), n, dim, R)
    r = np.linalg.norm(x, axis=1) / R
    assert r.max() <= 1.0
    D = kstest(r, lambda u: np.clip(u, 0, 1) ** dim).statistic
    assert D < 1.63 / np.sqrt(n), D
    # directions isotropic: the mean of x is 0 to 4 standard errors (std of a coordinate <= R)
    assert np.all(np.abs(x.mean(axis=0)) < 4 * R / np.sqrt(n))


def test_noisy_simulation_repeats_exactly():
    a = simulate(_loop(MeasurementNoise(seed=11)), Q0, W0, 5.0)
    b = simulate(_loop(MeasurementNoise(seed=11)), Q0, W0, 5.0)
    c = simulate(_loop(MeasurementNoise(seed=12)), Q0, W0, 5.0)
    assert a.solver["solver"] == "RK4" and a.solver["noise_seed"] == 11  # "auto" picks RK4 with noise
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert np.abs(a.x - c.x).max() > 1e-6
    assert a.J_p != c.J_p


def test_zero_noise_equals_no_noise():
    a = simulate(_loop(MeasurementNoise(sigma_q=0.0, sigma_w=0.0)), Q0, W0, 5.0)
    b = simulate(_loop(None), Q0, W0, 5.0, solver="RK4")
    np.testing.assert_array_equal(a.x, b.x)


def test_measured_quaternion_is_renormalised():
    # q_m = (q + n_q)/|q + n_q| (Section 2.8.1); PD+ regulation torque -kp s eps_m/2 - kd w_m
    loop = _loop(None)
    J, J_inv, law, p, c, s, ref, dist, known = loop.kernel_args(-1)
    x = np.zeros(14)
    x[0:4], x[4:7], x[7] = Q0, W0, 1.0
    n_q = np.array([0.03, -0.02, 0.01, 0.025])
    n_w = np.array([0.004, -0.006, 0.002])
    _, tau = _rhs_tau(0.0, x, J, J_inv, law, p, c, s, ref, dist, np.zeros(3), known, n_q, n_w)
    qm = (Q0 + n_q) / np.linalg.norm(Q0 + n_q)
    np.testing.assert_allclose(tau, -KP * s * qm[1:] / 2 - KD * (W0 + n_w), atol=1e-16)
    # the un-normalised measurement would give a different torque (|q + n_q| = 1.0006)
    raw = -KP * s * (Q0 + n_q)[1:] / 2 - KD * (W0 + n_w)
    assert np.abs(tau - raw).max() > 1e-5


def test_noise_held_over_each_step_and_initial_sign_from_measurement():
    noise = MeasurementNoise(seed=5)
    tr = simulate(_loop(noise), Q0, W0, 1.0, dt=0.01)
    smp = noise.samples(100)
    # recorded torque at step k is the law at the measured state with sample k
    for k in (0, 1, 37, 99):
        qm = tr.q[k] + smp[k, :4]
        qm /= np.linalg.norm(qm)
        wm = tr.w[k] + smp[k, 4:]
        np.testing.assert_allclose(tr.tau[k], -KP * tr.sign * qm[1:] / 2 - KD * wm, atol=1e-15)
    # the equilibrium is chosen from the measured initial state (sample 0)
    assert tr.sign == _loop(noise).choose_sign(Q0, W0, smp[0])


def test_shortest_equilibrium_sees_the_noisy_initial_measurement():
    # true eta(0) = cos(pi/2 + 0.01) = -0.0100 < 0, so noise-free "shortest" picks -1; with seed 3
    # the measured eta(0) is +0.0069 (sample 0 of that seed), so the noisy run picks +1, and
    # ball noise, seed 4 (measured -0.0246) keeps -1.  The selector uses what the controller measures.
    from toolbox.attitude.quaternion import from_angle_axis

    q0 = from_angle_axis(np.pi + 0.02, [0.0, 0.0, 1.0])
    assert q0[0] == pytest.approx(-0.0099998, abs=1e-7)
    assert simulate(_loop(None), q0, W0, 0.1).sign == -1
    assert simulate(_loop(MeasurementNoise(seed=3, distribution="ball")), q0, W0, 0.1).sign == 1
    assert simulate(_loop(MeasurementNoise(seed=4, distribution="ball")), q0, W0, 0.1).sign == -1


def test_box_noise_stays_in_the_ball_with_the_stated_variances():
    # distribution = "box": per component U(-sigma/2, sigma/2); inside sigma B^4 (corners at |n| = sigma)
    nz = MeasurementNoise(seed=4, distribution="box").samples(200_000)
    assert np.abs(nz[:, 0:4]).max() <= 0.025 and np.abs(nz[:, 4:7]).max() <= 0.005
    assert np.linalg.norm(nz[:, 0:4], axis=1).max() <= 0.05
    # per-component variance sigma^2/12 (ball: sigma^2/(n + 2)); 200k samples: ~0.5 % sampling error
    np.testing.assert_allclose(nz[:, 0:4].var(axis=0), 0.05**2 / 12, rtol=0.02)
    np.testing.assert_allclose(nz[:, 4:7].var(axis=0), 0.01**2 / 12, rtol=0.02)
    ball = MeasurementNoise(seed=4, distribution="ball").samples(200_000)
    np.testing.assert_allclose(ball[:, 0:4].var(axis=0), 0.05**2 / 6, rtol=0.02)
    # seeded and used by the simulator like the ball
    a = simulate(_loop(MeasurementNoise(seed=4, distribution="box")), Q0, W0, 1.0)
    b = simulate(_loop(MeasurementNoise(seed=4, distribution="box")), Q0, W0, 1.0)
    np.testing.assert_array_equal(a.x, b.x)


def test_noise_distribution_errors():
    from toolbox.batch.engine import simulate_batch
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError, match="noise.distribution"):
        MeasurementNoise(distribution="gauss")
    # both distributions run in the batched kernels (the box stream: tests/batch/test_box_noise.py)
    assert simulate_batch(_loop(MeasurementNoise(distribution="box")), Q0[None], W0[None], 0.1).J_p[0] > 0
