"""``tune`` on the Chapter 6 and Chapter 8 gains: every answer point re-checked and re-simulated.

The kinds keep their gains in several sections (``"follower.kp"``, ``"controller.K_p"``); each
point is one run of the scenario, scored on the metrics of its summary (toolbox.tune.kinds).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from toolbox.cli import main
from toolbox.conditions.api import check_from_scenario
from toolbox.errors import ToolboxInputError
from toolbox.scenario import parse_toml, simulate_any
from toolbox.tune import tune
from toolbox.tune.kinds import kind_tuning, with_gains

EX = "examples/"


def _sync():
    raw = parse_toml(EX + "synchronization.toml")
    raw["simulation"] = {"t_final": 20.0, "settle_deg": 5.0}
    raw["tune"] = {"vary": {"follower.kp": [0.3, 3.0], "follower.kd": [0.3, 3.0]}, "grid": 3,
                   "objectives": ["J_p", "settling_time"], "peak_torque": 1.5}
    return raw


def _recheck(raw, res):
    """Every Pareto point: the kind's check holds there, and a fresh run gives the row's metrics."""
    assert res.pareto
    kt = kind_tuning(raw)
    base = {k: v for k, v in raw.items() if k != "tune"}
    for row in res.pareto:
        d = with_gains(base, list(row["gains"]), list(row["gains"].values()))
        v = check_from_scenario(d)
        assert v.passed and v.theorem == res.theorem
        vals = kt.values(simulate_any(d))
        for m, x in vals.items():
            assert row[m] == pytest.approx(x, rel=1e-12) or (math.isinf(x) and math.isinf(row[m]))
        for k, lim in res.spec.constraints.items():
            assert (vals[k] >= lim) if k in res.spec.lower else (vals[k] <= lim)


def test_synchronization_front_is_rechecked_and_resimulated():
    raw = _sync()
    res = tune(raw, progress=False)
    assert res.theorem == "6.1" and len(res.points) == 9
    assert res.feasible.all()  # Theorem 6.1 holds for all positive gains
    _recheck(raw, res)
    # the constraint acts: points with a larger follower peak torque are not candidates
    over = np.nan_to_num(res.metrics["peak_torque"], nan=math.inf) > 1.5
    assert not np.any(res.candidates & over)


def test_formation_translation_front_is_rechecked():
    raw = parse_toml(EX + "formation_translation.toml")
    raw["simulation"] = {**raw["simulation"], "t_final": 200.0, "settle_m": 50.0}
    raw["tune"] = {"vary": {"controller.K_p": [0.05, 0.5], "controller.K_d": [1.0, 8.0]}, "grid": 3,
                   "objectives": ["J_pow", "settling_time"]}
    res = tune(raw, progress=False)
    assert res.theorem == "6.4"
    _recheck(raw, res)


def test_reconfiguration_min_distance_is_a_lower_limit():
    raw = parse_toml(EX + "reconfiguration_static.toml")
    raw["simulation"] = {"t_final": 30.0, "dt": 0.01}
    raw["tune"] = {"vary": {"controller.K_d": [0.5, 2.0], "avoidance.lambda_o": [0.5, 6.0]}, "grid": 2,
                   "objectives": ["J_pow"], "min_distance": 8.0}
    res = tune(raw, progress=False)
    assert res.theorem == "8"
    ran = ~np.isnan(res.metrics["min_distance"])
    assert ran.any() and not ran.all()  # lambda_o = 0.5 fails (8.60), lambda_o = 6 holds it
    np.testing.assert_array_equal(res.meets[ran], res.metrics["min_distance"][ran] >= 8.0)
    assert res.to_json_dict()["lower_limits"] == ["min_distance"]
    if res.pareto:
        _recheck(raw, res)


@pytest.mark.parametrize("change, field", [
    (lambda t: t.update(vary={"kp": [0.1, 1.0]}), "tune.vary.kp"),  # the kinds name their gains section.key
    (lambda t: t.update(runs=4), "tune.runs"),
    (lambda t: t.update(objectives=["J_pos"]), "tune.objectives[0]"),  # a translational metric, not the follower's
    (lambda t: t.update(peak_force=1.0), "tune.peak_force"),
])
def test_kind_tune_section_errors_name_the_field(change, field):
    raw = _sync()
    change(raw["tune"])
    with pytest.raises(ToolboxInputError) as e:
        tune(raw, progress=False)
    assert e.value.field == field


def test_kinds_without_gains_to_tune_are_refused():
    raw = parse_toml(EX + "pointing_nadir.toml")
    raw["tune"] = {"vary": {"controller.kp": [0.1, 1.0]}}
    with pytest.raises(ToolboxInputError) as e:
        tune(raw, progress=False)
    assert e.value.field == "kind"


def test_tune_cli_on_a_synchronization_file(tmp_path):
    f = tmp_path / "sync.toml"
    f.write_text(open(EX + "synchronization.toml").read().replace("t_final = 100.0", "t_final = 20.0")
                 + '\n[tune]\nvary = { "follower.kp" = [0.3, 3.0], "follower.kd" = [0.3, 3.0] }\ngrid = 2\n'
                   'objectives = ["J_p"]\n')
    r = CliRunner().invoke(main, ["tune", str(f), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["theorem"] == "6.1" and out["kind"] == "synchronization" and out["points"] == 4
    assert out["best"]["gains"].keys() == {"follower.kp", "follower.kd"}
    r = CliRunner().invoke(main, ["tune", str(f), "--out", str(tmp_path / "fig")])
    assert r.exit_code == 0, r.output
    assert r.output.startswith("Theorem 6.1, synchronization, pd+: 4 gain points")
    for name in ("feasibility_map.png", "pareto_front.png", "tune.json"):
        assert (tmp_path / "fig" / name).stat().st_size > 0
    r = CliRunner().invoke(main, ["simulate", str(f), "--json"])  # the same file runs through simulate
    assert r.exit_code == 0, r.output


@pytest.mark.parametrize("example, bad", [
    ("synchronization.toml", {"vary": {"follower.kp": [1.0, 0.5]}}),  # low above high
    ("reconfiguration_static.toml", {"vary": {"controller.K_p": [0.1, 1.0]}, "objectives": ["J_p"]}),
    ("formation_translation.toml", {"vary": {"controller.kp": [0.1, 1.0]}}),  # the law's key is K_p
])
def test_every_command_rejects_a_bad_tune_section(example, bad):
    """simulate (and check, campaign, report: they read the file the same way) rejects the [tune]
    mistakes tune would, naming the field."""
    raw = parse_toml(EX + example)
    raw["tune"] = bad
    with pytest.raises(ToolboxInputError) as e:
        simulate_any(raw)
    assert e.value.field.startswith("tune.")
