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

The rule takes A and B from there once per inertia (cached) and then works numerically:
the transition matrix and the Gramian below come from them (:class:`LQTerms`), for each
equilibrium from its own linearization.

The first row of A vanishes ("a loss of eta"), so the LQ problem lives on
``z = [e, w]`` with ``e`` the 3-vector attitude error, ``e_dot = 1/2 w``,
``J w_dot = tau``.  (The - equilibrium gives ``eps_dot = -1/2 w``; in terms of
the rotated error ``e = -eps`` it is the same system, which is how the thesis
treats both directions with one model.)

Reading of the initial attitude error (``error_reading``)
--------------------------------------------------------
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
------------------------------------------------------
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
----------------------------------------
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

import functools
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
import scipy.linalg as sla

from .._validate import finite_float, inertia as _inertia, positive
from ..attitude.quaternion import _kinematics, _skew, to_angle_axis
from ..errors import ToolboxInputError
from ._common import error_state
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
    ANGLE = "angle"  #: e0+ = (theta/2) k, e0- = ((theta - 2 pi)/2) k
    EPS = "eps"  #: e0+- = +-eps~


class OptimalModel(str, Enum):
    LQ = "lq"  #: the thesis's rule: open-loop LQ terminal error (5.33)
    PD_PLUS = "pd_plus"  #: variant: linearized PD+ closed-loop energy prediction


def _enum(cls, value, field):
    try:
        return cls(value)
    except ValueError:
        raise ToolboxInputError(field, f"unknown value {value!r}; expected one of "
                                       f"{[m.value for m in cls]}") from None


# --------------------------------------------------------------------------
# the symbolic models (toolbox.symbolic) and their linearization (5.22)-(5.24)
# --------------------------------------------------------------------------
def rigid_body_model() -> dict:
    """(5.20)-(5.21): the rigid body with torque input, :func:`toolbox.symbolic.rigid_body_model`.

    Returns the cached dict of named ``ca.Function`` ``f(x, tau, J)``, ``A``, ``B``.
    """
    from .. import symbolic

    return symbolic.rigid_body_model()


def pd_plus_model() -> dict:
    """PD+ (3.15) for regulation in closed loop with (5.20)-(5.21), :func:`toolbox.symbolic.pd_plus_model`.

    Returns the cached dict of named ``ca.Function`` ``f(x, J, kp, kd, s)``, ``A``, ``tau``.
    """
    from .. import symbolic

    return symbolic.pd_plus_model()


def rigid_body_rhs(x, tau, J) -> np.ndarray:
    """NumPy right-hand side of (5.20)-(5.21) (independent of the CasADi model)."""
    x = np.asarray(x, dtype=float)
    w = x[4:7]
    J = np.asarray(J, dtype=float)
    qdot = _kinematics(x[0:4], w)
    wdot = np.linalg.solve(J, np.asarray(tau, dtype=float) - _skew(w) @ (J @ w))
    return np.concatenate((qdot, wdot))


def pd_plus_rhs(x, J, kp, kd, s) -> np.ndarray:
    """NumPy right-hand side of PD+ (3.15) in closed loop with (5.20)-(5.21), ``tau = -kp s eps/2 - kd w``."""
    x = np.asarray(x, dtype=float)
    tau = -kp * s * x[1:4] / 2.0 - kd * x[4:7]
    return rigid_body_rhs(x, tau, J)


@dataclass(frozen=True)
class Linearization:
    """Linearization at ``q = [sign, 0, 0, 0]``, ``w = 0``.

    ``A`` (7x7), ``B`` (7x3; 7x0 for the closed loop, which has no input), and
    ``ss``: the same as a ``control.StateSpace`` with C = I, D = 0 (the closed
    loop gets one dummy all-zero input column, since python-control needs one).
    """

    sign: int
    A: np.ndarray
    B: np.ndarray
    ss: object
    closed_loop: bool


def _sign(sign) -> int:
    if sign not in (1, -1) or isinstance(sign, bool):
        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    return int(sign)


def _pd_packed(kp, kd) -> np.ndarray:
    """Packed PD+ parameters (the layout of :meth:`toolbox.control.law.Controller.packed`)."""
    p = np.zeros(10)
    p[0], p[1], p[9] = kp, kd, math.inf
    return p


def linearize(inertia, sign: int = 1, *, closed_loop: bool = False, kp: float = 1.0,
              kd: float = 2.0) -> Linearization:
    """(5.22)-(5.24) at the equilibrium ``sign``, from :mod:`toolbox.symbolic`.

    ``closed_loop=True`` linearizes PD+ (3.15) with gains kp, kd instead
    (regulating to the same equilibrium); then ``B`` is 7x0.
    """
    from .. import symbolic

    J = _inertia(inertia, "inertia")
    sign = _sign(sign)
    if closed_loop:
        kp = positive(kp, "kp")
        kd = positive(kd, "kd")
        lin, _ = symbolic.closed_loop_linearization(symbolic.LAW_PD, (5, 5, 5), _pd_packed(kp, kd), J, sign,
                                                    reduced=False, state_space=True)
    else:
        lin = symbolic.rigid_body_linearization(J, sign, state_space=True)
    return Linearization(sign, lin.A, lin.B, lin.ss, closed_loop)


def _key(M) -> tuple:
    return tuple(np.asarray(M, dtype=float).ravel().tolist())


@functools.lru_cache(maxsize=256)
def _error_model(J_key: tuple, sign: int):
    """(A, B) of (5.22)-(5.24) on ``z = [e, w]``, ``e = sign eps`` the rotated error, from the symbolic layer.

    Both equilibria give ``e_dot = w/2``, ``J w_dot = tau``; the rule uses each one's own linearization.
    """
    from .. import symbolic

    lin = symbolic.rigid_body_linearization(np.array(J_key).reshape(3, 3), sign, reduced=True)
    D = np.diag([float(sign)] * 3 + [1.0] * 3)
    return D @ lin.A @ D, D @ lin.B


@functools.lru_cache(maxsize=256)
def _lq_terms(J_key: tuple, R_key: tuple, t_final: float, sign: int):
    """``(Phi(tf, 0), W)`` of the terminal-cost LQ problem on the linearization of equilibrium ``sign``."""
    A, B = _error_model(J_key, sign)
    Rm = np.array(R_key).reshape(3, 3)
    G = B @ np.linalg.solve(Rm, B.T)
    if not np.any(A @ A):
        # A^2 = 0 (the rigid body, (5.24)): Phi(t) = I + t A, and the Gramian integral is a cubic in T
        T = float(t_final)
        Phi = np.eye(A.shape[0]) + T * A
        W = T * G + 0.5 * T * T * (A @ G + G @ A.T) + T**3 / 3.0 * (A @ G @ A.T)
    else:
        W, Phi = _van_loan(A, G, t_final)
    W.setflags(write=False)
    Phi.setflags(write=False)
    return Phi, W


@functools.lru_cache(maxsize=256)
def _pd_plus_error_model(J_key: tuple, kp: float, kd: float, sign: int):
    """``(A_cl, K)`` of PD+ (3.15) linearized at equilibrium ``sign``, on ``z = [e, w]``, ``e = sign eps``."""
    from .. import symbolic

    lin, K = symbolic.closed_loop_linearization(symbolic.LAW_PD, (5, 5, 5), _pd_packed(kp, kd),
                                                np.array(J_key).reshape(3, 3), sign)
    D = np.diag([float(sign)] * 3 + [1.0] * 3)
    return D @ lin.A @ D, K @ D


@functools.lru_cache(maxsize=256)
def closed_loop_gramians(J_key: tuple, kp: float, kd: float, t_final: float, sign: int = 1):
    """The two 6x6 finite-horizon Gramians (energy ``K^T K``, attitude ``diag(I, 0)``) of the linearized PD+ loop.

    ``P = z0^T G_tau z0 = int_0^tf tau^T tau dt`` and ``J_eps = z0^T G_eps z0 = int_0^tf e^T e dt`` for
    ``z0 = [e0, w0]``; ``J_key`` is the inertia as a flat tuple.
    """
    A, K = _pd_plus_error_model(J_key, kp, kd, sign)
    # A is Hurwitz for kp, kd > 0 (PD+ linearization), so the finite-horizon Gramian is
    # X - e^{A^T T} X e^{A T} with A^T X + X A = -Qc; this avoids the cancellation of the
    # Van Loan form, whose -A^T block grows like e^{|Re lambda| T}.
    Phi = sla.expm(A * float(t_final))
    E = np.zeros((6, 6))
    E[:3, :3] = np.eye(3)
    out = []
    for Qc in (K.T @ K, E):
        X = sla.solve_continuous_lyapunov(A.T, -Qc)
        G = X - Phi.T @ X @ Phi
        G.setflags(write=False)
        out.append(G)
    return tuple(out)


# --------------------------------------------------------------------------
# terminal-cost LQ, general closed form
# --------------------------------------------------------------------------
def _van_loan(A, G, T):
    """int_0^T e^{A s} G e^{A^T s} ds and e^{A T}, by one matrix exponential."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = G
    M[n:, n:] = A.T
    F = sla.expm(M * T)
    Phi = F[n:, n:].T
    return Phi @ F[:n, n:], Phi


@dataclass(frozen=True)
class TerminalLQ:
    """Solution of ``min 1/2 z_f^T Q_f z_f + 1/2 int u^T R u`` for ``z_dot = A z + B u``."""

    z_f: np.ndarray
    cost: float
    W: np.ndarray  #: the R^-1-weighted reachability Gramian over [t0, tf]
    Phi: np.ndarray  #: Phi(tf, t0)
    nu: np.ndarray  #: Q_f z_f = lambda(tf); u(t) = -R^-1 B^T Phi(tf, t)^T nu


def terminal_lq(A, B, Qf, R, z0, t_final) -> TerminalLQ:
    """General terminal-cost LQ closed form (see the module docstring)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    Qf = np.asarray(Qf, dtype=float)
    R = np.asarray(R, dtype=float)
    z0 = np.asarray(z0, dtype=float)
    T = positive(t_final, "t_final")
    W, Phi = _van_loan(A, B @ np.linalg.solve(R, B.T), T)
    n = A.shape[0]
    Hz = np.eye(n) + W @ Qf
    if np.linalg.matrix_rank(Hz) < n:
        raise ToolboxInputError("Q", "I + W Q_f is rank-deficient; the LQ problem has no unique stationary point")
    z_f = np.linalg.solve(Hz, Phi @ z0)
    nu = Qf @ z_f
    cost = 0.5 * z_f @ Qf @ z_f + 0.5 * nu @ W @ nu
    return TerminalLQ(z_f, float(cost), W, Phi, nu)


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
    Rm = np.eye(3) if R is None else _inertia(R, "R")  # same checks: 3 values or 3x3, SPD
    return Qt, Rm


@dataclass(frozen=True)
class LQTerms:
    """The terminal-cost LQ problem (5.25) on the linearization (5.22)-(5.24) of one equilibrium.

    ``Phi = Phi(tf, t0)`` and ``W`` (the R^-1-weighted Gramian) of ``z = [e, w]``; ``W_ee`` its e block
    and ``H = I + W_ee Q~`` of (5.34), so ``e_f = H^-1 (Phi z0)_e`` (5.33).
    """

    H: np.ndarray
    Phi: np.ndarray
    W_ee: np.ndarray


def _h_checked(H) -> np.ndarray:
    s = np.linalg.svd(H, compute_uv=False)
    if s[-1] <= 1e-12 * s[0]:
        raise ToolboxInputError("Q", f"H (5.34) is rank-deficient (rank {int(np.sum(s > 1e-12 * s[0]))} < 3, "
                                     f"singular values {s}); choose Q, R, t_final with rank(H) = 3")
    return H


def lq_terms(J, tf, Qt, Rm, sign: int = 1) -> LQTerms:
    """:class:`LQTerms` of equilibrium ``sign`` for validated J, tf, Q~, R (computed once per J, R, tf)."""
    Phi, W = _lq_terms(_key(J), _key(Rm), float(tf), int(sign))
    W_ee = W[:3, :3]
    return LQTerms(_h_checked(np.eye(3) + W_ee @ Qt), Phi, W_ee)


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
