"""Every file in examples/ through ``simulate --json``, ``report``, ``check`` and ``campaign``.

Every example runs through every command unchanged. Where a command has nothing to run for a
kind or law (no theorem behind ``check``, no batched kernel behind ``campaign``), it says so in
one line naming the field, and exits 2: NO_THEOREM and NO_KERNEL list those examples.
"""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from toolbox.cli import main

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"
NAMES = sorted(p.stem for p in EXAMPLES_DIR.glob("*.toml"))

#: Examples whose law or kind has no theorem behind ``toolbox check``: the field its one-line error names.
NO_THEOREM = {
    "supervisor": "controller.law",  # the supervisor (4.21)-(4.28) has no stability theorem of its own
    "pointing_nadir": "kind", "pointing_target": "kind",
    "relative_orbit_follower_body": "kind", "relative_orbit_leader_orbit": "kind", "relative_orbit_true_anomaly": "kind",
}
#: Examples with no batched kernel behind ``toolbox campaign``: the field its one-line error names.
NO_KERNEL = {
    "supervisor": "controller.law", "output_feedback": "controller.law", "output_feedback_exp": "controller.law",
    "hybrid_output_feedback": "controller.law",
    **{n: "kind" for n in ("formation_6dof", "formation_rotation", "formation_translation", "pointing_nadir",
                           "pointing_target", "reconfiguration_dynamic", "reconfiguration_static",
                           "relative_orbit_follower_body", "relative_orbit_leader_orbit",
                           "relative_orbit_true_anomaly", "synchronization", "tune_synchronization")},
}

LAWS = ["pd+", "sliding", "pd+exp", "pd+nonlinear", "output-feedback", "output-feedback-exp", "hybrid-pd+",
        "hybrid-sliding", "supervisor", "hybrid-output-feedback"]
KIND_VARIANTS = [("relative-orbit", "true-anomaly"), ("relative-orbit", "leader-orbit"),
                 ("relative-orbit", "follower-body"), ("synchronization", None), ("formation", "rotation"),
                 ("formation", "translation"), ("formation", "6dof"), ("pointing", "nadir"), ("pointing", "target"),
                 ("reconfiguration", "static"), ("reconfiguration", "dynamic")]


@pytest.fixture(autouse=True)
def _close_figures():
    """Reports built in memory keep their figures open; close them after each test."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _needed(t_final: float) -> int:
    """The fewest samples a figure of a t_final-second run may draw: min(20 per second, 1,000)."""
    return int(min(20 * t_final, 1000))


def _path(name: str) -> Path:
    return EXAMPLES_DIR / f"{name}.toml"


def _raw(name: str) -> dict:
    return tomllib.loads(_path(name).read_text())


def _variant(raw: dict):
    """(kind, law or variant) of a scenario: the law of an attitude file, the model/mode/type of the others."""
    kind = raw.get("kind", "attitude")
    if kind == "attitude":
        return kind, raw["controller"]["law"]
    if kind == "relative-orbit":
        return kind, raw.get("simulation", {}).get("model", "leader-orbit")
    if kind == "formation":
        return kind, raw.get("mode", "translation")
    if kind == "pointing":
        return kind, raw["reference"]["type"]
    if kind == "reconfiguration":
        return kind, raw["avoidance"]["task"]
    return kind, None


def _invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _same(a, b, rel=1e-12):
    """Equal JSON values, floats to ``rel``."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k], rel) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(_same(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=rel, abs_tol=1e-300)
    return a == b


# --------------------------------------------------------------------------- the set of examples
def test_every_law_and_every_kind_has_an_example():
    variants = {_variant(_raw(n)) for n in NAMES}
    for law in LAWS:
        assert ("attitude", law) in variants, law
    for kv in KIND_VARIANTS:
        assert kv in variants, kv


def test_examples_readme_lists_every_file_with_a_section():
    text = (EXAMPLES_DIR / "README.md").read_text()
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `([a-z0-9_]+)\.toml` \|.*\| ([^|]+) \|$", text, re.M)}
    assert sorted(rows) == NAMES
    for name, section in rows.items():
        assert re.match(r"\d\.\d(\.\d)?", section.strip()), name


@pytest.mark.parametrize("name", NAMES)
def test_example_cites_a_thesis_section_and_comments_its_horizon(name):
    text = _path(name).read_text()
    assert re.search(r"Section \d\.\d", text), name
    t_final = re.search(r"^t_final = .*$", text, re.M)
    assert t_final is not None and "#" in t_final.group(0), name  # the horizon line says what the thesis used


# --------------------------------------------------------------------------- simulate and report
@pytest.mark.parametrize("name", NAMES)
def test_example_simulates_and_reports(name, tmp_path):
    sim = _invoke("simulate", _path(name), "--json")
    assert sim.exit_code == 0, sim.output
    summary = json.loads(sim.stdout)
    out = tmp_path / "report"
    rep = _invoke("report", _path(name), "--out", out)
    assert rep.exit_code == 0, rep.output
    md = (out / "report.md").read_text()
    assert (out / "report.html").stat().st_size > 500
    assert "Law, equations and gains" in md and "Summary" in md
    # the report's summary is the one simulate --json prints
    assert _same(json.loads((out / "summary.json").read_text()), summary)
    # every figure the report names is written, is a PNG, and nothing else is
    named = set(re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", md))
    assert named, "the report has no figure"
    assert named == {p.name for p in out.glob("*.png")}
    for png in named:
        data = (out / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, png
        assert f"wrote {out / png}" in rep.stdout


def test_report_prints_the_law_and_its_gains():
    from toolbox.report import build_report

    md = build_report(_raw("hybrid_output_feedback"), "x").doc.markdown()
    for text in ("hybrid-output-feedback", "(4.29)-(4.38)", "| gain lp | 40 |", "| gain delta | 0.9 |"):
        assert text in md, text
    md = build_report(_raw("pd_plus_nonlinear"), "x").doc.markdown()
    for text in ("pd+nonlinear", "(3.21)", "| gain kd | 2.3 |", "| gain alpha.kind | cosh |"):
        assert text in md, text


def test_relative_orbit_report_with_a_controller():
    from toolbox.report import build_report

    raw = _raw("relative_orbit_leader_orbit")
    raw["controller"] = {"law": "pd", "kp": 0.1, "kd": 1.0, "rho_desired": [0.0, -50.0, 0.0]}
    raw["simulation"]["t_final"] = 600.0
    rep = build_report(raw, "x")
    assert {"J_pos", "J_vel", "J_pow"} <= set(rep.summary)
    fig = rep.figures[0][1]
    assert len(fig.axes) == 4 and fig.axes[3].get_ylabel().startswith("running (2.125)")


def _hybrid_pointing(raw):
    raw["controller"] = {"attitude_law": "hybrid-formation", "kq": 5.0, "kw": 10.0, "gamma": 1.0, "sigma": 0.1,
                         "kp_translation": 0.5, "kd_translation": 0.5, "gamma_translation": 1.0}
    raw["simulation"]["t_final"] = 20.0


def _output_sync(raw):
    raw["follower"]["feedback"] = "output"
    del raw["follower"]["rotate_coupling"]
    raw["noise"] = {"sigma_q": 0.05, "sigma_w": 0.0, "seed": 1}
    raw["simulation"]["t_final"] = 20.0


def _every_step(dt):
    return lambda t_final: min(_needed(t_final), round(t_final / dt) + 1)


VARIANTS = {  # example, change, fewest samples a trajectory of the report may have
    # adaptive hybrid pointing records the solver's steps, at most max_step = 0.5 s apart
    "hybrid-formation pointing": ("pointing_target", _hybrid_pointing, lambda t_final: t_final / 0.5),
    "output-feedback synchronization with noise": ("synchronization", _output_sync, _needed),
    "noisy formation rotation": ("formation_rotation", lambda r: r.update(noise={"enabled": True, "seed": 0}), _needed),
    # the translational RK4 steps 0.1 s (Section 6.5.2): every step is recorded
    "noisy 6dof formation": ("formation_6dof", lambda r: r.update(noise={"enabled": True, "seed": 0}), _every_step(0.1)),
    "noisy nadir pointing": ("pointing_nadir", lambda r: (r.update(noise={"seed": 0}),
                                                          r["simulation"].update(t_final=20.0)), _needed),
}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_report_of_kind_variants_keeps_the_summary(variant):
    """Noise, output feedback and hybrid pointing: the report's summary is simulate's, its figures dense."""
    from toolbox.report import build_report
    from toolbox.report._doc import _jsonable
    from toolbox.scenario import simulate_any

    name, change, fewest = VARIANTS[variant]
    raw = _raw(name)
    change(raw)
    rep = build_report(copy.deepcopy(raw), "x")
    assert _same(_jsonable(rep.summary), _jsonable(simulate_any(copy.deepcopy(raw))))
    assert rep.figures
    for tr in rep.trajectories.values():
        assert len(tr.t) >= fewest(float(tr.t[-1])), (variant, len(tr.t))


# --------------------------------------------------------------------------- check and campaign
@pytest.mark.parametrize("name", [n for n in NAMES if n not in NO_THEOREM])
def test_example_checks(name):
    res = _invoke("check", _path(name), "--json")
    verdict = json.loads(res.stdout)
    assert verdict["theorem"] and isinstance(verdict["feasible"], bool)
    # exit 0 exactly when the conditions hold and cover the scenario, 1 otherwise
    assert verdict["passed"] == (verdict["feasible"] and verdict.get("covers_scenario", {}).get("covers") is not False)
    assert res.exit_code == (0 if verdict["passed"] else 1), res.output


@pytest.mark.parametrize("name", [n for n in NAMES if n not in NO_KERNEL])
def test_example_campaign(name, tmp_path):
    res = _invoke("campaign", _path(name), "--runs", 4, "--seed", 1, "--json", "--out", tmp_path / "c.npz")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["runs"] == 4 and (tmp_path / "c.npz").exists()


@pytest.mark.parametrize("command, name, field", [("check", n, f) for n, f in sorted(NO_THEOREM.items())]
                         + [("campaign", n, f) for n, f in sorted(NO_KERNEL.items())])
def test_commands_say_what_they_cannot_run(command, name, field, tmp_path):
    extra = ("--runs", 4, "--out", tmp_path / "c.npz") if command == "campaign" else ()
    res = _invoke(command, _path(name), *extra)
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}:"), res.output
    assert not (tmp_path / "c.npz").exists()


def test_unsupported_lists_name_existing_examples():
    assert set(NO_THEOREM) <= set(NAMES) and set(NO_KERNEL) <= set(NAMES)


# --------------------------------------------------------------------------- figures
@pytest.mark.parametrize("name", ["pd_plus", "hybrid_sliding", "relative_orbit_true_anomaly", "pointing_nadir"])
def test_figures_are_sampled_densely(name):
    """A line of the first figure holds at least min(20 per second, 1000) points."""
    from toolbox.report import build_report

    raw = _raw(name)
    rep = build_report(raw, "x")
    t_final = float(rep.summary["t_final"])
    fig = rep.figures[0][1]
    points = sum(len(line.get_xdata()) for line in fig.axes[0].lines if len(line.get_xdata()) > 2)
    if name.startswith("hybrid"):  # one line per flow interval and component
        points /= 4
    assert points >= _needed(t_final), (name, points)
    for tr in rep.trajectories.values():
        assert len(tr.t) >= _needed(t_final)


@pytest.mark.parametrize("name", ["pd_plus", "hybrid_sliding"])
def test_long_noisy_runs_are_decimated_for_the_figures_only(name):
    """RK4 at 0.01 s over 500 s: every second step is drawn, the functionals are the summary's."""
    from toolbox.report import build_report

    raw = _raw(name)
    raw["noise"] = {"seed": 2}
    raw["simulation"]["t_final"] = 500.0
    rep = build_report(raw, "x")
    tr = next(iter(rep.trajectories.values()))
    assert _needed(500.0) <= len(tr.t) <= 25_001 + 2 * getattr(tr, "jumps", 0)
    assert tr.t[-1] == 500.0
    for key in ("J_q", "J_w", "J_p"):
        assert tr.functionals[key] == rep.summary[key], key


def test_the_adaptive_solver_alone_would_draw_corners():
    """Without the report's output grid, a PD+ run stores only its own steps: too few to draw."""
    from toolbox.scenario import load_scenario

    sc = load_scenario(_path("pd_plus"))
    assert len(sc.simulate().t) < _needed(sc.t_final)


@pytest.mark.parametrize("name", ["pd_plus", "pd_plus_exp", "hybrid_sliding", "supervisor", "hybrid_output_feedback"])
def test_dense_output_leaves_the_functionals_unchanged(name):
    from toolbox.report import figure_samples
    from toolbox.scenario import load_scenario

    sc = load_scenario(_path(name))
    grid = np.linspace(0.0, sc.t_final, figure_samples(sc.t_final))
    coarse, dense = sc.simulate(), sc.simulate(t_eval=grid)
    assert len(dense.t) > len(coarse.t)
    for key, value in coarse.functionals.items():
        assert dense.functionals[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    np.testing.assert_allclose(dense.x[-1], coarse.x[-1], rtol=1e-12, atol=1e-15)
    if hasattr(coarse, "jump_times"):
        np.testing.assert_allclose(dense.jump_times, coarse.jump_times, rtol=1e-12)


def test_hybrid_figure_breaks_lines_at_jumps_and_marks_them():
    from toolbox.report import build_report

    rep = build_report(_raw("hybrid_sliding"), "x")
    tr = next(iter(rep.trajectories.values()))
    assert tr.jumps >= 1
    ax = rep.figures[0][1].axes[0]  # error quaternion: 4 components
    flows = [ln for ln in ax.lines if len(ln.get_xdata()) > 2]
    assert len(flows) == 4 * (tr.jumps + 1)
    for ln in flows:  # no flow line spans a jump time
        t = np.asarray(ln.get_xdata())
        for tj in tr.jump_times:
            assert not (t.min() < tj < t.max())
    markers = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert len(markers) == 2 * 4 * tr.jumps  # open (before) and filled (after) per component and jump
    dashed = [ln for ln in ax.lines if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]
              and ln.get_linestyle() == "--"]
    assert dashed, "the jump time is not marked"


@pytest.mark.parametrize("name", ["pd_plus", "formation_rotation", "reconfiguration_static"])
def test_every_axis_has_a_unit_and_legends_cover_no_data(name):
    from toolbox.report import build_report

    rep = build_report(_raw(name), "x")
    for fname, fig in rep.figures:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                continue
            labels = [ax.get_ylabel()] + ([ax.get_zlabel()] if hasattr(ax, "get_zlabel") else [])
            if ax.get_xlabel():
                labels.append(ax.get_xlabel())
            for lab in labels:
                assert re.search(r"\[[^\]]+\]", lab), (fname, lab)
            leg = ax.get_legend()
            if leg is not None and ax.name != "3d":
                assert not leg.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer)), fname
        bottom = [ax for ax in fig.axes if ax.name != "3d"][-1]
        assert "[s]" in bottom.get_xlabel(), fname


# --------------------------------------------------------------------------- user mistakes
def _cli(*args):
    return subprocess.run([sys.executable, "-m", "toolbox.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["controller"].update(kp=-1.0), "controller.kp"),
    (lambda d: d.update(kind="swarm"), "kind"),
    (lambda d: d["simulation"].update(horizon=3.0), "simulation.horizon"),
])
def test_report_validates_before_it_creates_the_output(mutate, field, tmp_path):
    raw = copy.deepcopy(_raw("pd_plus"))
    mutate(raw)
    lines = []
    for section, table in raw.items():
        if isinstance(table, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{section} = {json.dumps(table)}")
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "never"
    res = _cli("report", path, "--out", out)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith(f"error: {field}:"), res.stderr
    assert "()" not in res.stderr and "Traceback" not in res.stderr
    assert not out.exists()


@pytest.mark.parametrize("name", ["formation_translation", "pointing_nadir", "reconfiguration_static"])
def test_kind_errors_name_the_field_and_no_function(name, tmp_path):
    text = _path(name).read_text().replace("[simulation]", "[simulation]\nbogus = 1", 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    res = _invoke("report", path, "--out", tmp_path / "never")
    assert res.exit_code == 2
    assert "simulation.bogus" in res.stderr and "()" not in res.stderr
    assert not (tmp_path / "never").exists()


def test_attitude_loader_rejects_other_kinds_without_naming_a_function():
    from toolbox.errors import ToolboxInputError
    from toolbox.scenario import scenario_from_dict

    with pytest.raises(ToolboxInputError) as exc:
        scenario_from_dict(_raw("synchronization"))
    assert exc.value.field == "kind" and "()" not in str(exc.value)
