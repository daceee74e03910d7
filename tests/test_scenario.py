"""Scenario files: the documented format, explicit normalisation, errors naming fields."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.scenario import DEFAULT_SCENARIO, scenario_from_dict


def test_default_scenario_reproduces_table_3_2_noise_free():
    sc = scenario_from_dict(DEFAULT_SCENARIO)
    tr = sc.simulate()
    # docs/findings.md: noise-free static PD+ (kp = kw = 2, negative equilibrium) gives
    # Jp = 2.385, Jq = 4.296, Jw = 0.768 (thesis, with noise and disturbances: 2.409 / 4.202 / 0.767).
    assert tr.sign == -1
    assert tr.J_p == pytest.approx(2.385, abs=1e-3)
    assert tr.J_q == pytest.approx(4.296, abs=1e-3)
    assert tr.J_w == pytest.approx(0.768, abs=1e-3)


def test_normalise_only_on_request():
    d = copy.deepcopy(DEFAULT_SCENARIO)
    d["initial"].pop("normalize")
    with pytest.raises(ToolboxInputError, match="initial.q"):
        scenario_from_dict(d)
    d["initial"]["normalize"] = True
    q0 = scenario_from_dict(d).q0
    assert np.linalg.norm(q0) == pytest.approx(1.0, abs=1e-15)


def test_euler_initial_state_and_nonlinear_law():
    d = {
        "controller": {"law": "pd+nonlinear", "kp": 0.7, "kd": 2.3, "alpha": {"kind": "cosh", "k": 1.0},
                       "nu": {"kind": "1-tanh", "k": 1.0}},
        "initial": {"euler": [30.0, -130.0, 150.0], "w": [-0.01, 0.04, 0.02]},
        "simulation": {"t_final": 5.0},
    }
    sc = scenario_from_dict(d)
    # Table 5.2 sim 3 quaternion (docs/findings.md), 4 decimals
    assert np.allclose(sc.q0, [-0.1209, 0.8739, -0.1209, 0.4550], atol=1e-4)
    assert sc.loop.controller.gains.alpha.kind == "cosh"


@pytest.mark.parametrize(
    "patch, field",
    [
        ({"controller": {"law": "pd+nonlinear", "alpha": {"kind": "sqrt"}}}, "controller.alpha.kind"),
        ({"controller": {"law": "pd+nonlinear", "nu": {"kind": "exp", "k": -1}}}, "controller.nu.k"),
        ({"reference": {"type": "spiral"}}, "reference.type"),
        ({"noise": {"sigma_q": -0.1}}, "noise.sigma_q"),
        ({"noise": {"distribution": "gauss"}}, "noise.distribution"),
        ({"noise": {"seed": 1}, "simulation": {"solver": "RK45"}}, "simulation.solver"),
        ({"simulation": {"solver": "RK4", "dt": 0.007}}, "simulation.dt"),
        ({"kind": "molecular"}, "kind"),
        ({"spacecraft": {"mass": 0.0}}, "spacecraft.mass"),
        ({"disturbance": {"constant": [0, 0]}}, "disturbance.constant"),
        ({"controller": {"torque_limit": 0.0}}, "controller.torque_limit"),
    ],
)
def test_bad_fields_are_named(patch, field):
    d = copy.deepcopy(DEFAULT_SCENARIO)
    for k, v in patch.items():
        d[k] = v if k == "kind" else {**d.get(k, {}), **v} if k != "controller" else v
    with pytest.raises(ToolboxInputError) as info:
        scenario_from_dict(d)
    assert info.value.field == field, str(info.value)


def test_box_noise_from_a_scenario():
    d = copy.deepcopy(DEFAULT_SCENARIO)
    d["noise"] = {"seed": 3, "distribution": "box"}
    d["simulation"] = {"t_final": 1.0, "solver": "RK4", "dt": 0.01}
    sc = scenario_from_dict(d)
    assert sc.loop.noise.distribution == "box" and sc.loop.noise.seed == 3
