"""Sections 6.3.2 and 6.4: translational laws on (2.62)."""

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.formation.translational import (
    TranslationalCase,
    TranslationalGains,
    batch_translational,
    simulate_translational,
    theorem_6_4_bound,
)
from toolbox.formation.translational_kernels import _model_terms
from toolbox.orbit.relative import euclidean_matrices


def test_model_terms_match_orbit_relative():
    """The compiled (2.63)-(2.65) equals toolbox.orbit.relative.euclidean_matrices (seeded points)."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        p, pd = rng.normal(size=3) * 500, rng.normal(size=3)
        w, a = rng.normal(size=3) * 1e-3, rng.normal(size=3) * 1e-6
        rl = np.array([7.0e6, 0.0, 0.0]) + rng.normal(size=3) * 1e3
        C, D, n = euclidean_matrices(p, rl, w, a, 100.0)
        out, _ = _model_terms(100.0, 3.986004418e14, *rl, *w, *a, p, pd)
        assert np.allclose(out, C @ pd + D @ p + n, rtol=1e-10, atol=1e-12)


def test_theorem_6_4_noise_free_converges_and_V_decreases():
    case = TranslationalCase()
    g = TranslationalGains(K_p=0.1, K_d=2.0, gamma=0.01)
    tr = simulate_translational(case, g, 3000.0, n_samples=601)
    V = tr.lyapunov()
    assert np.max(np.diff(V)) <= 1e-9 * V[0]  # (B.280) with F_d = 0
    assert tr.summary()["final_position_error"] < 1e-3


def test_theorem_6_4_ultimate_ball():
    """With |F_d| <= alpha the state enters the (B.282) ball and V_dot < 0 outside |x| > delta (B.281)."""
    dist = [0.05, -0.03, 0.02, 0.02, 0.02, 0.02, 2e-3, 1e-3, 3e-3, 0.0, 0.5, 1.0]
    case = TranslationalCase(disturbance=dist)
    Kp, Kd, gamma = np.diag([0.1, 0.2, 0.15]), np.diag([2.0, 3.0, 2.5]), 0.05
    g = TranslationalGains(K_p=Kp, K_d=Kd, gamma=gamma)
    alpha = float(np.linalg.norm(np.abs(dist[0:3]) + np.abs(dist[3:6])))
    b = theorem_6_4_bound(case.m_f, Kp, Kd, gamma, alpha)
    tr = simulate_translational(case, g, 6000.0, n_samples=1201)
    x = np.hstack((tr.p_err, tr.s))
    nx = np.linalg.norm(x, axis=1)
    late = tr.t > 4000.0
    assert np.all(nx[late] <= b["radius"])
    # the measured residual is well inside the (conservative) predicted radius; record both
    assert nx[late].max() < b["radius"]
    # V decreases on every sample interval that starts outside the delta-ball
    V = tr.lyapunov()
    out = nx[:-1] > 1.05 * b["delta"]
    assert np.all(np.diff(V)[out] < 0)


def test_i2_reduces_residual_under_assumption_6_4():
    """Constant mean a plus bounded b(t): the I^2 law's residual is smaller than without integral action."""
    dist = [0.05, -0.02, 0.03, 0.01, 0.01, 0.01, 1e-3, 2e-3, 1e-3, 0.0, 0.0, 0.0]
    case = TranslationalCase(rho0=[20.0, -80.0, 0.0], rho_d=[10.0, 20.0, -30.0], disturbance=dist)
    common = dict(K_p=0.1, K_d=10.0, k1=1e-4, k2=1e-2)
    with_i2 = simulate_translational(case, TranslationalGains("i2-exp", k_i=1e-3, k_xi=1.0, **common), 20000.0,
                                     n_samples=401)
    without = simulate_translational(case, TranslationalGains("i2-exp", gamma=1e-3, **common), 20000.0, n_samples=401)
    r_i2 = np.abs(with_i2.p_err[with_i2.t > 15000]).max()
    r_0 = np.abs(without.p_err[without.t > 15000]).max()
    assert r_i2 < 0.2 * r_0  # measured ~0.01 m vs ~0.65 m
    V = with_i2.lyapunov()
    assert V[-1] < 1e-3 * V[0]


def test_batch_matches_single_run():
    g = TranslationalGains(K_p=0.1, K_d=10.0, gamma=1e-3)
    rng = np.random.default_rng(0)
    p0, v0 = rng.normal(size=(3, 3)) * 50, rng.normal(size=(3, 3)) * 5
    b = batch_translational(g, p0, v0, t_final=200.0, dt=0.1)
    case = TranslationalCase(rho0=p0[1], rho_dot0=v0[1], rho_d=[10.0, 20.0, -30.0])
    tr = simulate_translational(case, g, 200.0, n_samples=11)
    assert b["J_pos"][1] == pytest.approx(tr.functionals()["J_pos"], rel=1e-6)
    assert b["J_pow"][1] == pytest.approx(tr.functionals()["J_pow"], rel=1e-6)


@pytest.mark.parametrize("bad", [[[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], -0.1, [1.0, -1.0, 1.0]])
def test_gain_matrix_not_spd(bad):
    with pytest.raises(ToolboxInputError, match="controller.K_p"):
        TranslationalGains(K_p=bad)


def test_follower_at_earth_centre_rejected():
    r0 = TranslationalCase().orbit.perigee_radius
    with pytest.raises(ToolboxInputError, match="follower.rho0"):
        TranslationalCase(rho0=[-r0, 0.0, 0.0])


def test_nonpositive_mass_rejected():
    with pytest.raises(ToolboxInputError, match="follower.mass"):
        TranslationalCase(m_f=0.0)


def test_batch_refines_stiff_exponential_runs():
    """Large initial |s| makes exp(k2 |s|^2) stiff: a plain 0.5 s RK4 diverged in 30 of the 10,000 Table 6.4
    runs of (6.31); step doubling refines those runs and matches the adaptive single run."""
    g = TranslationalGains("scalar-exp", K_p=0.1, K_d=10.0, gamma=1e-3, k1=1e-4, k2=1e-2)
    p0, v0 = np.array([[150.0, -100.0, 80.0]]), np.array([[15.0, -12.0, 10.0]])
    b = batch_translational(g, p0, v0, t_final=300.0, dt=0.5)
    assert b["refined_runs"] == 1 and np.isfinite(b["J_pow"]).all()
    tr = simulate_translational(TranslationalCase(rho0=p0[0], rho_dot0=v0[0], rho_d=[10.0, 20.0, -30.0]), g, 300.0,
                                n_samples=11)
    assert b["J_pos"][0] == pytest.approx(tr.functionals()["J_pos"], rel=1e-6)
    assert b["J_pow"][0] == pytest.approx(tr.functionals()["J_pow"], rel=1e-5)
