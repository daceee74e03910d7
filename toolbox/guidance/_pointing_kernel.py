r"""Compiled right-hand side of the Chapter 7 pointing closed loop (see :mod:`toolbox.guidance.pointing`).

State ``x`` (``NX = 43``):

=======  ==========================================================================
0:3      r_l       leader ECI position (two-body; perfectly controlled leader, 2.8.1)
3:6      v_l       leader ECI velocity
6:9      p         follower position relative to the leader, F^l (2.62)
9:12     p_dot     its F^l derivative
12:16    q_IBl     leader body attitude
16:19    w_IBl_B   leader body rate
19:23    q_IBf     follower body attitude
23:26    w_IBf_B   follower body rate
26:30    q_IDl     leader desired attitude, propagated with its reference rate
30:34    q_IDf     follower desired attitude, propagated with its reference rate
34:37    J_pos, J_vel, J_pow of the follower translation (2.125)
37:40    J_q, J_w, J_p (2.124) of the leader attitude
40:43    J_q, J_w, J_p (2.124) of the follower attitude
=======  ==========================================================================

Float parameters ``fp``: 0 mu, 1 follower mass, 2 sphere radius r_e (nadir mode),
3 omega_e, 4 alpha, 5:8 target r_t^ef, 8 kp_t, 9 kd_t, 10 gamma_t, 11 force limit,
12:15 p_d, 15 s_leader, 16 s_follower.  Integer parameters ``ip``: 0 mode
(0 nadir, 1 target), 1 leader law family, 2 follower law family.
Noise ``nz`` (26): 0:3 r_l, 3:6 v_l, 6:9 p, 9:12 p_dot, 12:15 eps_l, 15:18 w_l,
18:21 eps_f, 21:24 w_f (24:26 unused).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..attitude.quaternion import _kinematics, _qconj, _qmul, _rotation_matrix
from ..control._kernels import _law_torque

NX = 43
NAUX = 21
NNOISE = 26


@njit(cache=True)
def _orbit_frame(r, v, a):
    rn = math.sqrt(r @ r)
    e_r = r / rn
    h = np.cross(r, v)
    e_h = h / math.sqrt(h @ h)
    e_t = np.cross(e_h, e_r)
    R = np.empty((3, 3))
    R[:, 0] = e_r
    R[:, 1] = e_t
    R[:, 2] = e_h
    rr = r @ r
    w_I = h / rr
    wd_I = (rr * np.cross(r, a) - 2.0 * (r @ v) * h) / (rr * rr)
    return R, w_I, wd_I


@njit(cache=True)
def _min_norm(l, ld, ldd):
    ll = l @ l
    c = np.cross(l, ld)
    return c / ll, (np.cross(l, ldd) * ll - 2.0 * (l @ ld) * c) / (ll * ll)


@njit(cache=True)
def _relative_accel(p, pd, rl, w, wd, m, F, mu):
    """(2.62) in F^l: m p_ddot = F - C p_dot - D p - n (no disturbance)."""
    rlv = np.array([rl, 0.0, 0.0])
    rf = rlv + p
    rf3 = (rf @ rf) ** 1.5
    rl3 = rl**3
    Cpd = 2.0 * np.cross(w, pd)
    Dp = np.cross(w, np.cross(w, p)) + np.cross(wd, p) + (mu / rf3) * p
    n = mu * (1.0 / rf3 - 1.0 / rl3) * rlv
    return F / m - Cpd - Dp - n, Cpd * m, Dp * m, n * m


@njit(cache=True)
def _noisy_q(q, d):
    qm = q.copy()
    qm[1:4] = qm[1:4] + d
    return qm / math.sqrt(qm @ qm)


@njit(cache=True)
def pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz):
    """(dx, aux): aux = [F^l (3), tau_l (3), tau_f (3), w_D_l, wdot_D_l, w_D_f, wdot_D_f]."""
    mu = fp[0]
    m = fp[1]
    r = x[0:3].copy()
    v = x[3:6].copy()
    p = x[6:9].copy()
    pd = x[9:12].copy()
    a = -mu * r / (r @ r) ** 1.5
    R_IL, w_I, wd_I = _orbit_frame(r, v, a)
    R_LI = R_IL.T
    w_L = R_LI @ w_I
    wd_L = R_LI @ wd_I
    rl = math.sqrt(r @ r)
    # ---- measured states (Section 7.3.2 noise; zero otherwise) -----------------
    rm = r + nz[0:3]
    vm = v + nz[3:6]
    pm = p + nz[6:9]
    pdm = pd + nz[9:12]
    am = -mu * rm / (rm @ rm) ** 1.5
    R_ILm, w_Im, wd_Im = _orbit_frame(rm, vm, am)
    w_Lm = R_ILm.T @ w_Im
    wd_Lm = R_ILm.T @ wd_Im
    rlm = math.sqrt(rm @ rm)
    # ---- translational law (6.19)-(6.21); gamma = 0 is the PD+ of Section 7.3.1 --
    e = pm - fp[12:15]
    kp, kd, gam, flim = fp[8], fp[9], fp[10], fp[11]
    s = pdm + gam * e
    pdr = -gam * e  # (6.20): p_dot_r = p_dot_d - gamma p~, with p_d constant
    pddr = -gam * pdm  # p_ddot_r = p_ddot_d - gamma p~_dot
    _, Cpr, Dp, n = _relative_accel(pm, pdr, rlm, w_Lm, wd_Lm, m, np.zeros(3), mu)
    F = m * pddr + Cpr + Dp + n - kp * e - kd * s
    for i in range(3):
        F[i] = min(max(F[i], -flim), flim)
    pdd = _relative_accel(p, pd, rl, w_L, wd_L, m, F, mu)[0]
    pddm = _relative_accel(pm, pdm, rlm, w_Lm, wd_Lm, m, F, mu)[0]  # what the follower predicts
    # ---- references (inertial rates of the desired frames) ---------------------
    if ip[0] == 1:
        th = fp[3] * t + fp[4]
        c, sn = math.cos(th), math.sin(th)
        rE = fp[5:8]
        rt = np.array([c * rE[0] - sn * rE[1], sn * rE[0] + c * rE[1], rE[2]])
        we = fp[3]
        rtd = np.array([-we * rt[1], we * rt[0], 0.0])
        rtdd = np.array([-we * we * rt[0], -we * we * rt[1], 0.0])
        # leader (7.11), (7.13)-(7.14), (7.25)-(7.26)
        wl_I, wdl_I = _min_norm(rt - rm, rtd - vm, rtdd - am)
        # follower (7.29), (7.32)-(7.35)
        wp = np.cross(w_Lm, pm)
        rel = R_ILm @ pm
        rel_d = R_ILm @ (pdm + wp)
        rel_dd = R_ILm @ (pddm + 2.0 * np.cross(w_Lm, pdm) + np.cross(wd_Lm, pm) + np.cross(w_Lm, wp))
        wf_I, wdf_I = _min_norm(rt - rm - rel, rtd - vm - rel_d, rtdd - am - rel_dd)
    else:
        # leader nadir: the desired frame turns with F^l, omega = omega_il
        wl_I = w_Im
        wdl_I = wd_Im
        # follower (7.1), (7.6), (7.8), (7.4), (7.7) in F^l
        rv = rm @ vm
        w_h = rlm - fp[2]
        w_hd = rv / rlm
        w_hdd = (vm @ vm + rm @ am) / rlm - rv * rv / rlm**3
        l = -pm.copy()
        l[0] -= w_h
        ld = -pdm.copy()
        ld[0] -= w_hd
        ldd = -pddm.copy()
        ldd[0] -= w_hdd
        wld, wdld = _min_norm(l, ld, ldd)
        wf_I = R_ILm @ (w_Lm + wld)
        wdf_I = R_ILm @ (wd_Lm + wdld + np.cross(w_Lm, wld))
    q_dl = x[26:30].copy()
    q_df = x[30:34].copy()
    R_DIl = _rotation_matrix(q_dl).T
    R_DIf = _rotation_matrix(q_df).T
    wDl = R_DIl @ wl_I
    wdDl = R_DIl @ wdl_I
    wDf = R_DIf @ wf_I
    wdDf = R_DIf @ wdf_I
    # ---- attitude laws (toolbox Chapter 3 kernels, saturation in p[9]) ----------
    ql = x[12:16].copy()
    wl = x[16:19].copy()
    qf = x[19:23].copy()
    wf = x[23:26].copy()
    zero3 = np.zeros(3)
    tau_l = _law_torque(ip[1], pl, cl, fp[15], J, _noisy_q(ql, nz[12:15]), wl + nz[15:18], q_dl, wDl, wdDl, zero3)
    tau_f = _law_torque(ip[2], pf, cf, fp[16], J, _noisy_q(qf, nz[18:21]), wf + nz[21:24], q_df, wDf, wdDf, zero3)
    dx = np.empty(NX)
    dx[0:3] = v
    dx[3:6] = a
    dx[6:9] = pd
    dx[9:12] = pdd
    dx[12:16] = _kinematics(ql, wl)
    dx[16:19] = J_inv @ (tau_l - np.cross(wl, J @ wl))
    dx[19:23] = _kinematics(qf, wf)
    dx[23:26] = J_inv @ (tau_f - np.cross(wf, J @ wf))
    dx[26:30] = _kinematics(q_dl, wDl)
    dx[30:34] = _kinematics(q_df, wDf)
    # functionals with the true errors (2.124)-(2.125)
    et = p - fp[12:15]
    dx[34] = et @ et
    dx[35] = pd @ pd
    dx[36] = F @ F
    qe = _qmul(_qconj(q_dl), ql)
    ew = wl - _rotation_matrix(qe).T @ wDl
    dx[37] = qe[1:4] @ qe[1:4]
    dx[38] = ew @ ew
    dx[39] = tau_l @ tau_l
    qe = _qmul(_qconj(q_df), qf)
    ew = wf - _rotation_matrix(qe).T @ wDf
    dx[40] = qe[1:4] @ qe[1:4]
    dx[41] = ew @ ew
    dx[42] = tau_f @ tau_f
    aux = np.empty(NAUX)
    aux[0:3] = F
    aux[3:6] = tau_l
    aux[6:9] = tau_f
    aux[9:12] = wDl
    aux[12:15] = wdDl
    aux[15:18] = wDf
    aux[18:21] = wdDf
    return dx, aux


@njit(cache=True)
def pointing_rk4(x0, dt, n, rec, fp, ip, J, J_inv, pl, cl, pf, cf, noise):
    """Fixed-step RK4 (ODE4) with the noise held over each step; records every ``rec`` steps."""
    nrec = n // rec + 1
    T = np.empty(nrec)
    X = np.empty((nrec, NX))
    A = np.empty((nrec, NAUX))
    x = x0.copy()
    k = 0
    z = np.zeros(NNOISE)
    for i in range(n + 1):
        t = i * dt
        nzi = noise[i] if noise.shape[0] > 0 else z
        if i % rec == 0:
            T[k] = t
            X[k] = x
            A[k] = pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nzi)[1]
            k += 1
        if i == n:
            break
        k1 = pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nzi)[0]
        k2 = pointing_rhs(t + 0.5 * dt, x + 0.5 * dt * k1, fp, ip, J, J_inv, pl, cl, pf, cf, nzi)[0]
        k3 = pointing_rhs(t + 0.5 * dt, x + 0.5 * dt * k2, fp, ip, J, J_inv, pl, cl, pf, cf, nzi)[0]
        k4 = pointing_rhs(t + dt, x + dt * k3, fp, ip, J, J_inv, pl, cl, pf, cf, nzi)[0]
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return T[:k], X[:k], A[:k]
