"""Compiled unit-quaternion kernels: plain float arrays in and out, no validation.

The conventions are stated once, in :mod:`toolbox.attitude.quaternion`, whose
public functions validate their input and then call these kernels.  They are the
single source shared by the single-run simulators, the hybrid loops and the
batched campaign kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["skew", "qmul", "qconj", "rotation_matrix", "kinematics", "measured_q_s", "measured_q", "T_e"]


# --------------------------------------------------------------------------
# compiled kernels (plain arrays in, plain arrays out; no validation)
# --------------------------------------------------------------------------
@njit(cache=True)
def skew(v):
    """S(v), the cross-product matrix: S(a) b = a x b (2.7)."""
    out = np.zeros((3, 3))
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    return out


@njit(cache=True)
def qmul(q1, q2):
    """Quaternion product (2.28)."""
    out = np.empty(4)
    e1, x1, y1, z1 = q1[0], q1[1], q1[2], q1[3]
    e2, x2, y2, z2 = q2[0], q2[1], q2[2], q2[3]
    out[0] = e1 * e2 - x1 * x2 - y1 * y2 - z1 * z2
    out[1] = e1 * x2 + e2 * x1 + (y1 * z2 - z1 * y2)
    out[2] = e1 * y2 + e2 * y1 + (z1 * x2 - x1 * z2)
    out[3] = e1 * z2 + e2 * z1 + (x1 * y2 - y1 * x2)
    return out


@njit(cache=True)
def qconj(q):
    """Conjugate [eta, -eps] (2.26)."""
    out = np.empty(4)
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]
    return out


@njit(cache=True)
def rotation_matrix(q):
    """R = I + 2 eta S(eps) + 2 S(eps)^2 (2.27), entry by entry.

    With S = S(eps), S^2 = eps eps^T - |eps|^2 I, so R_ij = delta_ij + 2 eta S_ij + 2 (S^2)_ij.
    Written out, not as matrix products: a 3 x 3 product through BLAS and the five temporaries
    of the matrix form cost more than the arithmetic in the single-run loops.
    """
    e2 = 2.0 * q[0]
    x, y, z = q[1], q[2], q[3]
    out = np.empty((3, 3))
    out[0, 0] = 1.0 + 2.0 * (-(z * z) - y * y)
    out[0, 1] = -e2 * z + 2.0 * (y * x)
    out[0, 2] = e2 * y + 2.0 * (z * x)
    out[1, 0] = e2 * z + 2.0 * (x * y)
    out[1, 1] = 1.0 + 2.0 * (-(z * z) - x * x)
    out[1, 2] = -e2 * x + 2.0 * (z * y)
    out[2, 0] = -e2 * y + 2.0 * (x * z)
    out[2, 1] = e2 * x + 2.0 * (y * z)
    out[2, 2] = 1.0 + 2.0 * (-(y * y) - x * x)
    return out


@njit(cache=True)
def kinematics(q, w):
    """q_dot = T(q) w, T(q) = 1/2 [-eps^T; eta I + S(eps)] (2.82)."""
    out = np.empty(4)
    eta, ex, ey, ez = q[0], q[1], q[2], q[3]
    out[0] = -0.5 * (ex * w[0] + ey * w[1] + ez * w[2])
    out[1] = 0.5 * (eta * w[0] + (ey * w[2] - ez * w[1]))
    out[2] = 0.5 * (eta * w[1] + (ez * w[0] - ex * w[2]))
    out[3] = 0.5 * (eta * w[2] + (ex * w[1] - ey * w[0]))
    return out


@njit(cache=True, inline="always")
def measured_q_s(q0, q1, q2, q3, n0, n1, n2, n3):
    """Measured quaternion of the Section 2.8.1 noise model, scalar form.

    q_m = (q + n_q) / |q + n_q|: the normalisation belongs to the noise model (it
    puts the perturbed measurement back on S^3).  Without noise (n_q = 0) the
    controller sees the integrated state itself: it is not silently renormalised.
    """
    if n0 == 0.0 and n1 == 0.0 and n2 == 0.0 and n3 == 0.0:
        return q0, q1, q2, q3
    m0 = q0 + n0
    m1 = q1 + n1
    m2 = q2 + n2
    m3 = q3 + n3
    r = 1.0 / math.sqrt(m0 * m0 + m1 * m1 + m2 * m2 + m3 * m3)
    return m0 * r, m1 * r, m2 * r, m3 * r


@njit(cache=True)
def measured_q(q, n):
    """Array form of :func:`measured_q_s` (a new array)."""
    m = measured_q_s(q[0], q[1], q[2], q[3], n[0], n[1], n[2], n[3])
    return np.array([m[0], m[1], m[2], m[3]])


@njit(cache=True)
def T_e(q):
    """T(q) = 1/2 [-eps^T; eta I + S(eps)] of (2.82) as a 4x3 matrix."""
    out = np.empty((4, 3))
    out[0, :] = -0.5 * q[1:4]
    out[1:4, :] = 0.5 * (q[0] * np.eye(3) + skew(q[1:4]))
    return out
