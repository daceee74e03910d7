"""Batched hybrid laws (Chapter 4) and batched measurement noise (Section 2.8.1)
against the single-run simulators."""

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.batch import HybridLoop, simulate_batch
from toolbox.batch.noise_stream import noise_stream, run_keys
from toolbox.batch.distributions import initial_states
from toolbox.control.hybrid import law_spec
from toolbox.control.hybrid_kernels import hybrid_jump_distance
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.simulate import ClosedLoop, simulate

F = ("J_p", "J_q", "J_w")
T = 10.0


@pytest.fixture(scope="module")
def states():
    # seeded random initial states, sd stepped 0.01 -> 1.0 rad/s (the fast ones cross D)
    return initial_states(seed=11, start=0, stop=40, runs=40, q_kind="uniform", w_sd=(0.01, 1.0))


@pytest.mark.parametrize("name, gains", [("hybrid-pd+", {"sigma": 0.05}),
                                         ("hybrid-sliding", {"kq": 1.0, "kw": 2.0, "gamma": 1.0, "sigma": 0.2})])
def test_hybrid_matches_single_run_rk4(name, gains, states):
    """Functionals to 1e-12 relative and jump counts / final h exactly, against
    simulate_hybrid_attitude(..., solver="RK4") at seeded random states."""
    spec = law_spec(name, gains)
    body = RigidBody()
    r = simulate_batch(HybridLoop(body=body, law=spec), states["q0"], states["w0"], T, dt=0.01)
    total = 0
    for i in range(40):
        tr = simulate_hybrid_attitude(body, spec, states["q0"][i], states["w0"][i], T, solver="RK4", dt=0.01)
        assert tr.termination.value == "tspan"
        assert r.sign[i] == tr.x[0, 14]  # h(0) = sign of eta~(0)
        assert r.jumps[i] == tr.jumps
        assert r.h_f[i] == tr.final_h
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(tr, f), rel=1e-12, abs=0)
        total += tr.jumps
    assert total >= 2  # the comparison includes runs that jump


def test_jump_distance_scalar_forms_match_hyb_dist(states):
    """The inline scalar jump distances used by the batch equal hybrid_jump_distance (4.10)/(4.17)."""
    from toolbox.core.laws import tracking_errors_s as _tracking_errors_s
    from toolbox.control.hybrid import (
        jump_distance_s as _jump_distance_s,
        sliding_criterion_s as _sliding_criterion_s,
    )

    J = RigidBody().J_B
    for name in ("hybrid-pd+", "hybrid-sliding"):
        kind, pA, pB, c, H = law_spec(name).packed()
        for i in range(10):
            x = np.zeros(24)
            x[0:4], x[4:7], x[7], x[14] = states["q0"][i], states["w0"][i], 1.0, (-1.0) ** i
            ref = np.zeros(9)
            d = hybrid_jump_distance(0.0, x, kind, pA, pB, H, J, np.linalg.inv(J), ref, np.zeros(4), np.zeros(3))[0]
            q = x[0:4] / np.sqrt(x[0:4] @ x[0:4])
            e, ex, ey, ez, _, _, _, w0, w1, w2, _, _, _ = _tracking_errors_s(*q, 1.0, 0.0, 0.0, 0.0, *x[4:7], *([0.0] * 6))
            crit = e if name == "hybrid-pd+" else _sliding_criterion_s(pA[0], pA[8], J, e, ex, ey, ez, w0, w1, w2)
            assert _jump_distance_s(x[14], crit, H[0]) == pytest.approx(d, rel=1e-14, abs=1e-15)


def test_hybrid_block_and_chunk_independence(states):
    loop = HybridLoop(law=law_spec("hybrid-sliding"))
    full = simulate_batch(loop, states["q0"], states["w0"], 5.0)
    part = simulate_batch(loop, states["q0"][30:33], states["w0"][30:33], 5.0)
    np.testing.assert_array_equal(full.J_p[30:33], part.J_p)
    np.testing.assert_array_equal(full.jumps[30:33], part.jumps)


def test_given_noise_matches_single_run(states):
    """Given per-run noise samples reproduce simulate(..., solver="RK4") with MeasurementNoise."""
    noise = MeasurementNoise(seed=3)
    loop = ClosedLoop(noise=noise)
    n = int(round(T / 0.01))
    Z = np.broadcast_to(noise.samples(n), (40, n, 7))
    r = simulate_batch(ClosedLoop(), states["q0"], states["w0"], T, sign="+", noise_samples=Z, record=[5])
    for i in (0, 5, 39):
        tr = simulate(loop, states["q0"][i], states["w0"][i], T, solver="RK4", dt=0.01, sign=1)
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(tr, f), rel=1e-12, abs=0)
    tr = simulate(loop, states["q0"][5], states["w0"][5], T, solver="RK4", dt=0.01, sign=1)
    np.testing.assert_allclose(r.trajectories[5]["tau"], tr.tau, rtol=0, atol=1e-12)


def test_given_noise_hybrid_matches_single_run(states):
    noise = MeasurementNoise(seed=4)
    spec = law_spec("hybrid-pd+", {"sigma": 0.05})
    n = int(round(T / 0.01))
    ns = noise.samples(n + 1)
    qm = states["q0"] + ns[0, 0:4]
    h0 = np.where(qm[:, 0] >= 0, 1.0, -1.0)  # h(0) from the measured attitude, as the single run
    r = simulate_batch(HybridLoop(law=spec), states["q0"], states["w0"], T, sign=h0,
                       noise_samples=np.broadcast_to(ns, (40, n + 1, 7)))
    total = 0
    for i in range(40):
        tr = simulate_hybrid_attitude(RigidBody(), spec, states["q0"][i], states["w0"][i], T, noise=noise, dt=0.01)
        assert r.jumps[i] == tr.jumps and r.h_f[i] == tr.final_h
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(tr, f), rel=1e-12, abs=0)
        total += tr.jumps
    assert total >= 1


def test_noise_stream_statistics():
    """Uniform in the balls: |n| <= sigma, P(|n| <= r) = (r/sigma)^dim, zero mean, isotropic."""
    keys = run_keys(5, np.arange(64))
    Z = noise_stream(keys, 2000, 0.05, 0.01).reshape(-1, 7)
    rq = np.linalg.norm(Z[:, 0:4], axis=1) / 0.05
    rw = np.linalg.norm(Z[:, 4:7], axis=1) / 0.01
    assert rq.max() <= 1.0 and rw.max() <= 1.0
    m = len(Z)
    for r, dim in ((rq, 4), (rw, 3)):
        # (r)^dim is U(0, 1): mean 1/2 (sd 1/sqrt(12 m)), and the empirical CDF (KS distance)
        u = np.sort(r**dim)
        assert abs(u.mean() - 0.5) < 5.0 / np.sqrt(12 * m)
        assert np.max(np.abs(u - (np.arange(1, m + 1) - 0.5) / m)) < 1.63 / np.sqrt(m) + 1.0 / m  # 1% KS level
    assert np.all(np.abs(Z[:, 0:4].mean(axis=0)) < 5 * 0.05 / np.sqrt(6 * m))
    C = np.corrcoef(Z.T)
    assert np.max(np.abs(C - np.eye(7))) < 0.02  # components uncorrelated, q and w streams independent


def test_sincos2pi_against_extended_precision():
    """The libm-free sin/cos of the noise stream: within 1 ulp of long-double references."""
    from numba import njit

    from toolbox.batch.noise_stream import _sincos2pi

    if np.finfo(np.longdouble).eps > 1e-18:
        pytest.skip("needs an extended-precision long double for the reference")

    @njit
    def both(u):
        s, c = np.empty_like(u), np.empty_like(u)
        for i in range(u.size):
            s[i], c[i] = _sincos2pi(u[i])
        return s, c

    rng = np.random.default_rng(3)
    u = np.r_[rng.random(200_000), np.arange(64) / 64.0, 0.5 - 2**-53, 1.0 - 2**-53, 2**-54, 0.125 + 2**-52]
    s, c = both(u)
    pi_l = np.longdouble("3.14159265358979323846264338327950288")
    ul = u.astype(np.longdouble)
    assert np.abs(s - np.sin(2 * pi_l * ul)).max() < 2.3e-16
    assert np.abs(c - np.cos(2 * pi_l * ul)).max() < 2.3e-16
    # the quadrant rotation: exact values at the quarter turns
    s, c = both(np.array([0.0, 0.25, 0.5, 0.75]))
    np.testing.assert_array_equal(s, [0.0, 1.0, 0.0, -1.0])
    np.testing.assert_array_equal(c, [1.0, 0.0, -1.0, 0.0])


def test_noise_stream_deterministic_per_run(states):
    """A run's noisy result depends on (seed, run index) only: not on chunking or neighbours."""
    loop = ClosedLoop(noise=MeasurementNoise(seed=9, distribution="ball"))
    q, w = states["q0"], states["w0"]
    full = simulate_batch(loop, q, w, 3.0, sign="+", run_index=np.arange(100, 140))
    part = simulate_batch(loop, q[17:20], w[17:20], 3.0, sign="+", run_index=np.arange(117, 120))
    np.testing.assert_array_equal(full.J_p[17:20], part.J_p)
    clean = simulate_batch(ClosedLoop(), q, w, 3.0, sign="+")
    other = simulate_batch(ClosedLoop(noise=MeasurementNoise(seed=10, distribution="ball")), q, w, 3.0, sign="+")
    assert not np.any(full.J_p == clean.J_p) and not np.any(full.J_p == other.J_p[0])
    # the noise it used is the documented stream: feeding that stream gives the same runs
    Z = noise_stream(run_keys(9, np.arange(100, 140)), 300, 0.05, 0.01)
    fed = simulate_batch(ClosedLoop(), q, w, 3.0, sign="+", noise_samples=Z)
    np.testing.assert_allclose(fed.J_p, full.J_p, rtol=1e-13)


def test_campaign_hybrid_law_and_determinism():
    """CampaignSpec accepts the hybrid laws; results are chunk/worker independent and agree
    with the single-run RK4 hybrid simulator (accuracy_check)."""
    from toolbox.batch import DEFAULT_CAMPAIGN, CampaignSpec, run_campaign
    from toolbox.errors import ToolboxInputError

    d = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    d["simulation"]["t_final"] = 3.0
    d["controller"] = {"law": "hybrid-sliding", "kq": 1.0, "kw": 2.0, "gamma": 1.0, "sigma": 0.2}
    d["campaign"].update(runs=700, seed=4, w_sd=[0.01, 1.5], accuracy_sample=3)
    a = run_campaign(d, workers=1, chunk_size=700, progress=False)
    b = run_campaign(d, workers=2, chunk_size=129, progress=False)
    for k in ("J_p", "J_q", "J_w", "jumps", "h_f", "sign"):
        np.testing.assert_array_equal(a["base"][k], b["base"][k])
    assert a["base"]["jumps"].sum() > 0
    assert a.accuracy["passed"] and max(a.accuracy["max_rel_diff"].values()) < 1e-12
    assert a.to_json_dict()["provenance"]["spec"]["variants"]["base"]["law"] == "hybrid-sliding"
    d["controller"] = {"law": "hybrid-pd+", "kp": 1.0, "sigma": 1.5}
    with pytest.raises(ToolboxInputError, match="sigma"):
        CampaignSpec.from_dict(d)
    d["controller"] = {"law": "hybrid-pd+", "kq": 1.0}
    with pytest.raises(ToolboxInputError, match="controller.kq"):
        CampaignSpec.from_dict(d)
    d["controller"] = {"law": "hybrid-pd+", "sigma": 0.1, "equilibrium": "-"}  # a Chapter 3 key
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == "controller.equilibrium"
    d["controller"] = {"law": "hybrid-pd+", "sigma": 0.1, "h0": -1}  # h(0), as simulate reads it
    assert np.all(run_campaign(d, runs=10)["base"]["sign"] == -1)


def test_noisy_campaign_deterministic_across_chunks_and_workers():
    from toolbox.batch import DEFAULT_CAMPAIGN, run_campaign

    d = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    d["simulation"]["t_final"] = 2.0
    d["campaign"].update(runs=600, seed=8)
    d["noise"] = {"sigma_q": 0.05, "sigma_w": 0.01, "seed": 8}  # the scenario's [noise], as simulate reads it
    a = run_campaign(d, workers=1, chunk_size=600, progress=False)
    b = run_campaign(d, workers=2, chunk_size=77, progress=False)
    np.testing.assert_array_equal(a["base"]["J_p"], b["base"]["J_p"])
    d["noise"] = {"sigma_q": 0.0, "sigma_w": 0.0}
    clean = run_campaign(d, progress=False)
    assert not np.any(a["base"]["J_p"] == clean["base"]["J_p"])
    assert a.to_json_dict()["provenance"]["spec"]["noise"]["seed"] == 8


def test_hybrid_tracking_nondiagonal_inertia_matches_single_run(states):
    """Hybrid sliding with a sinusoidal reference and a non-diagonal inertia (general kernel path)."""
    from toolbox.sim.reference import Reference

    body = RigidBody(J_B=[[4.35, 0.1, -0.05], [0.1, 4.33, 0.02], [-0.05, 0.02, 3.664]])
    ref = Reference.sinusoid(scale=0.1)
    spec = law_spec("hybrid-sliding", {"sigma": 0.2})
    r = simulate_batch(HybridLoop(body=body, law=spec, reference=ref), states["q0"][:12], states["w0"][:12], T)
    total = 0
    for i in range(12):
        tr = simulate_hybrid_attitude(body, spec, states["q0"][i], states["w0"][i], T, reference=ref, solver="RK4")
        assert r.jumps[i] == tr.jumps
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(tr, f), rel=1e-12, abs=0)
        total += tr.jumps
    assert total >= 1
