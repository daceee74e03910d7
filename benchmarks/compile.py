"""One-off compilation of the batched kernels: cold (empty Numba cache) against warm (the cache loaded).

Each case runs in a fresh process with its own empty ``NUMBA_CACHE_DIR``, first cold, then a
second fresh process on the same directory (warm: the baseline of the same run, the cost a
later campaign pays).  Cases: the default PD+ campaign kernel, then in the same process a
second variant that differs only in its torque limit and hybrid kind (it shares the first's
right-hand side), and the batched translational kernel of Table 6.4.  Target: every batched
attitude kernel under 10 s cold on the 2-core host (they took 15-40 s when Numba copied the
right-hand side's IR into each of its six call sites).  Then, in a fresh process of their own,
the single-run kernels a fresh clone compiles first: the fixed-step hybrid attitude loop (noisy
hybrid PD+) and the Chapter 7 pointing loop (its right-hand side for the adaptive solver, the
fixed-step loop, and the hybrid-formation fixed-step loop), reported without a target.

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


_CASE_SINGLE = """
import json, time
import numpy as np
from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec
from toolbox.guidance.pointing import case_from_dict, simulate_pointing
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
out = {}
t = time.perf_counter()
spec = law_spec("hybrid-pd+", {"kp": 4.0, "kd": 5.0, "sigma": 0.1})
simulate_hybrid_attitude(RigidBody(), spec, [1.0, 0.0, 0.0, 0.0], [0.1, -0.3, 0.2], 1.0, noise=MeasurementNoise(seed=0))
out["hybrid-single"] = time.perf_counter() - t
q0 = np.array([0.9437, 0.1277, 0.1449, -0.2685])
q0 = (q0 / np.linalg.norm(q0)).tolist()
raw = {"kind": "pointing", "reference": {"type": "target", "lon": 0.0, "lat": 0.0},
       "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 79.0},
       "leader": {"q": q0, "w": [0.01, -0.02, 0.01]},
       "follower": {"p": [0.0, -100.0, 0.0], "p_d": [0.0, -1000.0, 500.0], "q": q0, "w": [0.01, -0.02, 0.01]},
       "controller": {"attitude_law": "hybrid-formation", "kq": 5.0, "kw": 10.0, "gamma": 1.0, "sigma": 0.1,
                      "kp_translation": 0.5, "kd_translation": 0.5},
       "simulation": {"t_final": 1.0}}
case, _ = case_from_dict(raw)
for key, solver in (("pointing-adaptive", "DOP853"), ("pointing-rk4", "RK4")):
    t = time.perf_counter()
    simulate_pointing(case, 1.0, solver=solver)
    out[key] = time.perf_counter() - t
print(json.dumps(out))
"""


def _measure(cache: str, case: str = _CASE) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", case], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run() -> list:
    with tempfile.TemporaryDirectory() as cache:
        cold = _measure(cache)
        warm = _measure(cache)
    with tempfile.TemporaryDirectory() as cache:
        cold.update(_measure(cache, _CASE_SINGLE))
        warm.update(_measure(cache, _CASE_SINGLE))
    names = {"pd+": "PD+ campaign kernel (and its right-hand side)",
             "hybrid": "hybrid PD+ variant, same process (shares the right-hand side)",
             "translational": "batched translational kernel (Table 6.4)",
             "hybrid-single": "single-run fixed-step hybrid attitude loop (noisy hybrid PD+)",
             "pointing-adaptive": "pointing loop, hybrid-formation law: right-hand side (adaptive solver)",
             "pointing-rk4": "pointing loop, hybrid-formation law: fixed-step hybrid loop, same process"}
    return [{"name": f"compile, cold cache: {names[k]}", "value": cold[k], "unit": "s",
             "target": 10.0 if k in ("pd+", "hybrid") else None, "baseline": warm[k]} for k in names]


if __name__ == "__main__":
    from benchmarks import format_table

    print(format_table(run()))
