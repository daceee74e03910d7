r"""Unit-quaternion algebra (thesis Section 2.4.4 and 2.6.1).

Convention, stated once for the whole toolbox
---------------------------------------------
* Scalar first: ``q = [eta, eps1, eps2, eps3]`` with ``eta = cos(theta/2)`` and
  ``eps = k sin(theta/2)`` for a rotation by ``theta`` about the unit axis ``k``.
* ``q_ab`` is the attitude of frame *b* relative to frame *a*; its rotation
  matrix ``R(q_ab) = R^a_b`` maps coordinates in *b* to coordinates in *a*
  (2.27): ``r^a = R(q_ab) r^b``.
* Product (2.28), Hamilton form:
  ``q1 (x) q2 = [eta1 eta2 - eps1.eps2, eta1 eps2 + eta2 eps1 + S(eps1) eps2]``.
  Composition follows the frame chain, ``q_ac = q_ab (x) q_bc`` (2.29), so
  ``R(q_ab (x) q_bc) = R(q_ab) R(q_bc)``.
* Kinematics (2.82): ``q_dot = T(q) omega_ab_b`` with
  ``T(q) = 1/2 [-eps^T ; eta I + S(eps)]`` and the angular velocity of *b*
  relative to *a* expressed in *b*.
* Euler angles are roll-pitch-yaw (phi, theta, psi) in the z-y-x sequence:
  ``R = Rz(psi) Ry(theta) Rx(phi)``.

The numerical kernels (:mod:`toolbox.core.quaternion`) are Numba-compiled and take
plain float arrays; they are the single source of truth shared by the single-run
simulator and the batched kernels.  The public functions validate their input
first.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..validate import unit_quaternion, vector

__all__ = [
    "skew",
    "qmul",
    "qconj",
    "rotation_matrix",
    "from_angle_axis",
    "to_angle_axis",
    "from_euler",
    "to_euler",
    "from_rotation_matrix",
    "kinematics_matrix",
    "error_quaternion",
]


from ..core.quaternion import (T_e as _T, kinematics as _kinematics, measured_q as _measured_q, measured_q_s as _measured_q_s, qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix, skew as _skew)  # noqa: F401  (the compiled kernels)


# --------------------------------------------------------------------------
# public, validated API
# --------------------------------------------------------------------------
def skew(v) -> np.ndarray:
    """Cross-product operator S(v), with S(a) b = a x b (Section 2.1)."""
    return _skew(vector(v, "v", 3))


def qmul(q1, q2) -> np.ndarray:
    """Quaternion product ``q1 (x) q2`` (2.28).  Inputs need not be unit."""
    return _qmul(vector(q1, "q1", 4), vector(q2, "q2", 4))


def qconj(q) -> np.ndarray:
    """Conjugate ``[eta, -eps]``, the inverse rotation for a unit quaternion."""
    return _qconj(vector(q, "q", 4))


def rotation_matrix(q) -> np.ndarray:
    """Rotation matrix R(q) of (2.27); ``R(q_ab) = R^a_b``."""
    return _rotation_matrix(unit_quaternion(q, "q"))


def kinematics_matrix(q) -> np.ndarray:
    """T(q) of (2.82), shape (4, 3); T(q)^T T(q) = I/4 for a unit q."""
    return _T(unit_quaternion(q, "q"))


def error_quaternion(q_d, q) -> np.ndarray:
    """Attitude error ``q~ = conj(q_d) (x) q`` (Section 3.1, before (3.2))."""
    return _qmul(_qconj(unit_quaternion(q_d, "q_d")), unit_quaternion(q, "q"))


def from_angle_axis(theta: float, axis) -> np.ndarray:
    """q = [cos(theta/2), k sin(theta/2)] for the angle-axis pair of (2.26)."""
    k = vector(axis, "axis", 3)
    n = float(np.linalg.norm(k))
    if abs(n - 1.0) > 1e-9:
        from ..errors import ToolboxInputError

        raise ToolboxInputError("axis", f"must be a unit vector, got |k| = {n:.9g}")
    th = float(theta)
    return np.concatenate(([math.cos(th / 2.0)], k * math.sin(th / 2.0)))


def to_angle_axis(q) -> tuple[float, np.ndarray]:
    """Angle theta in [0, 2 pi] and unit axis k with q = [cos(theta/2), k sin(theta/2)].

    For the identity (theta = 0 or 2 pi) the axis is undefined; [1, 0, 0] is returned.
    """
    q = unit_quaternion(q, "q")
    s = float(np.linalg.norm(q[1:]))
    theta = 2.0 * math.atan2(s, q[0])
    if s < 1e-15:
        return theta, np.array([1.0, 0.0, 0.0])
    return theta, q[1:] / s


def _axis_quat(i: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0] = math.cos(angle / 2.0)
    q[1 + i] = math.sin(angle / 2.0)
    return q


def from_euler(roll: float, pitch: float, yaw: float, degrees: bool = False) -> np.ndarray:
    """Quaternion of the roll-pitch-yaw angles, z-y-x: ``q = q_z(yaw) (x) q_y(pitch) (x) q_x(roll)``.

    The result equals ``R = Rz(yaw) Ry(pitch) Rx(roll)``; its sign is the one the
    product gives (eta may be negative), which matters for equilibrium choice.
    """
    angles = np.array([roll, pitch, yaw], dtype=float)
    if degrees:
        angles = np.deg2rad(angles)
    if not np.all(np.isfinite(angles)):
        from ..errors import ToolboxInputError

        raise ToolboxInputError("euler angles", "must be finite")
    r, p, y = angles
    return _qmul(_qmul(_axis_quat(2, y), _axis_quat(1, p)), _axis_quat(0, r))


def to_euler(q, degrees: bool = False) -> np.ndarray:
    """Roll, pitch, yaw (z-y-x) of a unit quaternion; pitch in [-pi/2, pi/2]."""
    R = rotation_matrix(q)
    pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    out = np.array([roll, pitch, yaw])
    return np.rad2deg(out) if degrees else out


def from_rotation_matrix(R) -> np.ndarray:
    """Unit quaternion with eta >= 0 whose (2.27) matrix is R (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        from ..errors import ToolboxInputError

        raise ToolboxInputError("R", f"must be a finite 3x3 matrix, got shape {R.shape}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        from ..errors import ToolboxInputError

        raise ToolboxInputError("R", "must be in SO(3) (R^T R = I, det R = 1)")
    tr = np.trace(R)
    cands = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    i = int(np.argmax(cands))
    q = np.empty(4)
    if i == 0:
        q[0] = 0.5 * math.sqrt(1.0 + tr)
        f = 0.25 / q[0]
        q[1] = (R[2, 1] - R[1, 2]) * f
        q[2] = (R[0, 2] - R[2, 0]) * f
        q[3] = (R[1, 0] - R[0, 1]) * f
    else:
        j, k = (i % 3) + 1, ((i + 1) % 3) + 1
        q[i] = 0.5 * math.sqrt(1.0 + 2.0 * R[i - 1, i - 1] - tr)
        f = 0.25 / q[i]
        q[0] = (R[k - 1, j - 1] - R[j - 1, k - 1]) * f
        q[j] = (R[j - 1, i - 1] + R[i - 1, j - 1]) * f
        q[k] = (R[k - 1, i - 1] + R[i - 1, k - 1]) * f
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)
