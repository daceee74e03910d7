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
    measured_q as _measured_q,
    measured_q_s as _measured_q_s,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..core.vec3 import dot3 as _dot3, mtv3 as _mtv3, mv3 as _mv3
from ..sim.engine import plant_rates_s as _plant_rates_s
from ..sim.integrate import hybrid_rk4_run
from ..core.laws import (
    LAW_PD,
    LAW_SLIDING,
    disturbance_s as _disturbance_s,
    law_torque_s as _law_torque_s,
    reference_rate as _reference_rate,
    reference_rate_s as _reference_rate_s,
    tracking_errors_s as _tracking_errors_s,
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


@njit(cache=True, inline="always")
def sliding_criterion_s(kq, gamma, J, e, x, y, z, ew0, ew1, ew2):
    r"""The h-free part of the (4.40) criterion of hybrid sliding, scalar form.

    .. math:: c/h = k_q \tilde\eta - \tfrac{\gamma}{2} \tilde\epsilon^T J e_\omega

    from eta~ = ``e``, eps~ = (x, y, z) and e_w (measured).  ``J`` is 3x3.
    """
    j0 = J[0, 0] * ew0 + J[0, 1] * ew1 + J[0, 2] * ew2
    j1 = J[1, 0] * ew0 + J[1, 1] * ew1 + J[1, 2] * ew2
    j2 = J[2, 0] * ew0 + J[2, 1] * ew1 + J[2, 2] * ew2
    return kq * e - 0.5 * gamma * (x * j0 + y * j1 + z * j2)


@njit(cache=True, inline="always")
def jump_distance_s(h, crit, sigma):
    r"""Signed distance to D of hybrid PD+ (4.10) (``crit`` = eta~) and hybrid sliding (4.17)
    (``crit`` = :func:`sliding_criterion_s`): d = h crit + sigma; x in D iff d <= 0 (to the
    event tolerance), and the jump map (4.11)/(4.16) is h -> -h.  As ``out[0]`` of :func:`hybrid_jump_distance`.
    """
    return h * crit + sigma


@njit(cache=True)
def _of_torque(x, H, J, J_inv, wdD, wddD, qm):
    """Output-feedback torque (3.27)/(3.30)/(4.29), saturated per axis, and the observer
    derivatives (z_dot, q_e_dot), from the measured attitude ``qm`` (the rate is not measured)."""
    tau, zdot, qedot, _ = _of_law(
        qm, x[7:11], wdD, wddD, x[16:20], x[20:23], x[IX_H], H[8], H[9], H[3], H[4], H[5], H[6], H[7], J, J_inv
    )
    lim = H[19]
    for i in range(3):
        tau[i] = min(max(tau[i], -lim), lim)
    return tau, zdot, qedot


@njit(cache=True)
def _sf_torque(x, kind, pA, pB, c, H, J, m0, m1, m2, m3, w0, w1, w2, r0, r1, r2, a0, a1, a2, k0, k1, k2):
    """State-feedback torque of the hybrid PD+, hybrid sliding, supervisor and continuous kinds
    (the law kernel :func:`toolbox.core.laws.law_torque_s`) from the measured (m, w), the
    reference rates (r, a) and the known disturbance (k)."""
    if kind == KIND_SUP:
        p = int(x[IX_MODE] + 0.5)
        law, s = _sup_law(H, pB, p)
        pp = pB if law == LAW_SLIDING else pA
    elif kind == KIND_HSL:
        law, s, pp = LAW_SLIDING, x[IX_H], pA
    elif kind == KIND_CONT:
        law = LAW_SLIDING if H[16] > 0.5 else LAW_PD
        s, pp = x[IX_H], pA
    else:
        law, s, pp = LAW_PD, x[IX_H], pA
    return _law_torque_s(law, pp, c, s, J, m0, m1, m2, m3, w0, w1, w2, x[7], x[8], x[9], x[10],
                         r0, r1, r2, a0, a1, a2, k0, k1, k2)


@njit(cache=True)
def hybrid_rhs_tau(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, tau_ext, known, n_q, n_w):
    """Flow map of the closed loop (plant (2.82)-(2.83), reference (3.1), law, observer, functionals (2.124)).

    Scalar code around the law kernels, in the operation order of :func:`toolbox.sim.engine.rhs_tau`;
    the law sees the Section 2.8.1 measurement q_m = (q + n_q)/|q + n_q| (q itself without
    noise) and w_m = w + n_w.  Returns (dx, tau).
    """
    q0, q1, q2, q3 = x[0], x[1], x[2], x[3]
    w0, w1, w2 = x[4], x[5], x[6]
    d0, d1, d2, d3 = x[7], x[8], x[9], x[10]
    r0, r1, r2, a0, a1, a2 = _reference_rate_s(t, ref)
    td0, td1, td2 = _disturbance_s(t, dist)
    td0 += tau_ext[0]
    td1 += tau_ext[1]
    td2 += tau_ext[2]
    dx = np.zeros(NXH)
    if kind == KIND_OF or kind == KIND_HOF:
        wdD = np.array([r0, r1, r2])
        wddD = np.array([a0, a1, a2])
        tau, zdot, qedot = _of_torque(x, H, J, J_inv, wdD, wddD, _measured_q(x[0:4], n_q))
        tau0, tau1, tau2 = tau[0], tau[1], tau[2]
        dx[16:20] = qedot
        dx[20:23] = zdot
        qeb = _qmul(_qconj(x[16:20]), x[0:4])
        dx[23] = 2.0 * (1.0 - qeb[0])  # J_eq = int e_eq^T e_eq (3.33)
    else:
        m0, m1, m2, m3 = _measured_q_s(q0, q1, q2, q3, n_q[0], n_q[1], n_q[2], n_q[3])
        tau0, tau1, tau2 = _sf_torque(x, kind, pA, pB, c, H, J, m0, m1, m2, m3, w0 + n_w[0], w1 + n_w[1],
                                      w2 + n_w[2], r0, r1, r2, a0, a1, a2, td0 * known, td1 * known, td2 * known)
    _plant_rates_s(dx, q0, q1, q2, q3, w0, w1, w2, d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, tau0, tau1, tau2,
                   td0, td1, td2, J, J_inv)
    tau = np.empty(3)
    tau[0] = tau0
    tau[1] = tau1
    tau[2] = tau2
    return dx, tau


@njit(cache=True, inline="always")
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
    h = x[IX_H]
    if kind == KIND_HOF:
        qm = _measured_q(x[0:4], n_q)
        q_d = x[7:11]
        qt = _qmul(_qconj(q_d), qm)
        lam = H[1]
        crit = qt[0]
        if lam > 0.0:
            wdD, wddD = _reference_rate(t, ref)
            _, _, _, w_hat = _of_law(
                qm, q_d, wdD, wddD, x[16:20], x[20:23], h, H[8], H[9], H[3], H[4], H[5], H[6], H[7], J, J_inv
            )
            e_w = w_hat - _mtv3(_rotation_matrix(qt), wdD)
            crit = qt[0] - lam / (2.0 * H[8]) * _dot3(qt[1:4], _mv3(J, e_w))
        out[0] = h * crit + H[0]
        qeb = _qmul(_qconj(x[16:20]), qm)
        out[1] = qeb[0] - H[2]
        return out
    m0, m1, m2, m3 = _measured_q_s(x[0], x[1], x[2], x[3], n_q[0], n_q[1], n_q[2], n_q[3])
    if kind == KIND_HSL:
        r0, r1, r2, a0, a1, a2 = _reference_rate_s(t, ref)
        e, ex, ey, ez, _, _, _, ew0, ew1, ew2, _, _, _ = _tracking_errors_s(
            m0, m1, m2, m3, x[7], x[8], x[9], x[10], x[4] + n_w[0], x[5] + n_w[1], x[6] + n_w[2],
            r0, r1, r2, a0, a1, a2
        )
        out[0] = jump_distance_s(h, sliding_criterion_s(pA[0], pA[8], J, e, ex, ey, ez, ew0, ew1, ew2), H[0])
        return out
    eta = x[7] * m0 + x[8] * m1 + x[9] * m2 + x[10] * m3  # eta~ of conj(q_d) (x) q_m (2.28)
    if kind == KIND_HPD:
        out[0] = jump_distance_s(h, eta, H[0])
    elif kind == KIND_SUP:
        p = int(x[IX_MODE] + 0.5)
        if p < 3:
            out[0] = H[10 + p] - eta
        if p > 0:
            out[1] = eta - H[13 + p - 1]
    return out


@njit(cache=True)
def hybrid_jump_distances(T, X, K, kind, pA, pB, H, J, J_inv, ref, noise):
    """:func:`hybrid_jump_distance` at the samples (T[i], X[i]) with noise sample K[i] (rows of ``noise``,
    (m, 7); none when m = 0): an (n, 2) array, in one compiled loop."""
    n = T.shape[0]
    out = np.empty((n, 2))
    n_q = np.zeros(4)
    n_w = np.zeros(3)
    for i in range(n):
        if noise.shape[0] > 0:
            n_q = noise[K[i], 0:4]
            n_w = noise[K[i], 4:7]
        d = hybrid_jump_distance(T[i], X[i], kind, pA, pB, H, J, J_inv, ref, n_q, n_w)
        out[i, 0] = d[0]
        out[i, 1] = d[1]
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
        xp[16:20] = _measured_q(x[0:4], n_q)
        return xp, 2
    return xp, 0


@njit(cache=True, inline="always")
def _hyb_held(P, k):
    """The noise sample (n_q, n_w) held over step k (zeros without noise)."""
    noise = P[10]
    if noise.shape[0] == 0:
        return P[11], P[12]
    kk = min(k, noise.shape[0] - 1)
    return noise[kk, 0:4], noise[kk, 4:7]


@njit(cache=True, inline="always")
def _hyb_model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: (dx, tau) of :func:`hybrid_rhs_tau`, noise sample k held."""
    kind, pA, pB, c, H, J, J_inv, ref, dist, known = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9]
    n_q, n_w = _hyb_held(P, k)
    return hybrid_rhs_tau(t, x, kind, pA, pB, c, H, J, J_inv, ref, dist, P[12], known, n_q, n_w)


@njit(cache=True, inline="always")
def _hyb_model_distance(t, x, k, P):
    """``jump_distance`` = ``flow_distance`` (C is the closure of the complement of D): :func:`hybrid_jump_distance`."""
    n_q, n_w = _hyb_held(P, k)
    return hybrid_jump_distance(t, x, P[0], P[1], P[2], P[4], P[5], P[6], P[7], n_q, n_w)


@njit(cache=True, inline="always")
def _hyb_model_jump(t, x, k, P, tol):
    """``jump``: :func:`hybrid_jump` (x+ and the jump kind code)."""
    n_q, n_w = _hyb_held(P, k)
    return hybrid_jump(t, x, P[0], P[1], P[2], P[4], P[5], P[6], P[7], n_q, n_w, tol)


@njit(cache=True, inline="always")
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
