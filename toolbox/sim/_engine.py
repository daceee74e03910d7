r"""Compiled closed-loop right-hand side and fixed-step integrators.

State layout ``x`` (``NX = 14``):

=======  ==============================================================
0:4      q_IB (true attitude, scalar first)
4:7      omega_IB_B (true angular velocity)
7:11     q_ID (desired attitude, integrated by (3.1))
11       J_q = int eps~^T eps~ dt    (2.124)
12       J_w = int e_w^T e_w dt      (2.124)
13       J_p = int tau^T tau dt      (2.124)
=======  ==============================================================

The functionals are integrated as states, so they are as accurate as the
solution itself; they use the true errors and the applied torque.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..attitude.quaternion import _kinematics, _qconj, _qmul, _rotation_matrix
from ..control._kernels import _disturbance, _law_torque, _reference_rate

NX = 14


@njit(cache=True)
def _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w):
    q = x[0:4]
    w = x[4:7]
    q_d = x[7:11]
    w_d_D, wdot_d_D = _reference_rate(t, ref)
    tau_d = _disturbance(t, dist) + tau_ext
    qm = q + n_q
    qm = qm / np.sqrt(qm @ qm)
    wm = w + n_w
    tau = _law_torque(law, p, c, s, J, qm, wm, q_d, w_d_D, wdot_d_D, tau_d * known)
    dx = np.empty(NX)
    dx[0:4] = _kinematics(q, w)
    dx[4:7] = J_inv @ (tau + tau_d - np.cross(w, J @ w))
    dx[7:11] = _kinematics(q_d, w_d_D)
    q_err = _qmul(_qconj(q_d), q)
    e_w = w - _rotation_matrix(q_err).T @ w_d_D
    dx[11] = q_err[1] * q_err[1] + q_err[2] * q_err[2] + q_err[3] * q_err[3]
    dx[12] = e_w @ e_w
    dx[13] = tau @ tau
    return dx, tau


@njit(cache=True)
def _rhs(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w):
    return _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w)[0]


@njit(cache=True)
def _rk4_run(x0, t0, dt, n, rec, J, J_inv, law, p, c, s, ref, dist, known, noise):
    """Classical RK4 (the thesis's ODE4) over n steps of dt, recording every rec steps.

    ``noise`` is (n, 7) (held over each step) or (0, 7) for none.  Returns the
    recorded times, states and applied torques (torque at the recorded time,
    with that step's noise sample).
    """
    nrec = (n + rec - 1) // rec + 1
    T = np.empty(nrec)
    X = np.empty((nrec, NX))
    TAU = np.empty((nrec, 3))
    x = x0.copy()
    z3 = np.zeros(3)
    n_q = np.zeros(4)
    n_w = np.zeros(3)
    has_noise = noise.shape[0] > 0
    i = 0
    t = t0
    for k in range(n):
        t = t0 + k * dt
        if has_noise:
            n_q = noise[k, 0:4]
            n_w = noise[k, 4:7]
        k1, tau = _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, z3, known, n_q, n_w)
        if k % rec == 0:
            T[i] = t
            X[i] = x
            TAU[i] = tau
            i += 1
        h2 = 0.5 * dt
        k2 = _rhs(t + h2, x + h2 * k1, J, J_inv, law, p, c, s, ref, dist, z3, known, n_q, n_w)
        k3 = _rhs(t + h2, x + h2 * k2, J, J_inv, law, p, c, s, ref, dist, z3, known, n_q, n_w)
        k4 = _rhs(t + dt, x + dt * k3, J, J_inv, law, p, c, s, ref, dist, z3, known, n_q, n_w)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    t = t0 + n * dt
    _, tau = _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, z3, known, n_q, n_w)
    T[i] = t
    X[i] = x
    TAU[i] = tau
    return T, X, TAU


@njit(cache=True)
def _orbit_torque(q, r_I, f_I, J, mu, r_c):
    """Gravity gradient (2.121) plus the offset torque S(r_c) f (2.122), body frame.

    ``r_I`` is the centre of mass (ECI), ``f_I`` the surface force (drag, SRP) in ECI.
    """
    qn = q / np.sqrt(q @ q)
    R_BI = _rotation_matrix(qn).T
    r_B = R_BI @ r_I
    rn = np.sqrt(r_B @ r_B)
    tau = (3.0 * mu / rn**5) * np.cross(r_B, J @ r_B)
    return tau + np.cross(r_c, R_BI @ f_I)


@njit(cache=True)
def _rk4_run_orbit(x0, t0, dt, n, rec, J, J_inv, law, p, c, s, ref, dist, known, noise, orbit, mu, r_c):
    """:func:`_rk4_run` with the Section 2.8.1 orbital torques evaluated at every stage.

    ``orbit`` is (2 n + 1, 6): the centre of mass r_I and the surface force f_I at
    t0 + j dt/2 (the attitude-independent part, tabulated once); the torque's
    attitude dependence is evaluated exactly at each RK4 stage.
    """
    nrec = (n + rec - 1) // rec + 1
    T = np.empty(nrec)
    X = np.empty((nrec, NX))
    TAU = np.empty((nrec, 3))
    x = x0.copy()
    n_q = np.zeros(4)
    n_w = np.zeros(3)
    has_noise = noise.shape[0] > 0
    i = 0
    h2 = 0.5 * dt
    for k in range(n):
        t = t0 + k * dt
        if has_noise:
            n_q = noise[k, 0:4]
            n_w = noise[k, 4:7]
        o0, o1, o2 = orbit[2 * k], orbit[2 * k + 1], orbit[2 * k + 2]
        d1 = _orbit_torque(x[0:4], o0[0:3], o0[3:6], J, mu, r_c)
        k1, tau = _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, d1, known, n_q, n_w)
        if k % rec == 0:
            T[i] = t
            X[i] = x
            TAU[i] = tau
            i += 1
        xa = x + h2 * k1
        k2 = _rhs(t + h2, xa, J, J_inv, law, p, c, s, ref, dist, _orbit_torque(xa[0:4], o1[0:3], o1[3:6], J, mu, r_c),
                  known, n_q, n_w)
        xb = x + h2 * k2
        k3 = _rhs(t + h2, xb, J, J_inv, law, p, c, s, ref, dist, _orbit_torque(xb[0:4], o1[0:3], o1[3:6], J, mu, r_c),
                  known, n_q, n_w)
        xc = x + dt * k3
        k4 = _rhs(t + dt, xc, J, J_inv, law, p, c, s, ref, dist, _orbit_torque(xc[0:4], o2[0:3], o2[3:6], J, mu, r_c),
                  known, n_q, n_w)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    t = t0 + n * dt
    oN = orbit[2 * n]
    _, tau = _rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, _orbit_torque(x[0:4], oN[0:3], oN[3:6], J, mu, r_c),
                      known, n_q, n_w)
    T[i] = t
    X[i] = x
    TAU[i] = tau
    return T, X, TAU
