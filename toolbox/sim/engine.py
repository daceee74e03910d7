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

from ..core.quaternion import measured_q_s as _measured_q_s
from ..core.torques import orbit_torque as _orbit_torque
from ..core.laws import (
    disturbance_s as _disturbance_s,
    law_torque_s as _law_torque_s,
    reference_rate_s as _reference_rate_s,
    tracking_errors_s as _tracking_errors_s,
)
from .integrate import rk4_run

NX = 14


@njit(cache=True, inline="always")
def plant_rates_s(dx, q0, q1, q2, q3, w0, w1, w2, d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, tau0, tau1, tau2,
                  td0, td1, td2, J, J_inv):
    """dx[0:14] of the attitude closed loop, in place: the kinematics (2.82) of the body (q, w) and of
    the desired frame (q_d, omega_d^D = r), the dynamics (2.83) under the applied torque tau and the
    disturbance td, and the functionals (2.124) on the true errors (a = d/dt omega_d^D).

    The one scalar form of the plant for :func:`rhs_tau` and the hybrid loop
    (:func:`toolbox.control.hybrid_kernels.hybrid_rhs_tau`).
    """
    # kinematics (2.82) of the body and of the desired frame (3.1)
    dx[0] = -0.5 * (q1 * w0 + q2 * w1 + q3 * w2)
    dx[1] = 0.5 * (q0 * w0 + (q2 * w2 - q3 * w1))
    dx[2] = 0.5 * (q0 * w1 + (q3 * w0 - q1 * w2))
    dx[3] = 0.5 * (q0 * w2 + (q1 * w1 - q2 * w0))
    dx[7] = -0.5 * (d1 * r0 + d2 * r1 + d3 * r2)
    dx[8] = 0.5 * (d0 * r0 + (d2 * r2 - d3 * r1))
    dx[9] = 0.5 * (d0 * r1 + (d3 * r0 - d1 * r2))
    dx[10] = 0.5 * (d0 * r2 + (d1 * r1 - d2 * r0))
    # dynamics (2.83): J w_dot = tau + tau_d - w x J w
    jw0 = J[0, 0] * w0 + J[0, 1] * w1 + J[0, 2] * w2
    jw1 = J[1, 0] * w0 + J[1, 1] * w1 + J[1, 2] * w2
    jw2 = J[2, 0] * w0 + J[2, 1] * w1 + J[2, 2] * w2
    u0 = tau0 + td0 - (w1 * jw2 - w2 * jw1)
    u1 = tau1 + td1 - (w2 * jw0 - w0 * jw2)
    u2 = tau2 + td2 - (w0 * jw1 - w1 * jw0)
    dx[4] = J_inv[0, 0] * u0 + J_inv[0, 1] * u1 + J_inv[0, 2] * u2
    dx[5] = J_inv[1, 0] * u0 + J_inv[1, 1] * u1 + J_inv[1, 2] * u2
    dx[6] = J_inv[2, 0] * u0 + J_inv[2, 1] * u1 + J_inv[2, 2] * u2
    # functionals (2.124) on the true errors
    e, ex, ey, ez, _, _, _, ew0, ew1, ew2, _, _, _ = _tracking_errors_s(
        q0, q1, q2, q3, d0, d1, d2, d3, w0, w1, w2, r0, r1, r2, a0, a1, a2
    )
    dx[11] = ex * ex + ey * ey + ez * ez
    dx[12] = ew0 * ew0 + ew1 * ew1 + ew2 * ew2
    dx[13] = tau0 * tau0 + tau1 * tau1 + tau2 * tau2


@njit(cache=True)
def rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w):
    """Closed-loop derivative and applied torque; scalar code around the law kernel."""
    q0, q1, q2, q3 = x[0], x[1], x[2], x[3]
    w0, w1, w2 = x[4], x[5], x[6]
    d0, d1, d2, d3 = x[7], x[8], x[9], x[10]
    r0, r1, r2, a0, a1, a2 = _reference_rate_s(t, ref)  # omega_d^D(t) and its derivative
    td0, td1, td2 = _disturbance_s(t, dist)  # parametric disturbance, plus the external one
    td0 += tau_ext[0]
    td1 += tau_ext[1]
    td2 += tau_ext[2]
    # measurement: q_m = (q + n_q)/|q + n_q| (q itself without noise), w_m = w + n_w (Section 2.8.1)
    m0, m1, m2, m3 = _measured_q_s(q0, q1, q2, q3, n_q[0], n_q[1], n_q[2], n_q[3])
    tau0, tau1, tau2 = _law_torque_s(
        law, p, c, s, J, m0, m1, m2, m3, w0 + n_w[0], w1 + n_w[1], w2 + n_w[2],
        d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, td0 * known, td1 * known, td2 * known,
    )
    dx = np.empty(NX)
    plant_rates_s(dx, q0, q1, q2, q3, w0, w1, w2, d0, d1, d2, d3, r0, r1, r2, a0, a1, a2, tau0, tau1, tau2,
                  td0, td1, td2, J, J_inv)
    tau = np.empty(3)
    tau[0] = tau0
    tau[1] = tau1
    tau[2] = tau2
    return dx, tau


@njit(cache=True, inline="always")
def rhs(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w):
    return rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w)[0]


@njit(cache=True, inline="always")
def _stage_torque(x, k, orbit, J, mu, r_c):
    """Orbital torque at half-step index k of the table, or zero without a table."""
    if orbit.shape[0] == 0:
        return np.zeros(3)
    o = orbit[k]
    return _orbit_torque(x[0:4], o[0:3], o[3:6], J, mu, r_c)


@njit(cache=True, inline="always")
def _engine_flow(t, x, k, stage, P):
    """Model ``flow`` of :mod:`toolbox.sim.integrate`: (dx, tau) with noise sample k held and the
    orbital torque at half-step 2 k + (0, 1, 1, 2)[stage] of the table."""
    J, J_inv, law, p, c, s, ref, dist, known, noise, orbit, mu, r_c, z4, z3 = P
    n_q = z4
    n_w = z3
    if noise.shape[0] > 0:
        kk = min(k, noise.shape[0] - 1)  # the final output (k = n) uses the last step's sample
        n_q = noise[kk, 0:4]
        n_w = noise[kk, 4:7]
    tau_ext = _stage_torque(x, 2 * k + (stage + 1) // 2, orbit, J, mu, r_c)
    return rhs_tau(t, x, J, J_inv, law, p, c, s, ref, dist, tau_ext, known, n_q, n_w)


@njit(cache=True)
def attitude_rk4(x0, t0, dt, n, rec, J, J_inv, law, p, c, s, ref, dist, known, noise, orbit, mu, r_c):
    """Classical RK4 (the thesis's ODE4) over n steps of dt, recording every rec steps and the last.

    ``noise`` is (n, 7) (held over each step) or (0, 7) for none.  ``orbit`` is
    (2 n + 1, 6) or (0, 6): the centre of mass r_I and the surface force f_I at
    t0 + j dt/2 (the attitude-independent part of the Section 2.8.1 torques,
    tabulated once); their attitude dependence is evaluated exactly at each RK4
    stage.  Returns the recorded times, states and applied torques (torque at
    the recorded time, with that step's noise sample).
    """
    P = (J, J_inv, law, p, c, s, ref, dist, known, noise, orbit, mu, r_c, np.zeros(4), np.zeros(3))
    return rk4_run(_engine_flow, x0, t0, dt, n, rec, P, 3)
