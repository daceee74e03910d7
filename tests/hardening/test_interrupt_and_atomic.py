"""Ctrl-C stops a campaign within about a second with nothing at --out; a writer killed mid-save leaves
the previous file intact; --out names exactly the file written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.io import atomic_write, check_out_dir, check_out_path

LONG = """
[controller]
law = "pd+"
[simulation]
t_final = 30.0
solver = "RK4"
[campaign]
runs = 5000000
q = "uniform"
w = "normal"
"""


def test_sigint_stops_a_campaign_within_two_seconds(tmp_path):
    scen = tmp_path / "long.toml"
    scen.write_text(LONG)
    out = tmp_path / "c.npz"
    proc = subprocess.Popen([sys.executable, "-m", "toolbox.cli", "campaign", str(scen), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # past the warm-up (the JIT compile or cache load takes seconds on a loaded host), into the chunks
        time.sleep(30.0)
        assert proc.poll() is None, proc.communicate()
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert elapsed < 2.0, f"took {elapsed:.2f} s to stop"
    assert proc.returncode == 130, err
    assert err.splitlines() == ["error: interrupted; nothing was written"], err
    assert not out.exists()
    assert [p for p in tmp_path.iterdir() if p.name != "long.toml"] == []  # no temporary file left either


def test_writer_killed_mid_save_leaves_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "result.npz"
    np.savez(path, x=np.arange(3))
    before = path.read_bytes()

    class Killed(BaseException):  # KeyboardInterrupt-like: not an Exception
        pass

    def dying_writer(tmp):
        with open(tmp, "wb") as fh:
            fh.write(b"PK\x03\x04 half a zip")
        raise Killed

    with pytest.raises(Killed):
        atomic_write(path, dying_writer)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.npz"]
    assert np.array_equal(np.load(path)["x"], np.arange(3))


def test_campaign_save_killed_mid_write_keeps_the_previous_npz(tmp_path, monkeypatch):
    from toolbox.batch import run_campaign

    d = {"controller": {"law": "pd+"}, "simulation": {"t_final": 0.5, "solver": "RK4"},
         "campaign": {"runs": 8, "q": "uniform", "w": "normal"}}
    res = run_campaign(d, progress=False)
    path = tmp_path / "c.npz"
    res.save(path)
    before = path.read_bytes()

    def explode(fh, **arrays):
        fh.write(b"PK partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", explode)
    with pytest.raises(KeyboardInterrupt):
        res.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]


def test_save_writes_exactly_the_named_file(tmp_path):
    from toolbox.batch import run_campaign

    d = {"controller": {"law": "pd+"}, "simulation": {"t_final": 0.5, "solver": "RK4"},
         "campaign": {"runs": 4, "q": "uniform", "w": "normal"}}
    path = tmp_path / "x.dat"
    run_campaign(d, progress=False).save(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.dat"]  # not x.dat.npz
    assert np.load(path)["q0"].shape == (4, 4)


@pytest.mark.parametrize("bad, problem", [("{f}/x.npz", "a file"), ("{d}", "directory"), ("", "file")])
def test_check_out_path(tmp_path, bad, problem):
    f = tmp_path / "plain"
    f.write_text("x")
    with pytest.raises(ToolboxInputError) as exc:
        check_out_path(bad.format(f=f, d=tmp_path), "--out")
    assert exc.value.field == "--out" and problem in exc.value.problem


def test_check_out_dir(tmp_path):
    f = tmp_path / "plain"
    f.write_text("x")
    for bad in (f, f / "sub"):
        with pytest.raises(ToolboxInputError) as exc:
            check_out_dir(bad, "--out")
        assert exc.value.field == "--out"
    assert check_out_dir(tmp_path / "new" / "deeper", "--out") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # checking creates nothing


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_check_out_path_unwritable(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(ToolboxInputError):
            check_out_path(ro / "c.npz", "--out")
    finally:
        ro.chmod(0o700)
