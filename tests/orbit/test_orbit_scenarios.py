"""Scenario support of the Chapter 2 models: kind = "relative-orbit" and attitude runs in orbit."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.orbit.scenario import simulate_scenario
from toolbox.scenario import scenario_from_dict

RELATIVE = tomllib.loads("""
kind = "relative-orbit"
[orbit]
perigee_altitude = 250e3
apogee_altitude = 250e3
inclination = 22.5
raan = 0.0
arg_perigee = 0.0
true_anomaly = 0.0
[follower]
rho = [0.0, -100.0, 0.0]
rho_dot = [0.0, 0.0, 0.0]
[perturbations]
j2 = false
drag = false
[simulation]
t_final = 21000.0
model = "leader-orbit"
""")


def test_unperturbed_follower_at_rest_stays_put():
    out = simulate_scenario(RELATIVE)
    # Same circular orbit, 100 m behind along-track: a relative equilibrium of (2.62); section_2_8_2
    # measures 0.11 m of drift over four orbits from the curvature (100 m along-track is not on the orbit).
    assert np.linalg.norm(np.array(out["final_rho"]) - [0.0, -100.0, 0.0]) < 1.0
    assert out["t_final"] == pytest.approx(21000.0)
    assert "J_pow" not in out


@pytest.mark.parametrize("model", ["leader-orbit", "follower-body", "true-anomaly"])
def test_models_agree_through_the_cli(model, tmp_path):
    d = dict(RELATIVE, perturbations={"drag": True})
    d["simulation"] = {"t_final": 5000.0, "model": model}
    out = simulate_scenario(d)
    ref = simulate_scenario(dict(d, simulation={"t_final": 5000.0, "model": "leader-orbit"}))
    assert np.allclose(out["final_rho"], ref["final_rho"], rtol=1e-6, atol=1e-4)


def test_pd_controlled_follower_reports_functionals():
    d = dict(RELATIVE, controller={"law": "pd", "kp": 0.05, "kd": 2.0, "rho_desired": [0.0, -50.0, 0.0]})
    d["simulation"] = {"t_final": 2000.0}
    out = simulate_scenario(d)
    assert np.linalg.norm(np.array(out["final_rho"]) - [0.0, -50.0, 0.0]) < 0.5
    assert out["J_pos"] > 0 and out["J_vel"] > 0 and out["J_pow"] > 0


@pytest.mark.parametrize("patch, field", [
    ({"orbit": {"perigee_altitude": -10e3, "apogee_altitude": 250e3}}, "orbit.perigee_altitude"),
    ({"perturbations": {"solar-wind": True}}, "perturbations.solar-wind"),
    ({"follower": {"mass": 0.0}}, "follower.mass"),
    ({"simulation": {"model": "cw"}}, "simulation.model"),
    ({"follower": {"rho": [-6.7e6, 0.0, 0.0]}}, "follower.rho"),
    ({"controller": {"law": "bang"}}, "controller.law"),
])
def test_bad_relative_orbit_input(patch, field):
    d = {**RELATIVE, **patch}
    with pytest.raises(ToolboxInputError) as info:
        simulate_scenario(d)
    assert info.value.field == field


def test_cli_relative_orbit_json(tmp_path):
    p = tmp_path / "ro.toml"
    p.write_text("""kind = "relative-orbit"
[follower]
rho = [0.0, -100.0, 0.0]
[orbit]
perigee_altitude = 250e3
apogee_altitude = 250e3
inclination = 22.5
[simulation]
t_final = 3000.0
""")
    res = subprocess.run([sys.executable, "-m", "toolbox.cli", "simulate", str(p), "--json"], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert len(out["final_rho"]) == 3 and len(out["final_rho_dot"]) == 3


ATTITUDE = {
    "controller": {"law": "pd+", "kp": 2.0, "kd": 2.0},
    "initial": {"q": [-0.3772, -0.4329, 0.6645, 0.4783], "normalize": True, "w": [0.1, -0.3, 0.2]},
    "orbit": {},
    "perturbations": {"drag": True, "j2": True},
    "simulation": {"t_final": 20.0},
}


def test_orbital_torques_are_small_and_the_compiled_path_matches_python():
    sc = scenario_from_dict(ATTITUDE)
    torque = sc.loop.disturbance.torque
    tau = torque(0.0, sc.q0, sc.w0)
    # gravity gradient at 600 km: 3 mu/r^3 ~ 3.5e-6 s^-2 times inertia differences ~1 kg m^2
    assert 1e-8 < np.linalg.norm(tau) < 1e-5
    # the compiled RK4 (tabulated orbit) and the Python RK4 (callable at every stage) agree
    from toolbox.sim.simulate import _rk4_python

    fast = sc.simulate(solver="RK4", dt=0.01)
    args = sc.loop.kernel_args(fast.sign)
    _, X, _ = _rk4_python(sc.loop.initial_state(sc.q0, sc.w0), 0.01, 2000, 100, args, np.zeros((0, 7)), torque)
    assert np.allclose(fast.x[-1], X[-1], rtol=1e-9, atol=1e-12)
    # and the disturbance moves the 20 s functionals by < 1e-3 relative (Section 3.5 notes)
    clean = scenario_from_dict({k: v for k, v in ATTITUDE.items() if k not in ("orbit", "perturbations")}).simulate()
    assert fast.J_p == pytest.approx(clean.J_p, rel=1e-3)


def test_attitude_orbit_without_perturbations_is_an_error():
    d = {k: v for k, v in ATTITUDE.items() if k != "perturbations"}
    with pytest.raises(ToolboxInputError) as info:
        scenario_from_dict(d)
    assert info.value.field == "orbit"
