r"""Rigid-body attitude kinematics and dynamics (thesis Section 2.6).

* Kinematics (2.82): ``q_dot = T(q) omega_IB_B``.
* Dynamics (2.83): ``J omega_dot = -S(omega) J omega + tau_a + tau_d``.
* Orbit-relative form (2.84)-(2.85), with ``omega_OB_B = omega_IB_B - R^B_O omega_IO_O``.
* Error functions (3.5)-(3.6), ``e_q+ = [1 - eta~, eps~]``, ``e_q- = [1 + eta~, eps~]``,
  and ``T_e(e_q+-) = 1/2 [+-eps~^T ; eta~ I + S(eps~)]``, so ``T_e^T e_q+- = +-eps~/2``.
* G of Lemma 3.2 (3.12)-(3.13): ``dT_e/dt^T e_q = G e_w`` with
  ``G+- = 1/4 (+-[eta~ I + S(eps~)] - I)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..validate import inertia as _check_inertia
from ..validate import positive, unit_quaternion, vector
from ..core.quaternion import kinematics as _kinematics, rotation_matrix as _rotation_matrix, skew as _skew

__all__ = [
    "RigidBody",
    "DEFAULT_INERTIA",
    "rigid_body_rhs",
    "orbit_relative_rate",
    "orbit_relative_acceleration",
    "error_function",
    "Te",
    "lemma_3_2_G",
]

#: Section 2.8.1: J = diag{4.35, 4.33, 3.664} kg m^2.
DEFAULT_INERTIA = (4.35, 4.33, 3.664)
#: Section 2.8.1: m = 100 kg.
DEFAULT_MASS = 100.0


@dataclass(frozen=True)
class RigidBody:
    """A rigid spacecraft: inertia J_B (kg m^2, body frame) and mass (kg).

    ``J_B`` may be given as 3 principal moments or a 3x3 matrix; it must be
    symmetric positive definite (Assumption 3.3).
    """

    J_B: np.ndarray = field(default_factory=lambda: np.diag(DEFAULT_INERTIA))
    mass: float = DEFAULT_MASS

    def __post_init__(self):
        object.__setattr__(self, "J_B", _check_inertia(self.J_B, "inertia"))
        object.__setattr__(self, "mass", positive(self.mass, "mass"))
        self.J_B.setflags(write=False)

    @property
    def J_inv(self) -> np.ndarray:
        return np.linalg.inv(self.J_B)

    @property
    def beta_J(self) -> tuple[float, float]:
        """(j_m, j_M): the bounds of (3.9), the extreme eigenvalues of J."""
        lam = np.linalg.eigvalsh(self.J_B)
        return float(lam[0]), float(lam[-1])


@njit(cache=True)
def _body_rate_dot(J, J_inv, w, tau):
    """omega_dot from (2.83) with total torque tau = tau_a + tau_d."""
    Jw = J @ w
    return J_inv @ (tau - np.cross(w, Jw))


@njit(cache=True)
def _rigid_body_rhs(J, J_inv, x, tau):
    out = np.empty(7)
    out[0:4] = _kinematics(x[0:4], x[4:7])
    out[4:7] = _body_rate_dot(J, J_inv, x[4:7], tau)
    return out


def rigid_body_rhs(body: RigidBody, x, tau) -> np.ndarray:
    """Right-hand side of (2.82)-(2.83) for x = [q_IB, omega_IB_B]."""
    x = vector(x, "x", 7)
    return _rigid_body_rhs(body.J_B, body.J_inv, x, vector(tau, "tau", 3))


def orbit_relative_rate(q_OB, omega_IB_B, omega_IO_O) -> np.ndarray:
    """omega_OB_B = omega_IB_B - R^B_O omega_IO_O (2.84)."""
    R_OB = _rotation_matrix(unit_quaternion(q_OB, "q_OB"))
    return vector(omega_IB_B, "omega_IB_B", 3) - R_OB.T @ vector(omega_IO_O, "omega_IO_O", 3)


def orbit_relative_acceleration(body: RigidBody, q_OB, omega_OB_B, omega_IO_O, omega_dot_IO_O, tau) -> np.ndarray:
    r"""omega_dot_OB_B of (2.85).

    .. math:: J\dot\omega^b_{o,b} = -S(\omega^b_{i,b}) J \omega^b_{i,b}
              + J S(\omega^b_{o,b}) R^b_o \omega^o_{i,o} - J R^b_o \dot\omega^o_{i,o} + \tau
    """
    R_BO = _rotation_matrix(unit_quaternion(q_OB, "q_OB")).T
    w_ob = vector(omega_OB_B, "omega_OB_B", 3)
    w_io_b = R_BO @ vector(omega_IO_O, "omega_IO_O", 3)
    w_ib = w_ob + w_io_b
    J = body.J_B
    rhs = (
        -np.cross(w_ib, J @ w_ib)
        + J @ np.cross(w_ob, w_io_b)
        - J @ (R_BO @ vector(omega_dot_IO_O, "omega_dot_IO_O", 3))
        + vector(tau, "tau", 3)
    )
    return body.J_inv @ rhs


@njit(cache=True)
def _error_function(q_err, s):
    out = np.empty(4)
    out[0] = 1.0 - s * q_err[0]
    out[1:4] = q_err[1:4]
    return out


@njit(cache=True)
def _Te(q_err, s):
    out = np.empty((4, 3))
    out[0, :] = 0.5 * s * q_err[1:4]
    out[1:4, :] = 0.5 * (q_err[0] * np.eye(3) + _skew(q_err[1:4]))
    return out


@njit(cache=True)
def _G(q_err, s):
    return 0.25 * (s * (q_err[0] * np.eye(3) + _skew(q_err[1:4])) - np.eye(3))


def _sign(sign) -> float:
    if sign not in (1, -1, 1.0, -1.0):
        from ..errors import ToolboxInputError

        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    return float(sign)


def error_function(q_err, sign) -> np.ndarray:
    """e_q+- of (3.5): [1 - eta~, eps~] for sign=+1, [1 + eta~, eps~] for sign=-1."""
    return _error_function(unit_quaternion(q_err, "q_err"), _sign(sign))


def Te(q_err, sign) -> np.ndarray:
    """T_e(e_q+-) of (3.6), shape (4, 3); e_q_dot = T_e e_w (3.5)."""
    return _Te(unit_quaternion(q_err, "q_err"), _sign(sign))


def lemma_3_2_G(q_err, sign) -> np.ndarray:
    """G+- of (3.13): d/dt(T_e)^T e_q = G e_w (Lemma 3.2, proof (B.6)-(B.8))."""
    return _G(unit_quaternion(q_err, "q_err"), _sign(sign))
