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
43       s_l / h_l  leader equilibrium sign: fixed (Chapter 3 laws) or the hybrid h_l (4.15)-(4.17)
44       s_f / h_f  follower sign: fixed, or the hybrid h_f of (6.13)-(6.15)
=======  ==========================================================================

Float parameters ``fp``: 0 mu, 1 follower mass, 2 sphere radius r_e (nadir mode),
3 omega_e, 4 alpha, 5:8 target r_t^ef, 8 kp_t, 9 kd_t, 10 gamma_t, 11 force limit,
12:15 p_d, 15 hysteresis sigma_l, 16 sigma_f, 17 torque limit of the hybrid-formation law,
18 leader-torque feed-forward (0/1).  Integer parameters ``ip``: 0 mode
(0 nadir, 1 target), 1 leader law family, 2 follower law family, 3 attitude law kind
(0: Chapter 3 kernel ``_law_torque`` with the fixed signs x[43:45]; 1: Section 6.3.1 hybrid
formation law, :func:`toolbox.formation.rotational.formation_torques`, with h = x[43:45]).

Hybrid formation law: adapter to the Chapter 7 generators
---------------------------------------------------------
:mod:`toolbox.formation.rotational` reads its references through
``_reference_rate(t, ref)`` (a sinusoidal :class:`~toolbox.sim.reference.Reference`) and the
propagated states ``x[14:18]`` (q_d) and ``x[18:22]`` (q_fd relative to the leader body).
Here the references come on line from the Chapter 7 generators, so :func:`_formation_inputs`
builds that 30-state vector from the (measured) pointing state and packs each rate pair
(omega, omega_dot) as a one-instant reference: amplitude |(omega_i, omega_dot_i)|, frequency 1,
phase atan2(omega_i, omega_dot_i), evaluated at t = 0, so ``_reference_rate(0, ref)``
returns exactly (omega, omega_dot) to rounding.  The follower's relative reference is
(7.31) ``q_lb,fd = q_IBl^* (x) q_IDf`` (relative to the *actual* leader body), (7.36)
``omega_fd = omega_IDf^fd - R^fd_lb omega_l`` and its fd-frame derivative (7.37),

.. math:: \dot\omega_{fd} = R^{fd}_i\dot\omega^i_{i,fd} + S(\omega_{fd}) R^{fd}_{lb}\omega_l
          - R^{fd}_{lb}\dot\omega_l,\quad \dot\omega_l = J_l^{-1}(\tau_l - S(\omega_l) J_l\omega_l),

which needs the leader's torque: ``_torques`` is called once for tau_l (its leader part does
not read the relative reference) and again for tau_f.  The owner could instead expose
``_torques`` taking (omega_d, omega_dot_d, omega_fd, omega_dot_fd) directly.
Noise ``nz`` (26): 0:3 r_l, 3:6 v_l, 6:9 p, 9:12 p_dot, 12:15 eps_l, 15:18 w_l,
18:21 eps_f, 21:24 w_f (24:26 unused).
"""

from __future__ import annotations

import math

import numpy as np
from numba import boolean as _boolean, njit

from ..core.quaternion import (
    kinematics as _kinematics,
    measured_q as _measured_q,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..core.laws import law_torque as _law_torque
from ..core.vec3 import dot3 as _dot3, mtv3 as _mtv3, mv3 as _mv3
from ..formation.rotational import formation_jump_distance as _formation_dist
from ..formation.rotational import formation_torques as _formation_torques
from ..sim.integrate import hybrid_rk4_run, no_projection, rk4_run

NX = 45
IX_HL = 43
IX_HF = 44
NAUX = 21
NNOISE = 26


@njit(cache=True)
def _orbit_frame(r, v, a):
    rn = math.sqrt(_dot3(r, r))
    e_r = r / rn
    h = np.cross(r, v)
    e_h = h / math.sqrt(_dot3(h, h))
    e_t = np.cross(e_h, e_r)
    R = np.empty((3, 3))
    R[:, 0] = e_r
    R[:, 1] = e_t
    R[:, 2] = e_h
    rr = _dot3(r, r)
    w_I = h / rr
    wd_I = (rr * np.cross(r, a) - 2.0 * _dot3(r, v) * h) / (rr * rr)
    return R, w_I, wd_I


@njit(cache=True)
def _min_norm(l, ld, ldd):
    ll = _dot3(l, l)
    c = np.cross(l, ld)
    return c / ll, (np.cross(l, ldd) * ll - 2.0 * _dot3(l, ld) * c) / (ll * ll)


@njit(cache=True)
def _relative_accel(p, pd, rl, w, wd, m, F, mu):
    """(2.62) in F^l: m p_ddot = F - C p_dot - D p - n (no disturbance)."""
    rlv = np.array([rl, 0.0, 0.0])
    rf = rlv + p
    rf3 = _dot3(rf, rf) ** 1.5
    rl3 = rl**3
    Cpd = 2.0 * np.cross(w, pd)
    Dp = np.cross(w, np.cross(w, p)) + np.cross(wd, p) + (mu / rf3) * p
    n = mu * (1.0 / rf3 - 1.0 / rl3) * rlv
    return F / m - Cpd - Dp - n, Cpd * m, Dp * m, n * m


@njit(cache=True)
def _noisy_q(q, d):
    """Noise d on the vector part only, then the Section 2.8.1 normalisation (q itself for d = 0)."""
    return _measured_q(q, np.array([0.0, d[0], d[1], d[2]]))


@njit(cache=True)
def _pack_rate(w, wd):
    """One-instant reference: ``_reference_rate(0, ref) == (w, wd)`` (see the module docstring)."""
    ref = np.zeros(9)
    for i in range(3):
        ref[i] = math.sqrt(w[i] * w[i] + wd[i] * wd[i])
        ref[3 + i] = 1.0
        ref[6 + i] = math.atan2(w[i], wd[i])
    return ref


@njit(cache=True)
def _formation_inputs(x, nz, J, J_inv, pl, pf, q_dl, q_df, wDl, wdDl, wDf, wdDf, tlim, ff):
    """(x30, ref, rref, tau_l) for :mod:`toolbox.formation.rotational` from the measured pointing state."""
    x30 = np.zeros(30)
    qlm = _noisy_q(x[12:16], nz[12:15])
    wlm = x[16:19] + nz[15:18]
    x30[0:4] = qlm
    x30[4:7] = wlm
    x30[7:11] = _noisy_q(x[19:23], nz[18:21])
    x30[11:14] = x[23:26] + nz[21:24]
    x30[14:18] = q_dl
    q_fd = _qmul(_qconj(qlm), q_df)  # (7.31)
    x30[18:22] = q_fd
    x30[22] = x[IX_HL]
    x30[23] = x[IX_HF]
    ref = _pack_rate(wDl, wdDl)
    zero3 = np.zeros(3)
    tau_l = _formation_torques(0.0, x30, pl, pf, J, J_inv, J, ref, ref, zero3, ff)[0]
    for i in range(3):
        tau_l[i] = min(max(tau_l[i], -tlim), tlim)
    wl_dot = _mv3(J_inv, tau_l - np.cross(wlm, _mv3(J, wlm)))
    R_lbfd = _rotation_matrix(q_fd)  # R^lb_fd; its transpose is R^fd_lb
    Rw = _mtv3(R_lbfd, wlm)
    w_rel = wDf - Rw  # (7.36)
    wd_rel = wdDf + np.cross(w_rel, Rw) - _mtv3(R_lbfd, wl_dot)  # (7.37)
    return x30, ref, _pack_rate(w_rel, wd_rel), tau_l


@njit(cache=True, inline="always")
def _formation_attitude(x, nz, J, J_inv, pl, pf, q_dl, q_df, wDl, wdDl, wDf, wdDf, tlim, ff):
    """(tau_l, tau_f): leader (4.15), follower (6.13) through ``rotational.formation_torques``; per-axis limit ``tlim``."""
    x30, ref, rref, tau_l = _formation_inputs(x, nz, J, J_inv, pl, pf, q_dl, q_df, wDl, wdDl, wDf, wdDf, tlim, ff)
    tau_f = _formation_torques(0.0, x30, pl, pf, J, J_inv, J, ref, rref, np.zeros(3), ff)[1]
    for i in range(3):
        tau_f[i] = min(max(tau_f[i], -tlim), tlim)
    return tau_l, tau_f


@njit(cache=True, inline="always")
def pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz):
    """(dx, aux): aux = [F^l (3), tau_l (3), tau_f (3), w_D_l, wdot_D_l, w_D_f, wdot_D_f]."""
    return _rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz, _boolean(False))


@njit(cache=True, inline="always")
def pointing_jump_distance(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz):
    """Jump distances (d_l, d_f) of (4.17) and (6.14) via ``rotational.formation_jump_distance`` (x in D_i iff d_i <= 0)."""
    return _rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz, _boolean(True))[1][0:2]


@njit(cache=True)
def _rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, nz, distance_only):
    mu = fp[0]
    m = fp[1]
    r = x[0:3].copy()
    v = x[3:6].copy()
    p = x[6:9].copy()
    pd = x[9:12].copy()
    a = -mu * r / _dot3(r, r) ** 1.5
    R_IL, w_I, wd_I = _orbit_frame(r, v, a)
    w_L = _mtv3(R_IL, w_I)
    wd_L = _mtv3(R_IL, wd_I)
    rl = math.sqrt(_dot3(r, r))
    # ---- measured states (Section 7.3.2 noise; zero otherwise) -----------------
    rm = r + nz[0:3]
    vm = v + nz[3:6]
    pm = p + nz[6:9]
    pdm = pd + nz[9:12]
    am = -mu * rm / _dot3(rm, rm) ** 1.5
    R_ILm, w_Im, wd_Im = _orbit_frame(rm, vm, am)
    w_Lm = _mtv3(R_ILm, w_Im)
    wd_Lm = _mtv3(R_ILm, wd_Im)
    rlm = math.sqrt(_dot3(rm, rm))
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
        rel = _mv3(R_ILm, pm)
        rel_d = _mv3(R_ILm, pdm + wp)
        rel_dd = _mv3(R_ILm, pddm + 2.0 * np.cross(w_Lm, pdm) + np.cross(wd_Lm, pm) + np.cross(w_Lm, wp))
        wf_I, wdf_I = _min_norm(rt - rm - rel, rtd - vm - rel_d, rtdd - am - rel_dd)
    else:
        # leader nadir: the desired frame turns with F^l, omega = omega_il
        wl_I = w_Im
        wdl_I = wd_Im
        # follower (7.1), (7.6), (7.8), (7.4), (7.7) in F^l
        rv = _dot3(rm, vm)
        w_h = rlm - fp[2]
        w_hd = rv / rlm
        w_hdd = (_dot3(vm, vm) + _dot3(rm, am)) / rlm - rv * rv / rlm**3
        l = -pm.copy()
        l[0] -= w_h
        ld = -pdm.copy()
        ld[0] -= w_hd
        ldd = -pddm.copy()
        ldd[0] -= w_hdd
        wld, wdld = _min_norm(l, ld, ldd)
        wf_I = _mv3(R_ILm, w_Lm + wld)
        wdf_I = _mv3(R_ILm, wd_Lm + wdld + np.cross(w_Lm, wld))
    q_dl = x[26:30].copy()
    q_df = x[30:34].copy()
    R_IDl = _rotation_matrix(q_dl)
    R_IDf = _rotation_matrix(q_df)
    wDl = _mtv3(R_IDl, wl_I)
    wdDl = _mtv3(R_IDl, wdl_I)
    wDf = _mtv3(R_IDf, wf_I)
    wdDf = _mtv3(R_IDf, wdf_I)
    # ---- attitude laws (toolbox Chapter 3 kernels, saturation in p[9]) ----------
    ql = x[12:16].copy()
    wl = x[16:19].copy()
    qf = x[19:23].copy()
    wf = x[23:26].copy()
    zero3 = np.zeros(3)
    if distance_only:
        out = np.zeros(NAUX)
        if ip[3] == 1:
            x30, ref, rref, _ = _formation_inputs(x, nz, J, J_inv, pl, pf, q_dl, q_df, wDl, wdDl, wDf, wdDf,
                                                  fp[17], fp[18])
            z7 = np.zeros(7)  # x30 is already the measured state: no further noise
            d = _formation_dist(0.0, x30, pl, pf, J, J, ref, rref, fp[15], fp[16], z7, z7)
            out[0], out[1] = d[0], d[1]
        else:
            out[0], out[1] = 10.0, 10.0  # fixed signs: no jump set
        return np.zeros(NX), out
    if ip[3] == 1:
        tau_l, tau_f = _formation_attitude(x, nz, J, J_inv, pl, pf, q_dl, q_df, wDl, wdDl, wDf, wdDf, fp[17], fp[18])
    else:
        tau_l = _law_torque(ip[1], pl, cl, x[IX_HL], J, _noisy_q(ql, nz[12:15]), wl + nz[15:18], q_dl, wDl, wdDl, zero3)
        tau_f = _law_torque(ip[2], pf, cf, x[IX_HF], J, _noisy_q(qf, nz[18:21]), wf + nz[21:24], q_df, wDf, wdDf, zero3)
    dx = np.empty(NX)
    dx[0:3] = v
    dx[3:6] = a
    dx[6:9] = pd
    dx[9:12] = pdd
    dx[12:16] = _kinematics(ql, wl)
    dx[16:19] = _mv3(J_inv, tau_l - np.cross(wl, _mv3(J, wl)))
    dx[19:23] = _kinematics(qf, wf)
    dx[23:26] = _mv3(J_inv, tau_f - np.cross(wf, _mv3(J, wf)))
    dx[26:30] = _kinematics(q_dl, wDl)
    dx[30:34] = _kinematics(q_df, wDf)
    # functionals with the true errors (2.124)-(2.125)
    et = p - fp[12:15]
    dx[34] = _dot3(et, et)
    dx[35] = _dot3(pd, pd)
    dx[36] = _dot3(F, F)
    qe = _qmul(_qconj(q_dl), ql)
    ew = wl - _mtv3(_rotation_matrix(qe), wDl)
    dx[37] = qe[1] * qe[1] + qe[2] * qe[2] + qe[3] * qe[3]
    dx[38] = _dot3(ew, ew)
    dx[39] = _dot3(tau_l, tau_l)
    qe = _qmul(_qconj(q_df), qf)
    ew = wf - _mtv3(_rotation_matrix(qe), wDf)
    dx[40] = qe[1] * qe[1] + qe[2] * qe[2] + qe[3] * qe[3]
    dx[41] = _dot3(ew, ew)
    dx[42] = _dot3(tau_f, tau_f)
    dx[43] = 0.0  # h (or the fixed sign) is constant along flows (6.15a)
    dx[44] = 0.0
    aux = np.empty(NAUX)
    aux[0:3] = F
    aux[3:6] = tau_l
    aux[6:9] = tau_f
    aux[9:12] = wDl
    aux[12:15] = wdDl
    aux[15:18] = wDf
    aux[18:21] = wdDf
    return dx, aux


@njit(cache=True, inline="always")
def _held(P, k):
    """Noise sample of step k (zeros without noise)."""
    noise = P[8]
    if noise.shape[0] == 0:
        return P[9]
    return noise[min(k, noise.shape[0] - 1)]


@njit(cache=True, inline="always")
def _model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: (dx, aux) of :func:`pointing_rhs`, noise sample k held."""
    return pointing_rhs(t, x, P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], _held(P, k))


@njit(cache=True, inline="always")
def _model_distance(t, x, k, P):
    """``jump_distance`` = ``flow_distance``: (d_l, d_f) of :func:`pointing_jump_distance` (C = {min d >= 0})."""
    return pointing_jump_distance(t, x, P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], _held(P, k))


@njit(cache=True, inline="always")
def _model_jump(t, x, k, P, tol):
    """``jump`` (4.16)/(6.15b): h_l -> -h_l and/or h_f -> -h_f where d_i <= tol; code 1 leader, 2 follower, 3 both."""
    d = _model_distance(t, x, k, P)
    xp = x.copy()
    code = 0
    if d[0] <= tol:
        xp[IX_HL] = -x[IX_HL]
        code += 1
    if d[1] <= tol:
        xp[IX_HF] = -x[IX_HF]
        code += 2
    return xp, code


@njit(cache=True)
def pointing_rk4(x0, dt, n, rec, fp, ip, J, J_inv, pl, cl, pf, cf, noise):
    """Fixed-step RK4 (ODE4) with the noise held over each step; records every ``rec`` steps and the last.

    The shared loop :func:`toolbox.sim.integrate.rk4_run`; returns (T, X, A).
    """
    P = (fp, ip, J, J_inv, pl, cl, pf, cf, noise, np.zeros(NNOISE))
    return rk4_run(_model_flow, x0, 0.0, dt, n, rec, P, NAUX)


@njit(cache=True)
def pointing_hybrid_rk4(x0, dt, n, rec, fp, ip, J, J_inv, pl, cl, pf, cf, noise, tol, jmax, zeno_n):
    """Fixed-step RK4 with hybrid (t, j) semantics: the shared loop :func:`toolbox.sim.integrate.hybrid_rk4_run`.

    At each step start t_k the jump distances (4.17)/(6.14) are evaluated on the measured state
    (noise sample k, held over the step); while x is in D it jumps (h -> -h for each d_i <= tol,
    jump priority), the pre- and post-jump samples recorded at t_k; then one RK4 step flows.
    Records every ``rec``-th step, the last and every jump.  Returns (T, Jc, X, A, cause, k_end)
    with ``cause`` a :class:`toolbox.sim.integrate.Cause` code.
    """
    P = (fp, ip, J, J_inv, pl, cl, pf, cf, noise, np.zeros(NNOISE))
    T, JJ, X, A, _, cause, kend = hybrid_rk4_run(_model_flow, _model_distance, _model_distance, _model_jump,
                                                 no_projection, x0, 0.0, dt, n, rec, P, NAUX, tol, jmax, zeno_n, jmax)
    return T, JJ, X, A, cause, kend
