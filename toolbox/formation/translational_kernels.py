"""Compiled kernels of the Chapter 6 translational laws: leader orbit, relative dynamics, (6.19)-(6.31).

Plain arrays in, no validation; the law codes ``LAW_*`` are defined here once.
:mod:`toolbox.formation.translational` validates the gains and cases and packs them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..sim.integrate import rk4_combine, rk4_run

LAW_SLIDING_T = 0
LAW_I2 = 1
LAW_SCALAR_EXP = 2


@njit(cache=True)
def kepler_leader(t, a, e, M0, mu):
    """Kepler leader at t: (r_l, r_dot, nu_dot, nu_ddot) from Kepler's equation (2.6) and (2.15)-(2.16)."""
    n = math.sqrt(mu / a**3)
    M = M0 + n * t
    E = M if e < 0.8 else math.pi
    for _ in range(50):
        f = E - e * math.sin(E) - M
        d = f / (1.0 - e * math.cos(E))
        E -= d
        if abs(d) < 1e-15:
            break
    nu = 2.0 * math.atan2(math.sqrt(1.0 + e) * math.sin(E / 2.0), math.sqrt(1.0 - e) * math.cos(E / 2.0))
    p = a * (1.0 - e * e)
    r = p / (1.0 + e * math.cos(nu))
    nu_dot = math.sqrt(mu * p) / (r * r)
    r_dot = math.sqrt(mu / p) * e * math.sin(nu)
    nu_ddot = -2.0 * nu_dot * r_dot / r
    return r, r_dot, nu_dot, nu_ddot, nu


@njit(cache=True)
def _frame_rates(rx, ry, rz, vx, vy, vz):
    """omega = S(r) v / r^T r (2.67) and omega_dot = -2 (r.v) S(r) v / (r^T r)^2 (2.68, Kepler)."""
    rr = rx * rx + ry * ry + rz * rz
    hx = ry * vz - rz * vy
    hy = rz * vx - rx * vz
    hz = rx * vy - ry * vx
    rv = rx * vx + ry * vy + rz * vz
    f = -2.0 * rv / (rr * rr)
    return hx / rr, hy / rr, hz / rr, f * hx, f * hy, f * hz


@njit(cache=True, inline="always")
def _model_terms_s(m, mu, rl0, rl1, rl2, w0, w1, w2, a0, a1, a2, p0, p1, p2, v0, v1, v2):
    """Scalar form: C_t p_dot + D_t p + n_t of (2.63)-(2.65) with p = (p0, p1, p2), p_dot = (v0, v1, v2); (o0, o1, o2, r_f)."""
    f0 = rl0 + p0
    f1 = rl1 + p1
    f2 = rl2 + p2
    rf = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    rl = math.sqrt(rl0 * rl0 + rl1 * rl1 + rl2 * rl2)
    g = mu / rf**3
    # C pd = 2 m w x pd
    c0 = 2.0 * m * (w1 * v2 - w2 * v1)
    c1 = 2.0 * m * (w2 * v0 - w0 * v2)
    c2 = 2.0 * m * (w0 * v1 - w1 * v0)
    # S(w)^2 p = w x (w x p); S(a) p = a x p
    u0 = w1 * p2 - w2 * p1
    u1 = w2 * p0 - w0 * p2
    u2 = w0 * p1 - w1 * p0
    d0 = m * ((w1 * u2 - w2 * u1) + (a1 * p2 - a2 * p1) + g * p0)
    d1 = m * ((w2 * u0 - w0 * u2) + (a2 * p0 - a0 * p2) + g * p1)
    d2 = m * ((w0 * u1 - w1 * u0) + (a0 * p1 - a1 * p0) + g * p2)
    k = mu * m * (1.0 / rf**3 - 1.0 / rl**3)
    return c0 + d0 + k * rl0, c1 + d1 + k * rl1, c2 + d2 + k * rl2, rf


@njit(cache=True)
def _model_terms(m, mu, rl0, rl1, rl2, w0, w1, w2, a0, a1, a2, p, pd):
    """C_t pd + D_t p + n_t of (2.63)-(2.65); returns (3-vector, r_f).  Array form of :func:`_model_terms_s`."""
    o0, o1, o2, rf = _model_terms_s(m, mu, rl0, rl1, rl2, w0, w1, w2, a0, a1, a2, p[0], p[1], p[2], pd[0], pd[1], pd[2])
    out = np.empty(3)
    out[0], out[1], out[2] = o0, o1, o2
    return out, rf


@njit(cache=True, inline="always")
def _law_force_s(P, m, mu, rl0, rl1, rl2, vl0, vl1, vl2, p0, p1, p2, v0, v1, v2, z0, z1, z2, x0, x1, x2, pd0, pd1, pd2):
    """F_a of (6.19)/(6.23)/(6.31), scalar form (allocation-free): (F0, F1, F2, s0, s1, s2).

    Inputs: measured leader state (rl, vl in F^l), p, p_dot, the I^2 states zeta, xi and p_d.
    """
    code = int(P[0])
    g, k1, k2, ki, kxi = P[1], P[2], P[3], P[4], P[5]
    w0, w1, w2, a0, a1, a2 = _frame_rates(rl0, rl1, rl2, vl0, vl1, vl2)
    e0, e1, e2 = p0 - pd0, p1 - pd1, p2 - pd2  # p~
    s0, s1, s2 = v0 + g * e0, v1 + g * e1, v2 + g * e2  # s = p~_dot + gamma p~
    # p_r_dot = p_d_dot - gamma p~ (p_d constant), p_r_ddot = -gamma p_dot
    # F = m p_r_ddot + C p_r_dot + D p + n: C part from p_r_dot (n vanishes at p = 0), D and n from p
    c0, c1, c2, _ = _model_terms_s(m, mu, rl0, rl1, rl2, w0, w1, w2, a0, a1, a2, 0.0, 0.0, 0.0,
                                   -g * e0, -g * e1, -g * e2)
    d0, d1, d2, _ = _model_terms_s(m, mu, rl0, rl1, rl2, w0, w1, w2, a0, a1, a2, p0, p1, p2, 0.0, 0.0, 0.0)
    F0 = -m * g * v0 + c0 + d0
    F1 = -m * g * v1 + c1 + d1
    F2 = -m * g * v2 + c2 + d2
    # K_p p~ and K_d s (row-major 3x3 in P[6:15], P[15:24])
    kp0 = P[6] * e0 + P[7] * e1 + P[8] * e2
    kp1 = P[9] * e0 + P[10] * e1 + P[11] * e2
    kp2 = P[12] * e0 + P[13] * e1 + P[14] * e2
    kd0 = P[15] * s0 + P[16] * s1 + P[17] * s2
    kd1 = P[18] * s0 + P[19] * s1 + P[20] * s2
    kd2 = P[21] * s0 + P[22] * s1 + P[23] * s2
    if code == LAW_SLIDING_T:
        F0 -= kp0 + kd0
        F1 -= kp1 + kd1
        F2 -= kp2 + kd2
    elif code == LAW_I2:
        F0 -= kp0 * math.exp(k1 * e0 * e0) + kd0 * math.exp(k2 * s0 * s0) + ki * z0 + kxi * x0
        F1 -= kp1 * math.exp(k1 * e1 * e1) + kd1 * math.exp(k2 * s1 * s1) + ki * z1 + kxi * x1
        F2 -= kp2 * math.exp(k1 * e2 * e2) + kd2 * math.exp(k2 * s2 * s2) + ki * z2 + kxi * x2
    else:
        ep = math.exp(k1 * (e0 * e0 + e1 * e1 + e2 * e2))
        es = math.exp(k2 * (s0 * s0 + s1 * s1 + s2 * s2))
        F0 -= ep * kp0 + es * kd0
        F1 -= ep * kp1 + es * kd1
        F2 -= ep * kp2 + es * kd2
    return F0, F1, F2, s0, s1, s2


@njit(cache=True, forceinline=True)
def translational_rhs_into(t, x, P, m, mu, a, e, M0, p_d, dist, fe0, fe1, fe2, noise, dx):
    """Flow of (2.62) in closed loop written into dx (allocation-free); returns F_a (3 scalars).

    ``forceinline`` (LLVM inlines the calls) rather than Numba's ``inline="always"`` (which
    copies the IR, laws included, into each of the five call sites of the batch kernel): the
    batch kernel then compiles in 11 s instead of 26 s, with the same arithmetic and results.

    noise: 12 = [r_l, p, v_l, p_dot] perturbations seen by the law (the plant uses the true state).
    """
    r, r_dot, nu_dot, nu_ddot, nu = kepler_leader(t, a, e, M0, mu)
    vly = r * nu_dot  # leader velocity in F^l coordinates: [r_dot, r nu_dot, 0]
    F0, F1, F2, _, _, _ = _law_force_s(
        P, m, mu, r + noise[0], noise[1], noise[2], r_dot + noise[6], vly + noise[7], noise[8],
        x[0] + noise[3], x[1] + noise[4], x[2] + noise[5], x[3] + noise[9], x[4] + noise[10], x[5] + noise[11],
        x[6], x[7], x[8], x[9], x[10], x[11], p_d[0], p_d[1], p_d[2])
    fd0 = dist[0] + dist[3] * math.sin(dist[6] * t + dist[9]) + fe0
    fd1 = dist[1] + dist[4] * math.sin(dist[7] * t + dist[10]) + fe1
    fd2 = dist[2] + dist[5] * math.sin(dist[8] * t + dist[11]) + fe2
    o0, o1, o2, rf = _model_terms_s(m, mu, r, 0.0, 0.0, 0.0, 0.0, nu_dot, 0.0, 0.0, nu_ddot,
                                    x[0], x[1], x[2], x[3], x[4], x[5])
    dx[0], dx[1], dx[2] = x[3], x[4], x[5]
    dx[3] = (F0 + fd0 - o0) / m
    dx[4] = (F1 + fd1 - o1) / m
    dx[5] = (F2 + fd2 - o2) / m
    # zeta_dot = p~ (6.24), xi_dot = p~_dot (6.25), from the measured p, p_dot
    dx[6] = x[0] + noise[3] - p_d[0]
    dx[7] = x[1] + noise[4] - p_d[1]
    dx[8] = x[2] + noise[5] - p_d[2]
    dx[9], dx[10], dx[11] = x[3] + noise[9], x[4] + noise[10], x[5] + noise[11]
    e0, e1, e2 = x[0] - p_d[0], x[1] - p_d[1], x[2] - p_d[2]
    dx[12] = e0 * e0 + e1 * e1 + e2 * e2
    dx[13] = x[3] * x[3] + x[4] * x[4] + x[5] * x[5]
    dx[14] = F0 * F0 + F1 * F1 + F2 * F2
    return F0, F1, F2


@njit(cache=True)
def translational_rhs_force(t, x, P, m, mu, a, e, M0, p_d, dist, F_ext, noise):
    """Flow of (2.62) in closed loop; returns (dx, F_a).  noise: 12 = [r_l, p, v_l, p_dot] perturbations."""
    dx = np.empty(15)
    F0, F1, F2 = translational_rhs_into(t, x, P, m, mu, a, e, M0, p_d, dist, F_ext[0], F_ext[1], F_ext[2], noise, dx)
    F = np.empty(3)
    F[0], F[1], F[2] = F0, F1, F2
    return dx, F


@njit(cache=True)
def translational_rhs(t, x, P, m, mu, a, e, M0, p_d, dist, F_ext, noise):
    return translational_rhs_force(t, x, P, m, mu, a, e, M0, p_d, dist, F_ext, noise)[0]


@njit(cache=True, inline="always")
def _trans_model_flow(t, x, k, stage, Q):
    """``flow`` of :mod:`toolbox.sim.integrate`: (dx, F_a) of :func:`translational_rhs_force`, noise sample k held."""
    noise = Q[8]
    nz = Q[10]
    if noise.shape[0] > 0:
        nz = noise[min(k, noise.shape[0] - 1)]
    return translational_rhs_force(t, x, Q[0], Q[1], Q[2], Q[3], Q[4], Q[5], Q[6], Q[7], Q[9], nz)


@njit(cache=True)
def translational_rk4(x0, dt, n, rec, P, m, mu, a, e, M0, p_d, dist, noise):
    """Fixed-step RK4 (the shared loop :func:`toolbox.sim.integrate.rk4_run`); records every rec-th step and the last."""
    Q = (P, m, mu, a, e, M0, p_d, dist, noise, np.zeros(3), np.zeros(12))
    T, X, _ = rk4_run(_trans_model_flow, x0, 0.0, dt, n, rec, Q, 3)
    return T, X


@njit(cache=True)
def _rk4_step_into(t, x, h, P, m, mu, a, e, M0, p_d, dist, z12, k1, k2, k3, k4, xt, out, k1_ready):
    """One classical RK4 step of size h from (t, x) into out (k1 = f(t, x) precomputed if k1_ready).

    A call, not inlined into :func:`translational_batch_rk4`: it takes three steps per step
    doubling, and inlined (with its four inlined right-hand sides each) the batch kernel took
    135 s to compile on a fresh clone; the arithmetic is the same (no fastmath), so the results
    are bit-identical."""
    if not k1_ready:
        translational_rhs_into(t, x, P, m, mu, a, e, M0, p_d, dist, 0.0, 0.0, 0.0, z12, k1)
    for i in range(15):
        xt[i] = x[i] + 0.5 * h * k1[i]
    translational_rhs_into(t + 0.5 * h, xt, P, m, mu, a, e, M0, p_d, dist, 0.0, 0.0, 0.0, z12, k2)
    for i in range(15):
        xt[i] = x[i] + 0.5 * h * k2[i]
    translational_rhs_into(t + 0.5 * h, xt, P, m, mu, a, e, M0, p_d, dist, 0.0, 0.0, 0.0, z12, k3)
    for i in range(15):
        xt[i] = x[i] + h * k3[i]
    translational_rhs_into(t + h, xt, P, m, mu, a, e, M0, p_d, dist, 0.0, 0.0, 0.0, z12, k4)
    for i in range(15):
        out[i] = rk4_combine(x[i], k1[i], k2[i], k3[i], k4[i], h)


@njit(cache=True, parallel=True)
def translational_batch_rk4(X0, dt, n, P, m, mu, a, e, M0, p_d, dist, rtol, atol):
    """RK4 with step doubling over many initial states (rows of X0); returns final states (J_pos, J_vel, J_pow in 12:15)
    and the number of accepted steps per run.

    Each step of size h (<= dt) is taken once and as two halves; the halves are accepted when
    max_i |x_half - x_full| / (atol + rtol max(|x_i|, |x_half_i|)) / 15 <= 1 (the RK4 Richardson
    estimate), otherwise h shrinks.  A smooth run keeps h = dt; a run whose exponential gains make
    the loop stiff (large initial |s|) is refined automatically instead of diverging.
    """
    N = X0.shape[0]
    out = np.empty((N, 15))
    steps = np.zeros(N, dtype=np.int64)
    T = n * dt
    hmin = 1e-7 * dt
    for i in prange(N):
        z12 = np.zeros(12)
        x = X0[i].copy()
        k1 = np.empty(15)
        k2 = np.empty(15)
        k3 = np.empty(15)
        k4 = np.empty(15)
        f0 = np.empty(15)
        xt = np.empty(15)
        xb = np.empty(15)
        xh = np.empty(15)
        xs = np.empty(15)
        t = 0.0
        h = dt
        ok = True
        while t < T * (1.0 - 1e-14) and ok:
            if t + h > T:
                h = T - t
            translational_rhs_into(t, x, P, m, mu, a, e, M0, p_d, dist, 0.0, 0.0, 0.0, z12, f0)
            for r in range(15):
                k1[r] = f0[r]
            _rk4_step_into(t, x, h, P, m, mu, a, e, M0, p_d, dist, z12, k1, k2, k3, k4, xt, xb, True)
            for r in range(15):
                k1[r] = f0[r]
            _rk4_step_into(t, x, 0.5 * h, P, m, mu, a, e, M0, p_d, dist, z12, k1, k2, k3, k4, xt, xh, True)
            _rk4_step_into(t + 0.5 * h, xh, 0.5 * h, P, m, mu, a, e, M0, p_d, dist, z12, k1, k2, k3, k4, xt, xs, False)
            err = 0.0
            for r in range(15):
                sc = atol + rtol * max(abs(x[r]), abs(xs[r]))
                d = abs(xs[r] - xb[r]) / sc
                if not d <= err:  # also catches NaN
                    err = d
            err /= 15.0
            if err <= 1.0 or h <= hmin:
                for r in range(15):
                    x[r] = xs[r]
                t += h
                steps[i] += 1
                if not np.all(np.isfinite(x)):
                    ok = False
                grow = 2.0 if err < 1e-4 else min(2.0, 0.9 * err ** -0.2)
                h = min(dt, h * grow)
            else:
                h = h * max(0.1, 0.9 * err ** -0.25) if err == err and err < 1e300 else 0.1 * h
        for r in range(15):
            out[i, r] = x[r]
    return out, steps
