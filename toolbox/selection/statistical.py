r"""Section 5.2: statistical (rule-of-thumb) choice of equilibrium.

What eta and eta_dot are
------------------------
``eta = eta~(t0)`` is the scalar part of the error quaternion
``q~ = conj(q_d) (x) q`` (3.2) relative to the desired attitude, and
``eta_dot = eta~_dot(t0) = -1/2 eps~(t0)^T w~(t0)`` comes from the kinematics
(2.82) with the initial angular-velocity error ``w~(t0)`` (body frame).  The
thesis's worked example in Section 5.4.1 uses exactly this:
``1 (-0.3772) - 70 0.5 [-0.4329, 0.6645, 0.4783][0.0212, -0.0283, 0.0354]^T = 0.0096``.

The three cases (choice by ``|w~(t0)|`` against the cut-offs)
--------------------------------------------------------------
* Case 1, ``|w~| < w_c1`` (5.13): ``e_q+`` if ``k_eta eta + k_eta_dot eta_dot >= 0``,
  else ``e_q-``.
* Case 2, ``w_c1 <= |w~| < w_c2`` (5.14)-(5.15): ``e_q+`` if ``eta_dot > 0``,
  ``e_q-`` if ``eta_dot < 0``; for ``eta_dot = 0``: ``e_q+`` if ``eta >= 0``, else ``e_q-``.
* Case 3, ``|w~| >= w_c2`` (5.16)-(5.17).  The OCR of (5.16) is garbled; the
  text says the system "prefers the opposite equilibrium compared to eta(t0)
  independently to the sign of eta_dot(t0)", so (5.16) reads
  ``e_q+`` if ``eta < 0``, ``e_q-`` if ``eta > 0``; for ``eta = 0`` (5.17):
  ``e_q+`` if ``eta_dot >= 0``, else ``e_q-`` (the rotation already under way).

Defaults are the thesis's Section 5.4.1 values ``k_eta = 1``, ``k_eta_dot = 70``,
``w_c1 = 0.1``, ``w_c2 = 0.4`` rad/s (tuned there for PD+ kp = 1, kd = 2 and the
Section 2.8.1 inertia).  The zero tests are exact, as printed.

Remark 5.1: with the attitude-error functional (5.18) the goal becomes the
weighted criterion (5.19); :func:`weighted_choice` evaluates it from the four
functionals (computed by rollouts or predictions), and :func:`control_functional`
/ :func:`attitude_error_functional` compute (5.12) / (5.18) from sampled data.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ..validate import finite_float, nonnegative
from ..errors import ToolboxInputError
from ._common import error_state, eta_dot
from .result import SelectionResult

__all__ = [
    "StatisticalCase",
    "statistical_rule",
    "weighted_choice",
    "control_functional",
    "attitude_error_functional",
]


class StatisticalCase(Enum):
    """The rate regime of the statistical rule, Section 5.2: (5.13), (5.14)-(5.15) or (5.16)-(5.17)."""

    CASE1 = 1  #: small rates, (5.13)
    CASE2 = 2  #: medium rates, (5.14)-(5.15)
    CASE3 = 3  #: large rates, (5.16)-(5.17)


def _case_of(w_norm: float, w_c1: float, w_c2: float) -> StatisticalCase:
    if w_norm < w_c1:
        return StatisticalCase.CASE1
    if w_norm < w_c2:
        return StatisticalCase.CASE2
    return StatisticalCase.CASE3


def statistical_rule(q0, w0, *, k_eta: float = 1.0, k_eta_dot: float = 70.0, w_c1: float = 0.1,
                     w_c2: float = 0.4, q_d=None, case: StatisticalCase | int | None = None
                     ) -> SelectionResult:
    """Statistical equilibrium choice of Section 5.2, (5.13)-(5.17).

    Parameters
    ----------
    q0 : error quaternion q~(t0) = [eta, eps] (or the attitude, if ``q_d`` is given).
    w0 : angular-velocity error w~(t0) in the body frame [rad/s].
    k_eta, k_eta_dot : scaling constants of (5.13) (Case 1).
    w_c1, w_c2 : cut-off rates [rad/s], 0 <= w_c1 <= w_c2.
    q_d : desired attitude; q~ = conj(q_d) (x) q0 when given.
    case : force a case instead of choosing it from |w0|.
    """
    q, w = error_state(q0, w0, q_d)
    k_eta = finite_float(k_eta, "k_eta")
    k_eta_dot = finite_float(k_eta_dot, "k_eta_dot")
    w_c1 = nonnegative(w_c1, "w_c1")
    w_c2 = nonnegative(w_c2, "w_c2")
    if w_c2 < w_c1:
        raise ToolboxInputError("w_c2", f"must be >= w_c1 = {w_c1}, got {w_c2}")
    eta = float(q[0])
    etad = eta_dot(q, w)
    wn = float(np.linalg.norm(w))
    if case is None:
        c = _case_of(wn, w_c1, w_c2)
    else:
        try:
            c = StatisticalCase(case.value if isinstance(case, StatisticalCase) else case)
        except ValueError:
            raise ToolboxInputError("case", f"must be 1, 2 or 3, got {case!r}") from None
    evidence = {"eta": eta, "eta_dot": etad, "w_norm": wn, "case": c.value}
    if c is StatisticalCase.CASE1:
        s = k_eta * eta + k_eta_dot * etad
        evidence["score"] = s
        choice = 1 if s >= 0.0 else -1
    elif c is StatisticalCase.CASE2:
        if etad != 0.0:
            choice = 1 if etad > 0.0 else -1
        else:
            choice = 1 if eta >= 0.0 else -1
    else:
        if eta != 0.0:
            choice = -1 if eta > 0.0 else 1
        else:
            choice = 1 if etad >= 0.0 else -1
    return SelectionResult(choice, f"statistical/case{c.value}", evidence)


def weighted_choice(J_tau_plus: float, J_tau_minus: float, J_eps_plus: float, J_eps_minus: float,
                    *, theta: float = 1.0) -> SelectionResult:
    r"""Remark 5.1, (5.19): ``min{theta J_tau+ + (1-theta) J_eps+, theta J_tau- + (1-theta) J_eps-}``.

    ``J_tau`` is the control functional (5.12), ``J_eps`` the attitude-error
    functional (5.18); ``0 <= theta <= 1``.  ``theta = 1`` is the goal (5.11).
    Ties go to +1.
    """
    vals = [nonnegative(v, n) for v, n in ((J_tau_plus, "J_tau_plus"), (J_tau_minus, "J_tau_minus"),
                                           (J_eps_plus, "J_eps_plus"), (J_eps_minus, "J_eps_minus"))]
    th = finite_float(theta, "theta")
    if not 0.0 <= th <= 1.0:
        raise ToolboxInputError("theta", f"must satisfy 0 <= theta <= 1, got {th}")
    jp = th * vals[0] + (1.0 - th) * vals[2]
    jm = th * vals[1] + (1.0 - th) * vals[3]
    return SelectionResult(1 if jp <= jm else -1, "weighted",
                           {"J_plus": jp, "J_minus": jm, "theta": th})


def _trapz(t, y) -> float:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[0] != t.shape[0] or t.shape[0] < 2:
        raise ToolboxInputError("t", "needs at least two samples matching the data's first axis")
    if np.any(np.diff(t) < 0):
        raise ToolboxInputError("t", "must be nondecreasing")
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def control_functional(t, tau) -> float:
    """(5.12): integral of tau^T tau dt by the trapezoidal rule; ``tau`` has shape (N, 3)."""
    tau = np.asarray(tau, dtype=float)
    return _trapz(t, np.sum(tau * tau, axis=1))


def attitude_error_functional(t, eps) -> float:
    """(5.18): integral of eps~^T eps~ dt by the trapezoidal rule; ``eps`` has shape (N, 3)."""
    eps = np.asarray(eps, dtype=float)
    return _trapz(t, np.sum(eps * eps, axis=1))
