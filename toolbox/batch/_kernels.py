r"""Compiled batched closed-loop kernels: many independent runs, one RK4 time loop.

Layout
------
The runs are cut into *kernel blocks* of ``B`` runs (``B`` a compile-time
constant, :data:`BLOCK`).  A block's state is a C-contiguous array of shape
``(NS, B)`` -- state index first, run index second -- so that the innermost
loop runs over runs with unit stride and LLVM can vectorise it.  A campaign
holds ``(n_blocks, NS, B)`` arrays; ``prange`` hands whole blocks to threads,
and inside a block the *time loop is outside* and the loop over the block's
runs inside.  Each inner iteration performs one complete classical RK4 step
(the thesis's ODE4) for one run in registers; memory is ``O(block)`` per
thread.  Float division by zero must not raise inside that loop (it would
stop vectorisation), hence ``error_model="numpy"``; the measured-attitude
normalisation uses one division (``q * (1/|q|)``, within an ulp of the single-run
``q / |q|``), which doubled the throughput.  Measured alternatives (2 cores,
AVX2 ymm; see benchmarks/campaign.py): FMA contraction and full fast-math gave
no gain, AVX-512 zmm was slower, and hand-interleaving two runs per iteration
defeated LLVM's vectoriser.

Batched state ``NS = 10`` (the single-run layout of :mod:`toolbox.sim._engine`
without q_d, which is the same for every run and is integrated once per step
and block, outside the run loop):

=======  ===========================================
0:4      q_IB
4:7      omega_IB_B
7        J_q = int eps~^T eps~ dt      (2.124)
8        J_w = int e_w^T e_w dt        (2.124)
9        J_p = int tau^T tau dt        (2.124)
=======  ===========================================

One source of truth
-------------------
The law is :func:`toolbox.control._kernels._law_torque_s`, the error
quaternion and rates :func:`~toolbox.control._kernels._tracking_errors_s`, the
reference :func:`~toolbox.control._kernels._reference_rate_s` and disturbance
:func:`~toolbox.control._kernels._disturbance_s`; all are ``inline="always"``
and get specialised here.  The plant (2.82)-(2.83) and the functionals (2.124)
are written in :func:`_closed_loop_rhs_s` with exactly the operation order of
:func:`toolbox.sim._engine._rhs_tau` (noise-free: the law sees ``q/|q|``, as
there), so a batched run reproduces ``simulate(..., solver="RK4")`` to rounding
(tested to 1e-12 relative).

Specialisation
--------------
:func:`get_kernels` builds (and memoises; Numba caches to disk) one kernel per
``(law family, Table 3.1 function codes, tracking?, diagonal inertia?, record?)``.
These are closure constants, so the law's branches and, for regulation
(q_d = [1, 0], omega_d = 0, no disturbance), every term multiplied by the zero
reference fold away at compile time.  The folding uses only the fast-math
flags ``nnan, ninf, nsz`` (:data:`FASTMATH`), which never change a finite
result (x * 0 -> 0, x + 0 -> x); reassociation and FMA contraction are not
enabled, so the arithmetic is the single-run kernel's.

Extension point
---------------
A new family of batched models (the hybrid laws of Chapter 4 with the
hysteresis variable h as an extra state and jumps checked at every step, the
translational laws of Chapter 6 with rho, rho_dot) registers a builder with
:func:`toolbox.batch.register_model`; see :mod:`toolbox.batch.models`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..control._kernels import _disturbance_s, _law_torque_s, _reference_rate_s, _tracking_errors_s

NS = 10
IQ, IW, IJQ, IJW, IJP = 0, 4, 7, 8, 9
#: runs per kernel block (a multiple of the SIMD width; every run, including the
#: padding of the last block, goes through the same vectorised code path)
BLOCK = 256
#: fast-math flags that allow constant folding but never change a finite result
FASTMATH = frozenset({"nnan", "ninf", "nsz"})
#: rows of a recorded trajectory: the NS states and the applied torque (3)
NREC = NS + 3


@njit(inline="always")
def _closed_loop_rhs_s(
    law, c, diag, p, s, J, Jt, Jit, q0, q1, q2, q3, w0, w1, w2, D, R, U, known,
):
    """Closed-loop derivative of one run (scalar form of ``_engine._rhs_tau``, noise-free).

    ``Jt``/``Jit``: the 9 entries of J and J^-1 (row major); ``D`` = q_d (4),
    ``R`` = (omega_d^D (3), d/dt omega_d^D (3)), ``U`` = tau_d(t) (3); the law
    cancels ``known * U``.  Returns (dq (4), dw (3), dJ_q, dJ_w, dJ_p, tau (3)).
    (Grouped into tuples: CPython passes calls with more than 30 arguments as
    ``*args``, which Numba cannot inline.)
    """
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = Jt
    i00, i01, i02, i10, i11, i12, i20, i21, i22 = Jit
    d0, d1, d2, d3 = D
    r0, r1, r2, a0, a1, a2 = R
    u0, u1, u2 = U
    # measured attitude as in _rhs_tau: q / |q|
    # (one division instead of four: within 1 ulp of q / |q|)
    rq = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    m0 = q0 * rq
    m1 = q1 * rq
    m2 = q2 * rq
    m3 = q3 * rq
    tau0, tau1, tau2 = _law_torque_s(
        law, p, c, s, J, m0, m1, m2, m3, w0, w1, w2, d0, d1, d2, d3, r0, r1, r2, a0, a1, a2,
        u0 * known, u1 * known, u2 * known,
    )
    # kinematics (2.82), as quaternion._kinematics
    dq0 = -0.5 * (q1 * w0 + q2 * w1 + q3 * w2)
    dq1 = 0.5 * (q0 * w0 + (q2 * w2 - q3 * w1))
    dq2 = 0.5 * (q0 * w1 + (q3 * w0 - q1 * w2))
    dq3 = 0.5 * (q0 * w2 + (q1 * w1 - q2 * w0))
    # dynamics (2.83): J_inv (tau + tau_d - w x J w)
    if diag:
        jw0 = j00 * w0
        jw1 = j11 * w1
        jw2 = j22 * w2
    else:
        jw0 = j00 * w0 + j01 * w1 + j02 * w2
        jw1 = j10 * w0 + j11 * w1 + j12 * w2
        jw2 = j20 * w0 + j21 * w1 + j22 * w2
    v0 = tau0 + u0 - (w1 * jw2 - w2 * jw1)
    v1 = tau1 + u1 - (w2 * jw0 - w0 * jw2)
    v2 = tau2 + u2 - (w0 * jw1 - w1 * jw0)
    if diag:
        dw0 = i00 * v0
        dw1 = i11 * v1
        dw2 = i22 * v2
    else:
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
    return dq0, dq1, dq2, dq3, dw0, dw1, dw2, gq, gw, gp, tau0, tau1, tau2


@njit(inline="always")
def _qd_kin(d0, d1, d2, d3, r0, r1, r2):
    """q_d kinematics (3.1), as quaternion._kinematics."""
    return (
        -0.5 * (d1 * r0 + d2 * r1 + d3 * r2),
        0.5 * (d0 * r0 + (d2 * r2 - d3 * r1)),
        0.5 * (d0 * r1 + (d3 * r0 - d1 * r2)),
        0.5 * (d0 * r2 + (d1 * r1 - d2 * r0)),
    )


def _build(law: int, codes: tuple, track: bool, diag: bool, record: bool, block: int, fastmath):
    LAW = int(law)
    C = (int(codes[0]), int(codes[1]), int(codes[2]))
    TRACK = bool(track)
    DIAG = bool(diag)
    RECORD = bool(record)
    B = int(block)

    @njit(fastmath=fastmath, error_model="numpy", cache=True)
    def run_block(X, S, n, dt, p, J, Ji, ref, dist, known, qd0, rec, REC, QD):
        """Integrate one block X (NS, B) in place over n RK4 steps of dt from t = 0.

        S (B,) equilibrium signs.  With RECORD, every rec-th step (and the end)
        is written to REC (nrec, NREC, B) and the shared q_d to QD (nrec, 4).
        """
        pt = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9])
        j00 = J[0, 0]; j01 = J[0, 1]; j02 = J[0, 2]  # noqa: E702
        j10 = J[1, 0]; j11 = J[1, 1]; j12 = J[1, 2]  # noqa: E702
        j20 = J[2, 0]; j21 = J[2, 1]; j22 = J[2, 2]  # noqa: E702
        i00 = Ji[0, 0]; i01 = Ji[0, 1]; i02 = Ji[0, 2]  # noqa: E702
        i10 = Ji[1, 0]; i11 = Ji[1, 1]; i12 = Ji[1, 2]  # noqa: E702
        i20 = Ji[2, 0]; i21 = Ji[2, 1]; i22 = Ji[2, 2]  # noqa: E702
        Jt = (j00, j01, j02, j10, j11, j12, j20, j21, j22)
        Jit = (i00, i01, i02, i10, i11, i12, i20, i21, i22)
        h2 = 0.5 * dt
        dt6 = dt / 6.0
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
                        f = _closed_loop_rhs_s(
                            LAW, C, DIAG, pt, S[i], J, Jt, Jit,
                            X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i],
                            (Da0, Da1, Da2, Da3), (ra0, ra1, ra2, aa0, aa1, aa2), (ua0, ua1, ua2), known,
                        )
                        for r in range(NS):
                            REC[ir, r, i] = X[r, i]
                        REC[ir, NS, i] = f[10]
                        REC[ir, NS + 1, i] = f[11]
                        REC[ir, NS + 2, i] = f[12]
                    ir += 1
            if k == n:
                break
            for i in range(B):
                s = S[i]
                q0 = X[0, i]; q1 = X[1, i]; q2 = X[2, i]; q3 = X[3, i]  # noqa: E702
                w0 = X[4, i]; w1 = X[5, i]; w2 = X[6, i]  # noqa: E702
                a = _closed_loop_rhs_s(
                    LAW, C, DIAG, pt, s, J, Jt, Jit,
                    q0, q1, q2, q3, w0, w1, w2,
                    (Da0, Da1, Da2, Da3), (ra0, ra1, ra2, aa0, aa1, aa2), (ua0, ua1, ua2), known,
                )
                b = _closed_loop_rhs_s(
                    LAW, C, DIAG, pt, s, J, Jt, Jit,
                    q0 + h2 * a[0], q1 + h2 * a[1], q2 + h2 * a[2], q3 + h2 * a[3],
                    w0 + h2 * a[4], w1 + h2 * a[5], w2 + h2 * a[6],
                    (Db0, Db1, Db2, Db3), (rb0, rb1, rb2, ab0, ab1, ab2), (ub0, ub1, ub2), known,
                )
                c = _closed_loop_rhs_s(
                    LAW, C, DIAG, pt, s, J, Jt, Jit,
                    q0 + h2 * b[0], q1 + h2 * b[1], q2 + h2 * b[2], q3 + h2 * b[3],
                    w0 + h2 * b[4], w1 + h2 * b[5], w2 + h2 * b[6],
                    (Dc0, Dc1, Dc2, Dc3), (rb0, rb1, rb2, ab0, ab1, ab2), (ub0, ub1, ub2), known,
                )
                d = _closed_loop_rhs_s(
                    LAW, C, DIAG, pt, s, J, Jt, Jit,
                    q0 + dt * c[0], q1 + dt * c[1], q2 + dt * c[2], q3 + dt * c[3],
                    w0 + dt * c[4], w1 + dt * c[5], w2 + dt * c[6],
                    (Dd0, Dd1, Dd2, Dd3), (rc0, rc1, rc2, ac0, ac1, ac2), (uc0, uc1, uc2), known,
                )
                X[0, i] = q0 + dt6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
                X[1, i] = q1 + dt6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
                X[2, i] = q2 + dt6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
                X[3, i] = q3 + dt6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3])
                X[4, i] = w0 + dt6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4])
                X[5, i] = w1 + dt6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5])
                X[6, i] = w2 + dt6 * (a[6] + 2.0 * b[6] + 2.0 * c[6] + d[6])
                X[7, i] = X[7, i] + dt6 * (a[7] + 2.0 * b[7] + 2.0 * c[7] + d[7])
                X[8, i] = X[8, i] + dt6 * (a[8] + 2.0 * b[8] + 2.0 * c[8] + d[8])
                X[9, i] = X[9, i] + dt6 * (a[9] + 2.0 * b[9] + 2.0 * c[9] + d[9])
            if TRACK:
                D0 = D0 + dt6 * (kd10 + 2.0 * kd20 + 2.0 * kd30 + kd40)
                D1 = D1 + dt6 * (kd11 + 2.0 * kd21 + 2.0 * kd31 + kd41)
                D2 = D2 + dt6 * (kd12 + 2.0 * kd22 + 2.0 * kd32 + kd42)
                D3 = D3 + dt6 * (kd13 + 2.0 * kd23 + 2.0 * kd33 + kd43)
        return ir

    @njit(parallel=True, error_model="numpy", cache=True)
    def run_blocks(X, S, n, dt, p, J, Ji, ref, dist, known, qd0):
        """All blocks X (n_blocks, NS, B) in place; prange over blocks."""
        REC = np.empty((0, NREC, B))
        QD = np.empty((0, 4))
        for b in prange(X.shape[0]):
            run_block(X[b], S[b], n, dt, p, J, Ji, ref, dist, known, qd0, 1, REC, QD)

    return run_block, run_blocks


_KERNELS: dict = {}


def get_kernels(law: int, codes, *, track: bool, diag: bool, record: bool = False, block: int = BLOCK,
                fastmath=FASTMATH):
    """(run_block, run_blocks) compiled for this configuration (memoised)."""
    fm = fastmath if isinstance(fastmath, bool) else frozenset(fastmath)
    key = (int(law), tuple(int(c) for c in codes), bool(track), bool(diag), bool(record), int(block), fm)
    if key not in _KERNELS:
        _KERNELS[key] = _build(*key[:6], set(fm) if not isinstance(fm, bool) else fm)
    return _KERNELS[key]
