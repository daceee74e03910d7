"""The `toolbox` command line: JSON contract, one-line errors with exit code 2, fast start-up."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

TOOLBOX = [sys.executable, "-m", "toolbox.cli"]

GOOD = """
[spacecraft]
inertia = [4.35, 4.33, 3.664]
[controller]
law = "pd+"
kp = 1.0
kd = 2.0
equilibrium = "+"
[initial]
q = [0.0, 1.0, 0.0, 0.0]
w = [0.01, 0.0, 0.0]
[simulation]
t_final = 30.0
"""


def run_cli(*args, cwd=None):
    return subprocess.run([*TOOLBOX, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def write(tmp_path: Path, text: str, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_simulate_json_contract(tmp_path):
    res = run_cli("simulate", str(write(tmp_path, GOOD)), "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    for key in ("J_q", "J_w", "J_p", "equilibrium", "final_q", "final_w", "t_final"):
        assert key in out
    assert out["equilibrium"] == 1
    assert out["t_final"] == pytest.approx(30.0)
    # Table 5.2 sim 1, P+ = 0.3358 in the thesis; 0.3357 measured (docs/findings.md), 0.5% acceptance
    assert out["J_p"] == pytest.approx(0.3358, rel=5e-3)
    assert len(out["final_q"]) == 4 and len(out["final_w"]) == 3


def test_simulate_table_output(tmp_path):
    res = run_cli("simulate", str(write(tmp_path, GOOD)))
    assert res.returncode == 0, res.stderr
    assert "J_p" in res.stdout and "0.3357" in res.stdout


BAD_CASES = {
    "nonunit_q": (GOOD.replace("q = [0.0, 1.0, 0.0, 0.0]", "q = [0.0, 1.1, 0.0, 0.0]"), "initial.q"),
    "nonsym_J": (GOOD.replace("inertia = [4.35, 4.33, 3.664]", "inertia = [[4, 1, 0], [0, 4, 0], [0, 0, 3]]"),
                 "symmetric"),
    "nonpd_J": (GOOD.replace("inertia = [4.35, 4.33, 3.664]", "inertia = [4.35, -4.33, 3.664]"), "positive definite"),
    "zero_gain": (GOOD.replace("kp = 1.0", "kp = 0.0"), "controller.kp"),
    "neg_gain": (GOOD.replace("kd = 2.0", "kd = -2.0"), "controller.kd"),
    "nan_gain": (GOOD.replace("kp = 1.0", "kp = nan"), "controller.kp"),
    "inf_w": (GOOD.replace("w = [0.01, 0.0, 0.0]", "w = [inf, 0.0, 0.0]"), "initial.w"),
    "shape_w": (GOOD.replace("w = [0.01, 0.0, 0.0]", "w = [0.01, 0.0]"), "initial.w"),
    "unknown_law": (GOOD.replace('law = "pd+"', 'law = "bang-bang"'), "controller.law"),
    "unknown_eq": (GOOD.replace('equilibrium = "+"', 'equilibrium = "nearest"'), "controller.equilibrium"),
    "unknown_key": (GOOD + "\n[extra]\nfoo = 1\n", "extra"),
    "unknown_ctrl_key": (GOOD.replace("kd = 2.0", "kd = 2.0\nkq = 1.0"), "controller.kq"),
    "wrong_law_gain": (GOOD.replace('law = "pd+"', 'law = "sliding"'), "controller.kp"),
    "bad_toml": ("[spacecraft\n", "invalid TOML"),
    "neg_tfinal": (GOOD.replace("t_final = 30.0", "t_final = -1.0"), "simulation.t_final"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_one_line_exit_2(tmp_path, case):
    text, needle = BAD_CASES[case]
    res = run_cli("simulate", str(write(tmp_path, text)), "--json")
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert needle in lines[0]
    assert "Traceback" not in res.stderr
    assert res.stdout == ""


def test_missing_file_and_usage_errors_exit_2(tmp_path):
    for args in (("simulate", str(tmp_path / "nope.toml")), ("simulate",), ("bogus-command",),
                 ("reproduce", "table-9.9"), ("reproduce",)):
        res = run_cli(*args)
        assert res.returncode == 2, (args, res.stderr)
        assert len(res.stderr.strip().splitlines()) == 1, (args, res.stderr)


def test_help_is_fast():
    # The budget is 1 s; heavy imports (numba, casadi, cvxpy, dask) must stay out of start-up.
    best = min(_timed([sys.executable, "-m", "toolbox.cli", "--help"]) for _ in range(3))
    assert best < 1.0
    probe = subprocess.run(
        [sys.executable, "-c", "import sys, toolbox.cli; print(sorted(m for m in ('numba','casadi','cvxpy','dask','scipy','matplotlib') if m in sys.modules))"],
        capture_output=True, text=True,
    )
    assert probe.stdout.strip() == "[]"


def _timed(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, capture_output=True, check=True)
    return time.perf_counter() - t0


def test_reproduce_list_and_json():
    res = run_cli("reproduce", "--list")
    assert res.returncode == 0
    ids = [line.split()[0] for line in res.stdout.splitlines()]
    assert "table-5.2" in ids and "table-3.2" in ids
    res = run_cli("reproduce", "table-5.2", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["id"] == "table-5.2"
    rows = {r["label"]: r for r in out["rows"]}
    for r in out["rows"]:
        assert set(r) >= {"label", "thesis", "measured", "rel_diff", "note"}
    # Acceptance: within 0.5% of the thesis for sims 1 and 3.
    for label in ("sim 1 P+", "sim 1 P-", "sim 3 P+", "sim 3 P-"):
        assert abs(rows[label]["rel_diff"]) < 5e-3, label
    # Sim 2 P-: measured 0.2205 vs printed 0.2221, reported with a note (docs/findings.md).
    assert rows["sim 2 P-"]["measured"] == pytest.approx(0.2205, abs=2e-4)
    assert rows["sim 2 P-"]["note"]


def test_report_writes_files(tmp_path):
    res = run_cli("report", "--out", str(tmp_path / "rep"))
    assert res.returncode == 0, res.stderr
    for name in ("report.html", "report.md", "comparison.png", "lyapunov.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 1000, name
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "Table 5.2" in md and "J_p" in md
    assert str(tmp_path / "rep" / "report.html") in res.stdout


def test_report_from_file(tmp_path):
    res = run_cli("report", str(write(tmp_path, GOOD)), "--out", str(tmp_path / "r2"))
    assert res.returncode == 0, res.stderr
    md = (tmp_path / "r2" / "report.md").read_text()
    assert "other equilibrium" in md


CHECK = """
[spacecraft]
inertia = [4.35, 4.33, 3.664]
[controller]
law = "hybrid-output-feedback"
kp = 1.0
kd = 3.0
lp = 40.0
ld = 25.0
[bounds]
w_d = 0.01
w_d_dot = 0.001
disturbance = 0.001
delta_w = 1.0
"""


def test_check_json_contract(tmp_path):
    res = run_cli("check", str(write(tmp_path, CHECK)), "--json")
    assert res.returncode == 1, res.stderr  # NOT FEASIBLE: exit 1, so check can guard a design in CI
    out = json.loads(res.stdout)
    assert out["theorem"] == "4.3" and out["feasible"] is False and out["passed"] is False
    names = {c["name"]: c for c in out["conditions"]}
    for c in out["conditions"]:
        assert set(c) >= {"name", "equation", "value", "bound", "holds"}
    # (B.207) bounds lambda: it carries lambda_max; kp = 1 is far below kp* for these bounds
    assert any("lambda_max" in c and c["equation"] == "B.207" for c in out["conditions"])
    assert names["kp above kp*"]["holds"] is False
    assert "delta" in out


@pytest.mark.parametrize("patch, needle", [
    (("disturbance = 0.001", "disturbance = -0.001"), "bounds.disturbance"),
    (("delta_w = 1.0", "delta_w = 0.0"), "bounds.delta_w"),
    (("w_d = 0.01", "w_d = -1.0"), "bounds.w_d"),
])
def test_check_rejects_malformed_bounds(tmp_path, patch, needle):
    res = run_cli("check", str(write(tmp_path, CHECK.replace(*patch))))
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and needle in res.stderr
