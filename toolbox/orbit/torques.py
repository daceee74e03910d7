r"""Orbital perturbing torques (thesis Section 2.7.2).

:func:`disturbance_torque_B` is the plain NumPy function an attitude simulator
calls: torque in the body frame from time, ``q_IB`` (body relative to ECI, the
convention of :mod:`toolbox.attitude.quaternion`) and the orbit state.
"""

from __future__ import annotations

import numpy as np

from ..validate import inertia as _inertia
from ..validate import unit_quaternion, vector
from ..attitude.quaternion import rotation_matrix
from .constants import MU_EARTH
from .perturbations import PerturbationModel, Spacecraft

__all__ = [
    "DEFAULT_CM_OFFSET_B",
    "gravity_gradient_torque",
    "offset_torque",
    "total_disturbance_torque",
    "disturbance_torque_B",
]

#: Section 2.8.1: centre-of-mass displacement r_c^b = [0.1, 0, 0] m.
DEFAULT_CM_OFFSET_B = (0.1, 0.0, 0.0)


def gravity_gradient_torque(r_B, J_B, mu: float = MU_EARTH) -> np.ndarray:
    r"""Gravity-gradient torque (2.121), body frame:

    .. math:: \tau_{gg} = \frac{3\mu}{r^5} S(r^b) J r^b, \quad r^b = R^b_i r^i

    ``r_B`` is the Earth-centre-to-spacecraft position expressed in the body frame.
    Zero when J = alpha I or r^b is along a principal axis.
    """
    r = np.asarray(r_B, dtype=float)
    J = np.asarray(J_B, dtype=float)
    rn2 = r @ r
    return 3.0 * mu / (rn2 * rn2 * np.sqrt(rn2)) * np.cross(r, J @ r)


def offset_torque(r_c_B, f_B) -> np.ndarray:
    r"""Torque of a force whose line of action is displaced by r_c from the centre of mass (2.122):
    ``tau = S(r_c) f`` (body frame, f in N)."""
    return np.cross(np.asarray(r_c_B, dtype=float), np.asarray(f_B, dtype=float))


def total_disturbance_torque(r_B, J_B, f_d_B, r_c_B=DEFAULT_CM_OFFSET_B, mu: float = MU_EARTH) -> np.ndarray:
    r"""Total disturbance torque (2.123): ``tau_d = tau_gg + S(r_c) f_d`` (body frame, f_d in N)."""
    return gravity_gradient_torque(r_B, J_B, mu) + offset_torque(r_c_B, f_d_B)


def disturbance_torque_B(
    t: float,
    q_IB,
    r_I,
    v_I,
    *,
    J_B,
    spacecraft: Spacecraft,
    perturbations: PerturbationModel,
    r_c_B=DEFAULT_CM_OFFSET_B,
) -> np.ndarray:
    r"""Disturbance torque in the body frame for an attitude simulator, (2.121)-(2.123).

    ``tau_d^b = 3 mu/r^5 S(r^b) J r^b + S(r_c^b) m R^b_i f_d^i/m`` with ``R^b_i = R(q_IB)^T``
    and f_d/m the total perturbing acceleration (2.120) of ``perturbations`` at
    (t, r_I, v_I).  Bind the keyword arguments with ``functools.partial`` to get a
    ``tau(t, q_IB, r_I, v_I)`` callable.
    """
    q = unit_quaternion(q_IB, "q_IB")
    r = vector(r_I, "r_I", 3)
    v = vector(v_I, "v_I", 3)
    J = _inertia(J_B, "J_B")
    rc = vector(r_c_B, "r_c_B", 3)
    R_B_I = rotation_matrix(q).T
    f_d_B = spacecraft.mass * (R_B_I @ perturbations.acceleration(t, r, v, spacecraft))
    return total_disturbance_torque(R_B_I @ r, J, f_d_B, rc, perturbations.mu)
