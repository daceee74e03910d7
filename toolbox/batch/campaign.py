r"""The Monte Carlo campaign runner: in-process on all cores, or on a Dask cluster.

:func:`run_campaign` cuts the runs into *execution chunks* (contiguous run
ranges), integrates each chunk with the compiled kernels for every compared
variant, and assembles per-run arrays in run order.  Results are bit-identical
for any worker count, chunk size, retry, and local versus cluster execution:

* a run's initial state depends only on (seed, run index) -- the random
  stream is defined on fixed seed blocks (:mod:`toolbox.batch.distributions`),
  independent of the execution chunking;
* a run's arithmetic does not depend on its neighbours or on which kernel block
  or thread it lands in (padded fixed-size blocks, no cross-run reductions,
  no reassociating fast-math; FMA contraction is the same for every run);
* chunk results are placed by chunk index, so a chunk that a cluster re-runs
  after a lost worker replaces nothing and duplicates nothing.  Dask tasks
  carry unique keys (``pure=False`` semantics) so identical arguments are
  never merged.

Timing: ``startup_s`` is the cluster start plus the JIT compile/cache load
(a one-step warm-up of every kernel, on every Dask worker); ``runs_per_s`` is
``runs / (wall_s - startup_s)``.

Progress: a tqdm bar on a terminal, after the warm-up lines ``campaign: compiling kernels ...``
and, when a kernel had to be compiled (the first run of a configuration on a machine),
``campaign: compiled N kernels in S s ...``.  With the environment variable ``TOOLBOX_PROGRESS=1``
one line on stderr as each phase starts, on any stderr, for logs and for tools that wait for a
phase: ``compiling kernels ...`` before the warm-up, ``compiled N kernels in S s ...`` or
``loaded the kernels from the Numba cache in S s`` after it (:mod:`toolbox.batch.warmup`), and
``running N runs in chunks`` before the first chunk.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
import uuid
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..budget import check_memory
from ..errors import RunError, ToolboxInputError
from ..io import atomic_write
from ._kernels import BLOCK
from .distributions import initial_states
from .engine import equilibrium_signs, simulate_batch
from .spec import CampaignSpec
from .translational import TRANS_FUNCTIONALS
from .warmup import warm_up as _warmup, warmup_message

__all__ = ["run_campaign", "CampaignResult", "accuracy_check", "FUNCTIONALS"]

FUNCTIONALS = ("J_p", "J_q", "J_w")
#: design metrics per run (toolbox.sim.metrics): maxima over the RK4 grid, settling time to settle_deg
METRICS = ("peak_torque", "peak_torque_axis", "settling_time")
_PCT = (5, 25, 50, 75, 95, 99)


def _as_spec(spec) -> CampaignSpec:
    if isinstance(spec, CampaignSpec):
        return spec
    if isinstance(spec, dict):
        return CampaignSpec.from_dict(spec)
    raise ToolboxInputError("spec", "must be a CampaignSpec or a scenario dict")


# ---------------------------------------------------------------------------
# one chunk (runs in-process or on a Dask worker)
# ---------------------------------------------------------------------------
def _chunk_states(spec: CampaignSpec, start: int, stop: int) -> dict:
    return initial_states(spec.seed, start, stop, spec.runs, spec.q, spec.w_sd, spec.rho_sd, spec.rho_dot_sd,
                          w_kind=spec.w, q_initial=spec.q_initial, q_sd_deg=spec.q_sd_deg, w_initial=spec.w_initial)


def _run_chunk(spec: CampaignSpec, start: int, stop: int, threads: Optional[int] = None) -> dict:
    """Integrate runs start..stop-1 for every variant; plain arrays out."""
    st = _chunk_states(spec, start, stop)
    out = {"start": start, "stop": stop}
    for v in spec.variants:
        loop = spec.loop(v)
        sign = v.sign if v.sign is not None else None
        r = simulate_batch(loop, st["q0"], st["w0"], spec.t_final, dt=spec.dt, sign=sign, threads=threads,
                           run_index=np.arange(start, stop), settle_deg=spec.settle_deg, max_steps=spec.max_steps)
        out[v.name] = {"J_p": r.J_p, "J_q": r.J_q, "J_w": r.J_w, "sign": r.sign.astype(np.int8),
                       "eps_f": r.eps_f, "w_f": np.linalg.norm(r.w_f, axis=1),
                       **{m: getattr(r, m) for m in METRICS}}
        if r.jumps is not None:
            out[v.name]["jumps"] = r.jumps.astype(np.int32)
            out[v.name]["h_f"] = r.h_f.astype(np.int8)
    if spec.compare == "equilibria":
        # the [controller] rule's choice, to score it against the exact rollouts
        out["rule_sign"] = equilibrium_signs(spec.rule_sign_loop(), st["q0"], st["w0"]).astype(np.int8)
    return out


def _chunks(runs: int, chunk_size: int):
    return [(a, min(a + chunk_size, runs)) for a in range(0, runs, chunk_size)]


class _Interrupt:
    """SIGINT during a campaign: raise KeyboardInterrupt as Python does, and remember it, because a
    KeyboardInterrupt raised inside a ctypes callback (the JIT compiler's: LLVM calls Numba's object
    cache hooks while it emits machine code) is printed as "Exception ignored ..." and dropped.
    :meth:`check` re-raises it between kernels of the warm-up and between chunks; while installed,
    :meth:`unraisable` keeps the dropped one off stderr (the command prints one line for it)."""

    def __init__(self):
        self.seen = False
        self.previous = self.previous_hook = None

    def handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def check(self):
        if self.seen:
            raise KeyboardInterrupt

    def unraisable(self, info):
        """``sys.unraisablehook``: a KeyboardInterrupt of :meth:`handler` is remembered, not printed."""
        if self.seen and info.exc_type is not None and issubclass(info.exc_type, KeyboardInterrupt):
            return
        (self.previous_hook or sys.__unraisablehook__)(info)

    def install(self):
        """Take over SIGINT (main thread, default handler only) and the unraisable hook;
        :meth:`restore` gives both back."""
        import signal
        import threading

        self.seen, self.previous, self.previous_hook = False, None, None
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self.previous = signal.signal(signal.SIGINT, self.handler)
            self.previous_hook, sys.unraisablehook = sys.unraisablehook, self.unraisable
        return self

    def restore(self):
        import signal

        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            self.previous = None
        if self.previous_hook is not None:
            sys.unraisablehook, self.previous_hook = self.previous_hook, None


_INTERRUPT = _Interrupt()

#: wall time one in-process chunk aims at [s]: a compiled kernel does not see Ctrl-C, so the
#: chunk length bounds how long an interrupted campaign takes to stop
CHUNK_SECONDS = 0.2
#: the largest in-process chunk [runs]
MAX_CHUNK = 16384


def _run_timed(spec: CampaignSpec, workers, bar, target: float = CHUNK_SECONDS) -> list:
    """Run all runs in-process in chunks sized to about ``target`` seconds each.

    The first chunk is one kernel block; each next chunk is sized from the measured time per
    run (whole blocks, at most :data:`MAX_CHUNK`).  Chunking never changes a run's result.
    """
    results, a, size = [], 0, BLOCK
    while a < spec.runs:
        _INTERRUPT.check()
        b = min(a + size, spec.runs)
        t = time.perf_counter()
        results.append(_run_chunk(spec, a, b, workers))
        per_run = max((time.perf_counter() - t) / (b - a), 1e-9)
        if bar is not None:
            bar.update(b - a)
        a = b
        size = int(min(MAX_CHUNK, max(BLOCK, (target / per_run) // BLOCK * BLOCK)))
    return results


# ---------------------------------------------------------------------------
# result
# ---------------------------------------------------------------------------
def _stats(x: np.ndarray) -> dict:
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):  # settling times of runs that never settle are inf
        fin = x[np.isfinite(x)]
        d = {"mean": math.inf, "std": float(fin.std(ddof=1)) if len(fin) > 1 else 0.0,
             "min": float(x.min()), "max": float(x.max()), "inf_fraction": float(np.mean(np.isinf(x)))}
        for p, v in zip(_PCT, np.percentile(x, _PCT, method="nearest")):
            d[f"p{p}"] = float(v)
        return d
    d = {"mean": float(x.mean()), "std": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
         "min": float(x.min()), "max": float(x.max())}
    for p, v in zip(_PCT, np.percentile(x, _PCT)):
        d[f"p{p}"] = float(v)
    return d


@dataclass
class CampaignResult:
    """Per-run arrays, summary statistics and provenance of one campaign.

    ``q0`` (runs, 4), ``w0`` (runs, 3): the initial states.  ``variants[name]``:
    dict of per-run arrays ``J_p``, ``J_q``, ``J_w``, ``sign`` (equilibrium
    used), ``eps_f`` (|eps(t_f)|) and ``w_f`` (|omega(t_f)|).  ``rule_sign``:
    for ``compare = "equilibria"``, the [controller] rule's choice per run.
    """

    spec: CampaignSpec
    q0: np.ndarray
    w0: np.ndarray
    variants: dict
    wall_s: float
    startup_s: float
    rule_sign: Optional[np.ndarray] = None
    trajectories: dict = field(default_factory=dict)
    accuracy: Optional[dict] = None
    execution: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return int(len(self.q0))

    @property
    def runs_per_s(self) -> float:
        compute = self.wall_s - self.startup_s
        return self.runs / compute if compute > 0 else math.inf

    def __getitem__(self, name) -> dict:
        return self.variants[name]

    def summary(self) -> dict:
        """Means, percentiles, win rates and (equilibria) hit rates."""
        out = {"variants": {n: {f: _stats(a[f]) for f in FUNCTIONALS} for n, a in self.variants.items()}}
        for n, a in self.variants.items():
            out["variants"][n]["plus_fraction"] = float(np.mean(a["sign"] > 0))
            out["variants"][n]["eps_f_max"] = float(np.max(a["eps_f"]))
            for m in METRICS:
                if m in a:
                    out["variants"][n][m] = _stats(a[m])
            if "jumps" in a:  # hybrid laws: jumps per run and the fraction of runs that jumped
                out["variants"][n]["jumps"] = _stats(a["jumps"])
                out["variants"][n]["jumped_fraction"] = float(np.mean(a["jumps"] > 0))
        names = list(self.variants)
        wins = {}
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                wins[f"{a} vs {b}"] = {
                    f: {"a_wins": float(np.mean(self.variants[a][f] < self.variants[b][f])),
                        "b_wins": float(np.mean(self.variants[b][f] < self.variants[a][f]))}
                    for f in FUNCTIONALS
                }
        if wins:
            out["win_rates"] = wins
        if self.spec.compare == "equilibria":
            jp, jm = self.variants["+"]["J_p"], self.variants["-"]["J_p"]
            best = np.where(jp <= jm, 1, -1)
            hits = int(np.sum(self.rule_sign == best))
            cheaper = np.minimum(jp, jm)
            chosen = np.where(self.rule_sign > 0, jp, jm)
            out["selector"] = {
                "rule": self.spec.base.equilibrium,
                "hits": hits, "hit_rate": hits / self.runs,
                "plus_cheaper_fraction": float(np.mean(best > 0)),
                "J_p_chosen_mean": float(chosen.mean()), "J_p_best_mean": float(cheaper.mean()),
                "J_p_regret_mean": float((chosen - cheaper).mean()),
            }
        return out

    def provenance(self) -> dict:
        import numba
        import scipy

        from .. import __version__

        return {
            "toolbox": __version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "python": sys.version.split()[0], "platform": platform.platform(),
            "spec": self.spec.describe(), "execution": dict(self.execution),
        }

    def to_json_dict(self) -> dict:
        """``runs``, ``wall_s``, ``runs_per_s``, ``startup_s``, J_p/J_q/J_w of the first variant,
        ``variants`` (one such object each), win rates, selector hit rate, accuracy, provenance."""
        s = self.summary()
        first = next(iter(self.variants))
        d = {
            "runs": self.runs, "seed": self.spec.seed, "wall_s": self.wall_s, "startup_s": self.startup_s,
            "runs_per_s": self.runs_per_s, "loops_per_s": self.runs_per_s * len(self.variants),
            **{f: s["variants"][first][f] for f in FUNCTIONALS},
            "variants": s["variants"],
        }
        for k in ("win_rates", "selector"):
            if k in s:
                d[k] = s[k]
        if self.accuracy is not None:
            d["accuracy"] = self.accuracy
        d["provenance"] = self.provenance()
        return d

    def save(self, path) -> None:
        """NPZ with the per-run arrays and a JSON provenance string (seed, versions, dt, law, gains, solver)."""
        arrays = {"q0": self.q0, "w0": self.w0}
        for n, a in self.variants.items():
            for k, v in a.items():
                arrays[f"{n}/{k}"] = v
        if self.rule_sign is not None:
            arrays["rule_sign"] = self.rule_sign
        meta = {"provenance": self.provenance(), "summary": self.summary(), "wall_s": self.wall_s,
                "startup_s": self.startup_s, "runs_per_s": self.runs_per_s, "accuracy": self.accuracy}
        arrays["provenance_json"] = np.array(json.dumps(meta, default=float))

        def write(tmp):
            with open(tmp, "wb") as fh:  # a file object: NumPy adds no ".npz", the file is exactly ``path``
                np.savez_compressed(fh, **arrays)

        atomic_write(path, write)


# ---------------------------------------------------------------------------
# runner
# ---------------------------------------------------------------------------
#: environment variable: "1" prints one stderr line as each campaign phase starts
PROGRESS_ENV = "TOOLBOX_PROGRESS"


def _phase(progress, message: str, bar_too: bool = False) -> None:
    """One line ``campaign: <message>`` on stderr when ``TOOLBOX_PROGRESS=1`` (and progress is not off);
    ``bar_too``: also where the progress bar is shown (a terminal)."""
    if progress is False:
        return
    if os.environ.get(PROGRESS_ENV, "").strip() not in ("", "0") or (bar_too and (progress or sys.stderr.isatty())):
        print(f"campaign: {message}", file=sys.stderr, flush=True)


def _progress_bar(progress, total):
    use = progress if progress is not None else sys.stderr.isatty()
    if not use:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="campaign", file=sys.stderr)


def run_campaign(
    spec,
    *,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    workers: Optional[int] = None,
    chunk_size: Optional[int] = None,
    dask: bool = False,
    scheduler: Optional[str] = None,
    progress: Optional[bool] = None,
) -> CampaignResult:
    """Run a campaign (:class:`CampaignSpec` or its dict form).

    ``runs``/``seed`` override the spec.  In-process (default): the compiled
    kernels on ``workers`` threads (default all cores).  ``dask=True``: an
    embedded ``LocalCluster`` with ``workers`` single-threaded worker processes
    (default 2); ``scheduler="tcp://host:port"``: an existing cluster.
    ``chunk_size``: runs per execution chunk (default: time-sized in-process, about
    four chunks per Dask worker); it never changes the results.  Without it, in-process chunks are
    sized to about :data:`CHUNK_SECONDS` of wall time each, so Ctrl-C (KeyboardInterrupt) stops a
    campaign within about that time; during the one-off JIT compilation it stops it at the next
    return to Python (see :class:`_Interrupt`).  ``progress``: tqdm bar (default only when stderr
    is a TTY); ``TOOLBOX_PROGRESS=1`` adds one stderr line per phase (:func:`_phase`).
    """
    t0 = time.perf_counter()
    spec = _as_spec(spec).with_overrides(runs=runs, seed=seed)
    # per run: the initial state twice (drawn, then assembled) and 6 numbers per variant
    check_memory(spec.runs * 8.0 * (14 + 6 * max(1, len(spec.variants))), "campaign.runs",
                 f"{spec.runs} runs; lower campaign.runs (or --runs) or split the campaign over seeds")
    if workers is not None:
        workers = int(workers)
        if workers < 1:
            raise ToolboxInputError("workers", f"must be >= 1, got {workers}")
    if chunk_size is not None:
        chunk_size = int(chunk_size)
        if chunk_size < 1:
            raise ToolboxInputError("chunk_size", f"must be >= 1, got {chunk_size}")
    distributed = bool(dask) or scheduler is not None
    client = cluster = None
    if distributed:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover
            raise ToolboxInputError("dask", "needs the 'dask' extra: pip install 'dask[distributed]'") from None
        if scheduler is not None:
            client = _connect(Client, scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or 2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        chunk_size = chunk_size or max(BLOCK, -(-spec.runs // (4 * n_workers)))
    chunks = _chunks(spec.runs, chunk_size) if chunk_size else None
    bar = None
    interrupt = _INTERRUPT.install()
    try:
        if distributed:
            # every worker compiles / loads its kernels now; a worker lost here is
            # simply replaced (its tasks are rescheduled), so errors are not fatal
            _phase(progress, "compiling kernels on the workers (or loading them from the Numba cache)")
            client.run(_warmup, spec, on_error="return")
            startup = time.perf_counter() - t0
            _phase(progress, f"running {spec.runs} runs in {len(chunks)} chunks")
            bar = _progress_bar(progress, spec.runs)
            results = _run_dask(client, spec, chunks, bar)
            execution = {"mode": "dask", "scheduler": client.scheduler.address, "workers": n_workers}
        else:
            _phase(progress, "compiling kernels (or loading them from the Numba cache)", bar_too=True)
            seconds, compiled = _warmup(spec, _INTERRUPT.check)
            startup = time.perf_counter() - t0  # the warm-up included, once
            interrupt.check()
            _phase(progress, warmup_message(seconds, compiled), bar_too=bool(compiled))
            _phase(progress, f"running {spec.runs} runs in chunks")
            bar = _progress_bar(progress, spec.runs)
            if chunks is None:  # time-sized chunks: Ctrl-C stops the campaign within about CHUNK_SECONDS
                results = _run_timed(spec, workers, bar)
            else:
                results = []
                for a, b in chunks:
                    interrupt.check()
                    results.append(_run_chunk(spec, a, b, workers))
                    if bar is not None:
                        bar.update(b - a)
            import numba

            execution = {"mode": "in-process", "threads": workers or numba.get_num_threads()}
    except Exception:
        if interrupt.seen:  # a failure after a Ctrl-C that the compiler dropped is that Ctrl-C: e.g. Numba's
            raise KeyboardInterrupt from None  # cache save misses the object code the interrupted hook never stored
        raise
    finally:
        interrupt.restore()
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    interrupt.check()  # a Ctrl-C dropped inside the JIT compiler still stops the campaign
    execution.update(chunk_size=chunk_size or max(r["stop"] - r["start"] for r in results), chunks=len(results))
    res = _assemble(spec, results)
    wall = time.perf_counter() - t0
    res.wall_s, res.startup_s, res.execution = wall, startup, execution
    if spec.record:
        st = _chunk_states(spec, 0, spec.runs) if spec.runs <= 1 << 20 else None
        v = spec.variants[0]
        idx = list(spec.record)
        q0, w0 = (st["q0"], st["w0"]) if st is not None else (res.q0, res.w0)
        r = simulate_batch(spec.loop(v), q0[idx], w0[idx], spec.t_final, dt=spec.dt,
                           sign=v.sign, record=range(len(idx)), max_steps=spec.max_steps)
        res.trajectories = {idx[k]: tr for k, tr in r.trajectories.items()}
    if spec.accuracy_sample:
        res.accuracy = accuracy_check(res, sample=spec.accuracy_sample)
    return res


#: seconds to reach an existing Dask scheduler before giving up
SCHEDULER_TIMEOUT = 5.0


def _connect(Client, scheduler: str):
    """A client of the scheduler at ``scheduler`` (``tcp://host:port`` or ``host:port``), or one-line errors:
    a malformed address is a ToolboxInputError, an unreachable one a RunError after SCHEDULER_TIMEOUT s."""
    import re

    if not isinstance(scheduler, str) or not re.fullmatch(r"(?:(?:tcp|tls|ws|wss|ucx|inproc)://)?[\w.\-\[\]:]+:\d{1,5}",
                                                          scheduler):
        raise ToolboxInputError("--scheduler", f"must be a scheduler address such as tcp://host:8786, got {scheduler!r}")
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        raise RunError(f"--scheduler: cannot reach {scheduler} within {SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}); "
                       f"start the scheduler or leave out --scheduler") from None


def _run_dask(client, spec, chunks, bar):
    from dask.distributed import as_completed

    tag = uuid.uuid4().hex[:12]
    futures = {}
    for i, (a, b) in enumerate(chunks):
        f = client.submit(_run_chunk, spec, a, b, 1, key=f"toolbox-campaign-{tag}-{i}", pure=False, retries=3)
        futures[f.key] = (i, f)
    results = [None] * len(chunks)
    for fut in as_completed([f for _, f in futures.values()]):
        i, _ = futures[fut.key]
        r = fut.result()
        if results[i] is None:  # a re-run chunk never lands twice
            results[i] = r
            if bar is not None:
                bar.update(r["stop"] - r["start"])
    return results


def _assemble(spec: CampaignSpec, results: list) -> CampaignResult:
    results = sorted(results, key=lambda r: r["start"])
    edges = [(r["start"], r["stop"]) for r in results]
    if edges[0][0] != 0 or edges[-1][1] != spec.runs or any(a[1] != b[0] for a, b in zip(edges, edges[1:])):
        raise RuntimeError(f"campaign chunks do not tile [0, {spec.runs}): {edges}")
    st = _chunk_states(spec, 0, spec.runs)
    variants = {v.name: {k: np.concatenate([r[v.name][k] for r in results]) for k in results[0][v.name]}
                for v in spec.variants}
    rule = np.concatenate([r["rule_sign"] for r in results]) if spec.compare == "equilibria" else None
    return CampaignResult(spec=spec, q0=st["q0"], w0=st["w0"], variants=variants, wall_s=0.0, startup_s=0.0,
                          rule_sign=rule)


# ---------------------------------------------------------------------------
# accuracy check
# ---------------------------------------------------------------------------
def accuracy_check(result: CampaignResult, *, sample: int = 4, rtol: float = 1e-12, indices=None,
                   solver: str = "DOP853") -> dict:
    """Re-run a sample of runs with SciPy ``solver`` at rtol = atol = ``rtol`` and compare functionals.

    Runs are spaced evenly over the campaign (so a stepped sd is covered), for
    every variant, with the sign the campaign used.  Returns the max relative
    difference per functional, the indices, and the RK4 step ``dt``; the RK4
    global error is O(dt^4), so at dt = 0.01 expect ~1e-8 and fail above
    ``tolerance`` (1e-6 by default reading of the thesis's ODE4 at 0.01 s).
    """
    from ..sim.hybrid_attitude import simulate_hybrid_attitude
    from ..sim.simulate import simulate
    from .engine import HybridLoop

    spec = result.spec
    if spec.noise is not None:
        raise ToolboxInputError("campaign.accuracy_sample", "the accuracy check re-runs noise-free; the batched noise "
                                "is its own stream (compare with simulate_batch(..., noise_samples=...) instead)")
    n = result.runs
    if indices is None:
        sample = max(1, min(int(sample), n))
        indices = np.unique(np.linspace(0, n - 1, sample).round().astype(int))
    rel = {f: 0.0 for f in FUNCTIONALS}
    for v in spec.variants:
        loop = spec.loop(v)
        for i in indices:
            sgn = int(result.variants[v.name]["sign"][i])
            if isinstance(loop, HybridLoop):
                # jumps at the step starts are part of the RK4 hybrid solution; compare with the
                # single-run fixed-step hybrid simulator (same semantics) instead of an adaptive one
                tr = simulate_hybrid_attitude(loop.body, loop.law, result.q0[i], result.w0[i], spec.t_final,
                                              reference=loop.reference, disturbance=loop.disturbance, h0=sgn,
                                              solver="RK4", dt=spec.dt)
            else:
                tr = simulate(loop, result.q0[i], result.w0[i], spec.t_final, solver=solver, rtol=rtol, atol=rtol,
                              sign=sgn)
            for f in FUNCTIONALS:
                ref = getattr(tr, f)
                rel[f] = max(rel[f], abs(result.variants[v.name][f][i] - ref) / max(abs(ref), 1e-300))
    tol = 1e-6
    return {"solver": solver, "rtol": rtol, "atol": rtol, "dt": spec.dt, "indices": [int(i) for i in indices],
            "max_rel_diff": rel, "tolerance": tol, "passed": bool(max(rel.values()) <= tol)}


# ---------------------------------------------------------------------------
# translational campaigns (Chapter 6 follower position)
# ---------------------------------------------------------------------------
def _translational_stats(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {"mean": float(x.mean()), "std": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
            "p50": float(np.median(x)), "p95": float(np.percentile(x, 95)), "max": float(x.max())}


def run_translational_campaign(spec, *, runs: Optional[int] = None, seed: Optional[int] = None,
                               chunk_size: int = 4096, orbit=None) -> dict:
    """Run every law of ``spec.translational`` on the campaign's seeded initial relative states.

    ``spec``: a CampaignSpec (or its dict form) with ``[campaign] rho_sd`` and ``rho_dot_sd`` and a
    ``[translational]`` section.  ``runs``/``seed`` override the spec; ``chunk_size`` bounds the
    memory and never changes a result; ``orbit``: leader orbit (default Section 2.8.1).

    Returns ``{"runs", "seed", "rho0" (runs, 3), "rho_dot0" (runs, 3), "laws": {name: {"J_pos",
    "J_vel", "J_pow", "final_error" (per-run arrays), "summary": {functional: stats}}},
    "wall_s", "runs_per_s", "provenance"}``.
    """
    from ..formation.translational import batch_translational
    from .distributions import initial_states

    spec = _as_spec(spec).with_overrides(runs=runs, seed=seed)
    ts = spec.translational
    if ts is None:
        raise ToolboxInputError("translational", "the campaign has no [translational] section")
    if spec.rho_sd is None or spec.rho_dot_sd is None:
        raise ToolboxInputError("campaign.rho_sd", "a translational campaign needs rho_sd and rho_dot_sd")
    chunk_size = int(chunk_size)
    if chunk_size < 1:
        raise ToolboxInputError("chunk_size", f"must be >= 1, got {chunk_size}")
    t0 = time.perf_counter()
    st = initial_states(spec.seed, 0, spec.runs, spec.runs, spec.q, spec.w_sd, spec.rho_sd, spec.rho_dot_sd)
    out = {}
    for name, g in ts.laws:
        parts = []
        for a in range(0, spec.runs, chunk_size):
            b = min(a + chunk_size, spec.runs)
            parts.append(batch_translational(g, st["rho0"][a:b], st["rho_dot0"][a:b], t_final=ts.t_final, dt=ts.dt,
                                             orbit=orbit, rho_d=ts.rho_d, m_f=ts.m_f, max_steps=ts.max_steps))
        res = {k: np.concatenate([p[k] for p in parts]) for k in TRANS_FUNCTIONALS + ("final_error",)}
        res["summary"] = {k: _translational_stats(res[k]) for k in TRANS_FUNCTIONALS}
        out[name] = res
    wall = time.perf_counter() - t0
    return {"runs": spec.runs, "seed": spec.seed, "rho0": st["rho0"], "rho_dot0": st["rho_dot0"], "laws": out,
            "wall_s": wall, "runs_per_s": spec.runs * len(ts.laws) / wall if wall > 0 else float("inf"),
            "provenance": {"spec": spec.describe(), "translational": ts.describe(),
                           "integrator": "toolbox.formation.translational.batch_translational"}}
