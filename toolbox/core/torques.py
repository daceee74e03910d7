"""Compiled environmental torque kernels: plain arrays in and out, no validation.

The validated forms are in :mod:`toolbox.orbit.torques`; these are the ones the
fixed-step loops evaluate at every stage.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .quaternion import rotation_matrix as _rotation_matrix

__all__ = ["orbit_torque"]


@njit(cache=True)
def orbit_torque(q, r_I, f_I, J, mu, r_c):
    """Gravity gradient (2.121) plus the offset torque S(r_c) f (2.122), body frame.

    ``r_I`` is the centre of mass (ECI), ``f_I`` the surface force (drag, SRP) in ECI.
    """
    qn = q / np.sqrt(q @ q)
    R_BI = _rotation_matrix(qn).T
    r_B = R_BI @ r_I
    rn = np.sqrt(r_B @ r_B)
    tau = (3.0 * mu / rn**5) * np.cross(r_B, J @ r_B)
    return tau + np.cross(r_c, R_BI @ f_I)

