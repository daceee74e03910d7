"""Campaign throughput: 100,000 PD+ runs of 30 s at RK4 dt = 0.01 s (J_p, J_q, J_w included).

In one process: the batched compiled kernels on all cores (``run_campaign``),
against two per-run ``solve_ivp`` loops timed on a few hundred runs of the same
campaign and extrapolated, all measured in this run: the toolbox's own
single-run simulator (compiled RHS, RK45 at rtol = atol = 1e-9, the thesis's
ODE45), and the plain-NumPy RHS a user would otherwise write (the "Python loop
over solve_ivp", quoted at about 43 runs/s elsewhere: the baseline of the 500x
target).  Targets:
<= 2 s (>= 50,000 runs/s), >= 500x the baseline's rate, peak memory < 500 MB, and
hybrid sliding-surface campaigns (4.15)-(4.17) at >= 20,000 runs/s.  Start-up/JIT
time is reported separately and excluded from the rates.  The rates are the best
of ``repeats`` campaigns (the machine is shared: the best run is the least disturbed).
A fresh campaign's ``startup_s`` (target 0.3 s) is printed beside Numba's floor, the first call of a
trivial cached function in a fresh process with the same imports (:func:`numba_floor`), measured
interleaved with it; their difference is the toolbox's own start-up (restated target 0.1 s).

``python -m benchmarks.campaign [runs] [baseline_runs]``
"""

from __future__ import annotations

import contextlib
import resource
import sys
import time
import tracemalloc

import numpy as np


_FRESH = """
import json
from toolbox.batch import DEFAULT_CAMPAIGN, run_campaign
spec = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
r = run_campaign(spec, runs=256, progress=False)  # the kernels are on disk: warm cache
again = run_campaign(spec, runs=256, progress=False)
print(json.dumps({"startup_s": r.startup_s, "kernels_s": again.startup_s}))
"""


_FLOOR = """
import json, time
import numba
import numpy as np
import toolbox.batch  # the imports of a campaign process, outside the timing as they are in startup_s


@numba.njit(cache=True)
def f(x):
    return x.sum()


a = np.ones(4)
t = time.perf_counter()
f(a)
print(json.dumps({"first_call_s": time.perf_counter() - t}))
"""


@contextlib.contextmanager
def numba_floor():
    """Numba's own cost of a first compiled call in a new process with a warm cache: a trivial ``cache=True``
    function (Numba's typing and target contexts, set up at the first call, and one cache load), timed after
    the imports a campaign makes.  A campaign's ``startup_s`` pays the same set-up, so the difference is the
    toolbox's own start-up.

    Yields a function that times one fresh process, after one that compiled the function into a temporary
    cache, so that the caller can interleave it with its own measurement (the host's load drifts)."""
    import json
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        script = Path(d) / "floor.py"
        script.write_text(_FLOOR)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(d) / "cache"))

        def once() -> float:
            out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=True, env=env)
            return json.loads(out.stdout.strip().splitlines()[-1])["first_call_s"]

        once()  # compiles into the cache
        yield once


def fresh_startup() -> dict:
    """``startup_s`` of a default campaign in a new process (warm kernel cache), and of a second
    campaign in that process (kernel dispatch only: Numba's typing and target contexts are set up)."""
    import json
    import os
    import subprocess

    out = subprocess.run([sys.executable, "-c", _FRESH], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(runs: int = 100000, baseline_runs: int = 200, repeats: int = 3) -> list:
    from toolbox.batch import DEFAULT_CAMPAIGN, run_campaign
    from toolbox.batch.distributions import initial_states
    from toolbox.sim.simulate import ClosedLoop, simulate

    spec = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    spec["campaign"]["runs"] = runs
    hyb = {k: dict(v) for k, v in spec.items()}
    hyb["controller"] = {"law": "hybrid-sliding", "kq": 1.0, "kw": 2.0, "gamma": 1.0, "sigma": 0.1}
    run_campaign(spec, runs=512, progress=False)  # JIT / cache load outside the measurement
    fresh, floors = [], []
    with numba_floor() as floor_once:
        for _ in range(7):  # best of 7, interleaved with the floor: the machine is shared
            fresh.append(fresh_startup())
            floors.append(floor_once())
    first = min(f["startup_s"] for f in fresh)
    kern = min(f["kernels_s"] for f in fresh)
    floor = min(floors)
    run_campaign(hyb, runs=512, progress=False)
    tracemalloc.start()
    res = run_campaign(spec, progress=False)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    compute = res.wall_s - res.startup_s
    for _ in range(repeats - 1):
        r = run_campaign(spec, progress=False)
        if r.wall_s - r.startup_s < compute:
            res, compute = r, r.wall_s - r.startup_s
    hyb_rate = max(run_campaign(hyb, progress=False).runs_per_s for _ in range(repeats))

    # baseline: the same runs, one solve_ivp call each
    st = initial_states(1, 0, baseline_runs, runs, "uniform", (0.1, 0.1))
    loop = ClosedLoop()
    simulate(loop, st["q0"][0], st["w0"][0], 1.0)  # warm the single-run kernels
    t = time.perf_counter()
    jp = [simulate(loop, q, w, 30.0, solver="RK45").J_p for q, w in zip(st["q0"], st["w0"])]
    base_rate = baseline_runs / (time.perf_counter() - t)
    from benchmarks.single_run import _numpy_baseline

    n_plain = max(20, baseline_runs // 4)
    t = time.perf_counter()
    jp_plain = [_numpy_baseline(q, w, sign=1.0 if q[0] >= 0 else -1.0) for q, w in zip(st["q0"][:n_plain],
                                                                                         st["w0"][:n_plain])]
    plain_rate = n_plain / (time.perf_counter() - t)
    assert np.allclose(jp_plain, jp[:n_plain], rtol=1e-6), "plain-NumPy baseline must be the same closed loop"
    # same runs, same answers (RK4 at 0.01 vs RK45 at 1e-9)
    agree = float(np.max(np.abs(res["base"]["J_p"][:baseline_runs] / np.array(jp) - 1.0)))
    return [
        {"name": "campaign 100k PD+ 30 s wall (excl. start-up)", "value": compute, "unit": "s", "target": 2.0,
         "baseline": runs / base_rate},
        {"name": "campaign runs/s", "value": res.runs_per_s, "unit": "runs/s", "target": 50000.0,
         "baseline": base_rate},
        {"name": "campaign speed-up vs solve_ivp loop (plain NumPy RHS)", "value": res.runs_per_s / plain_rate,
         "unit": "x", "target": 500.0, "baseline": plain_rate},
        {"name": "campaign speed-up vs solve_ivp loop (compiled RHS)", "value": res.runs_per_s / base_rate,
         "unit": "x", "target": None, "baseline": base_rate},
        {"name": "campaign hybrid-sliding (4.15)-(4.17) runs/s", "value": hyb_rate, "unit": "runs/s",
         "target": 20000.0, "baseline": None},
        {"name": "campaign start-up (JIT cache load)", "value": res.startup_s, "unit": "s", "target": None,
         "baseline": None},
        {"name": "campaign startup_s, fresh process, warm cache", "value": first, "unit": "s", "target": 0.3,
         "baseline": None},
        {"name": "  second campaign in that process (kernels only)", "value": kern, "unit": "s",
         "target": None, "baseline": None},
        {"name": "  Numba's floor: first call of a trivial cached function, fresh process", "value": floor,
         "unit": "s", "target": None, "baseline": None},
        {"name": "  startup_s over that floor (the toolbox's own start-up)", "value": first - floor, "unit": "s",
         "target": 0.1, "baseline": floor},
        {"name": "campaign peak traced memory", "value": peak / 2**20, "unit": "MB", "target": 500.0,
         "baseline": None},
        {"name": "campaign process max RSS", "value": rss, "unit": "MB", "target": 500.0, "baseline": None},
        {"name": "campaign J_p max rel diff vs RK45 1e-9", "value": agree, "unit": "", "target": 1e-6,
         "baseline": None},
    ]


if __name__ == "__main__":
    from benchmarks import format_table

    args = [int(a) for a in sys.argv[1:]]
    print(format_table(run(*args)))
