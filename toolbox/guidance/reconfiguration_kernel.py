"""Compiled closed loop of the Chapter 8 reconfiguration: relative dynamics, (8.7) and the NSB tasks.

The kernel integrates every follower of a :class:`toolbox.guidance.reconfiguration.ReconfigurationCase`
with the shared RK4 combination of :mod:`toolbox.sim.integrate`; it takes plain arrays only.
:func:`toolbox.guidance.reconfiguration.simulate_reconfiguration` packs a case for it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..sim.integrate import rk4_combine

__all__ = ["reconfiguration_kernel"]


@numba.njit(cache=True, inline="always")
def _norm3(x, y, z):
    """|(x, y, z)|, summed in index order as NumPy sums a 3-vector."""
    return math.sqrt(x ** 2 + y ** 2 + z ** 2)


@numba.njit(cache=True, inline="always")
def _clip(f, fmax):
    """f limited to [-fmax, fmax], and whether it was limited (a NaN passes unchanged)."""
    if f > fmax:
        return fmax, True
    if f < -fmax:
        return -fmax, True
    return f, False


@numba.njit(cache=True, inline="always")
def _model_terms(x, y, z, omega_z, omega_dot_z, r_l, m, mu):
    """D_t rho + n_t of (2.64)-(2.65) at rho = (x, y, z) for omega = [0, 0, w] (Keplerian leader)."""
    rfx = r_l + x
    rf3 = (rfx * rfx + y * y + z * z) ** 1.5
    g = mu / rf3
    w2 = omega_z * omega_z
    # S(w)^2 = [[-w2,0,0],[0,-w2,0],[0,0,0]], S(wd) = [[0,-wd,0],[wd,0,0],[0,0,0]]
    return (m * ((-w2 + g) * x - omega_dot_z * y) + mu * m * (1.0 / rf3 - 1.0 / r_l**3) * r_l,
            m * (omega_dot_z * x + (-w2 + g) * y),
            m * g * z)


@numba.njit(cache=True, inline="always")
def _relative_accel(x, y, z, vx, vy, vz, f0, f1, f2, omega_z, omega_dot_z, r_l, m, mu):
    """(2.62) solved for rho_ddot with C_t = 2 m S(w) and total force f, at rho = (x, y, z), rho_dot = (vx, vy, vz)."""
    t0, t1, t2 = _model_terms(x, y, z, omega_z, omega_dot_z, r_l, m, mu)
    # C rho_dot = 2 m [-w ydot, w xdot, 0]
    return ((f0 - 2.0 * m * (-omega_z * vy) - t0) / m,
            (f1 - 2.0 * m * (omega_z * vx) - t1) / m,
            (f2 - t2) / m)


@numba.njit(cache=True, inline="always")
def _control(x, y, z, vx, vy, vz, p0, p1, p2, d0, d1, d2, m, omega_z, omega_dot_z, r_l, mu, fd0, fd1, fd2, Kp, Kd,
             gam, sat_mode, fmax, known):
    """Sliding law (8.7) with pddot_d = 0, then the saturation, at the measured rho_m = (x, y, z), rho_dot_m =
    (vx, vy, vz), p_d = (p0, p1, p2) and pdot_d = (d0, d1, d2): (f0, f1, f2, saturated)."""
    t0, t1, t2 = _model_terms(x, y, z, omega_z, omega_dot_z, r_l, m, mu)
    e0, e1, e2 = x - p0, y - p1, z - p2
    r0, r1, r2 = d0 - gam * e0, d1 - gam * e1, d2 - gam * e2  # rho_dot_r (6.20)
    s0, s1, s2 = vx - r0, vy - r1, vz - r2  # (8.6)
    a0, a1, a2 = -gam * (vx - d0), -gam * (vy - d1), -gam * (vz - d2)  # rho_ddot_r with pddot_d = 0
    Cr0 = 2.0 * m * (-omega_z * r1)
    Cr1 = 2.0 * m * (omega_z * r0)
    f0 = m * a0 + Cr0 + t0 - Kp * e0 - Kd * s0
    f1 = m * a1 + Cr1 + t1 - Kp * e1 - Kd * s1
    f2 = m * a2 + t2 - Kp * e2 - Kd * s2
    if known:
        f0 -= fd0
        f1 -= fd1
        f2 -= fd2
    hit = False
    if sat_mode == 1:
        nf = math.sqrt(f0 ** 2 + f1 ** 2 + f2 ** 2)
        if nf > fmax:
            c = fmax / nf
            f0, f1, f2 = f0 * c, f1 * c, f2 * c
            hit = True
    elif sat_mode == 2:
        f0, h0 = _clip(f0, fmax)
        f1, h1 = _clip(f1, fmax)
        f2, h2 = _clip(f2, fmax)
        hit = h0 or h1 or h2
    return f0, f1, f2, hit


@numba.njit(cache=True)
def reconfiguration_kernel(rho0, rhod0, rho_des, mass, t_fail, obs, rl, nud, nudd, adist, noise,
            Kp, Kd, gam, Lr, lam_o, delta, k_o, d, fmax, dt, mu,
            mode, rigid, sat_mode, sw_t, sw_order, known, aw,
            R, RD, PD, PDD, F, JP, OB, LAM, SIG, EP, EV, DMIN):
    """Integrate every follower of the Chapter 8 reconfiguration by RK4, writing into the output arrays.

    Relative dynamics of the followers, the tracking force (8.7) and the NSB avoidance tasks, as
    packed by :func:`toolbox.guidance.reconfiguration.simulate_reconfiguration`, which documents
    each argument; the trajectories, forces, functionals and distances are written in place into
    ``R``, ``RD``, ``PD``, ``PDD``, ``F``, ``JP``, ``OB``, ``LAM``, ``SIG``, ``EP``, ``EV`` and ``DMIN``.
    """
    n = rho0.shape[0]
    nobs = obs.shape[0]
    N = R.shape[0] - 1
    nb = 1 + n + nobs
    P = rho0.copy()
    V = rhod0.copy()
    pd = rho0.copy()
    pdd = np.zeros((n, 3))
    Jp = np.zeros(n)
    Pm = np.empty((n, 3))
    Vm = np.empty((n, 3))
    vf = np.empty((n, 3))
    vo = np.zeros((n, 3))
    rh = np.zeros((n, 3))
    act = np.zeros(n, dtype=np.bool_)
    satf = np.zeros(n, dtype=np.bool_)
    ctrl = np.zeros(n, dtype=np.bool_)
    bodies = np.zeros((nb, 3))
    for k in range(nobs):
        bodies[1 + n + k] = obs[k]
    kP = np.empty((4, n, 3))
    kV = np.empty((4, n, 3))
    kJ = np.empty((4, n))
    Ps = np.empty((n, 3))
    Vs = np.empty((n, 3))
    for step in range(N + 1):
        t = step * dt
        # ---- measurements and health
        for i in range(n):
            ctrl[i] = t < t_fail[i]
            for c in range(3):
                Pm[i, c] = P[i, c] + noise[step, i, c]
                Vm[i, c] = V[i, c] + noise[step, i, 3 + c]
        order = 0
        for q in range(sw_t.shape[0]):
            if t >= sw_t[q]:
                order = sw_order[q]
        # ---- rigid formation task (8.28)-(8.30)
        ncl = 0
        for i in range(n):
            if ctrl[i]:
                ncl += 1
        if rigid == 1 and ncl > 0:
            for c in range(3):
                mdes = 0.0
                mpos = 0.0
                for i in range(n):
                    if ctrl[i]:
                        mdes += rho_des[i, c]
                        mpos += Pm[i, c]
                mdes /= ncl
                mpos /= ncl
                mean_st = 0.0
                for i in range(n):
                    if ctrl[i]:
                        vf[i, c] = (rho_des[i, c] - mdes) - (Pm[i, c] - mpos)
                        mean_st += vf[i, c]
                mean_st /= ncl
                for i in range(n):
                    if ctrl[i]:
                        vf[i, c] = Lr * (vf[i, c] - mean_st)  # J_b^+ Lambda sigma_tilde, J_b^+ = J_b
        for i in range(n):
            if not ctrl[i]:
                vf[i] = 0.0
            elif rigid != 1:
                for c in range(3):
                    vf[i, c] = Lr * (rho_des[i, c] - Pm[i, c])
        # ---- collision avoidance (8.16)-(8.27)
        for i in range(n):
            act[i] = False
            vo[i] = 0.0
            OB[step, i] = -1
            LAM[step, i] = 0.0
            SIG[step, i] = 0.0
            ep = _norm3(Pm[i, 0] - pd[i, 0], Pm[i, 1] - pd[i, 1], Pm[i, 2] - pd[i, 2])
            ev = _norm3(Vm[i, 0] - pdd[i, 0], Vm[i, 1] - pdd[i, 1], Vm[i, 2] - pdd[i, 2])
            EP[step, i] = ep
            EV[step, i] = ev
            if not ctrl[i]:
                continue
            best = -1
            best_key = 1e300
            best_rad = d
            for b in range(nb):
                if b == i + 1:
                    continue
                if b == 0:
                    ox, oy, oz = 0.0, 0.0, 0.0
                    ovx, ovy, ovz = 0.0, 0.0, 0.0
                elif b <= n:
                    ox, oy, oz = Pm[b - 1, 0], Pm[b - 1, 1], Pm[b - 1, 2]
                    ovx, ovy, ovz = Vm[b - 1, 0], Vm[b - 1, 1], Vm[b - 1, 2]
                else:
                    ox, oy, oz = obs[b - 1 - n, 0], obs[b - 1 - n, 1], obs[b - 1 - n, 2]
                    ovx, ovy, ovz = 0.0, 0.0, 0.0
                rx, ry, rz = Pm[i, 0] - ox, Pm[i, 1] - oy, Pm[i, 2] - oz
                dist = math.sqrt(rx * rx + ry * ry + rz * rz)
                if mode == 2:
                    rdot = rx * (Vm[i, 0] - ovx) + ry * (Vm[i, 1] - ovy) + rz * (Vm[i, 2] - ovz)
                    rad = max(d - k_o * rdot, d)  # (8.25)
                    if dist < rad and dist / rad < best_key:  # (8.27)
                        best, best_key, best_rad = b, dist / rad, rad
                else:
                    if dist < d and dist < best_key:  # nearest obstacle inside the sphere
                        best, best_key, best_rad = b, dist, d
            if best < 0:
                continue
            if best == 0:
                ox, oy, oz = 0.0, 0.0, 0.0
            elif best <= n:
                ox, oy, oz = Pm[best - 1, 0], Pm[best - 1, 1], Pm[best - 1, 2]
            else:
                ox, oy, oz = obs[best - 1 - n, 0], obs[best - 1 - n, 1], obs[best - 1 - n, 2]
            rx, ry, rz = Pm[i, 0] - ox, Pm[i, 1] - oy, Pm[i, 2] - oz
            dist = math.sqrt(rx * rx + ry * ry + rz * rz)
            if dist <= 0.0:
                continue
            rh[i, 0], rh[i, 1], rh[i, 2] = rx / dist, ry / dist, rz / dist  # (8.16)
            sig = best_rad - dist
            lam = lam_o
            if mode == 1:  # (8.60) + delta
                # velocity error relative to the projected lower-priority velocity, the
                # rho_tilde_dot of (8.58) whose avoidance part J^+ lambda sigma is written out
                dp = rh[i, 0] * vf[i, 0] + rh[i, 1] * vf[i, 1] + rh[i, 2] * vf[i, 2]
                ev = 0.0
                for c in range(3):
                    ev += (Vm[i, c] - (vf[i, c] - dp * rh[i, c])) ** 2
                ev = math.sqrt(ev)
                EV[step, i] = ev
                a = Kd * sig * sig
                bb = 2.0 * Kd * sig * (ep + ev)
                cc = Kd * ev * ev + 2.0 * Kd * ep * ev + gam * (Kp + gam * Kd) * ep * ep
                lam = (bb + math.sqrt(bb * bb + 4.0 * a * cc)) / (2.0 * a) + delta
            act[i] = True
            for c in range(3):
                vo[i, c] = lam * sig * rh[i, c]
            OB[step, i] = best
            LAM[step, i] = lam
            SIG[step, i] = sig
        # ---- null-space merge (8.14)
        if order == 0:  # avoidance first: pdot = v_o + (I - r r^T) v_f
            for i in range(n):
                if act[i]:
                    dp = rh[i, 0] * vf[i, 0] + rh[i, 1] * vf[i, 1] + rh[i, 2] * vf[i, 2]
                    for c in range(3):
                        pdd[i, c] = vo[i, c] + vf[i, c] - dp * rh[i, c]
                else:
                    pdd[i] = vf[i]
        else:  # formation first
            for c in range(3):
                mvo = 0.0
                if rigid == 1 and ncl > 0:  # N_b = (1/n) 1 1^T (x) I: the common mode of v_o
                    for i in range(n):
                        if ctrl[i]:
                            mvo += vo[i, c]
                    mvo /= ncl
                for i in range(n):
                    # leader task: N_r = 0 removes v_o entirely
                    pdd[i, c] = vf[i, c] + mvo if ctrl[i] else 0.0
        for i in range(n):
            if not ctrl[i]:
                pdd[i] = 0.0
                pd[i] = P[i]
            elif step > 0:
                if aw and satf[i]:  # anti-windup: the reference moves with the vehicle
                    for c in range(3):
                        pd[i, c] += dt * Vm[i, c]
                else:
                    for c in range(3):
                        pd[i, c] += dt * pdd[i, c]  # (8.12)
        # ---- log
        for i in range(n):
            R[step, i] = P[i]
            RD[step, i] = V[i]
            PD[step, i] = pd[i]
            PDD[step, i] = pdd[i]
            JP[step, i] = Jp[i]
            bodies[1 + i] = P[i]
        dmin = 1e300
        for a_ in range(nb):
            for b_ in range(a_ + 1, nb):
                dd = _norm3(bodies[a_, 0] - bodies[b_, 0], bodies[a_, 1] - bodies[b_, 1], bodies[a_, 2] - bodies[b_, 2])
                if dd < dmin:
                    dmin = dd
        DMIN[step] = dmin
        # force at t_k (for the log)
        g0 = 2 * step
        for i in range(n):
            if ctrl[i]:
                F[step, i, 0], F[step, i, 1], F[step, i, 2], satf[i] = _control(
                    Pm[i, 0], Pm[i, 1], Pm[i, 2], Vm[i, 0], Vm[i, 1], Vm[i, 2], pd[i, 0], pd[i, 1], pd[i, 2],
                    pdd[i, 0], pdd[i, 1], pdd[i, 2], mass[i], nud[g0], nudd[g0], rl[g0], mu, mass[i] * adist[g0, 0],
                    mass[i] * adist[g0, 1], mass[i] * adist[g0, 2], Kp, Kd, gam, sat_mode, fmax, known)
            else:
                F[step, i] = 0.0
        if step == N:
            break
        # ---- RK4 over [t, t + dt]; guidance held (ZOH), p_d first-order hold
        for st in range(4):
            if st == 0:
                tau = 0.0
                gi = 2 * step
            elif st == 3:
                tau = dt
                gi = 2 * step + 2
            else:
                tau = 0.5 * dt
                gi = 2 * step + 1
            for i in range(n):
                for c in range(3):
                    if st == 0:
                        Ps[i, c] = P[i, c]
                        Vs[i, c] = V[i, c]
                    else:
                        h = 0.5 * dt if st < 3 else dt
                        Ps[i, c] = P[i, c] + h * kP[st - 1, i, c]
                        Vs[i, c] = V[i, c] + h * kV[st - 1, i, c]
            for i in range(n):
                fd0, fd1, fd2 = mass[i] * adist[gi, 0], mass[i] * adist[gi, 1], mass[i] * adist[gi, 2]
                if ctrl[i]:
                    nz = noise[step, i]
                    f0, f1, f2, _ = _control(
                        Ps[i, 0] + nz[0], Ps[i, 1] + nz[1], Ps[i, 2] + nz[2], Vs[i, 0] + nz[3], Vs[i, 1] + nz[4],
                        Vs[i, 2] + nz[5], pd[i, 0] + tau * pdd[i, 0], pd[i, 1] + tau * pdd[i, 1],
                        pd[i, 2] + tau * pdd[i, 2], pdd[i, 0], pdd[i, 1], pdd[i, 2], mass[i], nud[gi], nudd[gi],
                        rl[gi], mu, fd0, fd1, fd2, Kp, Kd, gam, sat_mode, fmax, known)
                else:
                    f0, f1, f2 = 0.0, 0.0, 0.0
                kJ[st, i] = f0 * f0 + f1 * f1 + f2 * f2
                kV[st, i, 0], kV[st, i, 1], kV[st, i, 2] = _relative_accel(
                    Ps[i, 0], Ps[i, 1], Ps[i, 2], Vs[i, 0], Vs[i, 1], Vs[i, 2], f0 + fd0, f1 + fd1, f2 + fd2,
                    nud[gi], nudd[gi], rl[gi], mass[i], mu)
                for c in range(3):
                    kP[st, i, c] = Vs[i, c]
        for i in range(n):
            for c in range(3):
                P[i, c] = rk4_combine(P[i, c], kP[0, i, c], kP[1, i, c], kP[2, i, c], kP[3, i, c], dt)
                V[i, c] = rk4_combine(V[i, c], kV[0, i, c], kV[1, i, c], kV[2, i, c], kV[3, i, c], dt)
            Jp[i] = rk4_combine(Jp[i], kJ[0, i], kJ[1, i], kJ[2, i], kJ[3, i], dt)
