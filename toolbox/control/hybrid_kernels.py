"""Compiled kernels of the Chapter 4 closed loops: torques, flow and jump maps, distances, the RK4 run.

Plain arrays in, no validation.  The state layout (``NXH`` entries, h at ``IX_H``) and the law
codes ``KIND_*`` are defined here once; :mod:`toolbox.control.hybrid` builds the validated
specifications that pack into them, and :mod:`toolbox.sim.hybrid_attitude` wraps them as
hybrid systems.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.quaternion import (
    kinematics as _kinematics,
    measured_q as _measured_q,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..sim.integrate import hybrid_rk4_run
from ..core.laws import (
    LAW_PD,
    LAW_SLIDING,
    disturbance as _disturbance,
    law_torque_s as _law_torque_s,
    reference_rate as _reference_rate,
)
from .observer import output_feedback_law as _of_law


# state layout shared by all hybrid attitude systems (see toolbox.sim.hybrid)
NXH = 24
IX_H = 14
IX_MODE = 15

KIND_HPD = 0
KIND_HSL = 1
KIND_SUP = 2
KIND_OF = 3  # continuous output feedback (no jumps), sign fixed in x[14]
KIND_HOF = 4
KIND_CONT = 5  # continuous Chapter 3 state feedback, sign fixed in x[14] (for comparisons)

H_SIZE = 20
BIG = 10.0  # distance of a jump set that cannot be reached (|eta| <= 1)


@njit(cache=True)
def _sup_law(H, pB, p):
    """(law family, sign) of supervisor region p (Figure 4.1)."""
    return (LAW_SLIDING if H[4 + p] > 0.5 else LAW_PD), pB[2 + p]


@njit(cache=True)
def _hyb_torque(t, x, kind, pA, pB, c, H, J, J_inv, wdD, wddD, tau_known, qm, wm):
    """Applied torque and observer derivatives (tau, z_dot, q_e_dot) from measured qm, wm."""
    h = x[IX_H]
    zq = np.zeros(4)
    zz = np.zeros(3)
    if kind == KIND_OF or kind == KIND_HOF:
        tau, zdot, qedot, _ = _of_law(
            qm, x[7:11], wdD, wddD, x[16:20], x[20:23], h, H[8], H[9], H[3], H[4], H[5], H[6], H[7], J, J_inv
        )
        lim = H[19]
        for i in range(3):
            tau[i] = min(max(tau[i], -lim), lim)
        return tau, zdot, qedot
    if kind == KIND_SUP:
        p = int(x[IX_MODE] + 0.5)
        law, s = _sup_law(H, pB, p)
        pp = pB if law == LAW_SLIDING else pA
    elif kind == KIND_HSL:
        law, s, pp = LAW_SLIDING, h, pA
    elif kind == KIND_CONT:
        law = LAW_SLIDING if H[16] > 0.5 else LAW_PD
        s, pp = h, pA
    else:
        law, s, pp = LAW_PD, h, pA
    q_d = x[7:11]
    t3 = _law_torque_s(
        law, pp, c, s, J, qm[0], qm[1], qm[2], qm[3], wm[0], wm[1], wm[2], q_d[0], q_d[1], q_d[2], q_d[3],
        wdD[0], wdD[1], wdD[2], wddD[0], wddD[1], wddD[2], tau_known[0], tau_known[1], tau_known[2],
    )
    tau = np.empty(3)
    tau[0], tau[1], tau[2] = t3[0], t3[1], t3[2]
    return tau, zz, zq


@njit(cache=True)
def _measure(x, n_q, n_w):
    """Section 2.8.1 measurement (q_m = (q + n_q)/|q + n_q|, q itself without noise; w_m = w + n_w)."""
    return _measured_q(x[0:4], n_q), x[4:7] + n_w


@njit(cache=True)
def hybrid_rhs_tau(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, tau_ext, known, n_q, n_w):
    """Flow map of the closed loop (plant (2.82)-(2.83), reference (3.1), law, observer, functionals)."""
    q = x[0:4]
    w = x[4:7]
    q_d = x[7:11]
    wdD, wddD = _reference_rate(t, ref)
    tau_d = _disturbance(t, dist) + tau_ext
    qm, wm = _measure(x, n_q, n_w)
    tau, zdot, qedot = _hyb_torque(t, x, kind, pA, pB, c, H, J, J_inv, wdD, wddD, tau_d * known, qm, wm)
    dx = np.zeros(NXH)
    dx[0:4] = _kinematics(q, w)
    Jw = J @ w
    dx[4:7] = J_inv @ (tau + tau_d - np.cross(w, Jw))
    dx[7:11] = _kinematics(q_d, wdD)
    q_err = _qmul(_qconj(q_d), q)
    e_w = w - _rotation_matrix(q_err).T @ wdD
    dx[11] = q_err[1] * q_err[1] + q_err[2] * q_err[2] + q_err[3] * q_err[3]  # J_q (2.124)
    dx[12] = e_w @ e_w  # J_w (2.124)
    dx[13] = tau @ tau  # J_p (2.124)
    dx[16:20] = qedot
    dx[20:23] = zdot
    if kind == KIND_OF or kind == KIND_HOF:
        qeb = _qmul(_qconj(x[16:20]), q)
        dx[23] = 2.0 * (1.0 - qeb[0])  # J_eq = int e_eq^T e_eq (3.33)
    return dx, tau


@njit(cache=True)
def hybrid_rhs(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, tau_ext, known, n_q, n_w):
    return hybrid_rhs_tau(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, tau_ext, known, n_q, n_w)[0]


@njit(cache=True)
def hybrid_jump_distance(t, x, kind, pA, pB, H, J, J_inv, ref, n_q, n_w):
    """Signed distances (d1, d2) to the jump sets; x in D iff min(d) <= 0, in C iff min(d) >= 0.

    HPD (4.10): d1 = h eta~ + sigma.  HSL (4.17): d1 = h(k_q eta~ - gamma/2 eps~^T J e_w) + sigma.
    SUP (4.25)-(4.27): d1 = Lambda_{p+1} - eta~, d2 = eta~ - chi(Lambda_p).
    HOF (4.32)-(4.35): d1 = h(eta~ - lam/(2 k_p) eps~^T J e_w_hat) + sigma, d2 = eta_eb - delta.
    Unreachable sets get distance BIG.  Evaluated on the measured state.
    """
    out = np.empty(2)
    out[0] = BIG
    out[1] = BIG
    if kind == KIND_OF or kind == KIND_CONT:
        return out
    qm, wm = _measure(x, n_q, n_w)
    q_d = x[7:11]
    qt = _qmul(_qconj(q_d), qm)
    eta = qt[0]
    h = x[IX_H]
    if kind == KIND_HPD:
        out[0] = h * eta + H[0]
    elif kind == KIND_HSL:
        wdD, wddD = _reference_rate(t, ref)
        e_w = wm - _rotation_matrix(qt).T @ wdD
        crit = pA[0] * eta - 0.5 * pA[8] * (qt[1:4] @ (J @ e_w))  # (4.40)
        out[0] = h * crit + H[0]
    elif kind == KIND_SUP:
        p = int(x[IX_MODE] + 0.5)
        if p < 3:
            out[0] = H[10 + p] - eta
        if p > 0:
            out[1] = eta - H[13 + p - 1]
    elif kind == KIND_HOF:
        lam = H[1]
        crit = eta
        if lam > 0.0:
            wdD, wddD = _reference_rate(t, ref)
            _, _, _, w_hat = _of_law(
                qm, q_d, wdD, wddD, x[16:20], x[20:23], h, H[8], H[9], H[3], H[4], H[5], H[6], H[7], J, J_inv
            )
            e_w = w_hat - _rotation_matrix(qt).T @ wdD
            crit = eta - lam / (2.0 * H[8]) * (qt[1:4] @ (J @ e_w))
        out[0] = h * crit + H[0]
        qeb = _qmul(_qconj(x[16:20]), qm)
        out[1] = qeb[0] - H[2]
    return out


@njit(cache=True)
def hybrid_jump(t, x, kind, pA, pB, H, J, J_inv, ref, n_q, n_w, tol):
    """Jump map G (4.11)/(4.16)/(4.25)-(4.27)/(4.37)-(4.38); returns (x+, jump kind code).

    Codes: 1 h switch, 2 observer reset, 3 supervisor region up, 4 region down, 0 none.
    The first jump set containing x (within tol) decides: D1 before D2.
    """
    d = hybrid_jump_distance(t, x, kind, pA, pB, H, J, J_inv, ref, n_q, n_w)
    xp = x.copy()
    if kind == KIND_SUP:
        p = int(x[IX_MODE] + 0.5)
        if d[0] <= tol:
            p += 1
            code = 3
        elif d[1] <= tol:
            p -= 1
            code = 4
        else:
            return xp, 0
        xp[IX_MODE] = p
        xp[IX_H] = pB[2 + p]
        return xp, code
    if d[0] <= tol:
        xp[IX_H] = -x[IX_H]
        return xp, 1
    if kind == KIND_HOF and d[1] <= tol:
        qm, _ = _measure(x, n_q, n_w)
        xp[16:20] = qm
        return xp, 2
    return xp, 0


@njit(cache=True)
def _hyb_held(P, k):
    """The noise sample (n_q, n_w) held over step k (zeros without noise)."""
    noise = P[10]
    if noise.shape[0] == 0:
        return P[11], P[12]
    kk = min(k, noise.shape[0] - 1)
    return noise[kk, 0:4], noise[kk, 4:7]


@njit(cache=True)
def _hyb_model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: (dx, tau) of :func:`hybrid_rhs_tau`, noise sample k held."""
    kind, pA, pB, c, H, J, J_inv, ref, dist, known = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9]
    n_q, n_w = _hyb_held(P, k)
    return hybrid_rhs_tau(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, P[12], known, n_q, n_w)


@njit(cache=True)
def _hyb_model_distance(t, x, k, P):
    """``jump_distance`` = ``flow_distance`` (C is the closure of the complement of D): :func:`hybrid_jump_distance`."""
    n_q, n_w = _hyb_held(P, k)
    return hybrid_jump_distance(t, x, P[0], P[1], P[2], P[4], P[5], P[6], P[7], n_q, n_w)


@njit(cache=True)
def _hyb_model_jump(t, x, k, P, tol):
    """``jump``: :func:`hybrid_jump` (x+ and the jump kind code)."""
    n_q, n_w = _hyb_held(P, k)
    return hybrid_jump(t, x, P[0], P[1], P[2], P[4], P[5], P[6], P[7], n_q, n_w, tol)


@njit(cache=True)
def _hyb_model_project(x, P):
    """``project``: the observer estimate q_IE is a controller state, kept on S^3 (RK4 with the
    noisy high-gain observer rate would otherwise drift off the unit sphere over 10^5 steps)."""
    kind = P[0]
    if kind == KIND_OF or kind == KIND_HOF:
        nrm = math.sqrt(x[16] * x[16] + x[17] * x[17] + x[18] * x[18] + x[19] * x[19])
        for m in range(16, 20):
            x[m] = x[m] / nrm
    return x


@njit(cache=True)
def hybrid_rk4(x0, t0, dt, n, rec, kind, pA, pB, c, H, J, J_inv, ref, dist, known, noise, tol, jmax, zeno_n, jcap):
    """Fixed-step RK4 (the thesis's ODE4) with hybrid (t, j) semantics: the shared loop
    :func:`toolbox.sim.integrate.hybrid_rk4_run` on this closed loop.

    The jump condition is evaluated at each step start t_k on the measured state (noise sample
    k held over the step); jumps have priority.  Returns (T, Jc, X, TAU, jump_code, cause, k_end)
    with ``cause`` a :class:`toolbox.sim.integrate.Cause` code; ``jcap`` caps the recorded jumps.
    """
    P = (kind, pA, pB, c, H, J, J_inv, ref, dist, known, noise, np.zeros(4), np.zeros(3))
    return hybrid_rk4_run(_hyb_model_flow, _hyb_model_distance, _hyb_model_distance, _hyb_model_jump,
                          _hyb_model_project, x0, t0, dt, n, rec, P, 3, tol, jmax, zeno_n, jcap)
