"""Hybrid and output-feedback laws through scenario files and `toolbox simulate --json`."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.scenario import scenario_from_dict, simulate_any

V = np.array([3.0, -4.0, 5.0]) / np.linalg.norm([3.0, -4.0, 5.0])  # Section 4.4.1


def _scenario(law, gains, w0, t_final=20.0, **extra):
    return {"controller": {"law": law, **gains}, "initial": {"q": [1.0, 0.0, 0.0, 0.0], "w": list(w0)},
            "simulation": {"t_final": t_final}, **extra}


def test_section_4_4_1_no_jump_at_1_5v_and_switch_at_3_5v():
    gains = {"kq": 1.0, "kw": 2.0, "gamma": 1.0, "sigma": 0.1}
    slow = simulate_any(_scenario("hybrid-sliding", gains, 1.5 * V))
    fast = simulate_any(_scenario("hybrid-sliding", gains, 3.5 * V))
    assert slow["jumps"] == 0 and slow["h"] == 1 and slow["jump_times"] == []
    assert fast["jumps"] >= 1 and fast["h"] == -1
    assert fast["final_q"][0] == pytest.approx(-1.0, abs=1e-4)  # settles at the negative equilibrium
    assert all(0.0 < t < 20.0 for t in fast["jump_times"])


@pytest.mark.parametrize("law, gains", [
    ("hybrid-pd+", {"kp": 1.0, "kd": 2.0, "sigma": 0.1}),
    ("supervisor", {}),
    ("output-feedback", {}),
    ("output-feedback-exp", {}),
    ("hybrid-output-feedback", {}),
])
def test_every_hybrid_law_runs_from_a_scenario(law, gains):
    out = simulate_any(_scenario(law, gains, 0.1 * V, t_final=10.0))
    for key in ("J_q", "J_w", "J_p", "jumps", "jump_times", "h", "final_q", "final_w", "t_final"):
        assert key in out
    assert out["jumps"] == len(out["jump_times"])
    assert abs(np.linalg.norm(out["final_q"]) - 1.0) < 1e-6


def test_noisy_hybrid_scenario_is_seeded():
    d = _scenario("hybrid-sliding", {"sigma": 0.1}, 0.05 * V, t_final=5.0, noise={"seed": 4})
    a, b = simulate_any(d), simulate_any(d)
    assert a["J_p"] == b["J_p"] and a["solver"]["solver"] == "RK4"


@pytest.mark.parametrize("gains, field", [
    ({"sigma": 1.5}, "controller.sigma"),
    ({"sigma": -0.1}, "controller.sigma"),
    ({"kq": 0.0}, "controller.kq"),
    ({"kp": 1.0}, "controller.kp"),  # not a hybrid-sliding gain
    ({"h0": 0}, "controller.h0"),
    ({"q_e0": [1.0, 0.2, 0.0, 0.0]}, "controller.q_e0"),
])
def test_bad_hybrid_input(gains, field):
    with pytest.raises(ToolboxInputError) as info:
        scenario_from_dict(_scenario("hybrid-sliding", gains, V))
    assert info.value.field == field, str(info.value)


def test_bad_observer_gain():
    with pytest.raises(ToolboxInputError) as info:
        scenario_from_dict(_scenario("output-feedback", {"lp": -1.0}, V))
    assert info.value.field == "controller.lp"


def test_cli_reports_jumps(tmp_path):
    p = tmp_path / "h.toml"
    p.write_text('[controller]\nlaw = "hybrid-sliding"\nsigma = 0.1\n[initial]\nq = [1.0, 0.0, 0.0, 0.0]\n'
                 f"w = [{3.5 * V[0]}, {3.5 * V[1]}, {3.5 * V[2]}]\n[simulation]\nt_final = 20.0\n")
    res = subprocess.run([sys.executable, "-m", "toolbox.cli", "simulate", str(p), "--json"], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["jumps"] >= 1 and out["h"] == -1 and out["equilibrium"] == -1
    bad = subprocess.run([sys.executable, "-m", "toolbox.cli", "simulate", str(p).replace("h.toml", "b.toml")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
