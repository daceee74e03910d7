"""One-off compilation of the batched kernels: cold (empty Numba cache) against warm (the cache loaded).

Each case runs in a fresh process with its own empty ``NUMBA_CACHE_DIR``, first cold, then a
second fresh process on the same directory (warm: the baseline of the same run, the cost a
later campaign pays).  Cases: the default PD+ campaign kernel, then in the same process a
second variant that differs only in its torque limit and hybrid kind (it shares the first's
right-hand side), and the batched translational kernel of Table 6.4.  Target: every batched
attitude kernel under 10 s cold on the 2-core host (they took 15-40 s when Numba copied the
right-hand side's IR into each of its six call sites).

``python -m benchmarks.compile``
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

_CASE = """
import json, time
import numpy as np
from toolbox.batch import simulate_batch
from toolbox.batch.engine import HybridLoop
from toolbox.control.hybrid import law_spec
from toolbox.formation.translational import TranslationalGains, batch_translational
from toolbox.sim.simulate import ClosedLoop
q, w = np.array([[1.0, 0.0, 0.0, 0.0]]), np.zeros((1, 3))
out = {}
t = time.perf_counter(); simulate_batch(ClosedLoop(), q, w, 0.01); out["pd+"] = time.perf_counter() - t
hyb = HybridLoop(law=law_spec("hybrid-pd+", {"kp": 1.0, "kd": 2.0, "sigma": 0.1}))
t = time.perf_counter(); simulate_batch(hyb, q, w, 0.01); out["hybrid"] = time.perf_counter() - t
t = time.perf_counter()
batch_translational(TranslationalGains(), [[0.0, -100.0, 0.0]], [[0.0, 0.0, 0.0]], t_final=1.0, dt=0.5)
out["translational"] = time.perf_counter() - t
print(json.dumps(out))
"""


def _measure(cache: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", _CASE], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run() -> list:
    with tempfile.TemporaryDirectory() as cache:
        cold = _measure(cache)
        warm = _measure(cache)
    names = {"pd+": "PD+ campaign kernel (and its right-hand side)",
             "hybrid": "hybrid PD+ variant, same process (shares the right-hand side)",
             "translational": "batched translational kernel (Table 6.4)"}
    return [{"name": f"compile, cold cache: {names[k]}", "value": cold[k], "unit": "s",
             "target": 10.0 if k != "translational" else None, "baseline": warm[k]} for k in names]


if __name__ == "__main__":
    from benchmarks import format_table

    print(format_table(run()))
