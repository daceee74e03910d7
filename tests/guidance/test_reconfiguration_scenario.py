"""``kind = "reconfiguration"`` scenario files (toolbox simulate --json)."""

import copy
import json
import tomllib

import pytest

from toolbox.errors import ToolboxInputError
from toolbox.guidance.reconfiguration_scenario import simulate_scenario

TOML = """
kind = "reconfiguration"
[orbit]
perigee_altitude = 600e3
apogee_altitude = 600e3
inclination = 0.0
[avoidance]
task = "dynamic"          # "static", "static-variable" or "dynamic"
d = 10.0                  # m
k_o = 0.15                # growth of the dynamic spheres
[[followers]]
rho = [-40.0, -30.0, 0.0]         # m, leader orbit frame, starting at rest
rho_desired = [-20.0, 20.0, 0.0]
[simulation]
t_final = 200.0
"""


@pytest.fixture(scope="module")
def raw():
    return tomllib.loads(TOML)


def test_summary_format(raw):
    out = simulate_scenario(copy.deepcopy(raw))
    json.dumps(out)  # JSON-able
    assert isinstance(out["J_pow"], list) and len(out["J_pow"]) == 1
    # one follower, 53.9 m to go from rest: J_pow is dominated by the initial velocity step
    # m gamma |pdot_d(0)| = 100 * 0.1 * 53.85 N decaying in ~1/gamma s (N^2 s)
    assert 1.2e5 < out["J_pow"][0] < 1.8e5
    assert out["min_distance_pair"] == ["leader", "follower 1"]
    # straight path from (-40, -30, 0) to (-20, 20, 0): closest to the leader at |(-40)(50) - (-30)(20)| / 53.85 = 26.0 m
    assert out["min_distance"] == pytest.approx(1400.0 / 2900.0**0.5, abs=0.2)


def test_dispatch_through_lead_scenario_module(raw):
    from toolbox.scenario import simulate_any

    r = copy.deepcopy(raw)
    r["simulation"]["t_final"] = 20.0
    out = simulate_any(r)
    assert out["kind"] == "reconfiguration" and len(out["J_pow"]) == 1


def test_optional_keys(raw):
    r = copy.deepcopy(raw)
    r["followers"].append({"rho": [0.0, -40.0, 0.0], "rho_desired": [0.0, 30.0, 0.0], "mass": 80.0})
    r["controller"] = {"K_p": 0.8, "K_d": 1.0, "gamma": 1.0, "saturation": "axis", "f_max": 27.0, "anti_windup": True}
    r["formation"] = {"task": "leader", "Lambda_r": 0.1}
    r["noise"] = {"sigma_p": 0.1, "sigma_v": 0.02, "seed": 3}
    r["perturbations"] = {"j2": True, "drag": True}
    r["obstacles"] = [{"position": [30.0, 0.0, 0.0]}]
    r["supervisor"] = {"priority": ["avoidance", "formation"], "schedule": [{"t": 10.0, "priority": ["avoidance", "formation"]}]}
    r["simulation"] = {"t_final": 60.0, "dt": 0.02}
    out = simulate_scenario(r)
    assert len(out["J_pow"]) == 2 and out["saturation"] == "axis"
    assert out["min_distance_pair"][0] in ("leader", "follower 1", "follower 2")


@pytest.mark.parametrize(
    "edit,field",
    [
        (lambda r: r["avoidance"].update(task="spheres"), "avoidance.task"),
        (lambda r: r["avoidance"].pop("task"), "avoidance.task"),
        (lambda r: r["avoidance"].update(radius=3.0), "avoidance.radius"),
        (lambda r: r["avoidance"].update(d=0.0), "avoidance.d"),
        (lambda r: r["avoidance"].update(d=-5.0), "avoidance.d"),
        (lambda r: r["avoidance"].update(k_o=-0.1), "avoidance.k_o"),
        (lambda r: r.update(followers=[]), "followers"),
        (lambda r: r["followers"].append({"rho": [0.0, -40.0, 0.0], "rho_desired": [-20.0, 20.0, 0.0]}),
         "followers[1].rho_desired"),
        (lambda r: r["followers"].append({"rho": [0.0, -40.0, 0.0], "rho_desired": [-20.0, 26.0, 0.0]}),
         "followers[1].rho_desired"),
        (lambda r: r["followers"][0].update(rho_desired=[0.0, 4.0, 0.0]), "followers[0].rho_desired"),
        (lambda r: r["followers"][0].update(rho=[1.0, 2.0]), "followers[0].rho"),
        (lambda r: r["followers"][0].update(velocity=[0.0, 0.0, 0.0]), "followers[0].velocity"),
        (lambda r: r["followers"][0].pop("rho_desired"), "followers[0].rho_desired"),
        (lambda r: r["simulation"].update(t_final=-1.0), "simulation.t_final"),
        (lambda r: r["simulation"].update(solver="RK45"), "simulation.solver"),
        (lambda r: r.update(controller={"saturation": "clip"}), "controller.saturation"),
        (lambda r: r.update(formation={"task": "centroid"}), "formation.task"),
        (lambda r: r.update(noise={"sigma_p": -0.1}), "noise.sigma_p"),
        (lambda r: r.update(perturbations={"gravity_wells": True}), "perturbations.gravity_wells"),
        (lambda r: r["orbit"].update(perigee_altitude=-5.0), "orbit.perigee_altitude"),
        (lambda r: r.update(extra={}), "extra"),
        (lambda r: r.update(supervisor={"priority": ["formation"]}), "supervisor.priority"),
    ],
)
def test_bad_variants_name_the_field(raw, edit, field):
    r = copy.deepcopy(raw)
    edit(r)
    with pytest.raises(ToolboxInputError) as e:
        simulate_scenario(r)
    assert e.value.field == field, str(e.value)


def test_f_max_alone_means_the_thesis_per_axis_limit(raw):
    from toolbox.guidance.reconfiguration import Saturation
    from toolbox.guidance.reconfiguration_scenario import case_from_dict

    r = copy.deepcopy(raw)
    r["controller"] = {"f_max": 27.0}
    assert case_from_dict(copy.deepcopy(r)).saturation is Saturation.AXIS
    r["controller"]["saturation"] = "norm"
    assert case_from_dict(copy.deepcopy(r)).saturation is Saturation.NORM
    assert case_from_dict(copy.deepcopy(raw)).saturation is Saturation.NONE


def test_k_o_auto_is_computed_before_the_run_and_reported(raw):
    # one 100 kg follower, 27 N per axis, 53.85 m to its slot: closing-speed bound 0.1 * 53.85 = 5.39 m/s
    # > sqrt(2 a d) = 2.32 m/s, so k_o = 1/sqrt(8 a d) = 0.2152 s/m plus one 0.01 s step: 0.2155
    from toolbox.guidance.reconfiguration_scenario import auto_k_o, case_from_dict

    r = copy.deepcopy(raw)
    r["avoidance"]["k_o"] = "auto"
    r["controller"] = {"saturation": "axis", "f_max": 27.0}
    r["simulation"]["t_final"] = 20.0
    case = case_from_dict(r)
    assert case.k_o == pytest.approx(0.2155)
    out = simulate_scenario(r)
    info = out["k_o_auto"]
    assert info["k_o"] == case.k_o and info["pair"] == ["leader", "follower 1"]
    assert info["v_max"] == pytest.approx(0.1 * 2900.0**0.5) and info["a_brake"] == pytest.approx(0.27)
    assert 0.0 <= info["margin"] < 0.01 and out["keeps_d"] is True
    json.dumps(out)
    # a heavier follower brakes less: a larger k_o
    from toolbox.guidance.reconfiguration import Member

    heavy = auto_k_o((Member((-40.0, -30.0, 0.0), (-20.0, 20.0, 0.0), mass=200.0),), 10.0, 27.0, 0.1, 0.01)
    assert heavy["k_o"] == pytest.approx((8 * 0.135 * 10.0) ** -0.5, abs=1e-3) and heavy["k_o"] > case.k_o


@pytest.mark.parametrize("edit, field", [
    ({"avoidance": {"task": "static", "d": 10.0, "k_o": "auto"}}, "avoidance.k_o"),
    ({"avoidance": {"task": "dynamic", "d": 10.0, "k_o": "auto"}}, "avoidance.k_o"),  # no force limit
    ({"avoidance": {"task": "dynamic", "d": 10.0, "k_o": "fast"}}, "avoidance.k_o"),
])
def test_k_o_auto_errors_name_the_field(raw, edit, field):
    from toolbox.guidance.reconfiguration_scenario import case_from_dict

    r = {**copy.deepcopy(raw), **edit}
    with pytest.raises(ToolboxInputError) as e:
        case_from_dict(r)
    assert e.value.field == field
