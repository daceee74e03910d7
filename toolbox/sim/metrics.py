r"""Design metrics an engineer tunes against: peak torque and settling time.

These sit beside the thesis's functionals (2.124) (``J_q``, ``J_w``, ``J_p``, integrals
over the run): the functionals measure the cost of a manoeuvre, the metrics below
measure what an actuator and a requirement see.

* ``peak_torque``: :math:`\max_k \|\tau(t_k)\|_2`, the largest 2-norm of the applied
  torque over the recorded samples.
* ``peak_torque_axis``: :math:`\max_k \max_i |\tau_i(t_k)|`, the largest per-axis torque
  (what a per-axis torque limit, ``torque_limit``, is compared with).
* ``settling_time``: the first sample time after which the principal angle of the
  error quaternion, :math:`\theta = 2 \arccos |\tilde\eta|` (:math:`\tilde q =
  \bar q_d \otimes q`, (3.2); q and -q are the same attitude, hence the absolute
  value), stays at or below ``settle_deg`` until ``t_final``: :math:`t_{k^*+1}` with
  :math:`k^*` the last sample where :math:`\theta > \theta_s`; ``0`` if the angle never
  exceeds :math:`\theta_s`, ``inf`` if it still exceeds it at the last sample.

The comparison is made as :math:`|\tilde\eta| < \cos(\theta_s/2)` (no ``arccos``), as the
batched kernels make it, so a batched run and the single-run simulator give the same
settling time on the same RK4 grid.  On an adaptive run the samples are the solver's
steps (or ``t_eval``), so the settling time is resolved to that grid.

Translational kinds use the position error instead: :func:`translational_metrics`
(``settle_m`` in metres, ``peak_force`` / ``peak_force_axis`` in newtons).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ToolboxInputError
from ..validate import finite_float

__all__ = ["DEFAULT_SETTLE_DEG", "DEFAULT_SETTLE_M", "settle_deg_value", "settle_m_value", "settling_time",
           "attitude_metrics", "translational_metrics"]

#: default settling threshold of the attitude error [deg]
DEFAULT_SETTLE_DEG = 1.0
#: default settling threshold of the position error [m]
DEFAULT_SETTLE_M = 0.1


def settle_deg_value(value, field: str = "simulation.settle_deg") -> float:
    """A settling threshold in degrees: finite, in (0, 180)."""
    v = finite_float(value, field)
    if not 0.0 < v < 180.0:
        raise ToolboxInputError(field, f"must lie in (0, 180) degrees, got {v}")
    return v


def settle_m_value(value, field: str = "simulation.settle_m") -> float:
    """A settling threshold in metres: finite, > 0."""
    v = finite_float(value, field)
    if not v > 0.0:
        raise ToolboxInputError(field, f"must be > 0 metres, got {v}")
    return v


def settling_time(t, outside) -> float:
    """First time of ``t`` after which ``outside`` (bool per sample) stays False to the end.

    ``t_{k*+1}`` for the last ``k*`` with ``outside[k*]``; ``t[0]`` if never outside; ``inf`` if
    outside at the last sample.
    """
    t = np.asarray(t, dtype=float)
    outside = np.asarray(outside, dtype=bool)
    if t.shape != outside.shape or t.ndim != 1 or len(t) == 0:
        raise ToolboxInputError("t", "needs one sample time per error sample")
    idx = np.flatnonzero(outside)
    if len(idx) == 0:
        return float(t[0])
    k = int(idx[-1])
    return math.inf if k == len(t) - 1 else float(t[k + 1])


def _peaks(force) -> tuple:
    F = np.asarray(force, dtype=float)
    if F.ndim != 2 or F.shape[1] != 3:
        raise ToolboxInputError("tau", f"must have shape (n, 3), got {F.shape}")
    if len(F) == 0:
        return 0.0, 0.0
    return float(np.max(np.sqrt(np.einsum("ij,ij->i", F, F)))), float(np.max(np.abs(F)))


def attitude_metrics(t, eta_err, tau, settle_deg: float = DEFAULT_SETTLE_DEG) -> dict:
    """``peak_torque``, ``peak_torque_axis``, ``settling_time`` of one run (module docstring).

    ``eta_err``: the scalar part of the error quaternion at each sample (the true state);
    ``tau``: the applied torque (n, 3) at the same samples.
    """
    settle_deg = settle_deg_value(settle_deg, "settle_deg")
    eta = np.abs(np.asarray(eta_err, dtype=float))
    peak, peak_axis = _peaks(tau)
    c = math.cos(math.radians(settle_deg) / 2.0)
    return {"peak_torque": peak, "peak_torque_axis": peak_axis,
            "settling_time": settling_time(t, eta < c), "settle_deg": settle_deg}


def translational_metrics(t, pos_err, force, settle_m: float = DEFAULT_SETTLE_M) -> dict:
    """``peak_force``, ``peak_force_axis`` [N] and ``settling_time`` of the position error [m]."""
    settle_m = settle_m_value(settle_m, "settle_m")
    E = np.asarray(pos_err, dtype=float)
    if E.ndim != 2 or E.shape[1] != 3:
        raise ToolboxInputError("pos_err", f"must have shape (n, 3), got {E.shape}")
    peak, peak_axis = _peaks(force)
    return {"peak_force": peak, "peak_force_axis": peak_axis,
            "settling_time": settling_time(t, np.linalg.norm(E, axis=1) > settle_m), "settle_m": settle_m}
