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


@numba.njit(cache=True)
def _model_terms(rho, omega_z, omega_dot_z, r_l, m, mu, out_D_rho_n):
    """D_t rho + n_t of (2.64)-(2.65) for omega = [0, 0, w] (Keplerian leader), into out."""
    x, y, z = rho[0], rho[1], rho[2]
    rfx = r_l + x
    rf3 = (rfx * rfx + y * y + z * z) ** 1.5
    g = mu / rf3
    w2 = omega_z * omega_z
    # S(w)^2 = [[-w2,0,0],[0,-w2,0],[0,0,0]], S(wd) = [[0,-wd,0],[wd,0,0],[0,0,0]]
    out_D_rho_n[0] = m * ((-w2 + g) * x - omega_dot_z * y) + mu * m * (1.0 / rf3 - 1.0 / r_l**3) * r_l
    out_D_rho_n[1] = m * (omega_dot_z * x + (-w2 + g) * y)
    out_D_rho_n[2] = m * g * z


@numba.njit(cache=True)
def _relative_accel(rho, rho_dot, f, omega_z, omega_dot_z, r_l, m, mu, out):
    """(2.62) solved for rho_ddot with C_t = 2 m S(w) and total force f."""
    tmp = np.empty(3)
    _model_terms(rho, omega_z, omega_dot_z, r_l, m, mu, tmp)
    # C rho_dot = 2 m [-w ydot, w xdot, 0]
    out[0] = (f[0] - 2.0 * m * (-omega_z * rho_dot[1]) - tmp[0]) / m
    out[1] = (f[1] - 2.0 * m * (omega_z * rho_dot[0]) - tmp[1]) / m
    out[2] = (f[2] - tmp[2]) / m


@numba.njit(cache=True)
def _control(rho_m, rhod_m, pd, pdd, m, omega_z, omega_dot_z, r_l, mu, fd, Kp, Kd, gam, sat_mode, fmax, known, out):
    """Sliding law (8.7) with pddot_d = 0; saturation; into out."""
    tmp = np.empty(3)
    _model_terms(rho_m, omega_z, omega_dot_z, r_l, m, mu, tmp)
    et = rho_m - pd
    rr = pdd - gam * et  # rho_dot_r (6.20)
    s = rhod_m - rr  # (8.6)
    rdd_r = -gam * (rhod_m - pdd)  # rho_ddot_r with pddot_d = 0
    Cr0 = 2.0 * m * (-omega_z * rr[1])
    Cr1 = 2.0 * m * (omega_z * rr[0])
    out[0] = m * rdd_r[0] + Cr0 + tmp[0] - Kp * et[0] - Kd * s[0]
    out[1] = m * rdd_r[1] + Cr1 + tmp[1] - Kp * et[1] - Kd * s[1]
    out[2] = m * rdd_r[2] + tmp[2] - Kp * et[2] - Kd * s[2]
    if known:
        out[0] -= fd[0]
        out[1] -= fd[1]
        out[2] -= fd[2]
    hit = False
    if sat_mode == 1:
        nf = math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2)
        if nf > fmax:
            out *= fmax / nf
            hit = True
    elif sat_mode == 2:
        for k in range(3):
            if out[k] > fmax:
                out[k] = fmax
                hit = True
            elif out[k] < -fmax:
                out[k] = -fmax
                hit = True
    return hit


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
    f = np.empty(3)
    acc = np.empty(3)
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
        mean_st = np.zeros(3)
        for i in range(n):
            if ctrl[i]:
                ncl += 1
        if rigid == 1 and ncl > 0:
            mdes = np.zeros(3)
            mpos = np.zeros(3)
            for i in range(n):
                if ctrl[i]:
                    mdes += rho_des[i]
                    mpos += Pm[i]
            mdes /= ncl
            mpos /= ncl
            for i in range(n):
                if ctrl[i]:
                    vf[i] = (rho_des[i] - mdes) - (Pm[i] - mpos)
                    mean_st += vf[i]
            mean_st /= ncl
        for i in range(n):
            if not ctrl[i]:
                vf[i] = 0.0
            elif rigid == 1:
                vf[i] = Lr * (vf[i] - mean_st)  # J_b^+ Lambda sigma_tilde, J_b^+ = J_b
            else:
                vf[i] = Lr * (rho_des[i] - Pm[i])
        # ---- collision avoidance (8.16)-(8.27)
        for i in range(n):
            act[i] = False
            vo[i] = 0.0
            OB[step, i] = -1
            LAM[step, i] = 0.0
            SIG[step, i] = 0.0
            ep = math.sqrt(((Pm[i] - pd[i]) ** 2).sum())
            ev = math.sqrt(((Vm[i] - pdd[i]) ** 2).sum())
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
            mvo = np.zeros(3)
            if rigid == 1 and ncl > 0:  # N_b = (1/n) 1 1^T (x) I: the common mode of v_o
                for i in range(n):
                    if ctrl[i]:
                        mvo += vo[i]
                mvo /= ncl
            for i in range(n):
                if ctrl[i]:
                    pdd[i] = vf[i] + mvo  # leader task: N_r = 0 removes v_o entirely
                else:
                    pdd[i] = 0.0
        for i in range(n):
            if not ctrl[i]:
                pdd[i] = 0.0
                pd[i] = P[i]
            elif step > 0:
                if aw and satf[i]:  # anti-windup: the reference moves with the vehicle
                    for c in range(3):
                        pd[i, c] += dt * Vm[i, c]
                else:
                    pd[i] += dt * pdd[i]  # (8.12)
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
                dd = math.sqrt(((bodies[a_] - bodies[b_]) ** 2).sum())
                if dd < dmin:
                    dmin = dd
        DMIN[step] = dmin
        # force at t_k (for the log)
        for i in range(n):
            if ctrl[i]:
                satf[i] = _control(Pm[i], Vm[i], pd[i], pdd[i], mass[i], nud[2 * step], nudd[2 * step], rl[2 * step], mu,
                                   mass[i] * adist[2 * step], Kp, Kd, gam, sat_mode, fmax, known, f)
                F[step, i] = f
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
                fd = mass[i] * adist[gi]
                if ctrl[i]:
                    _control(Ps[i] + noise[step, i, 0:3], Vs[i] + noise[step, i, 3:6], pd[i] + tau * pdd[i], pdd[i],
                             mass[i], nud[gi], nudd[gi], rl[gi], mu, fd, Kp, Kd, gam, sat_mode, fmax, known, f)
                else:
                    f[:] = 0.0
                kJ[st, i] = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
                _relative_accel(Ps[i], Vs[i], f + fd, nud[gi], nudd[gi], rl[gi], mass[i], mu, acc)
                for c in range(3):
                    kP[st, i, c] = Vs[i, c]
                    kV[st, i, c] = acc[c]
        for i in range(n):
            for c in range(3):
                P[i, c] = rk4_combine(P[i, c], kP[0, i, c], kP[1, i, c], kP[2, i, c], kP[3, i, c], dt)
                V[i, c] = rk4_combine(V[i, c], kV[0, i, c], kV[1, i, c], kV[2, i, c], kV[3, i, c], dt)
            Jp[i] = rk4_combine(Jp[i], kJ[0, i], kJ[1, i], kJ[2, i], kJ[3, i], dt)
