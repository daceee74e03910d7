"""The 'synchronization' and 'formation' scenario kinds: good inputs and bad inputs."""

import json

import pytest

from toolbox.errors import ToolboxInputError
from toolbox.formation.scenario import simulate_formation, simulate_synchronization

SYNC = {
    "kind": "synchronization",
    "controller": {"law": "pd+"},
    "leader": {"q": [-0.3772, -0.4329, 0.6645, 0.4783], "normalize": True, "w": [0.1, -0.3, 0.2], "kp": 1.0, "kd": 2.0},
    "follower": {"q": [0.5, 0.5, 0.5, 0.5], "w": [0.2, -0.3, 0.1], "kp": 1.0, "kd": 2.0, "mode": "track"},
    "simulation": {"t_final": 100.0},
}


def test_synchronization_summary():
    out = simulate_synchronization(SYNC)
    json.dumps(out)
    assert out["J_q"] == pytest.approx(10.158, rel=5e-3)  # Table 6.1 tracking row
    assert out["final_sync_attitude_error"] < 1e-4


def test_synchronization_sliding_with_disturbance():
    d = {**SYNC, "controller": {"law": "sliding"},
         "leader": {**{k: v for k, v in SYNC["leader"].items() if k not in ("kp", "kd")}, "kq": 1.0, "kw": 2.0},
         "follower": {"q": [0.5, 0.5, 0.5, 0.5], "mode": "sync"},
         "disturbance": {"leader": {"amplitude": [0.02, -0.04, 0.025], "frequency": [0.005, 0.005, 0.01]}},
         "simulation": {"t_final": 50.0}}
    out = simulate_synchronization(d)
    assert out["equations"] == "leader (3.17), follower (6.7)"


TRANS = {"kind": "formation", "mode": "translation",
         "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 71.0},
         "follower": {"rho": [0.0, -100.0, 0.0], "rho_d": [0.0, -1000.0, 500.0], "mass": 100.0},
         "controller": {"law": "sliding", "K_p": 0.1, "K_d": 2.0, "gamma": 0.01},
         "disturbance": {"constant": [0.01, 0.0, 0.0]},
         "simulation": {"t_final": 3000.0}}


def test_formation_translation_summary():
    out = simulate_formation(TRANS)
    json.dumps(out)
    assert out["final_state_norm"] < out["theorem_6_4_radius"]
    for k in ("J_pos", "J_vel", "J_pow"):
        assert out[k] > 0


def test_formation_rotation_summary():
    d = {"kind": "formation", "mode": "rotation",
         "leader": {"q": [0.5, 0.5, 0.5, 0.5], "w": [0.8, -0.2, 0.05]},
         "follower": {"q": [-0.866, 0.5, 0.0, 0.0], "normalize": True, "w": [0.8, -0.2, 1.0]},
         "reference": {"type": "chapter6"}, "relative_reference": {"type": "chapter6"},
         "simulation": {"t_final": 20.0}}
    out = simulate_formation(d)
    json.dumps(out)
    assert out["jumps_leader"] >= 1 and out["h_leader"] in (-1, 1) and out["h_follower"] in (-1, 1)


@pytest.mark.parametrize("mutate,field", [
    (lambda d: d["follower"].update(kp=1.0), "follower.kp"),  # sliding keys only under 'sliding'... here a typo key
    (lambda d: d["leader"].update(mass=-1.0), "leader.mass"),
    (lambda d: d["leader"].update(kd=0.0), "leader.kd"),
    (lambda d: d["follower"].update(mode="chase"), "follower.mode"),
    (lambda d: d.update(extra={}), "extra"),
    (lambda d: d["leader"].update(inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "leader.inertia"),
])
def test_synchronization_bad_input(mutate, field):
    import copy

    d = copy.deepcopy(SYNC)
    if field == "follower.kp":
        d["controller"]["law"] = "sliding"
        d["leader"] = {"q": [1.0, 0.0, 0.0, 0.0]}
        d["follower"] = {"q": [1.0, 0.0, 0.0, 0.0]}
    mutate(d)
    with pytest.raises(ToolboxInputError) as exc:
        simulate_synchronization(d)
    assert exc.value.field == field


@pytest.mark.parametrize("mutate,field", [
    (lambda d: d["follower"].update(mass=0.0), "follower.mass"),
    (lambda d: d["controller"].update(K_p=[[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "controller.K_p"),
    (lambda d: d["controller"].update(K_d=[1.0, -2.0, 1.0]), "controller.K_d"),
    (lambda d: d["follower"].update(rho=[-6.978e6, 0.0, 0.0]), "follower.rho0"),
    (lambda d: d["controller"].update(law="pid"), "controller.law"),
    (lambda d: d["controller"].update(kp=1.0), "controller.kp"),
    (lambda d: d.update(mode="4dof"), "mode"),
    (lambda d: d["orbit"].update(perigee_altitude=-5.0), "orbit.perigee_altitude"),
])
def test_formation_bad_input(mutate, field):
    import copy

    d = copy.deepcopy(TRANS)
    mutate(d)
    with pytest.raises(ToolboxInputError) as exc:
        simulate_formation(d)
    assert exc.value.field == field


def test_dispatch_through_lead_scenario():
    from toolbox.scenario import simulate_any

    out = simulate_any({**TRANS, "simulation": {"t_final": 500.0}})
    assert out["kind"] == "formation"


OF_SYNC = {
    "kind": "synchronization",
    "controller": {"law": "pd+"},
    "leader": {"q": [-0.3772, -0.4329, 0.6645, 0.4783], "normalize": True, "w": [0.1, -0.3, 0.2]},
    "follower": {"q": [0.5, 0.5, 0.5, 0.5], "w": [0.2, -0.3, 0.1], "feedback": "output", "lp": 40.0, "ld": 25.0},
    "simulation": {"t_final": 100.0},
}


def test_output_feedback_synchronization_through_simulate_any():
    """[follower] feedback = "output" (future work 9.2.2): no gyros; J_q measured 9.839 (state feedback 9.675)."""
    from toolbox.scenario import simulate_any

    out = simulate_any(OF_SYNC)
    json.dumps(out)
    assert out["kind"] == "synchronization" and out["feedback"] == "output" and out["leader_feedback"] == "output"
    assert out["J_q"] == pytest.approx(9.839, rel=2e-3)
    assert out["final_sync_attitude_error"] < 1e-4 and out["final_follower_estimation_error"] < 1e-5
    noisy = simulate_any({**OF_SYNC, "noise": {"sigma_q": 0.05, "sigma_w": 0.0, "seed": 1},
                          "simulation": {"t_final": 40.0}})
    assert noisy["solver"] == "RK4" and noisy["final_sync_attitude_error"] < 0.05


@pytest.mark.parametrize("mutate,field", [
    (lambda d: d["controller"].update(law="sliding"), "controller.law"),
    (lambda d: d["leader"].update(feedback="gyro"), "leader.feedback"),
    (lambda d: d["follower"].update(ld=-1.0), "follower.ld"),
    (lambda d: d["follower"].update(rotate_coupling=False), "follower.rotate_coupling"),
    (lambda d: d["follower"].update(feedback="gyro", lp=None) or d["follower"].pop("lp") or d["follower"].pop("ld"),
     "follower.feedback"),
])
def test_output_feedback_bad_input(mutate, field):
    import copy

    d = copy.deepcopy(OF_SYNC)
    if field == "controller.law":
        d["follower"] = {"feedback": "output"}
    mutate(d)
    with pytest.raises(ToolboxInputError) as exc:
        simulate_synchronization(d)
    assert exc.value.field == field


def test_lp_needs_output_feedback():
    d = {**SYNC, "follower": {**SYNC["follower"], "lp": 40.0}}
    with pytest.raises(ToolboxInputError) as exc:
        simulate_synchronization(d)
    assert exc.value.field == "follower.lp"


def test_formation_rotation_with_noise():
    d = {"kind": "formation", "mode": "rotation",
         "leader": {"q": [0.5, 0.5, 0.5, 0.5], "w": [0.8, -0.2, 0.05]},
         "follower": {"q": [-0.866, 0.5, 0.0, 0.0], "normalize": True, "w": [0.8, -0.2, 1.0]},
         "reference": {"type": "chapter6"}, "relative_reference": {"type": "chapter6"},
         "noise": {"enabled": True, "seed": 2}, "simulation": {"t_final": 20.0}}
    out = simulate_formation(d)
    json.dumps(out)
    assert out["noise"] and out["solver"] == "RK4" and out["jumps_leader"] >= 1
    d["simulation"]["solver"] = "RK45"
    with pytest.raises(ToolboxInputError) as exc:
        simulate_formation(d)
    assert exc.value.field == "simulation.solver"
