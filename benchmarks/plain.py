"""In-run baseline for the batched kernels: a plain blocked structure-of-arrays Numba RK4.

The same closed loop as the default campaign -- PD+ (3.15) regulation to the identity,
tau = -kp (s/2) eps - kd omega, on (2.82)-(2.83) with the default inertia, J_p of (2.124)
integrated -- written the obvious way: state (q, omega, J_p) as an (n_blocks, 8, 1024)
array, one RK4 step for all 1,024 runs of a block per time step (inner loop over runs,
vectorised by LLVM), ``prange`` over blocks.  No metrics, no other functionals.
``python -m benchmarks`` reports toolbox/plain on the same runs, in the same process,
and the host's vector width.

``python -m benchmarks.plain [runs]``
"""

from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit, prange

BLOCK = 1024
J = (4.35, 4.33, 3.664)
JI = (1.0 / J[0], 1.0 / J[1], 1.0 / J[2])


@njit(inline="always")
def _f(q0, q1, q2, q3, w0, w1, w2, s, kp, kd):
    hs = 0.5 * s
    t0 = -kp * hs * q1 - kd * w0
    t1 = -kp * hs * q2 - kd * w1
    t2 = -kp * hs * q3 - kd * w2
    dq0 = -0.5 * (q1 * w0 + q2 * w1 + q3 * w2)
    dq1 = 0.5 * (q0 * w0 + q2 * w2 - q3 * w1)
    dq2 = 0.5 * (q0 * w1 + q3 * w0 - q1 * w2)
    dq3 = 0.5 * (q0 * w2 + q1 * w1 - q2 * w0)
    dw0 = JI[0] * (t0 + (J[1] - J[2]) * w1 * w2)
    dw1 = JI[1] * (t1 + (J[2] - J[0]) * w2 * w0)
    dw2 = JI[2] * (t2 + (J[0] - J[1]) * w0 * w1)
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2, t0 * t0 + t1 * t1 + t2 * t2


@njit(fastmath={"nnan", "nsz", "contract"}, error_model="numpy", cache=True)
def _block(X, S, n, dt, kp, kd):
    h = 0.5 * dt
    d6 = dt / 6.0
    for _ in range(n):
        for i in range(X.shape[1]):
            x = (X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i])
            s = S[i]
            a = _f(x[0], x[1], x[2], x[3], x[4], x[5], x[6], s, kp, kd)
            b = _f(x[0] + h * a[0], x[1] + h * a[1], x[2] + h * a[2], x[3] + h * a[3],
                   x[4] + h * a[4], x[5] + h * a[5], x[6] + h * a[6], s, kp, kd)
            c = _f(x[0] + h * b[0], x[1] + h * b[1], x[2] + h * b[2], x[3] + h * b[3],
                   x[4] + h * b[4], x[5] + h * b[5], x[6] + h * b[6], s, kp, kd)
            d = _f(x[0] + dt * c[0], x[1] + dt * c[1], x[2] + dt * c[2], x[3] + dt * c[3],
                   x[4] + dt * c[4], x[5] + dt * c[5], x[6] + dt * c[6], s, kp, kd)
            X[0, i] = x[0] + d6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
            X[1, i] = x[1] + d6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
            X[2, i] = x[2] + d6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
            X[3, i] = x[3] + d6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3])
            X[4, i] = x[4] + d6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4])
            X[5, i] = x[5] + d6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5])
            X[6, i] = x[6] + d6 * (a[6] + 2.0 * b[6] + 2.0 * c[6] + d[6])
            X[7, i] = X[7, i] + d6 * (a[7] + 2.0 * b[7] + 2.0 * c[7] + d[7])


@njit(parallel=True, cache=True)
def plain_rk4(X, S, n, dt, kp, kd):
    """Advance all blocks X (n_blocks, 8, BLOCK) by n RK4 steps of dt (prange over blocks)."""
    for b in prange(X.shape[0]):
        _block(X[b], S[b], n, dt, kp, kd)


def plain_campaign(q0, w0, t_final=30.0, dt=0.01, kp=1.0, kd=2.0):
    """J_p of every run (shortest-equilibrium sign), and the wall time of the integration."""
    n = len(q0)
    nb = -(-n // BLOCK)
    X = np.zeros((nb * BLOCK, 8))
    X[:, 0] = 1.0
    X[:n, 0:4] = q0
    X[:n, 4:7] = w0
    S = np.ones(nb * BLOCK)
    S[:n] = np.where(q0[:, 0] >= 0.0, 1.0, -1.0)
    X = np.ascontiguousarray(X.reshape(nb, BLOCK, 8).transpose(0, 2, 1))
    S = S.reshape(nb, BLOCK)
    t = time.perf_counter()
    plain_rk4(X, S, int(round(t_final / dt)), dt, kp, kd)
    wall = time.perf_counter() - t
    return X.transpose(0, 2, 1).reshape(-1, 8)[:n, 7], wall


def vector_width() -> str:
    """The host's widest double-precision vector unit, from LLVM's host CPU features."""
    import llvmlite.binding as ll

    feats = set(ll.get_host_cpu_features().flatten().split(","))
    if "+avx512f" in feats:
        return "avx512f (8 doubles)"
    if "+avx2" in feats:
        return "avx2 (4 doubles)"
    return "sse2 (2 doubles)"


def run(runs: int = 100000, repeats: int = 3) -> list:
    from toolbox.batch import simulate_batch
    from toolbox.batch.distributions import initial_states
    from toolbox.sim.noise import MeasurementNoise
    from toolbox.sim.simulate import ClosedLoop

    st = initial_states(1, 0, runs, runs, "uniform", (0.1, 0.1))
    loop = ClosedLoop()
    box = ClosedLoop(noise=MeasurementNoise(distribution="box"))
    plain_campaign(st["q0"][:BLOCK], st["w0"][:BLOCK], t_final=0.01)  # JIT / cache load
    simulate_batch(loop, st["q0"][:8], st["w0"][:8], 0.01)
    simulate_batch(box, st["q0"][:8], st["w0"][:8], 0.01)
    best_p = best_t = best_b = np.inf
    for _ in range(repeats):  # interleaved: both see the same machine load
        jp, wall = plain_campaign(st["q0"], st["w0"])
        best_p = min(best_p, wall)
        t = time.perf_counter()
        r = simulate_batch(loop, st["q0"], st["w0"], 30.0)
        best_t = min(best_t, time.perf_counter() - t)
        t = time.perf_counter()
        simulate_batch(box, st["q0"], st["w0"], 30.0)
        best_b = min(best_b, time.perf_counter() - t)
    agree = float(np.max(np.abs(r.J_p / jp - 1.0)))
    return [
        {"name": "plain SoA RK4 PD+ (blocks of 1024, state + J_p) runs/s", "value": runs / best_p,
         "unit": "runs/s", "target": None, "baseline": None},
        {"name": "toolbox PD+ kernel / plain SoA RK4 (rate ratio)", "value": best_p / best_t, "unit": "x",
         "target": 0.9, "baseline": None},
        {"name": "toolbox vs plain J_p max rel diff", "value": agree, "unit": "", "target": 1e-12,
         "baseline": None},
        {"name": "box-noise PD+ kernel / noise-free (rate ratio, Section 2.8.1 box stream)",
         "value": best_t / best_b, "unit": "x", "target": 0.7, "baseline": None},
        {"name": "host vector width", "value": vector_width(), "unit": "", "target": None, "baseline": None},
    ]


if __name__ == "__main__":
    from benchmarks import format_table

    print(format_table(run(*[int(a) for a in sys.argv[1:]])))
