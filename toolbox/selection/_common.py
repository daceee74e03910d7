"""Shared input handling of the selection rules.

Every rule works on the *error* state of Section 3.1: the error quaternion
``q~ = conj(q_d) (x) q = [eta~, eps~]`` (3.2) and the angular-velocity error
``w~`` in the body frame, with the error kinematics (3.2)/(2.82)
``q~_dot = T(q~) w~``, so that ``eta~_dot = -1/2 eps~^T w~``.  For the
regulation problem of Chapter 5 (q_d = [1, 0], w_d = 0) these are the attitude
and the body rate themselves.
"""

from __future__ import annotations

import numpy as np

from ..validate import unit_quaternion, vector
from ..attitude.quaternion import error_quaternion


def error_state(q0, w0, q_d=None) -> tuple[np.ndarray, np.ndarray]:
    """Validated (q~(t0), w~(t0)).  ``q0`` is the error quaternion unless ``q_d`` is given."""
    q = unit_quaternion(q0, "q0")
    w = vector(w0, "w0", 3)
    if q_d is not None:
        q = error_quaternion(unit_quaternion(q_d, "q_d"), q)
    return q, w


def eta_dot(q, w) -> float:
    """eta~_dot = -1/2 eps~^T w~, first row of (2.82)."""
    return float(-0.5 * np.dot(q[1:], w))
