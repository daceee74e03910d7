"""Section 2.5 relative translational models against the inertial truth (2.38)-(2.39)."""

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.orbit import (
    ConstantRateAttitude,
    ExponentialAtmosphere,
    LeaderOrbitAligned,
    PerturbationModel,
    RelativeOrbitCase,
    Spacecraft,
    body_to_leader,
    elements_from_altitudes,
    elements_to_state,
    leader_to_body,
    simulate_relative,
    true_anomaly_model,
    leader_orbit_model,
    orbit_rate,
    orbit_rate_dot,
)

CIRC = elements_from_altitudes(250e3, 250e3, 22.5)
ELL = elements_from_altitudes(250e3, 2000e3, 40.0, 30.0, 60.0, 20.0)  # e = 0.11
TUMBLE = ConstantRateAttitude((0.5, 0.5, -0.5, 0.5), (2e-3, -1e-3, 3e-3))


# A smooth atmosphere: the piecewise Vallado table jumps (0.2 %) at its band bases (250 km is
# one), and a discontinuous right-hand side limits any adaptive integrator's accuracy to ~1e-6.
SMOOTH_ATM = ExponentialAtmosphere()


def _case(orbit, perturbed, rho0=(200.0, -500.0, 300.0), rhod0=(0.05, -0.1, 0.02)):
    pert = PerturbationModel(["j2", "drag"] if perturbed else [], atmosphere=SMOOTH_ATM)
    return RelativeOrbitCase(orbit, rho0, rhod0, leader=Spacecraft(120.0, drag_area=1.5),
                             follower=Spacecraft(100.0, drag_area=1.0, drag_coefficient=2.2),
                             leader_perturbations=pert, follower_perturbations=pert)


def _rel_err(a, b):
    return max(np.abs(a.rho_L - b.rho_L).max() / np.abs(b.rho_L).max(),
               np.abs(a.rho_dot_L - b.rho_dot_L).max() / np.abs(b.rho_dot_L).max())


@pytest.mark.slow
@pytest.mark.parametrize("orbit", [CIRC, ELL], ids=["circular", "elliptic"])
@pytest.mark.parametrize("perturbed", [False, True], ids=["kepler", "j2+drag"])
def test_euclidean_models_match_inertial_truth_four_orbits(orbit, perturbed):
    case = _case(orbit, perturbed)
    T = 4 * orbit.period
    truth = simulate_relative(case, T, model="inertial", n_samples=121)
    lo = simulate_relative(case, T, model="leader-orbit", t_eval=truth.t)
    fb = simulate_relative(case, T, model="follower-body", t_eval=truth.t, body_attitude=TUMBLE)
    assert _rel_err(lo, truth) < 1e-6
    assert _rel_err(fb, truth) < 1e-6
    # leader-orbit and follower-body models give the same trajectory after (2.80)-(2.81)
    assert _rel_err(fb, lo) < 1e-6
    assert np.abs(truth.rho_L).max() > 500.0  # the motion is not trivial


@pytest.mark.parametrize("orbit", [CIRC, ELL], ids=["circular", "elliptic"])
def test_true_anomaly_model_in_plane(orbit):
    # (2.52) assumes e_h constant (2.46): Keplerian leader, follower in the leader's plane
    case = RelativeOrbitCase(orbit, (150.0, -400.0, 0.0), (0.1, 0.05, 0.0), leader=Spacecraft(100.0),
                             follower=Spacecraft(100.0), follower_perturbations=PerturbationModel(["drag"], atmosphere=SMOOTH_ATM))
    T = 4 * orbit.period
    truth = simulate_relative(case, T, model="inertial", n_samples=201)
    ta = simulate_relative(case, T, model="true-anomaly", t_eval=truth.t)
    assert _rel_err(ta, truth) < 1e-6
    assert np.abs(ta.rho_L[:, 2]).max() < 1e-9


def test_true_anomaly_rates_equal_2_15_2_16_and_models_agree_keplerian():
    # at one instant, (2.52) with (2.15)-(2.16) equals (2.62) with (2.67)-(2.68)
    el = ELL
    r, v = elements_to_state(el)
    w_L = np.array([0.0, 0.0, orbit_rate(el.nu, el.a, el.e)])
    wd_L = np.array([0.0, 0.0, orbit_rate_dot(el.nu, el.a, el.e)])
    rl = np.linalg.norm(r)
    rho, rhod, F = np.array([10.0, -40.0, 5.0]), np.array([0.01, 0.02, -0.03]), np.array([0.1, -0.2, 0.3])
    a1 = true_anomaly_model(rho, rhod, rl, w_L[2], wd_L[2], 100.0, F, np.zeros(3))
    a2 = leader_orbit_model(rho, rhod, rl, w_L, wd_L, 100.0, F, np.zeros(3))
    np.testing.assert_allclose(a1, a2, rtol=1e-12, atol=1e-18)


def test_conversions_2_80_2_81_roundtrip():
    rng = np.random.default_rng(7)
    from toolbox.attitude.quaternion import from_euler, rotation_matrix

    R_B_L = rotation_matrix(from_euler(*rng.uniform(-3, 3, 3)))
    w = rng.normal(size=3) * 1e-3
    rho, rhod = rng.normal(size=3) * 100, rng.normal(size=3)
    rb, rbd = leader_to_body(rho, rhod, R_B_L, w)
    r2, r2d = body_to_leader(rb, rbd, R_B_L, w)
    np.testing.assert_allclose(r2, rho, atol=1e-12)
    np.testing.assert_allclose(r2d, rhod, atol=1e-12)


def test_control_hook_and_functionals_2_125():
    case = _case(CIRC, False, rho0=(0.0, -100.0, 0.0), rhod0=(0.0, 0.0, 0.0))
    T = CIRC.period
    k, c = 1e-3, 5e-2  # PD relative force in N, leader orbit frame

    def control(t, rho, rho_dot):
        return -k * 100.0 * rho - c * 100.0 * rho_dot

    ts = np.linspace(0, T, 4001)
    lo = simulate_relative(case, T, model="leader-orbit", control=control, t_eval=ts)
    truth = simulate_relative(case, T, model="inertial", control=control, t_eval=ts, rtol=1e-13)
    fb = simulate_relative(case, T, model="follower-body", control=control, t_eval=ts, body_attitude=TUMBLE)
    assert _rel_err(lo, truth) < 1e-6 and _rel_err(fb, truth) < 1e-6
    assert np.linalg.norm(lo.rho_L[-1]) < 1.0  # regulated from 100 m
    # functionals agree with quadrature of the sampled trajectory
    F = np.array([control(t, r, rd) for t, r, rd in zip(lo.t, lo.rho_L, lo.rho_dot_L)])
    from scipy.integrate import simpson

    trap = lambda y: simpson(y, x=lo.t)
    assert lo.J_pos[-1] == pytest.approx(trap(np.sum(lo.rho_L**2, 1)), rel=1e-5)
    assert lo.J_vel[-1] == pytest.approx(trap(np.sum(lo.rho_dot_L**2, 1)), rel=1e-5)
    assert lo.J_pow[-1] == pytest.approx(trap(np.sum(F**2, 1)), rel=1e-5)
    for f in ("J_pos", "J_vel", "J_pow"):
        assert getattr(fb, f)[-1] == pytest.approx(getattr(lo, f)[-1], rel=1e-6)
    # reference offsets the error functionals: tracking rho itself gives zero
    ref = simulate_relative(case, T, control=control, t_eval=ts[:50],
                            reference=lambda t: (np.zeros(3), np.zeros(3)))
    assert ref.J_pos[-1] == pytest.approx(lo.J_pos[49], rel=1e-6)


def test_unperturbed_section_2_8_2_follower_nearly_at_rest():
    # rho = [0, -100, 0] at rest on a circular orbit: r_f = r (1 + d^2/2), d = 100/r, and
    # |v_f| = n r_f, so (2.12) gives E_f = mu/r (-1/2 + d^2) and a_f - a = 2 d^2 r; the follower
    # falls behind by 3 pi (a_f - a) per orbit (closed form, first order in d^2)
    case = RelativeOrbitCase(CIRC)
    tr = simulate_relative(case, 4 * CIRC.period, n_samples=401)
    r = CIRC.a
    da = 2 * (100.0 / r) ** 2 * r
    drift = np.abs(tr.rho_L[-1, 1] - tr.rho_L[0, 1])
    assert drift == pytest.approx(4 * 3 * np.pi * da, rel=0.01)
    assert tr.rho_L[-1, 1] < tr.rho_L[0, 1]  # behind
    assert drift < 0.2


def test_bad_inputs():
    case = RelativeOrbitCase(CIRC)
    with pytest.raises(ToolboxInputError) as ei:
        simulate_relative(case, 100.0, model="hill")
    assert ei.value.field == "model"
    with pytest.raises(ToolboxInputError) as ei:
        simulate_relative(case, 0.0)
    assert ei.value.field == "duration"
    with pytest.raises(ToolboxInputError) as ei:
        RelativeOrbitCase(CIRC, rho0_L=(1.0, 2.0))
    assert ei.value.field == "rho0_L"
    with pytest.raises(ToolboxInputError) as ei:
        RelativeOrbitCase(CIRC, follower=Spacecraft(mass=-1.0))
    assert ei.value.field == "mass"
    with pytest.raises(ToolboxInputError) as ei:
        LeaderOrbitAligned((1.0, 1.0, 0.0, 0.0))
    assert ei.value.field == "q_LB"
