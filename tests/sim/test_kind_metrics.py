"""The design metrics of the leader-follower kinds: what the summaries report is what the samples say.

Synchronization (6.6) and the hybrid formation attitude law (6.13)-(6.15) report the follower's peak
torque and the settling time of its synchronization error; reconfiguration (8.6)-(8.7) the followers'
peak force and the time after which every follower stays within ``settle_m`` of its slot.
"""

import copy
import math

import numpy as np
import pytest

from toolbox.formation.scenario import formation_run, synchronization_run
from toolbox.guidance.reconfiguration import simulate_reconfiguration
from toolbox.guidance.reconfiguration_scenario import case_from_dict, simulate_scenario
from toolbox.scenario import parse_toml

EX = "examples/"


def _check_settling(t, angle_deg, ts, settle):
    """settling_time semantics: inside the threshold from ts on; outside at the sample before."""
    k = int(np.searchsorted(t, ts - 1e-12))
    assert np.all(angle_deg[k:] <= settle + 1e-9)
    assert k == 0 or angle_deg[k - 1] > settle


def test_synchronization_metrics_match_the_samples():
    raw = parse_toml(EX + "synchronization.toml")
    raw["simulation"] = {"t_final": 60.0, "settle_deg": 2.0}
    tr, out = synchronization_run(raw)
    tl, tf = tr.torques()
    qe, _ = tr.sync_error()
    assert out["peak_torque"] == pytest.approx(np.max(np.linalg.norm(tf, axis=1)), rel=1e-14)
    assert out["peak_torque_axis"] == pytest.approx(np.max(np.abs(tf)), rel=1e-14)
    assert out["peak_torque_leader"] == pytest.approx(np.max(np.linalg.norm(tl, axis=1)), rel=1e-14)
    assert out["peak_torque"] / math.sqrt(3) <= out["peak_torque_axis"] <= out["peak_torque"]
    assert out["settle_deg"] == 2.0
    angle = np.degrees(2 * np.arccos(np.clip(np.abs(qe[:, 0]), 0, 1)))
    assert math.isfinite(out["settling_time"]) and 0 < out["settling_time"] < 60.0
    _check_settling(tr.t, angle, out["settling_time"], 2.0)


def test_synchronization_settle_deg_is_validated():
    from toolbox.errors import ToolboxInputError

    raw = parse_toml(EX + "synchronization.toml")
    raw["simulation"] = {"t_final": 1.0, "settle_deg": 200.0}
    with pytest.raises(ToolboxInputError, match="settle_deg"):
        synchronization_run(raw)


def test_formation_rotation_metrics_match_the_samples():
    raw = parse_toml(EX + "formation_rotation.toml")
    raw["simulation"] = {**raw.get("simulation", {}), "settle_deg": 5.0}
    runs, out = formation_run(raw)
    run = runs["rotation"]
    tf = np.array([run.system.torques(t, x)[1] for t, x in zip(run.t, run.x)])
    assert out["peak_torque"] == pytest.approx(np.max(np.linalg.norm(tf, axis=1)), rel=1e-14)
    qtf = run.errors()[2]
    angle = np.degrees(2 * np.arccos(np.clip(np.abs(qtf[:, 0]), 0, 1)))
    ts = out["settling_time"]
    if math.isinf(ts):
        assert angle[-1] > 5.0
    else:
        _check_settling(run.t, angle, ts, 5.0)


def test_reconfiguration_metrics_match_the_samples():
    raw = parse_toml(EX + "reconfiguration_static.toml")
    raw = copy.deepcopy(raw)
    raw["simulation"] = {"t_final": 60.0, "dt": 0.01, "settle_m": 2.0}
    out = simulate_scenario(raw)
    res = simulate_reconfiguration(case_from_dict(raw))
    F = res.force.reshape(-1, 3)
    assert out["peak_force"] == pytest.approx(np.max(np.linalg.norm(F, axis=1)), rel=1e-14)
    assert out["peak_force_axis"] == pytest.approx(np.max(np.abs(F)), rel=1e-14)
    slots = np.array([f["rho_desired"] for f in raw["followers"]])
    worst = np.max(np.linalg.norm(res.rho - slots[None], axis=2), axis=1)
    ts = out["settling_time"]
    if math.isinf(ts):
        assert worst[-1] > 2.0
    else:
        _check_settling(res.t, worst, ts, 2.0)
    assert out["settle_m"] == 2.0
