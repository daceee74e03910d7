"""``toolbox init``: a template for every kind and every attitude law, each of which simulates.

The templates are the example files plus the schema's key list; the test runs each through
``toolbox simulate --json`` with a short horizon (the [simulation] t_final of the template is
overridden in the test, nothing else).
"""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
import tomllib

import pytest
from click.testing import CliRunner

from toolbox.cli import main
from toolbox.control.schema import LAWS
from toolbox.scenario import KINDS
from toolbox.templates import template_sources

CASES = [(k, None) for k in sorted(KINDS)] + [("attitude", law) for law in LAWS]
#: short horizons per kind [s]: long enough for a few steps of each kind's integrator
T_SHORT = {"relative-orbit": 60.0, "reconfiguration": 0.5}


def _init(tmp_path, kind, law):
    out = tmp_path / "scenario.toml"
    args = ["init", kind, "--out", str(out)] + (["--law", law] if law else [])
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert res.output.strip() == f"wrote {out}"
    return out


@pytest.mark.parametrize("kind, law", CASES, ids=[f"{k}-{l or 'default'}" for k, l in CASES])
def test_every_template_simulates(tmp_path, kind, law):
    out = _init(tmp_path, kind, law)
    text = out.read_text()
    raw = tomllib.loads(text)
    assert raw.get("kind", "attitude") == kind
    if kind == "attitude":
        assert raw["controller"].get("law", "pd+") == (law or "pd+")
        # every gain key of the law is listed with the default of its gains dataclass
        schema = LAWS[law or "pd+"]
        for f in dataclasses.fields(schema.gains):
            assert re.search(rf"^#   {re.escape(f.name)} = ", text, re.M), f.name
    raw.setdefault("simulation", {})["t_final"] = T_SHORT.get(kind, 1.0)
    short = tmp_path / "short.toml"
    short.write_text(_dump(raw))
    res = CliRunner().invoke(main, ["simulate", str(short), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    # the run covered the short horizon (formation prefixes its keys: rotation.t_final, ...)
    horizons = [v for k, v in summary.items() if k.split(".")[-1] == "t_final"]
    assert horizons and all(h == pytest.approx(T_SHORT.get(kind, 1.0)) for h in horizons)


def test_default_law_defaults_are_the_dataclass_defaults(tmp_path):
    # the listed default of kd is PDPlusGains().kd, not the example's value (2.0 in both today,
    # so check a law whose example differs from the defaults: pd+nonlinear's example has kp = 0.7)
    from toolbox.control.gains import NonlinearGains

    text = _init(tmp_path, "attitude", "pd+nonlinear").read_text()
    assert f"#   kp = {NonlinearGains().kp!r}" in text
    assert re.search(r"^kp = 0\.7$", text, re.M)  # the example's own value stays the active one


def test_init_refuses_to_overwrite_and_bad_names(tmp_path):
    out = tmp_path / "x.toml"
    out.write_text("keep me")
    for args, field in ((["init", "attitude", "--out", str(out)], "--out"),
                        (["init", "attitude", "--law", "pid", "--out", str(tmp_path / "y.toml")], "--law"),
                        (["init", "formation", "--law", "pd+", "--out", str(tmp_path / "y.toml")], "--law"),
                        (["init", "galaxy", "--out", str(tmp_path / "y.toml")], "KIND")):
        res = subprocess.run([sys.executable, "-m", "toolbox.cli", *args], capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 2, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1 and field in res.stderr
    assert out.read_text() == "keep me"
    assert not (tmp_path / "y.toml").exists()


def test_every_kind_and_law_has_a_source():
    src = template_sources()
    assert {k for k, _ in src} == KINDS
    assert {l for k, l in src if k == "attitude" and l} == set(LAWS)


def _dump(d: dict) -> str:
    """Minimal TOML writer for the parsed templates (tables, inline tables, arrays, scalars)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v) if v == v and abs(v) != float("inf") else ("inf" if v > 0 else "-inf")
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {val(x)}" for k, x in v.items()) + " }"
        raise TypeError(v)

    lines = [f"{json.dumps(k)} = {val(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {val(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"
