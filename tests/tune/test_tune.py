"""Certified gain tuning: every Pareto point is re-checked by `check` and re-simulated."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings, strategies as st

from toolbox.cli import main
from toolbox.conditions import check_from_scenario
from toolbox.errors import ToolboxInputError
from toolbox.scenario import simulate_any
from toolbox.tune import pareto_mask, tune, tune_section

#: a 10 degree slew with the hybrid controller-observer (no batched kernel: single-run path)
HOF = {
    "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
    "controller": {"law": "hybrid-output-feedback", "lam": 0.01},
    "initial": {"q": [0.9961946980917455, 0.08715574274765817, 0.0, 0.0], "w": [0.0, 0.0, 0.0]},
    "simulation": {"t_final": 20.0, "solver": "RK4", "dt": 0.01},
    "tune": {"vary": {"kp": [10.0, 300.0], "lp": [10.0, 300.0]}, "grid": 5,
             "objectives": ["J_p", "settling_time"], "settling_time": 15.0},
}


def _point(raw, gains):
    d = copy.deepcopy(raw)
    d.pop("tune")
    d["controller"].update(gains)
    return d


def test_hybrid_output_feedback_finds_certified_gains_and_each_is_rechecked():
    res = tune(copy.deepcopy(HOF), progress=False)
    assert res.theorem == "4.3" and res.pareto, res.message
    for row in res.pareto:
        d = _point(HOF, row["gains"])
        v = check_from_scenario(d)
        assert v.feasible and v.covers_scenario and v.passed
        s = simulate_any(d)  # the scenario's own solver: RK4 at dt, as tune
        assert s["settling_time"] <= 15.0
        assert s["J_p"] == pytest.approx(row["J_p"], rel=1e-12)
        assert s["settling_time"] == row["settling_time"]
    # the best point has the smallest first objective on the front
    assert res.best["J_p"] == min(r["J_p"] for r in res.pareto)


def test_a_box_without_certified_points_says_so_and_exits_1(tmp_path):
    raw = copy.deepcopy(HOF)
    raw["tune"]["vary"] = {"kp": [0.1, 5.0], "lp": [0.1, 5.0]}  # far below kp* = 41.4 and lp* = 74 (B.223)-(B.224)
    res = tune(copy.deepcopy(raw), progress=False)
    assert res.pareto == [] and res.best is None
    assert "no gain point in the box satisfies the conditions of Theorem 4.3" in res.message
    import tomllib  # noqa: F401  (the file below is TOML)

    p = tmp_path / "t.toml"
    p.write_text(_toml(raw))
    out = CliRunner().invoke(main, ["tune", str(p), "--json"])
    assert out.exit_code == 1
    assert json.loads(out.stdout)["pareto"] == []


def _toml(d):
    lines = []
    for sec, t in d.items():
        lines.append(f"[{sec}]")
        for k, v in t.items():
            lines.append(f"{k} = {_val(v)}")
    return "\n".join(lines) + "\n"


def _val(v):
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_val(x)}" for k, x in v.items()) + " }"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return repr(v)


@pytest.mark.parametrize("change, field", [
    (lambda t: t.update(foo=1), "tune.foo"),
    (lambda t: t["vary"].update(kq=[1.0, 2.0]), "tune.vary.kq"),
    (lambda t: t["vary"].update(kp=[2.0, 1.0]), "tune.vary.kp"),
    (lambda t: t["vary"].update(kp=["1", 2.0]), "tune.vary.kp[0]"),
    (lambda t: t.update(objectives=["J_x"]), "tune.objectives[0]"),
    (lambda t: t.update(objectives="J_p"), "tune.objectives"),
    (lambda t: t.update(grid=1), "tune.grid"),
    (lambda t: t.update(peak_torque=-1.0), "tune.peak_torque"),
    (lambda t: t.update(certify="loose"), "tune.certify"),
])
def test_tune_section_errors_name_the_field(change, field):
    raw = copy.deepcopy(HOF)
    change(raw["tune"])
    with pytest.raises(ToolboxInputError) as e:
        tune_section(raw, ("kp", "kd", "lp", "ld", "sigma", "delta", "lam"))
    assert e.value.field == field


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=30))
def test_pareto_front_is_non_dominated_and_dominates_the_rest(rows):
    F = np.array(rows, dtype=float)
    front = pareto_mask(F)
    for i in front:
        assert not np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
    for k in range(len(F)):
        if k not in front:
            assert any(np.all(F[i] <= F[k]) for i in front)


EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "tune_pd_plus.toml"


def test_pd_plus_example_front_is_rechecked_and_resimulated_over_the_campaign():
    """Batched path (per-run gains): each Pareto point re-run as a campaign on the same draws."""
    import tomllib

    from toolbox.batch import CampaignSpec, run_campaign

    raw = tomllib.loads(EXAMPLE.read_text())
    # grid 12: coarser grids hold no point that both settles within 40 s and keeps the torque
    # bound over the sublevel set of V below 0.5 N m (tune says so: see the next test)
    res = tune(copy.deepcopy(raw), grid=12, progress=False)
    assert res.theorem == "C3.1" and res.pareto, res.message
    assert res.runs == raw["tune"]["runs"]
    for row in res.pareto:
        d = _point(raw, row["gains"])
        d["campaign"]["runs"] = raw["tune"]["runs"]
        camp = run_campaign(CampaignSpec.from_dict(copy.deepcopy(d)), progress=False)
        a = camp["base"]
        assert float(np.max(a["peak_torque_axis"])) <= raw["tune"]["peak_torque_axis"]
        assert float(np.max(a["settling_time"])) <= raw["tune"]["settling_time"]
        assert float(np.mean(a["J_p"])) == pytest.approx(row["J_p"], rel=1e-12)
        assert float(np.max(a["settling_time"])) == row["settling_time"]
        v = check_from_scenario(d)
        assert v.feasible and v.passed, v.coverage.reasons


def test_a_coarse_grid_says_saturation_is_what_empties_it():
    import tomllib

    res = tune(tomllib.loads(EXAMPLE.read_text()), grid=6, progress=False)
    assert res.pareto == [] and ("lets saturation act" in res.message or "saturates" in res.message)
    assert res.candidates.any()  # conditions, coverage and constraints hold somewhere: the torque bound decides


def test_tune_cli_writes_the_figures(tmp_path):
    out = CliRunner().invoke(main, ["tune", str(EXAMPLE), "--grid", "4", "--out", str(tmp_path / "t"), "--json"])
    assert out.exit_code in (0, 1), out.output
    d = json.loads(out.stdout)
    for name in ("feasibility_map.png", "pareto_front.png", "tune.json"):
        p = tmp_path / "t" / name
        assert p.exists() and p.stat().st_size > 0
    assert (tmp_path / "t" / "feasibility_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(d) >= {"theorem", "evaluated", "feasible_points", "wall_s", "pareto", "best"}
    assert out.exit_code == (0 if d["pareto"] else 1)
