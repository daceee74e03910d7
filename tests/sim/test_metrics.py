"""Design metrics (toolbox.sim.metrics): peak torque and settling time, with their semantics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from toolbox.errors import ToolboxInputError
from toolbox.sim.metrics import attitude_metrics, settling_time, translational_metrics


def test_settling_time_semantics():
    t = np.arange(6.0)
    assert settling_time(t, [True, True, False, True, False, False]) == 4.0  # after the last excursion
    assert settling_time(t, [False] * 6) == 0.0  # never outside
    assert settling_time(t, [False] * 5 + [True]) == math.inf  # outside at t_final


@settings(max_examples=60, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=40))
def test_settling_time_is_the_first_time_after_which_the_error_stays_inside(flags):
    t = np.cumsum(np.ones(len(flags)))
    ts = settling_time(t, flags)
    if flags[-1]:
        assert ts == math.inf
    else:
        k = int(np.searchsorted(t, ts))
        assert not any(flags[k:]) and (k == 0 or flags[k - 1])


def test_attitude_metrics_values():
    t = np.array([0.0, 1.0, 2.0])
    ang = np.radians([10.0, 1.5, 0.5])  # principal angles
    eta = np.cos(ang / 2)
    tau = np.array([[0.3, -0.4, 0.0], [0.0, 0.0, -0.45], [0.1, 0.0, 0.0]])
    m = attitude_metrics(t, -eta, tau, settle_deg=1.0)  # |eta|: q and -q are the same attitude
    assert m["peak_torque"] == pytest.approx(0.5, rel=1e-15)
    assert m["peak_torque_axis"] == pytest.approx(0.45, rel=1e-15)
    assert m["settling_time"] == 2.0
    assert attitude_metrics(t, eta, tau, settle_deg=2.0)["settling_time"] == 1.0


def test_translational_metrics_values():
    t = np.array([0.0, 1.0, 2.0])
    e = np.array([[3.0, 4.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.01]])
    f = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    m = translational_metrics(t, e, f, settle_m=0.1)
    assert (m["peak_force"], m["peak_force_axis"], m["settling_time"]) == (3.0, 2.0, 1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, 180.0, math.nan, "1"])
def test_settle_deg_is_validated(bad):
    with pytest.raises(ToolboxInputError, match="settle_deg"):
        attitude_metrics([0.0], [1.0], np.zeros((1, 3)), settle_deg=bad)


def test_simulate_reports_the_metrics_of_its_trajectory():
    from toolbox.scenario import scenario_from_dict, simulate_any

    d = {"controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "torque_limit": 0.5},
         "initial": {"q": [0.0, 1.0, 0.0, 0.0], "w": [0.0, 0.0, 0.0]},
         "simulation": {"t_final": 40.0, "solver": "RK4", "dt": 0.05, "settle_deg": 2.0}}
    s = simulate_any(d)
    tr = scenario_from_dict(d).simulate()
    ang = 2 * np.degrees(np.arccos(np.minimum(1.0, np.abs(tr.q_err[:, 0]))))
    k = int(np.flatnonzero(ang > 2.0)[-1])
    assert s["settling_time"] == pytest.approx(tr.t[k + 1], abs=1e-12)
    assert s["peak_torque_axis"] == pytest.approx(0.5, rel=1e-12)  # saturated at the limit
    assert s["peak_torque"] == pytest.approx(np.max(np.linalg.norm(tr.tau, axis=1)), rel=1e-15)


def test_formation_translation_reports_force_metrics_and_settling_in_metres():
    import copy
    import tomllib
    from pathlib import Path

    from toolbox.formation.scenario import formation_run
    from toolbox.scenario import simulate_any

    raw = tomllib.loads((Path(__file__).resolve().parents[2] / "examples" / "formation_translation.toml").read_text())
    raw.setdefault("simulation", {})["settle_m"] = 50.0
    s = simulate_any(copy.deepcopy(raw))
    assert s["settle_m"] == 50.0
    assert s["peak_force_axis"] <= s["peak_force"] <= math.sqrt(3) * s["peak_force_axis"] + 1e-12
    runs, _ = formation_run(copy.deepcopy(raw))
    tr = runs["translation"]
    e = np.linalg.norm(tr.p_err, axis=1)
    assert s["peak_force"] == pytest.approx(float(np.max(np.linalg.norm(tr.force, axis=1))), rel=1e-12)
    if e[-1] > 50.0:
        assert s["settling_time"] == math.inf
    else:
        k = np.flatnonzero(e > 50.0)
        assert s["settling_time"] == (tr.t[k[-1] + 1] if len(k) else tr.t[0])
