"""Chapter 8 closed loop: plant/law consistency, guidance consistency, gain condition, no collisions."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolbox.errors import ToolboxInputError
from toolbox.guidance import nsb
from toolbox.guidance.reconfiguration import (
    THESIS_8_5_1,
    Member,
    ReconfigurationCase,
    random_case,
    simulate_reconfiguration,
)
from toolbox.orbit.kepler import elements_from_altitudes
from toolbox.orbit.relative import leader_orbit_model

# Section 8.5 tolerance on "never below d": the avoidance boundary is soft (the commanded radial
# velocity vanishes on the sphere), so a member sliding tangentially along another's sphere sits at
# |rho_o| = d up to the O(dt^2) sampling of the guidance; 1 mm absorbs that, nothing more.
D_TOL = 1e-3


def thesis_members():
    return tuple(Member(a, b) for a, b in zip(THESIS_8_5_1["rho0"], THESIS_8_5_1["rho_desired"]))


def thesis_case(mode, d, sat="none", **kw):
    kw.setdefault("noise", (0.1, 0.02))
    return ReconfigurationCase(members=thesis_members(), avoidance=mode, d=d, saturation=sat, t_final=200.0, **kw)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for mode, d in (("static", 10.0), ("dynamic", 10.0), ("dynamic", 5.0)):
        for sat in ("none", "axis"):
            out[(mode, d, sat)] = simulate_reconfiguration(thesis_case(mode, d, sat))
    return out


# ---------------------------------------------------------------- plant and guidance consistency
def test_kernel_plant_matches_leader_orbit_model():
    # an uncontrolled member (malfunction at t = 0) follows (2.62) exactly as toolbox.orbit.relative does
    orbit = elements_from_altitudes(600e3, 600e3, 0.0)
    m = Member((-25.0, 15.0, 3.0), (100.0, 100.0, 100.0), rho_dot0=(0.1, -0.2, 0.05), malfunction_time=0.0)
    case = ReconfigurationCase(members=(m,), avoidance="static", orbit=orbit, t_final=300.0, dt=0.05)
    res = simulate_reconfiguration(case)
    w = math.sqrt(orbit.mu / orbit.a**3)

    def rhs(t, x):
        return np.r_[x[3:], leader_orbit_model(x[:3], x[3:], orbit.a, [0, 0, w], [0, 0, 0], 100.0, np.zeros(3), np.zeros(3))]

    sol = solve_ivp(rhs, (0, 300.0), np.r_[m.rho0, m.rho_dot0], rtol=1e-11, atol=1e-12, t_eval=res.t[::600])
    assert np.abs(sol.y[:3].T - res.rho[::600, 0]).max() < 1e-6  # m, RK4 at 0.05 s vs RK45 at 1e-11
    assert np.all(res.force == 0.0)


@pytest.mark.parametrize("mode,rigid", [("static", "leader"), ("dynamic", "leader"), ("dynamic", "barycenter")])
def test_kernel_guidance_matches_reference_nsb(mode, rigid):
    # the compiled merge equals toolbox.guidance.nsb (8.14) evaluated at the logged (noise-free) states
    obstacle = (0.0, -25.0, 0.0)  # a fixed point in F^l on the way of follower 3
    case = ReconfigurationCase(members=thesis_members(), avoidance=mode, rigid=rigid, d=10.0, t_final=40.0,
                               obstacles=(obstacle,))
    res = simulate_reconfiguration(case)
    sd = np.array(THESIS_8_5_1["rho_desired"])
    tasks = {"avoidance": nsb.CollisionAvoidanceTask(mode, d=10.0, lambda_o=0.5, k_o=0.15),
             "formation": (nsb.LeaderFormationTask if rigid == "leader" else nsb.BarycenterFormationTask)(sd, gain=0.1)}
    active_seen = 0
    for k in range(0, len(res.t), 97):
        v, outs = nsb.nsb_velocity(tasks, ("avoidance", "formation"), res.rho[k], res.rho_dot[k],
                                   obstacles_p=[obstacle])
        assert np.allclose(v, res.pdot_d[k], atol=1e-9)
        active_seen += outs["avoidance"].active
    assert active_seen > 0


def test_saturation_respected_and_thesis_dynamic_runs_converge(runs):
    for (mode, d, sat), r in runs.items():
        if sat == "axis":
            assert np.abs(r.force).max() <= 27.0 + 1e-9
        assert max(r.summary()["final_position_error"]) < 0.5  # m, all slots reached within 200 s


# ---------------------------------------------------------------- collision avoidance
@pytest.mark.parametrize("d", [10.0, 5.0])
def test_dynamic_spheres_thesis_scenario_never_below_d(runs, d):
    # Section 8.5.1, Figure 8.7 / Table 8.1 text: "never below 10 m" / "never within five meters"
    r = runs[("dynamic", d, "none")]
    assert r.min_distance >= d - D_TOL, (r.min_distance, r.min_pair)


def test_saturated_dynamic_spheres_measured_penetration(runs):
    # The thesis also states >= d with 27 N saturation (Figure 8.8).  We measure a shallow entry:
    # member 2 passes the leader at ~2.5 m/s tangentially, which needs ~0.6 m/s^2 centripetal
    # acceleration at 10 m, more than 27 N / 100 kg per axis can give.  Reported, not tuned away.
    r10, r5 = runs[("dynamic", 10.0, "axis")], runs[("dynamic", 5.0, "axis")]
    assert 0.95 * 10.0 < r10.min_distance < 10.0
    assert 0.90 * 5.0 < r5.min_distance < 5.0


def test_static_sphere_minimum_distances_match_text(runs):
    # Section 8.5.1: "drops to about eight meters" (unsaturated), "about six meters" (saturated)
    assert runs[("static", 10.0, "none")].min_distance == pytest.approx(8.0, abs=0.75)
    assert runs[("static", 10.0, "axis")].min_distance == pytest.approx(6.0, abs=0.5)
    assert runs[("static", 10.0, "none")].min_pair == ("leader", "follower 2")


@pytest.mark.slow
def test_fifty_random_reconfigurations_never_below_d():
    worst = math.inf
    for seed in range(50):
        case = random_case(seed, t_final=150.0, dt=0.01)
        assert 5 <= case.n <= 10
        r = simulate_reconfiguration(case)
        worst = min(worst, r.min_distance)
        assert r.min_distance >= case.d - D_TOL, (seed, r.min_distance, r.min_pair)
    assert worst < 10.5  # the spheres were actually exercised


def test_variable_gain_condition_holds_at_every_activation():
    # (8.58) in its norm form (8.59): a lambda^2 - b lambda - c > 0 whenever the task is active,
    # recomputed from the logged errors, with and without saturation/noise
    for sat, aw in (("none", False), ("axis", True)):
        r = simulate_reconfiguration(thesis_case("static-variable", 10.0, sat, anti_windup=aw))
        act = r.obstacle >= 0
        assert act.sum() > 50
        m = nsb.gain_condition_margin(r.lambda_o[act], r.sigma_tilde[act], r.e_p[act], r.e_v[act], 1.0, 1.0, 0.8, 1.0)
        assert np.all(m > 0.0)
        lam_star = np.array([nsb.variable_gain(s, ep, ev, 1.0, 1.0, 0.8, 1.0, 0.0)
                             for s, ep, ev in zip(r.sigma_tilde[act], r.e_p[act], r.e_v[act])])
        assert np.allclose(r.lambda_o[act], lam_star + 1.0, rtol=1e-9)  # delta = 1 (Section 8.5)


def test_malfunctioning_member_is_avoided():
    # a member that loses control at t = 0 and drifts across a healthy member's slot
    healthy = Member((-50.0, 0.0, 0.0), (-50.0, 0.0, 0.0))
    drifter = Member((-25.0, 15.0, 0.0), (-25.0, 15.0, 0.0), rho_dot0=(-0.45, -0.25, 0.0), malfunction_time=0.0)
    base = dict(members=(healthy, drifter), d=10.0, t_final=150.0)
    with_ca = simulate_reconfiguration(ReconfigurationCase(avoidance="dynamic", **base))
    without = simulate_reconfiguration(ReconfigurationCase(avoidance="dynamic", priority=("formation", "avoidance"), **base))
    d_with, d_without = with_ca.distance(1, 2).min(), without.distance(1, 2).min()
    assert d_without < 5.0  # it would have been hit (leader task first projects avoidance away, (8.30))
    # the drifter does not cooperate, so the soft sphere is entered by ~0.9 m (measured 9.09 m)
    assert d_with > 0.85 * 10.0 and d_with > d_without + 4.0
    assert np.all(with_ca.force[:, 1] == 0.0)
    assert np.abs(with_ca.rho[-1, 0] - healthy.rho_desired).max() < 0.5  # back in its slot


def test_supervisor_schedule_switches_priority_in_closed_loop():
    # from t = 0 formation first (avoidance projected away), switching to avoidance first at 3 s
    base = dict(members=thesis_members(), avoidance="static", d=10.0, t_final=60.0)
    late = simulate_reconfiguration(ReconfigurationCase(priority=("formation", "avoidance"),
                                                        priority_schedule=((3.0, ("avoidance", "formation")),), **base))
    never = simulate_reconfiguration(ReconfigurationCase(priority=("formation", "avoidance"), **base))
    assert np.all(late.obstacle[late.t < 3.0] == -1)
    assert np.any(late.obstacle[late.t >= 3.0] >= 0)
    assert never.min_distance < late.min_distance


# ---------------------------------------------------------------- bad input
def test_bad_inputs_name_the_field():
    mem = thesis_members()
    with pytest.raises(ToolboxInputError, match="avoidance.d"):
        ReconfigurationCase(members=mem, d=0.0)
    with pytest.raises(ToolboxInputError, match="avoidance.d"):
        ReconfigurationCase(members=mem, d=-1.0)
    shared = mem[:4] + (Member((30.0, -40.0, 0.0), mem[0].rho_desired),)
    with pytest.raises(ToolboxInputError, match=r"followers\[4\].rho_desired") as e:
        ReconfigurationCase(members=shared)
    assert "share" in str(e.value)
    near = mem[:4] + (Member((30.0, -40.0, 0.0), (-20.0, 25.0, 0.0)),)  # 5 m from follower 1's slot
    with pytest.raises(ToolboxInputError, match=r"followers\[4\].rho_desired") as e:
        ReconfigurationCase(members=near)
    assert "Remark 8.1" in str(e.value)
    with pytest.raises(ToolboxInputError, match="leader"):
        ReconfigurationCase(members=(Member((0.0, -40.0, 0.0), (0.0, 5.0, 0.0)),))
    with pytest.raises(ToolboxInputError, match="avoidance.task"):
        ReconfigurationCase(members=mem, avoidance="spheres")
    with pytest.raises(ToolboxInputError, match="formation.task"):
        ReconfigurationCase(members=mem, rigid="centroid")
