"""Every bad input is one stderr line naming the field, exit 2 (user mistake) or 1 (runtime failure).

The corpus is in :mod:`tests.hardening.cases`; the CLI runs in-process through click's CliRunner,
a handful of cases through a real subprocess.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from click.testing import CliRunner

from toolbox.cli import main

from .cases import all_cases

CASES = all_cases()


def materialise(tmp_path, args, files):
    for name, content in files.items():
        p = tmp_path / f"{name}.toml"
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    subs = {name: str(tmp_path / f"{name}.toml") for name in files} | {"out": str(tmp_path)}
    return [a.format(**subs) for a in args]


def field_of(line: str) -> str:
    """The error line's field: between ``error: `` and the next ``: `` (the whole line for click's usage errors)."""
    body = line.removeprefix("error: ")
    return body if body.startswith(("Invalid value", "No such", "Missing", "Got unexpected", "Error")) else \
        body.split(": ")[0]


def assert_one_line(code, stderr, expect_code, field, where):
    """One ``error:`` line, no traceback, the expected exit code, and the field named: in the field part
    of a ToolboxInputError line (``error: FIELD: problem``), anywhere in the line for options, paths and
    runtime failures."""
    lines = stderr.splitlines()
    assert "Traceback" not in stderr, f"{where}: {stderr}"
    assert len(lines) == 1, f"{where}: {len(lines)} stderr lines: {stderr!r}"
    assert lines[0].startswith("error: "), f"{where}: {lines[0]!r}"
    assert code == expect_code, f"{where}: exit {code}, expected {expect_code}: {lines[0]!r}"
    loose = expect_code == 1 or field.startswith(("--", "FILE")) or "/" in field or " " in field or "." in field \
        and field.endswith("toml")
    assert field in (lines[0] if loose else field_of(lines[0])), f"{where}: {lines[0]!r} does not name {field!r}"


def test_corpus_is_large_and_covers_every_command_and_kind():
    from toolbox.scenario import KINDS

    assert len(CASES) >= 150
    commands = {c[1][0] for c in CASES}
    help_text = CliRunner().invoke(main, ["--help"]).output
    listed = {line.split()[0] for line in help_text.split("Commands:")[1].splitlines() if line.strip()}
    assert listed <= commands, f"commands without a bad-input case: {listed - commands}"
    texts = " ".join(str(f) for c in CASES for f in c[2].values())
    for kind in KINDS - {"attitude"}:
        assert f'kind = "{kind}"' in texts or f'"kind" = "{kind}"' in texts, kind
    assert {1, 2} == {c[3] for c in CASES}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line(case, tmp_path):
    name, args, files, code, field = case
    argv = materialise(tmp_path, args, files)
    res = CliRunner().invoke(main, argv)
    assert not isinstance(res.exception, (Exception,)) or isinstance(res.exception, SystemExit), \
        f"{name}: {res.exception!r}"
    assert_one_line(res.exit_code, res.stderr, code, field, name)
    assert not (tmp_path / "c.npz").exists() and not (tmp_path / "r").exists(), f"{name}: output written"


SUBPROCESS = ["empty-file", "binary", "law-list", "t-final-1e9", "w-1e200", "campaign-scheduler-notaurl",
              "select-t-final-negative", "report-out-is-file"]


@pytest.mark.parametrize("name", SUBPROCESS)
def test_bad_input_is_one_line_in_a_real_process(name, tmp_path):
    _, args, files, code, field = next(c for c in CASES if c[0] == name)
    argv = materialise(tmp_path, args, files)
    res = subprocess.run([sys.executable, "-m", "toolbox.cli", *argv], capture_output=True, text=True, timeout=120)
    assert_one_line(res.returncode, res.stderr, code, field, name)


def test_debug_shows_the_traceback(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[controller]\nlaw = "pid"\n')
    res = subprocess.run([sys.executable, "-m", "toolbox.cli", "--debug", "simulate", str(p)], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode != 0 and "Traceback" in res.stderr and "ToolboxInputError" in res.stderr
