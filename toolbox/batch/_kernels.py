r"""Compiled batched closed-loop kernels: many independent runs, one RK4 time loop.

Layout
------
The runs are cut into *kernel blocks* of ``B`` runs (``B`` a compile-time
constant, :data:`BLOCK`).  A block's state is a C-contiguous array of shape
``(NS, B)`` -- state index first, run index second -- so that the innermost
loop runs over runs with unit stride and LLVM vectorises it (AVX-512 zmm, 8 runs
per instruction; ymm, 4, without AVX-512).  A campaign holds ``(n_blocks, NS, B)`` arrays;
a thread pool hands whole blocks to threads (the kernel releases the GIL), and inside a block the *time loop is
outside* and the loop over the block's runs inside.  Each inner iteration performs
one complete classical RK4 step (the thesis's ODE4) for one run in registers;
memory is ``O(block)`` per thread.  Float division by zero must not raise inside
that loop (it would stop vectorisation), hence ``error_model="numpy"``.

Batched state ``NS = 14`` (the single-run layout of :mod:`toolbox.sim.engine`
without q_d, which is the same for every run and is integrated once per step
and block, outside the run loop, then three design metrics over the RK4 grid
t_k = k dt, k = 0..n):

=======  ===========================================
0:4      q_IB
4:7      omega_IB_B
7        J_q = int eps~^T eps~ dt      (2.124)
8        J_w = int e_w^T e_w dt        (2.124)
9        J_p = int tau^T tau dt        (2.124)
10       number of jumps (hybrid laws)
11       max_k |tau(t_k)|^2            (applied torque: the law's at the step start, and at t_n)
12       max_k max_i |tau_i(t_k)|
13       last k with |eta~(t_k)| < cos(settle/2) (true state), -1 if none
=======  ===========================================

Per-run gains
-------------
With the closure flag ``GAINS`` the law parameters are a block array ``P (10, B)``
(one packed row per run, the layout of ``Controller.packed()[1]``), loaded per
lane inside the run loop; without it (the default) the shared tuple ``p`` is a
loop constant, so the shared-gain kernel is the one it was (bit-identical).
``GAINS_LAW`` takes rows 0-8 per run and the torque limit ``p[9]`` shared (what a
gain study needs); ``GAINS_ALL`` takes the limit per run too.  A per-lane limit
adds one more stream to the loop's memory dependences, and with it the saturated
loop no longer vectorises (LLVM gives up its runtime alias checks): measured on
AVX2, PD+ with a 0.5 N m limit, 16,384 runs, the per-lane limit ran at 0.32-0.45x
the shared-gain rate and compiled to 146 ymm references against 1,075; with the
limit shared, 1,056.

The per-run sign array ``S`` (B,) is the fixed equilibrium sign s of the Chapter 3
laws, or the hybrid variable h of the Chapter 4 laws (updated in place at jumps).

One source of truth
-------------------
The law is :func:`toolbox.core.laws._law_torque_s`, the error
quaternion and rates :func:`~toolbox.core.laws._tracking_errors_s`, the
reference :func:`~toolbox.core.laws._reference_rate_s` and disturbance
:func:`~toolbox.core.laws._disturbance_s`; the hybrid jump sets (4.10)/(4.17)
are :func:`toolbox.control.hybrid_kernels.jump_distance_s` and
:func:`~toolbox.control.hybrid_kernels.sliding_criterion_s`, which the single-run hybrid loop
calls too.  All are ``inline="always"`` and get specialised here.  The plant (2.82)-(2.83) and
the functionals (2.124) are written in :func:`_closed_loop_rhs_s` with the operation order of
:func:`toolbox.sim.engine._rhs_tau` (the law sees ``(q + n_q)/|q + n_q|``, or q itself without noise, as there),
so a batched run reproduces ``simulate(..., solver="RK4")`` and the hybrid runs
``simulate_hybrid_attitude(..., solver="RK4")`` to rounding (tested to 1e-12
relative; jump counts exactly).

Specialisation and speed (measured on the 2-core shared machine, 20,000 PD+ runs of
3000 steps, best of 3 interleaved, same process; see benchmarks/campaign.py)
-------------------------------------------------------------------------------------
:func:`get_kernels` builds (and memoises; Numba caches to disk) one kernel per
``(law family, Table 3.1 function codes, tracking?, diagonal inertia?, record?,
saturation?, hybrid kind, noise mode, inertia)``.  These are closure constants, so
the law's branches and, for regulation (q_d = [1, 0], omega_d = 0, no disturbance),
every term multiplied by the zero reference fold away at compile time
(``nnan, nsz``: x * 0 -> 0, x + 0 -> x never change a finite result).

* FMA contraction (``contract``): 1.23x (19.6k -> 24.6k runs/s on one thread).  Each
  fused a*b + c rounds once instead of twice, so results move by ~1 ulp per
  operation: measured <= 2e-15 relative on the functionals against the unfused
  single-run kernel (the tests hold 1e-12).  The earlier note that "FMA gave no
  gain" was an artefact: the ``fastmath`` option is *not* part of Numba's cache
  key, so every fastmath variant loaded the first one's cached machine code; the
  flags are now encoded in the closure (``FMCODE``) and hence in the key.
* no torque limit -> ``min(max(tau, -inf), inf)`` folded at compile time: 1.12x more
  (bit-identical results).
* the 1/2 of the quaternion kinematics folded into the step constants (exact in
  binary, bit-identical).
* the inertia as a compile-time constant: the sliding laws' loads of J inside the
  run loop (J might alias X for LLVM) had kept that loop scalar (7.4k -> 32k runs/s
  on 2 threads for hybrid sliding).
* noise-free, the law sees q itself (:func:`toolbox.attitude.quaternion._measured_q_s`:
  the normalisation belongs to the noise model): no sqrt/divide per stage, and the
  law's and the functionals' error quaternions coincide (27.0k -> 36.5k runs/s, 1 thread).
* gains times s/2 formed once in the law (exact, bit-identical) and, for a diagonal
  inertia, Euler's equations with (J_j - J_k)/J_i folded: 40.4k runs/s.
* 512-bit vectors (``toolbox._wide_simd`` lifts LLVM's prefer-256-bit tuning on AVX-512
  hosts; lanes are independent, so bit-identical): 49.5k runs/s on one thread, ~94k on two.
* the hybrid jumps in a loop of their own before each step's run loop (the jump set on the
  measured state at t_k, h -> -h, the jump count), instead of inside it: hybrid PD+ 23.9k ->
  27.0k runs/s, hybrid sliding 17.3k -> 18.7k on one thread, interleaved.  The same operations;
  hybrid sliding is bit-identical, and hybrid PD+ moves by at most 3.4e-13 relative, where
  LLVM's FMA contraction of the stages changed with the loop.  With noise, the jump loop draws
  the step's noise as the run loop does (the same values; a block buffer instead kept the run
  loop scalar).
* Tried and dropped: a polynomial 1/sqrt (no divider) gave no gain (then bound by
  FMA-port throughput); two runs per iteration (i, i + B/2) defeated the vectoriser;
  block sizes 128/256/512 equal.

Compile time: the right-hand side is compiled once, as its own function with the law,
function codes and inertia bound (:func:`_rhs_for`, shared by the kernels that differ only
in the other flags, and cached on disk), marked ``forceinline`` (LLVM's alwaysinline), and
called at the six sites of run_block.  Numba's own ``inline="always"`` copied its IR (the
whole law, with every nested inlined helper) into each site, and the copies took half of a
20 s compilation; LLVM inlines the calls before it vectorises, so the machine code is the
same (same vector instructions, results bit-identical in the noise-free, hybrid and noisy
kernels; the sliding law with tracking moves by FMA contraction, 2e-13 relative at most).
A kernel now compiles in about 5 s, a variant sharing its right-hand side in about 2 s
(``benchmarks/compile.py``).  The per-lane loads of the four loops (the step's noise, the law
parameters) are one small function per noise mode and per gains mode (``_lane_noise_*``,
``_lane_params_*``), bound into run_block's globals as the right-hand side is: on the 2-core host the
hybrid variant compiled in 2.8-2.9 s against 3.4 s with the modes' branches written out in each loop,
with the same vector instructions (964 ymm references for PD+, 2,090 with the box stream) and the
same results (bit-identical, except the recorded torque of the ball stream, 4e-15 relative, by FMA
contraction).

Measurement noise
-----------------
``NOISE_ARRAY``: given samples (n_samples, 7, B) per block (sample min(k, n_samples - 1)
at step k).  ``NOISE_STREAM``: Section 2.8.1 noise drawn in the kernel from a
counter-based stream (splitmix64 of (run key, 12 k + j)), so a run's noise depends on
(seed, global run index) only (:mod:`toolbox.batch.noise_stream`).  ``NOISE_BOX``:
each component uniform in [-sigma/2, sigma/2], two components per splitmix64 draw (4 draws per step;
:func:`~toolbox.batch.noise_stream.noise_stream_box`), the box reading of Section 2.8.1 (``MeasurementNoise``
``distribution = "box"``, the default).

What noise costs: with the box stream the kernel runs at about 0.55x the noise-free rate on AVX2
(one thread), and most of that is the measurement, not the stream: fed noise that costs nothing to
draw, it runs at 0.61x.  The law sees (q + n_q)/|q + n_q| at each of the four RK4 stages
(Section 2.8.1), a square root and a division per stage on the step's dependency chain, where the
noise-free law sees q itself.  A divider-free 1/sqrt (bit-level estimate and four Newton steps,
within 1.3 ulp) measured slower (0.39x-0.42x against 0.42x-0.47x with the divider, interleaved
runs): it moves the work onto the multiply-add ports the rest of the step already fills.

Extension point
---------------
Other model families register with :func:`toolbox.batch.register_model`; the
translational laws of Chapter 6 run through :mod:`toolbox.batch.translational`.
"""

from __future__ import annotations

import math
import types
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import njit

from ..core.quaternion import measured_q_s as _measured_q_s
from ..core.laws import (
    disturbance_s as _disturbance_s,
    law_torque_s as _law_torque_s,
    reference_rate_s as _reference_rate_s,
    tracking_errors_s as _tracking_errors_s,
)
from ..control.hybrid import jump_distance_s as _jump_distance_s, sliding_criterion_s as _sliding_criterion_s
from ..sim.integrate import rk4_combine
from .noise_stream import noise_box as _noise_box, noise_sample as _noise_sample

#: state rows of a block: q (4), omega (3), J_q, J_w, J_p, number of jumps (hybrid laws),
#: peak |tau|^2, peak max_i |tau_i|, last grid index outside the settling cone
NS = 14
IQ, IW, IJQ, IJW, IJP, IJUMPS, IPK2, IPKAX, ISETTLE = 0, 4, 7, 8, 9, 10, 11, 12, 13
#: packed law parameters per run (toolbox.core.laws P_SIZE)
NP = 10
#: runs per kernel block (a multiple of the SIMD width; every run, including the
#: padding of the last block, goes through the same vectorised code path)
BLOCK = 256
#: fast-math flags: nnan/ninf/nsz let the zero reference fold away (never change a finite
#: result); contract lets LLVM fuse a*b + c into one FMA (one rounding instead of two:
#: results move by ~1 ulp per operation, ~1e-14 relative on the functionals, see the tests)
FASTMATH = frozenset({"nnan", "nsz", "contract"})
#: rows of a recorded trajectory: q, omega, J_q, J_w, J_p and the applied torque (3)
NREC = 13
#: hybrid kinds of the batched kernels (0: continuous Chapter 3 law with fixed sign)
HYB_NONE, HYB_PD, HYB_SLIDING = 0, 1, 2
#: noise modes: none, samples given per run (n_blocks, n_samples, 7, B), in-kernel stream
NOISE_NONE, NOISE_ARRAY, NOISE_STREAM, NOISE_BOX = 0, 1, 2, 3
#: per-run parameters: none (shared p), rows 0-8 per run with the shared limit p[9], all ten per run
GAINS_NONE, GAINS_LAW, GAINS_ALL = 0, 1, 2
_FM_BITS = {"nnan": 1, "ninf": 2, "nsz": 4, "contract": 8, "arcp": 16, "afn": 32, "reassoc": 64, "fast": 128}


@njit(inline="always")
def _closed_loop_rhs_s(
    law, c, diag, p, s, J, Jt, Jit, q0, q1, q2, q3, w0, w1, w2, N, D, R, U, known,
):
    """Closed-loop derivative of one run (scalar form of ``_engine._rhs_tau``).

    ``Jt``/``Jit``: the 9 entries of J and J^-1 (row major); ``N`` = measurement noise
    (n_q (4), n_w (3)), held over the step; ``D`` = q_d (4), ``R`` = (omega_d^D (3),
    d/dt omega_d^D (3)), ``U`` = tau_d(t) (3); the law cancels ``known * U``.
    Returns (2 dq (4), dw (3), dJ_q, dJ_w, dJ_p, tau (3), eta~ of the true state).
    (Grouped into tuples: CPython passes calls with more than 30 arguments as
    ``*args``, which Numba cannot inline.)
    """
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = Jt
    i00, i01, i02, i10, i11, i12, i20, i21, i22 = Jit
    n0, n1, n2, n3, nw0, nw1, nw2 = N
    d0, d1, d2, d3 = D
    r0, r1, r2, a0, a1, a2 = R
    u0, u1, u2 = U
    # measurement as in _rhs_tau: q_m = (q + n_q) / |q + n_q| (q itself without noise), w_m = w + n_w
    m0, m1, m2, m3 = _measured_q_s(q0, q1, q2, q3, n0, n1, n2, n3)
    tau0, tau1, tau2 = _law_torque_s(
        law, p, c, s, J, m0, m1, m2, m3, w0 + nw0, w1 + nw1, w2 + nw2,
        d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, u0 * known, u1 * known, u2 * known,
    )
    # kinematics (2.82), as quaternion._kinematics but *without* its factor 1/2: the caller
    # folds 1/2 into its step constants (exact in binary, so the same roundings)
    dq0 = -(q1 * w0 + q2 * w1 + q3 * w2)
    dq1 = q0 * w0 + (q2 * w2 - q3 * w1)
    dq2 = q0 * w1 + (q3 * w0 - q1 * w2)
    dq3 = q0 * w2 + (q1 * w1 - q2 * w0)
    # dynamics (2.83): J_inv (tau + tau_d - w x J w)
    if diag:
        # Euler's equations: (w x J w)_0 = (J_2 - J_1) w_1 w_2 etc., with the constant
        # (J_1 - J_2)/J_0 folded at compile time (~1 ulp from the matrix form of _rhs_tau)
        dw0 = i00 * (tau0 + u0) + ((j11 - j22) * i00) * (w1 * w2)
        dw1 = i11 * (tau1 + u1) + ((j22 - j00) * i11) * (w2 * w0)
        dw2 = i22 * (tau2 + u2) + ((j00 - j11) * i22) * (w0 * w1)
    else:
        jw0 = j00 * w0 + j01 * w1 + j02 * w2
        jw1 = j10 * w0 + j11 * w1 + j12 * w2
        jw2 = j20 * w0 + j21 * w1 + j22 * w2
        v0 = tau0 + u0 - (w1 * jw2 - w2 * jw1)
        v1 = tau1 + u1 - (w2 * jw0 - w0 * jw2)
        v2 = tau2 + u2 - (w0 * jw1 - w1 * jw0)
        dw0 = i00 * v0 + i01 * v1 + i02 * v2
        dw1 = i10 * v0 + i11 * v1 + i12 * v2
        dw2 = i20 * v0 + i21 * v1 + i22 * v2
    # functionals (2.124) from the true errors
    e, x, y, z, wd0, wd1, wd2, ew0, ew1, ew2, wdd0, wdd1, wdd2 = _tracking_errors_s(
        q0, q1, q2, q3, d0, d1, d2, d3, w0, w1, w2, r0, r1, r2, a0, a1, a2
    )
    gq = x * x + y * y + z * z
    gw = ew0 * ew0 + ew1 * ew1 + ew2 * ew2
    gp = tau0 * tau0 + tau1 * tau1 + tau2 * tau2
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2, gq, gw, gp, tau0, tau1, tau2, e


@njit(inline="always")
def _qd_kin(d0, d1, d2, d3, r0, r1, r2):
    """q_d kinematics (3.1), as quaternion._kinematics."""
    return (
        -0.5 * (d1 * r0 + d2 * r1 + d3 * r2),
        0.5 * (d0 * r0 + (d2 * r2 - d3 * r1)),
        0.5 * (d0 * r1 + (d3 * r0 - d1 * r2)),
        0.5 * (d0 * r2 + (d1 * r1 - d2 * r0)),
    )


@njit(inline="always")
def _metrics(pk2, pkax, kout, k, f, cset):
    """Rows 11-13 of a run updated with the applied torque f[10:13] (|tau|^2 = f[9]) and
    eta~ = f[13] at grid point k.  (Scalars in and out: an array argument of an inlined
    function brings reference counting calls into the run loop, which stop vectorisation.)"""
    return (max(pk2, f[9]), max(pkax, max(abs(f[10]), max(abs(f[11]), abs(f[12])))),
            float(k) if abs(f[13]) < cset else kout)


# Per-lane loads of run_block, one function per mode: _build binds the kernel's pair (noise mode, gains mode)
# in run_block's globals, so each of its loops reads a lane's noise and law parameters in one call, and
# the other modes' loads are not in the kernel at all.  (Numba inlines them into run_block's IR.  Their array
# arguments add a few reference-count calls per step, outside the run loops; the vectorised run loops hold
# no call, as before.)

@njit(inline="always")
def _lane_noise_none(Z, KEY, kz, k, i, sq, sw):
    """No measurement noise: n_q = 0, n_w = 0."""
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(inline="always")
def _lane_noise_given(Z, KEY, kz, k, i, sq, sw):
    """NOISE_ARRAY: lane i's given sample kz (n_q (4), n_w (3))."""
    return Z[kz, 0, i], Z[kz, 1, i], Z[kz, 2, i], Z[kz, 3, i], Z[kz, 4, i], Z[kz, 5, i], Z[kz, 6, i]


@njit(inline="always")
def _lane_noise_ball(Z, KEY, kz, k, i, sq, sw):
    """NOISE_STREAM: step k of lane i's stream, uniform in the balls of radii sq, sw."""
    return _noise_sample(KEY[i], k, sq, sw)


@njit(inline="always")
def _lane_noise_box(Z, KEY, kz, k, i, sq, sw):
    """NOISE_BOX: step k of lane i's stream, each component uniform in [-side/2, side/2]."""
    return _noise_box(KEY[i], k, sq, sw)


@njit(inline="always")
def _lane_params_shared(P, i, pt):
    """GAINS_NONE: the shared parameters (a loop constant)."""
    return pt


@njit(inline="always")
def _lane_params_law(P, i, pt):
    """GAINS_LAW: lane i's law rows 0-8, the shared torque limit pt[9]."""
    return P[0, i], P[1, i], P[2, i], P[3, i], P[4, i], P[5, i], P[6, i], P[7, i], P[8, i], pt[9]


@njit(inline="always")
def _lane_params_all(P, i, pt):
    """GAINS_ALL with a torque limit: all ten rows of lane i."""
    return P[0, i], P[1, i], P[2, i], P[3, i], P[4, i], P[5, i], P[6, i], P[7, i], P[8, i], P[9, i]


@njit(inline="always")
def _lane_params_all_unlimited(P, i, pt):
    """GAINS_ALL without a torque limit: lane i's rows 0-8 and inf (the saturation folds away)."""
    return P[0, i], P[1, i], P[2, i], P[3, i], P[4, i], P[5, i], P[6, i], P[7, i], P[8, i], math.inf


#: the closed-loop right-hand side and the per-lane loads that run_block calls: bound per kernel, in
#: run_block's own globals, by _build (compile-time constants for Numba); these module-level names are
#: only their placeholders
_rhs = None
_lane_noise = None
_lane_params = None


def _with_globals(fn, **names):
    """``fn`` with ``names`` added to the globals it sees (Numba reads globals as compile-time constants)."""
    return types.FunctionType(fn.__code__, {**fn.__globals__, **names}, fn.__name__, fn.__defaults__, fn.__closure__)


_RHS: dict = {}


def _rhs_for(law, codes, diag, inertia, fastmath, fmcode):
    """The closed-loop right-hand side with the law, the function codes and the inertia bound (memoised:
    the kernels that differ only in saturation, hybrid kind, noise, gains or recording share it, and it is
    cached on disk).  Compiled as its own function, ``forceinline`` (LLVM inlines it at run_block's call
    sites, module docstring)."""
    key = (law, codes, diag, inertia, fmcode)
    if key not in _RHS:
        LAW, C, DIAG, FMCODE = law, codes, diag, fmcode
        JC = np.array(inertia[:9], dtype=np.float64).reshape(3, 3)
        JT, JIT = tuple(inertia[:9]), tuple(inertia[9:])

        @njit(fastmath=fastmath, error_model="numpy", forceinline=True, cache=True)
        def rhs(pr, s, q0, q1, q2, q3, w0, w1, w2, N, D, R, U, known):
            _ = FMCODE  # (the fastmath flags are not in Numba's cache key; the closure is)
            return _closed_loop_rhs_s(LAW, C, DIAG, pr, s, JC, JT, JIT, q0, q1, q2, q3, w0, w1, w2, N, D, R, U, known)

        _RHS[key] = rhs
    return _RHS[key]


def _build(law: int, codes: tuple, track: bool, diag: bool, record: bool, block: int, fastmath,
           sat: bool, hyb: int, noise: int, inertia: tuple, gains: int = 0):
    LAW = int(law)
    C = (int(codes[0]), int(codes[1]), int(codes[2]))
    TRACK = bool(track)
    DIAG = bool(diag)
    RECORD = bool(record)
    B = int(block)
    SAT = bool(sat)
    # the inertia is a compile-time constant: loads of J inside the run loop (J might alias X
    # for LLVM) kept the sliding law's loop from vectorising; as constants they fold
    JC = np.array(inertia[:9], dtype=np.float64).reshape(3, 3)
    JIC = np.array(inertia[9:], dtype=np.float64).reshape(3, 3)
    HYB = int(hyb)
    NOISE = int(noise)
    GAINS = int(gains)
    # part of the closure, hence of Numba's cache key (the njit options are not)
    FMCODE = fastmath if isinstance(fastmath, bool) else sum(_FM_BITS[f] for f in fastmath)
    FMCODE = 255 if FMCODE is True else (0 if FMCODE is False else int(FMCODE))

    rhs = _rhs_for(LAW, C, DIAG, tuple(inertia), fastmath, FMCODE)

    def run_block(X, S, n, dt, p, J, Ji, ref, dist, known, qd0, H, Z, KEY, sq, sw, P, cset, rec, REC, QD):
        """Integrate one block X (NS, B) in place over n RK4 steps of dt from t = 0.

        S (B,): equilibrium signs, or the hybrid h (updated in place at the jumps;
        H = [sigma, event tolerance]).  Z (n_samples, 7, B): given noise samples
        (NOISE_ARRAY), KEY (B,): stream keys and sq, sw the radii (NOISE_STREAM) or box sides (NOISE_BOX).
        P (10, B): per-run law parameters (GAINS; else p is shared).  cset: cos of half
        the settling angle (row 13 keeps the last k with |eta~(t_k)| < cset).
        With RECORD, every rec-th step (and the end) is written to REC (nrec, NREC, B)
        and the shared q_d to QD (nrec, 4).  Returns the number of records.
        """
        if FMCODE < 0:  # never: keeps FMCODE, the constants bound in _rhs and the modes of the per-lane loads
            # (_lane_noise, _lane_params) in the closure, hence in Numba's cache key, which has no globals
            return LAW + C[0] + C[1] + C[2] + DIAG + int(JIC[0, 0]) + NOISE + GAINS
        # without a torque limit the saturation min(max(tau, -inf), inf) folds away
        pt = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9] if SAT else math.inf)
        J = JC  # (the J, Ji arguments equal JC, JIC; get_kernels keys on them)
        sigma = H[0]
        tol = H[1]
        nz = Z.shape[0]
        h2 = 0.5 * dt
        hq = 0.5 * h2  # 1/2 of the kinematics folded in (exact)
        dq = 0.5 * dt
        # shared desired attitude (integrated once per step, outside the run loop)
        D0 = qd0[0]; D1 = qd0[1]; D2 = qd0[2]; D3 = qd0[3]  # noqa: E702
        # regulation constants (folded away unless TRACK)
        ra0 = 0.0; ra1 = 0.0; ra2 = 0.0; aa0 = 0.0; aa1 = 0.0; aa2 = 0.0  # noqa: E702
        rb0 = 0.0; rb1 = 0.0; rb2 = 0.0; ab0 = 0.0; ab1 = 0.0; ab2 = 0.0  # noqa: E702
        rc0 = 0.0; rc1 = 0.0; rc2 = 0.0; ac0 = 0.0; ac1 = 0.0; ac2 = 0.0  # noqa: E702
        ua0 = 0.0; ua1 = 0.0; ua2 = 0.0; ub0 = 0.0; ub1 = 0.0; ub2 = 0.0  # noqa: E702
        uc0 = 0.0; uc1 = 0.0; uc2 = 0.0  # noqa: E702
        Da0 = 1.0; Da1 = 0.0; Da2 = 0.0; Da3 = 0.0  # noqa: E702
        Db0 = 1.0; Db1 = 0.0; Db2 = 0.0; Db3 = 0.0  # noqa: E702
        Dc0 = 1.0; Dc1 = 0.0; Dc2 = 0.0; Dc3 = 0.0  # noqa: E702
        Dd0 = 1.0; Dd1 = 0.0; Dd2 = 0.0; Dd3 = 0.0  # noqa: E702
        kd10 = 0.0; kd11 = 0.0; kd12 = 0.0; kd13 = 0.0  # noqa: E702
        kd20 = 0.0; kd21 = 0.0; kd22 = 0.0; kd23 = 0.0  # noqa: E702
        kd30 = 0.0; kd31 = 0.0; kd32 = 0.0; kd33 = 0.0  # noqa: E702
        kd40 = 0.0; kd41 = 0.0; kd42 = 0.0; kd43 = 0.0  # noqa: E702
        ir = 0
        for k in range(n + 1):
            t = k * dt
            kz = min(k, nz - 1)
            if TRACK:
                # reference, disturbance and q_d at the four stages (3.1), as _rk4_run
                ra0, ra1, ra2, aa0, aa1, aa2 = _reference_rate_s(t, ref)
                rb0, rb1, rb2, ab0, ab1, ab2 = _reference_rate_s(t + h2, ref)
                rc0, rc1, rc2, ac0, ac1, ac2 = _reference_rate_s(t + dt, ref)
                ua0, ua1, ua2 = _disturbance_s(t, dist)
                ub0, ub1, ub2 = _disturbance_s(t + h2, dist)
                uc0, uc1, uc2 = _disturbance_s(t + dt, dist)
                Da0 = D0; Da1 = D1; Da2 = D2; Da3 = D3  # noqa: E702
                kd10, kd11, kd12, kd13 = _qd_kin(Da0, Da1, Da2, Da3, ra0, ra1, ra2)
                Db0 = D0 + h2 * kd10; Db1 = D1 + h2 * kd11; Db2 = D2 + h2 * kd12; Db3 = D3 + h2 * kd13  # noqa
                kd20, kd21, kd22, kd23 = _qd_kin(Db0, Db1, Db2, Db3, rb0, rb1, rb2)
                Dc0 = D0 + h2 * kd20; Dc1 = D1 + h2 * kd21; Dc2 = D2 + h2 * kd22; Dc3 = D3 + h2 * kd23  # noqa
                kd30, kd31, kd32, kd33 = _qd_kin(Dc0, Dc1, Dc2, Dc3, rb0, rb1, rb2)
                Dd0 = D0 + dt * kd30; Dd1 = D1 + dt * kd31; Dd2 = D2 + dt * kd32; Dd3 = D3 + dt * kd33  # noqa
                kd40, kd41, kd42, kd43 = _qd_kin(Dd0, Dd1, Dd2, Dd3, rc0, rc1, rc2)
            if RECORD:
                if k % rec == 0 or k == n:
                    QD[ir, 0] = Da0; QD[ir, 1] = Da1; QD[ir, 2] = Da2; QD[ir, 3] = Da3  # noqa: E702
                    for i in range(B):
                        f = _rhs(
                            _lane_params(P, i, pt), S[i],
                            X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i],
                            _lane_noise(Z, KEY, kz, k, i, sq, sw),
                            (Da0, Da1, Da2, Da3), (ra0, ra1, ra2, aa0, aa1, aa2), (ua0, ua1, ua2), known,
                        )
                        for r in range(10):
                            REC[ir, r, i] = X[r, i]
                        REC[ir, 10, i] = f[10]
                        REC[ir, 11, i] = f[11]
                        REC[ir, 12, i] = f[12]
                    ir += 1
            if k == n:
                # the metrics at t_n: the law's torque at the final state
                for i in range(B):
                    f = _rhs(
                        _lane_params(P, i, pt), S[i],
                        X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i],
                        _lane_noise(Z, KEY, kz, k, i, sq, sw),
                        (Da0, Da1, Da2, Da3), (ra0, ra1, ra2, aa0, aa1, aa2), (ua0, ua1, ua2), known,
                    )
                    X[11, i], X[12, i], X[13, i] = _metrics(X[11, i], X[12, i], X[13, i], k, f, cset)
                break
            if HYB != HYB_NONE:
                # the jump set at the step start, on the measured state (as toolbox.control.hybrid_kernels.hybrid_rk4),
                # in a loop of its own before the step's: jump map h -> -h (4.11)/(4.16), branch-free
                for i in range(B):
                    s = S[i]
                    pr = _lane_params(P, i, pt)
                    q0 = X[0, i]; q1 = X[1, i]; q2 = X[2, i]; q3 = X[3, i]  # noqa: E702
                    w0 = X[4, i]; w1 = X[5, i]; w2 = X[6, i]  # noqa: E702
                    n0, n1, n2, n3, nw0, nw1, nw2 = _lane_noise(Z, KEY, kz, k, i, sq, sw)
                    m0, m1, m2, m3 = _measured_q_s(q0, q1, q2, q3, n0, n1, n2, n3)
                    e, x, y, z, _, _, _, ew0, ew1, ew2, _, _, _ = _tracking_errors_s(
                        m0, m1, m2, m3, Da0, Da1, Da2, Da3, w0 + nw0, w1 + nw1, w2 + nw2,
                        ra0, ra1, ra2, aa0, aa1, aa2,
                    )
                    if HYB == HYB_SLIDING:
                        crit = _sliding_criterion_s(pr[0], pr[8], J, e, x, y, z, ew0, ew1, ew2)
                    else:
                        crit = e
                    jmp = 1.0 if _jump_distance_s(s, crit, sigma) <= tol else 0.0
                    X[10, i] = X[10, i] + jmp
                    S[i] = s - 2.0 * jmp * s
            for i in range(B):
                s = S[i]
                pr = _lane_params(P, i, pt)
                q0 = X[0, i]; q1 = X[1, i]; q2 = X[2, i]; q3 = X[3, i]  # noqa: E702
                w0 = X[4, i]; w1 = X[5, i]; w2 = X[6, i]  # noqa: E702
                N = _lane_noise(Z, KEY, kz, k, i, sq, sw)
                a = _rhs(
                    pr, s,
                    q0, q1, q2, q3, w0, w1, w2, N,
                    (Da0, Da1, Da2, Da3), (ra0, ra1, ra2, aa0, aa1, aa2), (ua0, ua1, ua2), known,
                )
                b = _rhs(
                    pr, s,
                    q0 + hq * a[0], q1 + hq * a[1], q2 + hq * a[2], q3 + hq * a[3],
                    w0 + h2 * a[4], w1 + h2 * a[5], w2 + h2 * a[6], N,
                    (Db0, Db1, Db2, Db3), (rb0, rb1, rb2, ab0, ab1, ab2), (ub0, ub1, ub2), known,
                )
                c = _rhs(
                    pr, s,
                    q0 + hq * b[0], q1 + hq * b[1], q2 + hq * b[2], q3 + hq * b[3],
                    w0 + h2 * b[4], w1 + h2 * b[5], w2 + h2 * b[6], N,
                    (Dc0, Dc1, Dc2, Dc3), (rb0, rb1, rb2, ab0, ab1, ab2), (ub0, ub1, ub2), known,
                )
                d = _rhs(
                    pr, s,
                    q0 + dq * c[0], q1 + dq * c[1], q2 + dq * c[2], q3 + dq * c[3],
                    w0 + dt * c[4], w1 + dt * c[5], w2 + dt * c[6], N,
                    (Dd0, Dd1, Dd2, Dd3), (rc0, rc1, rc2, ac0, ac1, ac2), (uc0, uc1, uc2), known,
                )
                X[11, i], X[12, i], X[13, i] = _metrics(X[11, i], X[12, i], X[13, i], k, a, cset)
                # the shared RK4 combination; for q with step dq = dt/2, since (dt/2)/6 = (dt/6)/2
                # exactly, this is the kinematics' 1/2 folded in (bit-identical)
                X[0, i] = rk4_combine(q0, a[0], b[0], c[0], d[0], dq)
                X[1, i] = rk4_combine(q1, a[1], b[1], c[1], d[1], dq)
                X[2, i] = rk4_combine(q2, a[2], b[2], c[2], d[2], dq)
                X[3, i] = rk4_combine(q3, a[3], b[3], c[3], d[3], dq)
                X[4, i] = rk4_combine(w0, a[4], b[4], c[4], d[4], dt)
                X[5, i] = rk4_combine(w1, a[5], b[5], c[5], d[5], dt)
                X[6, i] = rk4_combine(w2, a[6], b[6], c[6], d[6], dt)
                X[7, i] = rk4_combine(X[7, i], a[7], b[7], c[7], d[7], dt)
                X[8, i] = rk4_combine(X[8, i], a[8], b[8], c[8], d[8], dt)
                X[9, i] = rk4_combine(X[9, i], a[9], b[9], c[9], d[9], dt)
            if TRACK:
                D0 = rk4_combine(D0, kd10, kd20, kd30, kd40, dt)
                D1 = rk4_combine(D1, kd11, kd21, kd31, kd41, dt)
                D2 = rk4_combine(D2, kd12, kd22, kd32, kd42, dt)
                D3 = rk4_combine(D3, kd13, kd23, kd33, kd43, dt)
        return ir

    lane_noise = {NOISE_NONE: _lane_noise_none, NOISE_ARRAY: _lane_noise_given, NOISE_STREAM: _lane_noise_ball,
                  NOISE_BOX: _lane_noise_box}[NOISE]
    lane_params = {GAINS_NONE: _lane_params_shared, GAINS_LAW: _lane_params_law,
                   GAINS_ALL: _lane_params_all if SAT else _lane_params_all_unlimited}[GAINS]
    # the right-hand side and the loads reach run_block as globals, not through its closure: a closure
    # cell holding a dispatcher would enter Numba's cache key as a pickle with a per-process identity,
    # and every process would then compile the kernel again
    run_block = njit(fastmath=fastmath, error_model="numpy", cache=True, nogil=True)(
        _with_globals(run_block, _rhs=rhs, _lane_noise=lane_noise, _lane_params=lane_params))
    REC0 = np.empty((0, NREC, B))
    QD0 = np.empty((0, 4))

    def run_blocks(X, S, n, dt, p, J, Ji, ref, dist, known, qd0, H, Z, KEY, sq, sw, P, cset):
        """All blocks X (n_blocks, NS, B) in place (Z (n_blocks, ns, 7, B), KEY (n_blocks, B),
        P (n_blocks, 10, B) with GAINS, else (n_blocks, 0, B)), a block per task on
        ``numba.get_num_threads()`` threads (run_block releases the GIL).  (A ``prange``
        closure over run_block was recompiled in every process: its cache key holds the
        dispatcher, which differs per process, so start-up took seconds.)"""

        def one(b):
            run_block(X[b], S[b], n, dt, p, J, Ji, ref, dist, known, qd0, H, Z[b], KEY[b], sq, sw, P[b], cset, 1,
                      REC0, QD0)

        nt = min(numba.get_num_threads(), X.shape[0])
        if nt <= 1:
            for b in range(X.shape[0]):
                one(b)
        else:
            with ThreadPoolExecutor(nt) as ex:
                list(ex.map(one, range(X.shape[0])))

    return run_block, run_blocks


_KERNELS: dict = {}


def get_kernels(law: int, codes, *, track: bool, diag: bool, record: bool = False, block: int = BLOCK,
                fastmath=FASTMATH, sat: bool = True, hyb: int = HYB_NONE, noise: int = NOISE_NONE,
                J=None, J_inv=None, gains: int = GAINS_NONE):
    """(run_block, run_blocks) compiled for this configuration and inertia J, J^-1 (memoised);
    ``gains``: per-run law parameters (a block array P) instead of the shared p: ``GAINS_LAW``
    (rows 0-8, the torque limit p[9] shared) or ``GAINS_ALL`` (module docstring)."""
    J = np.diag([4.35, 4.33, 3.664]) if J is None else np.asarray(J, dtype=float)
    J_inv = np.linalg.inv(J) if J_inv is None else np.asarray(J_inv, dtype=float)
    inertia = tuple(float(v) for v in np.concatenate((J.ravel(), J_inv.ravel())))
    fm = fastmath if isinstance(fastmath, bool) else frozenset(fastmath)
    key = (int(law), tuple(int(c) for c in codes), bool(track), bool(diag), bool(record), int(block), fm,
           bool(sat), int(hyb), int(noise), inertia, int(gains))
    if key not in _KERNELS:
        _KERNELS[key] = _build(*key[:6], set(fm) if not isinstance(fm, bool) else fm, *key[7:])
    return _KERNELS[key]
