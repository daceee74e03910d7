"""`toolbox campaign`: embedded default without a scheduler, the JSON contract, and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest


def run_cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "toolbox.cli", "campaign", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_embedded_default_json(tmp_path):
    out_file = tmp_path / "c.npz"
    res = run_cli("--runs", "600", "--seed", "3", "--json", "--out", str(out_file))
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    for key in ("runs", "wall_s", "runs_per_s", "startup_s"):
        assert key in out
    assert out["runs"] == 600
    for f in ("J_p", "J_q", "J_w"):
        assert out[f]["mean"] <= out[f]["max"]
    data = np.load(out_file)
    prov = json.loads(str(data["provenance_json"]))["provenance"]
    assert prov["spec"]["seed"] == 3 and prov["spec"]["dt"] == 0.01 and "numpy" in prov
    # same seed, same numbers (bit-identical reruns)
    again = json.loads(run_cli("--runs", "600", "--seed", "3", "--json", "--out", str(tmp_path / "d.npz")).stdout)
    assert again["J_p"] == out["J_p"]


@pytest.mark.parametrize("text, needle", [
    ("[campaign]\nruns = -10\n", "campaign.runs"),
    ("[campaign]\nruns = 10\nq = \"gaussian-ish\"\n", "campaign.q"),
    ("[campaign]\nruns = 10\nw_sd = -0.1\n", "campaign.w_sd"),
])
def test_bad_campaign_specs(tmp_path, text, needle):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    res = run_cli(str(p), "--out", str(tmp_path / "x.npz"))
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and needle in res.stderr


def test_bad_runs_flag(tmp_path):
    res = run_cli("--runs", "0", "--out", str(tmp_path / "x.npz"))
    assert res.returncode == 2 and "--runs" in res.stderr
