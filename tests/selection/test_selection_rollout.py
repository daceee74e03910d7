"""The rollout rule, the select_equilibrium interface, scenario selectors and `toolbox select`."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from toolbox.attitude.quaternion import from_euler
from toolbox.errors import ToolboxInputError
from toolbox.scenario import scenario_from_dict
from toolbox.selection import METHODS, select_equilibrium

# Table 5.2 (docs/findings.md): the cheaper equilibrium is -1, +1, +1 for sims 1-3.
CASES = [
    (from_euler(180, 0, 0, degrees=True), (0.01, 0.0, 0.0), -1, (0.3357, 0.2922)),
    (from_euler(0, 90, 0, degrees=True), (0.01, 0.0, 0.0), 1, (0.1402, 0.2205)),
    (from_euler(30, -130, 150, degrees=True), (-0.01, 0.04, 0.02), 1, (0.3014, 0.3109)),
]


@pytest.mark.parametrize("q0, w0, cheaper, P", CASES)
def test_rollout_picks_the_cheaper_equilibrium(q0, w0, cheaper, P):
    res = select_equilibrium(q0, w0, method="rollout")
    assert res.choice == cheaper
    assert res.evidence["P_plus"] == pytest.approx(P[0], abs=2e-4)
    assert res.evidence["P_minus"] == pytest.approx(P[1], abs=2e-4)


@pytest.mark.parametrize("method", METHODS)
def test_every_method_returns_a_sign(method):
    res = select_equilibrium(CASES[0][0], CASES[0][1], method=method)
    assert res.choice in (1, -1)


def test_bad_inputs():
    with pytest.raises(ToolboxInputError, match="q0"):
        select_equilibrium([1.0, 0.1, 0.0, 0.0], [0, 0, 0])
    with pytest.raises(ToolboxInputError, match="method"):
        select_equilibrium([1.0, 0.0, 0.0, 0.0], [0, 0, 0], method="coin-flip")


@pytest.mark.parametrize("method, expected", [("rollout", -1), ("optimal", -1), ("statistical", -1), ("shortest", 1)])
def test_scenario_selectors(method, expected):
    sc = scenario_from_dict({"controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "equilibrium": method},
                             "initial": {"q": [0.0, 1.0, 0.0, 0.0], "w": [0.01, 0.0, 0.0]}})
    assert sc.simulate().sign == expected


def test_cli_select_json():
    res = subprocess.run([sys.executable, "-m", "toolbox.cli", "select", "--q0", "0,1,0,0", "--w0", "0.01,0,0",
                          "--method", "rollout", "--json"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["method"] == "rollout" and out["choice"] == -1
    assert out["P_plus"] > out["P_minus"]
    bad = subprocess.run([sys.executable, "-m", "toolbox.cli", "select", "--q0", "0,1.2,0,0", "--w0", "0,0,0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "q0" in bad.stderr
