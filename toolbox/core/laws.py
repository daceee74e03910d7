r"""Compiled kernels of the Chapter 3 laws: the single source of truth for their equations.

Everything here takes plain floats and arrays (no validation) so that the
single-run simulator, the fixed-step integrators and the batched campaign
kernels all evaluate the very same code.

Packed law parameters ``p`` (float64 array, ``P_SIZE`` entries):

====  =========================================================
idx   meaning
====  =========================================================
0     kp (PD family) or kq (sliding)
1     kd (PD family) or kw (sliding)
2,3   alpha: k, a        (Table 3.1, increasing; proportional gain)
4,5   beta:  k, a        (Table 3.1, increasing; derivative gain)
6,7   nu:    k, a        (Table 3.1, decreasing; derivative gain)
8     gamma (sliding surface)
9     per-axis actuator saturation |tau_i| <= p[9] (inf: none)
====  =========================================================

Function codes ``c = [alpha_code, beta_code, nu_code]`` (int64), see
:mod:`toolbox.control.gains`.  Law family ``law``: 0 = PD+ family
((3.14), (3.15), (3.18)-(3.21)), 1 = sliding surface ((3.16), (3.17)).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


P_SIZE = 10
LAW_PD = 0
LAW_SLIDING = 1


@njit(cache=True, inline="always")
def alpha(code, k, a, r):
    """Increasing gain alpha(r) of Table 3.1 (alpha(0) = 1)."""
    if code == 0:
        return math.exp(k * r)
    if code == 1:
        return a ** (k * r)
    if code == 2:
        return math.cosh(k * r)
    if code == 3:
        return 1.0 + math.sinh(k * r)
    if code == 4:
        return math.log(math.e + k * r)
    return 1.0


@njit(cache=True, inline="always")
def xi(code, k, a, r):
    """Primitive xi(r) = int_0^r alpha(s) ds of Table 3.1 (xi(0) = 0)."""
    if code == 0:
        return math.expm1(k * r) / k
    if code == 1:
        la = math.log(a)
        return math.expm1(k * r * la) / (k * la)
    if code == 2:
        return math.sinh(k * r) / k
    if code == 3:
        return (math.cosh(k * r) - 1.0) / k + r
    if code == 4:
        u = math.e + k * r
        return (u * math.log(u) - u) / k
    return r


@njit(cache=True, inline="always")
def nu(code, k, a, r):
    """Decreasing gain nu(r) of Table 3.1 (nu(0) = 1)."""
    if code == 0:
        return math.exp(-k * r)
    if code == 1:
        return a ** (-k * r)
    if code == 2:
        return math.cos(0.5 * math.pi * math.tanh(k * r))
    if code == 3:
        return 1.0 - math.tanh(k * r)
    if code == 4:
        return 1.0 - (2.0 / math.pi) * math.atan(k * r)
    return 1.0


@njit(cache=True, inline="always")
def tracking_errors_s(q0, q1, q2, q3, d0, d1, d2, d3, w0, w1, w2, r0, r1, r2, a0, a1, a2):
    """Scalar form of the error quaternion (3.2) and body-frame reference rates.

    q~ = conj(q_d) (x) q;  omega_d^B = R(q~)^T omega_d^D;  e_w = omega - omega_d^B;
    d/dt omega_d^B = R(q~)^T omegadot_d^D - S(e_w) omega_d^B   (cf. (3.23)-(3.24)).
    Inputs: q (q0..q3), q_d (d0..d3), omega (w0..w2), omega_d^D (r0..r2) and its
    derivative (a0..a2).  Returns (eta~, eps~ (3), omega_d^B (3), e_w (3), d/dt omega_d^B (3)).
    """
    # q~ = conj(q_d) (x) q, (2.28)
    e = d0 * q0 + d1 * q1 + d2 * q2 + d3 * q3
    x = d0 * q1 - q0 * d1 - (d2 * q3 - d3 * q2)
    y = d0 * q2 - q0 * d2 - (d3 * q1 - d1 * q3)
    z = d0 * q3 - q0 * d3 - (d1 * q2 - d2 * q1)
    # R(q~)^T v = v - 2 e S(eps) v + 2 S(eps)^2 v  (transpose of (2.27))
    cx = y * r2 - z * r1
    cy = z * r0 - x * r2
    cz = x * r1 - y * r0
    ccx = y * cz - z * cy
    ccy = z * cx - x * cz
    ccz = x * cy - y * cx
    wd0 = r0 - 2.0 * e * cx + 2.0 * ccx
    wd1 = r1 - 2.0 * e * cy + 2.0 * ccy
    wd2 = r2 - 2.0 * e * cz + 2.0 * ccz
    cx = y * a2 - z * a1
    cy = z * a0 - x * a2
    cz = x * a1 - y * a0
    ccx = y * cz - z * cy
    ccy = z * cx - x * cz
    ccz = x * cy - y * cx
    ew0 = w0 - wd0
    ew1 = w1 - wd1
    ew2 = w2 - wd2
    # R^T a - e_w x omega_d
    wdd0 = a0 - 2.0 * e * cx + 2.0 * ccx - (ew1 * wd2 - ew2 * wd1)
    wdd1 = a1 - 2.0 * e * cy + 2.0 * ccy - (ew2 * wd0 - ew0 * wd2)
    wdd2 = a2 - 2.0 * e * cz + 2.0 * ccz - (ew0 * wd1 - ew1 * wd0)
    return e, x, y, z, wd0, wd1, wd2, ew0, ew1, ew2, wdd0, wdd1, wdd2


@njit(cache=True, inline="always")
def law_torque_s(law, p, c, s, J, q0, q1, q2, q3, w0, w1, w2, d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, k0, k1, k2):
    r"""Actuator torque of the Chapter 3 laws from the (measured) state, scalar form.

    PD family, (3.19)/(3.21) (with (3.14)/(3.15) for constant and (3.18)/(3.20)
    for exponential functions):

    .. math:: \tau = J\dot\omega_d - S(J\omega)\omega_d - \tau_d
              - k_p \alpha(|e_q|^2) T_e^T e_q - k_d \beta(|e_w|^2)\nu(|e_q|^2) e_w

    Sliding surface (3.16)/(3.17), :math:`\omega_r = \omega_d - \gamma T_e^T e_q`,
    :math:`s = e_w + \gamma T_e^T e_q`, and
    :math:`\dot\omega_r = \dot\omega_d \mp \frac{\gamma}{4}[\tilde\eta I + S(\tilde\epsilon)] e_w`
    (3.16c), i.e. minus gamma times d/dt(T_e^T e_q):

    .. math:: \tau = J\dot\omega_r - S(J\omega)\omega_r - k_q T_e^T e_q - k_w s - \tau_d

    ``s`` is the chosen equilibrium (+1 or -1), so that ``T_e^T e_q = s eps~/2``
    and ``|e_q|^2 = 2 (1 - s eta~)`` (3.5)-(3.6).  ``k0..k2`` is the disturbance
    the law cancels (zero for the unknown-disturbance variants).  Per-axis
    saturation at ``p[9]``.
    """
    e, x, y, z, wd0, wd1, wd2, ew0, ew1, ew2, wdd0, wdd1, wdd2 = tracking_errors_s(
        q0, q1, q2, q3, d0, d1, d2, d3, w0, w1, w2, r0, r1, r2, a0, a1, a2
    )
    # T_e^T e_q = hs eps~ with hs = s/2 (3.6); a gain k enters as (k hs) eps~, which equals
    # k (hs eps~) exactly (hs = +-1/2), with one multiply fewer per component
    hs = 0.5 * s
    jw0 = J[0, 0] * w0 + J[0, 1] * w1 + J[0, 2] * w2
    jw1 = J[1, 0] * w0 + J[1, 1] * w1 + J[1, 2] * w2
    jw2 = J[2, 0] * w0 + J[2, 1] * w1 + J[2, 2] * w2
    if law == LAW_SLIDING:
        kq = p[0]
        kw = p[1]
        g = p[8]
        # omega_r, s, and d/dt omega_r
        gs = g * hs
        v0 = wd0 - gs * x
        v1 = wd1 - gs * y
        v2 = wd2 - gs * z
        s0 = ew0 + gs * x
        s1 = ew1 + gs * y
        s2 = ew2 + gs * z
        h = 0.25 * s * g
        u0 = wdd0 - h * (e * ew0 + (y * ew2 - z * ew1))
        u1 = wdd1 - h * (e * ew1 + (z * ew0 - x * ew2))
        u2 = wdd2 - h * (e * ew2 + (x * ew1 - y * ew0))
        kqs = kq * hs
        f0 = -(kqs * x) - kw * s0
        f1 = -(kqs * y) - kw * s1
        f2 = -(kqs * z) - kw * s2
    else:
        r_q = 2.0 * (1.0 - s * e)
        r_w = ew0 * ew0 + ew1 * ew1 + ew2 * ew2
        gp = p[0] * alpha(c[0], p[2], p[3], r_q)
        gd = p[1] * alpha(c[1], p[4], p[5], r_w) * nu(c[2], p[6], p[7], r_q)
        v0 = wd0
        v1 = wd1
        v2 = wd2
        u0 = wdd0
        u1 = wdd1
        u2 = wdd2
        gps = gp * hs
        f0 = -(gps * x) - gd * ew0
        f1 = -(gps * y) - gd * ew1
        f2 = -(gps * z) - gd * ew2
    # J u - S(J omega) v + f - tau_known
    tau0 = J[0, 0] * u0 + J[0, 1] * u1 + J[0, 2] * u2 - (jw1 * v2 - jw2 * v1) + f0 - k0
    tau1 = J[1, 0] * u0 + J[1, 1] * u1 + J[1, 2] * u2 - (jw2 * v0 - jw0 * v2) + f1 - k1
    tau2 = J[2, 0] * u0 + J[2, 1] * u1 + J[2, 2] * u2 - (jw0 * v1 - jw1 * v0) + f2 - k2
    lim = p[9]
    tau0 = min(max(tau0, -lim), lim)
    tau1 = min(max(tau1, -lim), lim)
    tau2 = min(max(tau2, -lim), lim)
    return tau0, tau1, tau2


@njit(cache=True)
def tracking_errors(q, w, q_d, w_d_D, wdot_d_D):
    """Array form of :func:`tracking_errors_s`: (q~, omega_d^B, e_w, d/dt omega_d^B)."""
    r = tracking_errors_s(
        q[0], q[1], q[2], q[3], q_d[0], q_d[1], q_d[2], q_d[3], w[0], w[1], w[2],
        w_d_D[0], w_d_D[1], w_d_D[2], wdot_d_D[0], wdot_d_D[1], wdot_d_D[2],
    )
    q_err = np.array([r[0], r[1], r[2], r[3]])
    return q_err, np.array([r[4], r[5], r[6]]), np.array([r[7], r[8], r[9]]), np.array([r[10], r[11], r[12]])


@njit(cache=True)
def law_torque(law, p, c, s, J, q, w, q_d, w_d_D, wdot_d_D, tau_known):
    """Array form of :func:`law_torque_s` (same equations, same code path)."""
    t = law_torque_s(
        law, p, c, s, J, q[0], q[1], q[2], q[3], w[0], w[1], w[2], q_d[0], q_d[1], q_d[2], q_d[3],
        w_d_D[0], w_d_D[1], w_d_D[2], wdot_d_D[0], wdot_d_D[1], wdot_d_D[2],
        tau_known[0], tau_known[1], tau_known[2],
    )
    return np.array([t[0], t[1], t[2]])


@njit(cache=True)
def lyapunov(law, p, c, s, J, q, w, q_d, w_d_D, wdot_d_D):
    """The proofs' Lyapunov function and its closed-loop derivative (disturbance-free).

    PD family: V = 1/2 e_w^T J e_w + kp/2 xi(|e_q|^2)  ((B.10) for xi(r) = r),
    dV/dt = -kd beta nu |e_w|^2  ((B.12)).
    Sliding: V = 1/2 s^T J s + kq/2 e_q^T e_q  (B.31),
    dV/dt = -kw |s|^2 - gamma kq |T_e^T e_q|^2  (B.35).
    Returns (V, dV/dt).
    """
    q_err, w_d, e_w, wdot_d = tracking_errors(q, w, q_d, w_d_D, wdot_d_D)
    eta = q_err[0]
    Tq = 0.5 * s * q_err[1:4]
    r_q = 2.0 * (1.0 - s * eta)
    if law == LAW_SLIDING:
        kq, kw, gamma = p[0], p[1], p[8]
        sv = e_w + gamma * Tq
        V = 0.5 * sv @ (J @ sv) + 0.5 * kq * r_q
        Vdot = -kw * (sv @ sv) - gamma * kq * (Tq @ Tq)
    else:
        r_w = e_w @ e_w
        V = 0.5 * e_w @ (J @ e_w) + 0.5 * p[0] * xi(c[0], p[2], p[3], r_q)
        Vdot = -p[1] * alpha(c[1], p[4], p[5], r_w) * nu(c[2], p[6], p[7], r_q) * r_w
    return V, Vdot


# ---------------------------------------------------------------------------
# references and disturbances given by parameters (usable inside compiled loops)
# ---------------------------------------------------------------------------
# Reference rate, in the desired frame:  omega_d^D(t)_i = A_i sin(f_i t + phi_i)
# ref = [A0, A1, A2, f0, f1, f2, phi0, phi1, phi2]; all zero -> regulation.
REF_SIZE = 9
# Disturbance torque, body frame: tau_d(t)_i = c_i + B_i sin(g_i t + psi_i)
# dist = [c0..2, B0..2, g0..2, psi0..2]
DIST_SIZE = 12


@njit(cache=True)
def reference_rate(t, ref):
    """Array form of :func:`reference_rate_s`: (omega_d^D, d/dt omega_d^D)."""
    r = reference_rate_s(t, ref)
    return np.array([r[0], r[1], r[2]]), np.array([r[3], r[4], r[5]])


@njit(cache=True)
def disturbance(t, dist):
    """Array form of :func:`disturbance_s`."""
    d = disturbance_s(t, dist)
    return np.array([d[0], d[1], d[2]])


# ---------------------------------------------------------------------------
# scalar forms of the reference and disturbance: the single source of their
# equations (single-run engine, batched kernels, and the array forms above).
# ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def reference_rate_s(t, ref):
    """Scalar form of :func:`reference_rate`: (omega_d^D (3), d/dt omega_d^D (3))."""
    g0 = ref[3] * t + ref[6]
    g1 = ref[4] * t + ref[7]
    g2 = ref[5] * t + ref[8]
    return (
        ref[0] * math.sin(g0),
        ref[1] * math.sin(g1),
        ref[2] * math.sin(g2),
        ref[0] * ref[3] * math.cos(g0),
        ref[1] * ref[4] * math.cos(g1),
        ref[2] * ref[5] * math.cos(g2),
    )


@njit(cache=True, inline="always")
def disturbance_s(t, dist):
    """Scalar form of :func:`disturbance`: tau_d(t) (3)."""
    return (
        dist[0] + dist[3] * math.sin(dist[6] * t + dist[9]),
        dist[1] + dist[4] * math.sin(dist[7] * t + dist[10]),
        dist[2] + dist[5] * math.sin(dist[8] * t + dist[11]),
    )
