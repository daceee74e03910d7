r"""Section 5.3: optimal choice of equilibrium from a linearized LQ problem.

The system (5.20)-(5.21)
------------------------
(5.20)-(5.21) is the *open-loop* rigid body with the actuator torque as input,
written in error coordinates for regulation (q_d = [1, 0], w_d = 0):

.. math::  \dot q = T(q)\,\omega, \qquad J\dot\omega = \tau_a - S(\omega) J \omega .

State ``x = [q (4), w (3)]``, input ``tau (3)``.  The model and its Jacobians are those of
the symbolic layer (:func:`toolbox.symbolic.rigid_body_model`, ``casadi.jacobian``);
:func:`toolbox.symbolic.rigid_body_linearization` evaluates them at
``(q, w) = (+-1, 0, 0)`` and gives (5.22)-(5.24):

.. math::  A_\pm = \begin{bmatrix} 0_{4\times4} & \tfrac12\begin{bmatrix}0_{1\times3}\\ \pm I\end{bmatrix}\\
                   0_{3\times4} & 0_{3\times3}\end{bmatrix},\qquad
           B = \begin{bmatrix}0_{4\times3}\\ J^{-1}\end{bmatrix}.

The rule takes A and B from there once per inertia (cached, :mod:`toolbox.selection.linear_models`)
and then works numerically: the transition matrix and the Gramian below come from them
(:class:`~toolbox.selection.linear_models.LQTerms`), for each equilibrium from its own linearization.

The first row of A vanishes ("a loss of eta"), so the LQ problem lives on
``z = [e, w]`` with ``e`` the 3-vector attitude error, ``e_dot = 1/2 w``,
``J w_dot = tau``.  (The - equilibrium gives ``eps_dot = -1/2 w``; in terms of
the rotated error ``e = -eps`` it is the same system, which is how the thesis
treats both directions with one model.)

Reading of the initial attitude error (``error_reading``)
---------------------------------------------------------
With ``theta = 2 acos(eta~) in [0, 2 pi]`` and the unit axis ``k`` of q~:

* ``"angle"`` (literal reading of "rotate by theta for the positive equilibrium
  and by theta - 2 pi for the opposite"): ``e0+ = (theta/2) k``,
  ``e0- = ((theta - 2 pi)/2) k``.  These are the small-angle values of eps for a
  rotation of the same length, so the rule sees the path length.  At
  ``theta = 0`` (or ``2 pi``) the axis of the full turn is undefined; we take it
  along ``w0`` (against ``w0``), the cheapest full turn.
* ``"eps"`` (the printed ``e(t0) = [1 - eta, +-eps]``): ``e0+ = eps~``,
  ``e0- = -eps~``.  Then ``|e_f+| = |e_f-|`` whenever ``w0 = 0`` and the rule
  reduces to the sign of eta.

The terminal-cost LQ problem (5.25)-(5.31), closed form
-------------------------------------------------------
Cost ``J = 1/2 e_f^T Q~ e_f + 1/2 int tau^T R tau dt`` (5.25), ``Q~`` the eps
block of Q (the eta row/column is dropped, as in (5.27), since eta is lost in the
linearization).  For a general linear system ``z_dot = A z + B u`` and terminal
weight ``Q_f`` the Pontryagin conditions (A.62)-(A.64) give
``lambda(t) = Phi(tf, t)^T Q_f z_f`` and ``u = -R^-1 B^T lambda``; inserting,

.. math::  z_f = \Phi(t_f,t_0) z_0 - W Q_f z_f \;\Rightarrow\;
           z_f = (I + W Q_f)^{-1}\Phi z_0,\qquad
           W = \int_{t_0}^{t_f}\Phi(t_f,s) B R^{-1}B^T\Phi(t_f,s)^T ds,

and the optimal cost ``1/2 z_f^T Q_f z_f + 1/2 (Q_f z_f)^T W (Q_f z_f)``
(:func:`terminal_lq`, W by Van Loan's matrix exponential; no Riccati equation), which the
rule evaluates on the symbolic linearization.
For the rigid body ``Phi z0 = [e0 + (tf/2) w0, w0]`` and the e-block of W is
``(tf^3/12) J^-1 R^-1 J^-1`` (from ``int_0^tf (tf - s)^2/4 ds = tf^3/12``), so

.. math::  e_{f\pm} = H^{-1}\Big[e_{0\pm} + \frac{t_f}{2}\,\omega_0\Big],\qquad
           H = I + \frac{t_f^3}{12} J^{-1}R^{-1}J^{-1}\tilde Q .          (5.33)-(5.34)

(The OCR prints (5.34) with 1/6 and (5.33) with ``w0 tf``; those follow if the
1/2 of the kinematics is kept in the costate (5.27) but dropped when
integrating (5.32).  The derivation above is consistent and is checked against
a numerical Riccati solution in the tests.  The thesis does not state the Q and R
of Table 5.2; the defaults here are identities.)  H must have rank 3; for
positive-semidefinite Q~ it always has (``J^-1 R^-1 J^-1 Q~`` has nonnegative
eigenvalues), so a rank-deficient H means an indefinite Q and raises
:class:`~toolbox.errors.ToolboxInputError`.

Decision (summary after (5.34)): if ``w0 = 0`` choose by the sign of eta
(``+`` for eta >= 0); otherwise choose the equilibrium with the smaller
``|e_f|``; an exact tie falls back to the sign of eta.

Closed-loop variant (``model="pd_plus"``)
-----------------------------------------
The rule is applied to PD+ (3.14), ``tau = -kp T_e^T e_q - kd w`` with
``T_e^T e_q+- = +-eps/2``.  Linearizing the closed loop at either equilibrium
(in the rotated error e) gives ``e_dot = w/2``, ``J w_dot = -kp/2 e - kd w``,
i.e. ``z_dot = A_cl z``, ``tau = -K z``, ``K = [kp/2 I, kd I]``; ``A_cl`` and ``K`` are the
symbolic layer's (:func:`toolbox.symbolic.closed_loop_linearization`), once per inertia and gains.  The predicted
energy ``P+- = int_0^tf tau^T tau dt = z0^T (int e^{A_cl^T s} K^T K e^{A_cl s} ds) z0``
(a Lyapunov equation; A_cl is Hurwitz) is then compared directly with the quantity of Table 5.2, and the
attitude-error functional (5.18) is predicted the same way, so the weighted
criterion (5.19) can be used via ``theta``.  This variant is an addition, not
the thesis's rule.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from ..validate import finite_float, inertia as _inertia, positive, spd3
from ..attitude.quaternion import to_angle_axis
from ..errors import ToolboxInputError
from ._common import error_state
from .linear_models import (  # noqa: F401  (re-exported: the rule's models live there)
    Linearization,
    LQTerms,
    TerminalLQ,
    _error_model,
    _key,
    _lq_terms,
    _pd_plus_error_model,
    _sign,
    closed_loop_gramians,
    linearize,
    lq_terms,
    pd_plus_model,
    pd_plus_rhs,
    rigid_body_model,
    rigid_body_rhs,
    terminal_lq,
)
from .result import SelectionResult

__all__ = [
    "ErrorReading",
    "OptimalModel",
    "rigid_body_model",
    "pd_plus_model",
    "rigid_body_rhs",
    "pd_plus_rhs",
    "Linearization",
    "linearize",
    "terminal_lq",
    "TerminalLQ",
    "h_matrix",
    "LQTerms",
    "lq_terms",
    "terminal_errors",
    "initial_errors",
    "closed_loop_prediction",
    "closed_loop_gramians",
    "optimal_rule",
]


class ErrorReading(str, Enum):
    """How the initial error of the Section 5.3 rule is read from q~: the rotation angle or eps~."""

    ANGLE = "angle"  #: e0+ = (theta/2) k, e0- = ((theta - 2 pi)/2) k
    EPS = "eps"  #: e0+- = +-eps~


class OptimalModel(str, Enum):
    """The model of the Section 5.3 rule: the open-loop LQ terminal error (5.33), or linearized PD+."""

    LQ = "lq"  #: the thesis's rule: open-loop LQ terminal error (5.33)
    PD_PLUS = "pd_plus"  #: variant: linearized PD+ closed-loop energy prediction


def _enum(cls, value, field):
    try:
        return cls(value)
    except ValueError:
        raise ToolboxInputError(field, f"unknown value {value!r}; expected one of "
                                       f"{[m.value for m in cls]}") from None


def _weights(Q, R):
    if Q is None:
        Qt = np.eye(3)
    else:
        Qa = np.asarray(Q, dtype=float)
        if Qa.shape in ((3,), (4,)):
            Qa = np.diag(Qa)
        if Qa.shape == (4, 4):
            Qa = Qa[1:, 1:]  # eta row/column: eta is lost in the linearization (5.27)
        if Qa.shape != (3, 3):
            raise ToolboxInputError("Q", f"must be 3 or 4 weights or a 3x3/4x4 matrix, got shape {Qa.shape}")
        if not np.all(np.isfinite(Qa)):
            raise ToolboxInputError("Q", "must be finite")
        if not np.allclose(Qa, Qa.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(Qa).max())):
            raise ToolboxInputError("Q", "must be symmetric")
        Qt = Qa
    Rm = np.eye(3) if R is None else spd3(R, "R")  # 3 values or 3x3, SPD (a weight: no triangle inequality)
    return Qt, Rm


def h_matrix(inertia, t_final, Q=None, R=None, *, sign: int = 1) -> np.ndarray:
    """H of (5.34), ``I + W_ee Q~`` with the Gramian of the symbolic linearization; raises if rank(H) < 3.

    For the rigid body ``W_ee = (tf^3/12) J^-1 R^-1 J^-1`` (module docstring), the same for both equilibria.
    """
    J = _inertia(inertia, "inertia")
    tf = positive(t_final, "t_final")
    Qt, Rm = _weights(Q, R)
    return lq_terms(J, tf, Qt, Rm, _sign(sign)).H

def initial_errors(q, w, reading: ErrorReading) -> tuple[np.ndarray, np.ndarray]:
    """(e0+, e0-) for the two directions of rotation under ``reading``."""
    if reading is ErrorReading.EPS:
        return q[1:].copy(), -q[1:]
    theta, k = to_angle_axis(q)
    wn = float(np.linalg.norm(w))
    if float(np.linalg.norm(q[1:])) < 1e-15 and wn > 0.0:
        k = w / wn if q[0] > 0 else -w / wn
    return 0.5 * theta * k, 0.5 * (theta - 2.0 * math.pi) * k


def terminal_errors(e0_plus, e0_minus, w0, lq_plus: LQTerms, lq_minus: LQTerms):
    """e_f+- of (5.33): ``H^-1 (Phi z0)_e`` (``= H^-1 [e0+- + (tf/2) w0]`` for the rigid body)."""
    w0 = np.asarray(w0, dtype=float)
    out = []
    for e0, lq in ((e0_plus, lq_plus), (e0_minus, lq_minus)):
        out.append(np.linalg.solve(lq.H, lq.Phi[:3, :3] @ e0 + lq.Phi[:3, 3:] @ w0))
    return out[0], out[1]


def closed_loop_prediction(e0, w0, inertia, kp, kd, t_final, *, sign: int = 1) -> tuple[float, float]:
    """Linearized PD+ prediction of (int tau^T tau, int e^T e) over [0, tf] from (e0, w0).

    The linearization is that of the symbolic layer at equilibrium ``sign``, in the rotated error e.
    """
    J = _inertia(inertia, "inertia")
    G_tau, G_eps = closed_loop_gramians(_key(J), float(kp), float(kd), float(t_final), _sign(sign))
    z0 = np.concatenate((e0, w0))
    return float(z0 @ G_tau @ z0), float(z0 @ G_eps @ z0)


def rule_options(inertia, kp, kd, t_final, error_reading, model, theta, Q, R):
    """Validated options of the optimal rule, shared by the scalar and batched forms.

    Returns (J, kp, kd, tf, reading, model, theta, Q~, R, (lq+, lq-)) with the :class:`LQTerms`
    of both equilibria (H of (5.34) among them).
    """
    J = _inertia(inertia, "inertia")
    kp = positive(kp, "kp")
    kd = positive(kd, "kd")
    tf = positive(t_final, "t_final")
    reading = _enum(ErrorReading, error_reading, "error_reading")
    mdl = _enum(OptimalModel, model, "model")
    th = finite_float(theta, "theta")
    if not 0.0 <= th <= 1.0:
        raise ToolboxInputError("theta", f"must satisfy 0 <= theta <= 1, got {th}")
    Qt, Rm = _weights(Q, R)
    return J, kp, kd, tf, reading, mdl, th, Qt, Rm, (lq_terms(J, tf, Qt, Rm, 1), lq_terms(J, tf, Qt, Rm, -1))


def optimal_rule(q0, w0, inertia=(4.35, 4.33, 3.664), *, kp: float = 1.0, kd: float = 2.0,
                 t_final: float = 30.0, Q=None, R=None, error_reading: ErrorReading | str = "angle",
                 model: OptimalModel | str = "lq", theta: float = 1.0, q_d=None) -> SelectionResult:
    """Optimal equilibrium choice of Section 5.3.

    Parameters
    ----------
    q0, w0 : initial error quaternion q~(t0) and angular-velocity error [rad/s]
        (``q_d``: desired attitude, if q0 is the attitude).
    inertia : J (3 principal moments or 3x3), default Section 2.8.1.
    kp, kd : PD+ gains the choice is made for (Table 5.2: 1, 2).  Used by
        ``model="pd_plus"``; the thesis's LQ rule does not depend on them.
    t_final : horizon tf [s] (Table 5.2: 30).
    Q, R : LQ weights (default identity); Q 3 or 4 weights / 3x3 or 4x4 (eta row dropped).
    error_reading : ``"angle"`` or ``"eps"`` (module docstring).
    model : ``"lq"`` (thesis, (5.33)-(5.34)) or ``"pd_plus"`` (linearized closed-loop energy).
    theta : weight of (5.19) for ``model="pd_plus"`` (1: energy only).

    Notes
    -----
    ``evidence`` has ``e_f_plus``, ``e_f_minus`` (vectors), their norms, the LQ
    costs ``J_plus``/``J_minus``, ``H``, and for ``pd_plus`` the predictions
    ``P_plus``/``P_minus`` and ``Jeps_plus``/``Jeps_minus``.
    """
    q, w = error_state(q0, w0, q_d)
    J, kp, kd, tf, reading, mdl, th, Qt, Rm, lq = rule_options(inertia, kp, kd, t_final, error_reading, model,
                                                                theta, Q, R)
    e0p, e0m = initial_errors(q, w, reading)
    efp, efm = terminal_errors(e0p, e0m, w, *lq)
    # optimal LQ costs (5.25) from the Gramian form: 1/2 e^T Q e + 1/2 nu^T W_ee nu
    costs = [0.5 * e @ Qt @ e + 0.5 * (Qt @ e) @ t.W_ee @ (Qt @ e) for e, t in zip((efp, efm), lq)]
    H = lq[0].H
    eta = float(q[0])
    ev = {
        "eta": eta, "error_reading": reading.value, "model": mdl.value, "t_final": tf, "kp": kp, "kd": kd,
        "e0_plus": e0p, "e0_minus": e0m, "e_f_plus": efp, "e_f_minus": efm,
        "e_f_plus_norm": float(np.linalg.norm(efp)), "e_f_minus_norm": float(np.linalg.norm(efm)),
        "J_plus": float(costs[0]), "J_minus": float(costs[1]), "H": H,
    }
    fallback = 1 if eta >= 0.0 else -1
    if mdl is OptimalModel.LQ:
        a, b = ev["e_f_plus_norm"], ev["e_f_minus_norm"]
        if not np.any(w != 0.0) or a == b:
            choice, why = fallback, "sign(eta)"
        else:
            choice, why = (1 if a < b else -1), "|e_f|"
    else:
        pp, jp = closed_loop_prediction(e0p, w, J, kp, kd, tf, sign=1)
        pm, jm = closed_loop_prediction(e0m, w, J, kp, kd, tf, sign=-1)
        ev.update(P_plus=pp, P_minus=pm, Jeps_plus=jp, Jeps_minus=jm)
        sp, sm = th * pp + (1 - th) * jp, th * pm + (1 - th) * jm
        if sp == sm:
            choice, why = fallback, "sign(eta)"
        else:
            choice, why = (1 if sp < sm else -1), "predicted energy"
    ev["decided_by"] = why
    return SelectionResult(choice, f"optimal/{mdl.value}/{reading.value}", ev)
