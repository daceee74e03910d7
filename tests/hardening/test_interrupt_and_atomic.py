"""Ctrl-C stops a campaign within two seconds with nothing at --out, in its chunks and in the one-off JIT
compilation; a writer killed mid-save leaves the previous file intact; --out names exactly the file written."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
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


INTERRUPTED = "error: interrupted; nothing was written"
COMPILING = "campaign: compiling kernels"  # the phase lines of TOOLBOX_PROGRESS=1 start so
RUNNING = "campaign: running"
#: the phase lines, as regular expressions (the warm-up line says compiled or loaded, with its seconds)
WARMED = r"campaign: (compiled \d+ kernels? in [\d.]+ s \(the first run of this configuration on this machine; " \
         r"later runs load them from the Numba cache\)|loaded the kernels from the Numba cache in [\d.]+ s)"
PHASES = [re.escape("campaign: compiling kernels (or loading them from the Numba cache)"), WARMED,
          re.escape("campaign: running 5000000 runs in chunks")]
#: seconds from SIGINT to the command's exit
STOP_S = 2.0


def _default_sigint():
    """In the child before exec: SIGINT delivered and handled by default, as in a terminal.  A child inherits
    an ignored or blocked SIGINT (from whatever ran in the test process before), and Python then leaves it
    so: the command would rightly ignore the Ctrl-C, as under nohup."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])


class _Command:
    """``toolbox campaign FILE --out OUT`` in a subprocess, its stderr read line by line by a thread
    (``TOOLBOX_PROGRESS=1``: one line as each phase starts)."""

    def __init__(self, scen, out, env=None):
        self.lines, self._lock = [], threading.Lock()
        self.proc = subprocess.Popen([sys.executable, "-m", "toolbox.cli", "campaign", str(scen), "--out", str(out)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                     env={**os.environ, "TOOLBOX_PROGRESS": "1", **(env or {})},
                                     preexec_fn=_default_sigint)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stderr:
            with self._lock:
                self.lines.append(line.rstrip("\n"))

    def stderr(self) -> list:
        with self._lock:
            return list(self.lines)

    def wait_for(self, prefix: str, deadline_s: float) -> float:
        """Block until a stderr line starts with ``prefix``; returns the seconds waited."""
        t = time.monotonic()
        while not any(line.startswith(prefix) for line in self.stderr()):
            assert self.proc.poll() is None, f"exited {self.proc.returncode} before {prefix!r}: {self.stderr()}"
            assert time.monotonic() - t < deadline_s, f"no {prefix!r} within {deadline_s} s: {self.stderr()}"
            time.sleep(0.05)
        return time.monotonic() - t

    def interrupt(self) -> float:
        """SIGINT, then the seconds until the process exits (measured from the signal; the wait is retried
        once, so a slow stop is measured rather than killed)."""
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=STOP_S)
        except subprocess.TimeoutExpired:
            try:
                self.proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                raise AssertionError(f"still running 60 s after SIGINT; its stderr: {self.stderr()}") from None
        elapsed = time.monotonic() - t0
        self._reader.join(10)
        return elapsed

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def _assert_stopped(cmd, elapsed, out, tmp_path, phases):
    err = cmd.stderr()
    assert elapsed < STOP_S, f"took {elapsed:.2f} s to stop after SIGINT"
    assert cmd.proc.returncode == 130, err
    assert len(err) == len(phases) + 1 and all(re.fullmatch(p, line) for p, line in zip(phases, err)), err  # the phases
    assert err[-1] == INTERRUPTED, err  # the one error line: no traceback, no "Exception ignored"
    assert not any("Traceback" in line or "Exception ignored" in line for line in err), err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name != "long.toml"] == []  # no temporary file left either


def test_sigint_stops_a_campaign_within_two_seconds(tmp_path):
    """Once the chunks run (the warm-up of a warm cache takes seconds on a loaded host), SIGINT stops it."""
    scen = tmp_path / "long.toml"
    scen.write_text(LONG)
    out = tmp_path / "c.npz"
    cmd = _Command(scen, out)
    try:
        cmd.wait_for(RUNNING, 120.0)
        time.sleep(0.5)  # inside the chunks
        assert cmd.proc.poll() is None, cmd.stderr()
        elapsed = cmd.interrupt()
    finally:
        cmd.kill()
    _assert_stopped(cmd, elapsed, out, tmp_path, PHASES)


def test_sigint_during_the_jit_compilation_stops_the_campaign(tmp_path, tmp_path_factory):
    """A cold Numba cache (an empty NUMBA_CACHE_DIR) compiles the kernels for many seconds; SIGINT in the middle
    of it stops the command as promptly, with the same one line and nothing written."""
    scen = tmp_path / "long.toml"
    scen.write_text(LONG)
    out = tmp_path / "c.npz"
    cache = tmp_path_factory.mktemp("numba-cache")
    cmd = _Command(scen, out, env={"NUMBA_CACHE_DIR": str(cache)})
    try:
        cmd.wait_for(COMPILING, 120.0)
        time.sleep(2.0)  # into the compilation (it takes 10-30 s here)
        assert cmd.proc.poll() is None and not any(line.startswith(RUNNING) for line in cmd.stderr()), cmd.stderr()
        elapsed = cmd.interrupt()
    finally:
        cmd.kill()
    _assert_stopped(cmd, elapsed, out, tmp_path, PHASES[:1])


def test_a_ctrl_c_dropped_inside_a_ctypes_callback_is_remembered_and_not_printed(capfd):
    """The JIT compiler's callbacks drop a KeyboardInterrupt (printing "Exception ignored"); the campaign's
    handler remembers it, its unraisable hook keeps it off stderr, and check() raises it."""
    import ctypes

    from toolbox.batch.campaign import _Interrupt

    it = _Interrupt()
    callback = ctypes.CFUNCTYPE(None)(lambda: it.handler(signal.SIGINT, None))
    previous = sys.unraisablehook  # pytest's own; Python's default prints to stderr
    try:
        sys.unraisablehook = sys.__unraisablehook__
        callback()  # without the campaign's hook: what a user would see
        assert "Exception ignored" in capfd.readouterr().err and it.seen
        it.seen = False
        it.previous_hook, sys.unraisablehook = sys.__unraisablehook__, it.unraisable
        callback()
    finally:
        sys.unraisablehook = previous
    assert capfd.readouterr().err == "" and it.seen
    with pytest.raises(KeyboardInterrupt):
        it.check()


def test_a_failure_after_a_dropped_ctrl_c_is_the_ctrl_c(monkeypatch):
    """Numba's cache save fails (RuntimeError) when the interrupted callback never stored its object code:
    the campaign reports the Ctrl-C, not the failure it caused."""
    from toolbox.batch import campaign as C

    def warmup(spec, check=None):
        try:
            C._INTERRUPT.handler(signal.SIGINT, None)  # the Ctrl-C, raised inside a callback and dropped
        except KeyboardInterrupt:
            pass
        raise RuntimeError("no compiled object yet")

    monkeypatch.setattr(C, "_warmup", warmup)
    d = {"controller": {"law": "pd+"}, "simulation": {"t_final": 0.5, "solver": "RK4"},
         "campaign": {"runs": 8, "q": "uniform", "w": "normal"}}
    with pytest.raises(KeyboardInterrupt):
        C.run_campaign(d, progress=False)


def test_the_phase_lines_are_one_line_each_and_only_on_request(capfd, monkeypatch):
    from toolbox.batch import run_campaign

    d = {"controller": {"law": "pd+"}, "simulation": {"t_final": 0.5, "solver": "RK4"},
         "campaign": {"runs": 8, "q": "uniform", "w": "normal"}}
    monkeypatch.delenv("TOOLBOX_PROGRESS", raising=False)
    run_campaign(d)
    assert capfd.readouterr().err == ""  # not a terminal, no variable: silent, as before
    monkeypatch.setenv("TOOLBOX_PROGRESS", "1")
    run_campaign(d)
    lines = capfd.readouterr().err.splitlines()
    assert len(lines) == 3 and all(re.fullmatch(p, line) for p, line in zip(PHASES[:2], lines[:2])), lines
    assert lines[2] == "campaign: running 8 runs in chunks"
    run_campaign(d)  # the kernels are loaded now
    assert capfd.readouterr().err.splitlines()[1].startswith("campaign: loaded the kernels from the Numba cache in ")
    run_campaign(d, progress=False)  # --json turns progress off
    assert capfd.readouterr().err == ""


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
