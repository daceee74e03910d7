"""The box reading of the Section 2.8.1 noise (the default) in the batched in-kernel stream."""

import numpy as np
import pytest

from toolbox.batch import simulate_batch
from toolbox.batch.noise_stream import noise_stream_box, run_keys
from toolbox.batch.distributions import initial_states
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.simulate import ClosedLoop

SQ, SW = 0.05, 0.01


def test_box_stream_is_uniform_in_the_box():
    z = noise_stream_box(run_keys(3, np.arange(200)), 1000, SQ, SW).reshape(-1, 7)  # 200,000 samples
    side = np.array([SQ] * 4 + [SW] * 3)
    # bounds exact: sigma (u - 1/2) with u in (0, 1)
    assert np.all(np.abs(z) <= side / 2)
    # moments of U(-sigma/2, sigma/2): mean 0, variance sigma^2/12, E x^4 = sigma^4/80
    # (200k samples: standard error of the mean sigma/sqrt(12 n) ~ 6.5e-4 sigma; 5 s.e. allowed)
    assert np.all(np.abs(z.mean(axis=0)) <= 5 * side / np.sqrt(12 * len(z)))
    np.testing.assert_allclose(z.var(axis=0), side**2 / 12, rtol=0.02)
    np.testing.assert_allclose((z**4).mean(axis=0), side**4 / 80, rtol=0.03)
    # the extremes are reached (uniform to the faces), components uncorrelated
    assert np.all(np.abs(z).max(axis=0) >= 0.499 * side)
    c = np.corrcoef(z.T)
    assert np.max(np.abs(c - np.eye(7))) < 0.01


M64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15


def _splitmix(z):
    """The splitmix64 finaliser in Python integers (an independent implementation)."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


@pytest.mark.parametrize("seed", [0, 9, 2**40 + 5])
def test_box_stream_matches_a_python_integer_reference(seed):
    """Step k, component m: sigma ((h + 1/2) 2^-32 - 1/2), h the high (even m) or low (odd m) 32 bits
    of splitmix64(key + (4 k + m // 2 + 1) golden), bit for bit, with exact rational arithmetic."""
    from fractions import Fraction

    keys = run_keys(seed, np.array([0, 1, 12345, 99999]))
    z = noise_stream_box(keys, 6, 1.0, 1.0)  # sigma = 1: the values v themselves
    for i, key in enumerate(int(k) for k in keys):
        for k in range(6):
            for m in range(7):
                v = _splitmix((key + (4 * k + m // 2 + 1) * GOLDEN) & M64)
                half = v >> 32 if m % 2 == 0 else v & 0xFFFFFFFF
                assert Fraction(z[i, k, m]) == (Fraction(half) + Fraction(1, 2)) / 2**32 - Fraction(1, 2)


def test_box_stream_scales_exactly_and_lies_on_its_grid():
    """n = sigma v with v on the odd multiples of 2^-33 in (-1/2, 1/2), so 2^33 (v + 1/2) is an odd integer."""
    keys = run_keys(1, np.arange(50))
    v = noise_stream_box(keys, 400, 1.0, 1.0)
    g = (v + 0.5) * 2.0**33
    assert np.all(g == np.round(g)) and np.all(np.round(g) % 2 == 1)
    assert np.all((v > -0.5) & (v < 0.5))
    np.testing.assert_array_equal(noise_stream_box(keys, 400, SQ, SW), v * np.array([SQ] * 4 + [SW] * 3))


def test_box_stream_drives_the_kernel():
    """simulate_batch with distribution="box" equals the kernel fed the same samples as an array."""
    st = initial_states(seed=2, start=0, stop=20, runs=20, q_kind="uniform", w_sd=(0.05, 0.5))
    loop = ClosedLoop(noise=MeasurementNoise(seed=9, distribution="box"))
    n = 300
    r = simulate_batch(loop, st["q0"], st["w0"], n * 0.01, sign="+")
    Z = noise_stream_box(run_keys(9, np.arange(20)), n + 1, SQ, SW)
    g = simulate_batch(ClosedLoop(), st["q0"], st["w0"], n * 0.01, sign="+", noise_samples=Z)
    for f in ("J_p", "J_q", "J_w", "q_f", "peak_torque", "settling_time"):
        np.testing.assert_array_equal(getattr(r, f), getattr(g, f), err_msg=f)
    # and it is not the ball stream
    ball = simulate_batch(ClosedLoop(noise=MeasurementNoise(seed=9, distribution="ball")), st["q0"], st["w0"], n * 0.01,
                          sign="+")
    assert not np.any(ball.J_p == r.J_p)
    assert r.J_p == pytest.approx(ball.J_p, rel=0.5)


def test_batched_default_is_the_box_stream_and_ball_still_runs():
    """simulate_batch with MeasurementNoise() draws the box stream; distribution="ball" the ball stream."""
    from toolbox.batch.noise_stream import noise_stream

    st = initial_states(seed=2, start=0, stop=8, runs=8, q_kind="uniform", w_sd=(0.05, 0.5))
    n = 200
    r = simulate_batch(ClosedLoop(noise=MeasurementNoise(seed=5)), st["q0"], st["w0"], n * 0.01, sign="+")
    box = noise_stream_box(run_keys(5, np.arange(8)), n + 1, SQ, SW)
    fed = simulate_batch(ClosedLoop(), st["q0"], st["w0"], n * 0.01, sign="+", noise_samples=box)
    np.testing.assert_array_equal(r.J_p, fed.J_p)
    ball = simulate_batch(ClosedLoop(noise=MeasurementNoise(seed=5, distribution="ball")), st["q0"], st["w0"],
                          n * 0.01, sign="+")
    fed_ball = simulate_batch(ClosedLoop(), st["q0"], st["w0"], n * 0.01, sign="+",
                              noise_samples=noise_stream(run_keys(5, np.arange(8)), n + 1, SQ, SW))
    np.testing.assert_allclose(ball.J_p, fed_ball.J_p, rtol=1e-13)
    assert not np.any(ball.J_p == r.J_p)
