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
