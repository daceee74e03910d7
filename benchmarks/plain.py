"""In-run baseline for the batched kernels: a plain blocked structure-of-arrays Numba RK4.

The same closed loop as the default campaign -- PD+ (3.15) regulation to the identity,
tau = -kp (s/2) eps - kd omega, on (2.82)-(2.83) with the default inertia, J_p of (2.124)
integrated -- written the obvious way: state (q, omega, J_p) as an (n_blocks, 8, 1024)
array, one RK4 step for all 1,024 runs of a block per time step (inner loop over runs,
vectorised by LLVM), ``prange`` over blocks.  No metrics, no other functionals.
``python -m benchmarks`` reports toolbox/plain on the same runs, in the same process,
and the host's vector width.

The toolbox's kernel computes more than state + J_p: J_q and J_w (2.124), and at every grid
point the peak |tau|^2, the peak max_i |tau_i| and the settling index.  The ``outputs``
kernels (:func:`plain_rk4_out`) compute those too, in the obvious loop, so that the ratio
against them compares equal work.

``python -m benchmarks.plain [runs]``
"""

from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit, prange

BLOCK = 1024
#: runs per block of the kernels with the toolbox's outputs (the toolbox's own block): their 13 rows
#: of 1,024 doubles lie 8 KiB apart, and that loop measured 1.6x slower than with 256
OUT_BLOCK = 256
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


@njit(inline="always")
def _f_out(q0, q1, q2, q3, w0, w1, w2, s, kp, kd):
    """_f with the toolbox's other integrands: (dx (7), |tau|^2, |eps|^2, |omega|^2, tau (3))."""
    hs = 0.5 * s
    t0 = -kp * hs * q1 - kd * w0
    t1 = -kp * hs * q2 - kd * w1
    t2 = -kp * hs * q3 - kd * w2
    f = _f(q0, q1, q2, q3, w0, w1, w2, s, kp, kd)
    return (f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], q1 * q1 + q2 * q2 + q3 * q3, w0 * w0 + w1 * w1 + w2 * w2,
            t0, t1, t2)


@njit(fastmath={"nnan", "nsz", "contract"}, error_model="numpy", cache=True)
def _block_out(X, S, n, dt, kp, kd, cset, sigma, tol, hybrid):
    """_block computing what the toolbox's kernel computes: J_p, J_q, J_w (rows 7-9), and at every grid
    point the peak |tau|^2 (row 10), the peak max_i |tau_i| (row 11) and the last k with |eta| < cset
    (row 12); ``hybrid``: the jumps of _block_hybrid before each step, in a loop of their own; the
    metrics of the final state in a loop of their own.  The metrics are read and written after the
    four stages: updated between the stages' loads and the state's stores, the loop ran 3.7x slower."""
    h = 0.5 * dt
    d6 = dt / 6.0
    for k in range(n):
        if hybrid:
            for i in range(X.shape[1]):
                if S[i] * X[0, i] + sigma <= tol:
                    S[i] = -S[i]
        for i in range(X.shape[1]):
            x = (X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i])
            s = S[i]
            a = _f_out(x[0], x[1], x[2], x[3], x[4], x[5], x[6], s, kp, kd)
            b = _f_out(x[0] + h * a[0], x[1] + h * a[1], x[2] + h * a[2], x[3] + h * a[3],
                       x[4] + h * a[4], x[5] + h * a[5], x[6] + h * a[6], s, kp, kd)
            c = _f_out(x[0] + h * b[0], x[1] + h * b[1], x[2] + h * b[2], x[3] + h * b[3],
                       x[4] + h * b[4], x[5] + h * b[5], x[6] + h * b[6], s, kp, kd)
            d = _f_out(x[0] + dt * c[0], x[1] + dt * c[1], x[2] + dt * c[2], x[3] + dt * c[3],
                       x[4] + dt * c[4], x[5] + dt * c[5], x[6] + dt * c[6], s, kp, kd)
            m0, m1, m2 = X[10, i], X[11, i], X[12, i]
            X[10, i], X[11, i], X[12, i] = (max(m0, a[7]), max(m1, max(abs(a[10]), max(abs(a[11]), abs(a[12])))),
                                            float(k) if abs(x[0]) < cset else m2)
            X[0, i] = x[0] + d6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
            X[1, i] = x[1] + d6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
            X[2, i] = x[2] + d6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
            X[3, i] = x[3] + d6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3])
            X[4, i] = x[4] + d6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4])
            X[5, i] = x[5] + d6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5])
            X[6, i] = x[6] + d6 * (a[6] + 2.0 * b[6] + 2.0 * c[6] + d[6])
            X[7, i] = X[7, i] + d6 * (a[7] + 2.0 * b[7] + 2.0 * c[7] + d[7])
            X[8, i] = X[8, i] + d6 * (a[8] + 2.0 * b[8] + 2.0 * c[8] + d[8])
            X[9, i] = X[9, i] + d6 * (a[9] + 2.0 * b[9] + 2.0 * c[9] + d[9])
    for i in range(X.shape[1]):  # the metrics at t_n
        a = _f_out(X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], S[i], kp, kd)
        m0, m1, m2 = X[10, i], X[11, i], X[12, i]
        X[10, i], X[11, i], X[12, i] = (max(m0, a[7]), max(m1, max(abs(a[10]), max(abs(a[11]), abs(a[12])))),
                                        float(n) if abs(X[0, i]) < cset else m2)


@njit(parallel=True, cache=True)
def plain_rk4_out(X, S, n, dt, kp, kd, cset, sigma, tol, hybrid):
    """plain_rk4 with the toolbox's outputs (X: n_blocks, 13, OUT_BLOCK)."""
    for b in prange(X.shape[0]):
        _block_out(X[b], S[b], n, dt, kp, kd, cset, sigma, tol, hybrid)


@njit(fastmath={"nnan", "nsz", "contract"}, error_model="numpy", cache=True)
def _block_hybrid(X, S, n, dt, kp, kd, sigma, tol):
    """Hybrid PD+ (4.9)-(4.11), regulation: at each step start h -> -h where h eta + sigma <= tol
    (the jump set D of (4.10)), then the PD+ step above with s = h."""
    for _ in range(n):
        for i in range(X.shape[1]):
            if S[i] * X[0, i] + sigma <= tol:
                S[i] = -S[i]
        _block(X, S, 1, dt, kp, kd)


@njit(inline="always")
def _fn(q0, q1, q2, q3, w0, w1, w2, s, kp, kd, n):
    """PD+ on the measured state q_m = (q + n_q)/|q + n_q|, w_m = w + n_w (Section 2.8.1)."""
    m0 = q0 + n[0]
    m1 = q1 + n[1]
    m2 = q2 + n[2]
    m3 = q3 + n[3]
    r = 1.0 / np.sqrt(m0 * m0 + m1 * m1 + m2 * m2 + m3 * m3)
    hs = 0.5 * s
    t0 = -kp * hs * (m1 * r) - kd * (w0 + n[4])
    t1 = -kp * hs * (m2 * r) - kd * (w1 + n[5])
    t2 = -kp * hs * (m3 * r) - kd * (w2 + n[6])
    dq0 = -0.5 * (q1 * w0 + q2 * w1 + q3 * w2)
    dq1 = 0.5 * (q0 * w0 + q2 * w2 - q3 * w1)
    dq2 = 0.5 * (q0 * w1 + q3 * w0 - q1 * w2)
    dq3 = 0.5 * (q0 * w2 + q1 * w1 - q2 * w0)
    dw0 = JI[0] * (t0 + (J[1] - J[2]) * w1 * w2)
    dw1 = JI[1] * (t1 + (J[2] - J[0]) * w2 * w0)
    dw2 = JI[2] * (t2 + (J[0] - J[1]) * w0 * w1)
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2, t0 * t0 + t1 * t1 + t2 * t2


@njit(inline="always")
def _splitmix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(fastmath={"nnan", "nsz", "contract"}, error_model="numpy", cache=True)
def _block_box(X, S, K, n, dt, kp, kd, sq, sw):
    """PD+ with box noise held over each step: component m of step k is sigma (u - 1/2), u from
    32 bits of splitmix64(key + (4 k + m // 2 + 1) golden) (the high half for even m, the low for
    odd), the obvious way (uint64 arithmetic and conversions; the toolbox's stream, so the runs
    must agree)."""
    h = 0.5 * dt
    d6 = dt / 6.0
    g = np.uint64(0x9E3779B97F4A7C15)
    for k in range(n):
        for i in range(X.shape[1]):
            z = np.empty(7)
            for m in range(7):
                v = _splitmix(K[i] + (np.uint64(4 * k + m // 2) + np.uint64(1)) * g)
                half = v >> np.uint64(32) if m % 2 == 0 else v & np.uint64(0xFFFFFFFF)
                z[m] = (sq if m < 4 else sw) * ((float(half) + 0.5) * (1.0 / 4294967296.0) - 0.5)
            x = (X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i])
            s = S[i]
            a = _fn(x[0], x[1], x[2], x[3], x[4], x[5], x[6], s, kp, kd, z)
            b = _fn(x[0] + h * a[0], x[1] + h * a[1], x[2] + h * a[2], x[3] + h * a[3],
                    x[4] + h * a[4], x[5] + h * a[5], x[6] + h * a[6], s, kp, kd, z)
            c = _fn(x[0] + h * b[0], x[1] + h * b[1], x[2] + h * b[2], x[3] + h * b[3],
                    x[4] + h * b[4], x[5] + h * b[5], x[6] + h * b[6], s, kp, kd, z)
            d = _fn(x[0] + dt * c[0], x[1] + dt * c[1], x[2] + dt * c[2], x[3] + dt * c[3],
                    x[4] + dt * c[4], x[5] + dt * c[5], x[6] + dt * c[6], s, kp, kd, z)
            for r in range(7):
                X[r, i] = x[r] + d6 * (a[r] + 2.0 * b[r] + 2.0 * c[r] + d[r])
            X[7, i] = X[7, i] + d6 * (a[7] + 2.0 * b[7] + 2.0 * c[7] + d[7])


@njit(parallel=True, cache=True)
def plain_rk4_hybrid(X, S, n, dt, kp, kd, sigma, tol):
    """plain_rk4 with the hybrid PD+ jumps (S holds h, updated in place)."""
    for b in prange(X.shape[0]):
        _block_hybrid(X[b], S[b], n, dt, kp, kd, sigma, tol)


@njit(parallel=True, cache=True)
def plain_rk4_box(X, S, K, n, dt, kp, kd, sq, sw):
    """plain_rk4 with box measurement noise from the per-run keys K (n_blocks, BLOCK)."""
    for b in prange(X.shape[0]):
        _block_box(X[b], S[b], K[b], n, dt, kp, kd, sq, sw)


@njit(parallel=True, cache=True)
def plain_rk4(X, S, n, dt, kp, kd):
    """Advance all blocks X (n_blocks, 8, BLOCK) by n RK4 steps of dt (prange over blocks)."""
    for b in prange(X.shape[0]):
        _block(X[b], S[b], n, dt, kp, kd)


def plain_campaign(q0, w0, t_final=30.0, dt=0.01, kp=1.0, kd=2.0, kind="pd+", sigma=0.1, keys=None,
                   sq=0.0, sw=0.0, outputs=False, settle_deg=1.0):
    """J_p of every run (shortest-equilibrium sign), and the wall time of the integration.
    ``kind``: "pd+", "hybrid-pd+" (jump threshold ``sigma``) or "box" (noise sides sq, sw, run ``keys``);
    ``outputs`` (pd+ and hybrid-pd+): also the toolbox's other outputs, all 13 rows per run returned."""
    if outputs and kind == "box":
        raise ValueError("outputs: pd+ and hybrid-pd+ only")
    n = len(q0)
    blk = OUT_BLOCK if outputs else BLOCK
    nb = -(-n // blk)
    X = np.zeros((nb * blk, 13 if outputs else 8))
    X[:, 0] = 1.0
    X[:n, 0:4] = q0
    X[:n, 4:7] = w0
    if outputs:
        X[:, 12] = -1.0
    S = np.ones(nb * blk)
    S[:n] = np.where(q0[:, 0] >= 0.0, 1.0, -1.0)
    X = np.ascontiguousarray(X.reshape(nb, blk, X.shape[1]).transpose(0, 2, 1))
    S = S.reshape(nb, blk)
    n_steps = int(round(t_final / dt))
    t = time.perf_counter()
    if outputs:
        plain_rk4_out(X, S, n_steps, dt, kp, kd, np.cos(np.radians(settle_deg) / 2.0), sigma, 1e-10,
                      kind == "hybrid-pd+")
        wall = time.perf_counter() - t
        return X.transpose(0, 2, 1).reshape(-1, 13)[:n], wall
    if kind == "hybrid-pd+":
        plain_rk4_hybrid(X, S, n_steps, dt, kp, kd, sigma, 1e-10)
    elif kind == "box":
        K = np.zeros(nb * BLOCK, dtype=np.uint64)
        K[:n] = keys
        plain_rk4_box(X, S, K.reshape(nb, BLOCK), n_steps, dt, kp, kd, sq, sw)
    else:
        plain_rk4(X, S, n_steps, dt, kp, kd)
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
    from toolbox.batch.noise_stream import run_keys
    from toolbox.batch.distributions import initial_states
    from toolbox.batch.engine import HybridLoop
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.noise import MeasurementNoise
    from toolbox.sim.simulate import ClosedLoop

    st = initial_states(1, 0, runs, runs, "uniform", (0.1, 0.1))
    q0, w0 = st["q0"], st["w0"]
    loop = ClosedLoop()
    sigma = 0.1
    hyb = HybridLoop(law=law_spec("hybrid-pd+", {"kp": 1.0, "kd": 2.0, "sigma": sigma}))
    box = ClosedLoop(noise=MeasurementNoise(distribution="box"))
    keys = run_keys(box.noise.seed, np.arange(runs))
    # the plain box stream is slow (it does not vectorise): it runs a tenth of the runs; the toolbox's
    # box kernel runs all of them, so that its ratio to the noise-free kernel compares equal block counts
    nbox = max(BLOCK, runs // 10)
    cases = {  # name: (loop, plain kernel options, plain runs)
        "pd+": (loop, {}, runs),
        "pd+ outputs": (loop, {"outputs": True}, runs),
        "hybrid": (hyb, {"kind": "hybrid-pd+", "sigma": sigma}, runs),
        "hybrid outputs": (hyb, {"kind": "hybrid-pd+", "sigma": sigma, "outputs": True}, runs),
        "box": (box, {"kind": "box", "sq": box.noise.sigma_q, "sw": box.noise.sigma_w}, nbox),
    }
    for name, (lp, kw, m) in cases.items():  # JIT / cache load
        kw1 = dict(kw, keys=keys[:BLOCK]) if name == "box" else kw
        plain_campaign(q0[:BLOCK], w0[:BLOCK], t_final=0.01, **kw1)
        simulate_batch(lp, q0[:8], w0[:8], 0.01)
    best = {name: [np.inf, np.inf] for name in cases}
    agree = {}
    for _ in range(repeats):  # interleaved: all see the same machine load
        for name, (lp, kw, m) in cases.items():
            kw1 = dict(kw, keys=keys[:m]) if name == "box" else kw
            jp, wall = plain_campaign(q0[:m], w0[:m], **kw1)
            t = time.perf_counter()
            r = simulate_batch(lp, q0, w0, 30.0)
            best[name] = [min(best[name][0], wall), min(best[name][1], time.perf_counter() - t)]
            if kw.get("outputs"):  # J_p, J_q, J_w, peak |tau|^2 and peak max_i |tau_i|
                mine = np.stack([r.J_p, r.J_q, r.J_w, r.peak_torque ** 2, r.peak_torque_axis], axis=1)[:m]
                agree[name] = float(np.max(np.abs(mine / jp[:, 7:12] - 1.0)))
            else:
                agree[name] = float(np.max(np.abs(r.J_p[:m] / jp - 1.0)))
    rate = {name: (cases[name][2] / b[0], runs / b[1]) for name, b in best.items()}
    return [
        {"name": "plain SoA RK4 PD+ (blocks of 1024, state + J_p) runs/s", "value": rate["pd+"][0],
         "unit": "runs/s", "target": None, "baseline": None},
        {"name": "toolbox PD+ kernel / plain SoA RK4 (rate ratio)", "value": rate["pd+"][1] / rate["pd+"][0],
         "unit": "x", "target": 0.9, "baseline": rate["pd+"][0]},
        {"name": "plain with the toolbox's outputs (J_q, J_w, peak torque, peak axis, settling) runs/s",
         "value": rate["pd+ outputs"][0], "unit": "runs/s", "target": None, "baseline": None},
        {"name": "toolbox PD+ kernel / plain with the same outputs (rate ratio)",
         "value": rate["pd+ outputs"][1] / rate["pd+ outputs"][0], "unit": "x", "target": 0.9,
         "baseline": rate["pd+ outputs"][0]},
        {"name": "toolbox hybrid PD+ (4.9)-(4.11) / plain (rate ratio)", "value": rate["hybrid"][1] / rate["hybrid"][0],
         "unit": "x", "target": 0.9, "baseline": rate["hybrid"][0]},
        {"name": "toolbox hybrid PD+ / plain with the same outputs (rate ratio)",
         "value": rate["hybrid outputs"][1] / rate["hybrid outputs"][0], "unit": "x", "target": 0.9,
         "baseline": rate["hybrid outputs"][0]},
        {"name": "toolbox box-noise PD+ / plain (rate ratio)", "value": rate["box"][1] / rate["box"][0],
         "unit": "x", "target": 0.9, "baseline": rate["box"][0]},
        {"name": "toolbox vs plain max rel diff (J_p; with the outputs also J_q, J_w, peak torque and axis)",
         "value": max(agree.values()), "unit": "", "target": 1e-12, "baseline": None},
        {"name": "box-noise PD+ kernel / noise-free (rate ratio, Section 2.8.1 box stream)",
         "value": rate["box"][1] / rate["pd+"][1], "unit": "x", "target": 0.7, "baseline": None},
        {"name": "host vector width", "value": vector_width(), "unit": "", "target": None, "baseline": None},
    ]


if __name__ == "__main__":
    from benchmarks import format_table

    print(format_table(run(*[int(a) for a in sys.argv[1:]])))
