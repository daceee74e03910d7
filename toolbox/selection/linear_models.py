r"""The linear models of the Section 5.3 rule, from the symbolic layer, and the terminal-cost LQ algebra.

The rule's models are those of :mod:`toolbox.symbolic`: the rigid body (5.20)-(5.21) linearized
at either equilibrium (5.22)-(5.24), and for the PD+ variant the linearized PD+ closed loop.
They are evaluated once per inertia (and gains, horizon and R), cached, and then used with
NumPy alone, in the rotated error ``e = s eps`` of the equilibrium ``s``
(:mod:`toolbox.selection.optimal` explains the rule).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..validate import inertia as _inertia, positive
from ..core.quaternion import kinematics as _kinematics, skew as _skew
from ..errors import ToolboxInputError

__all__ = [
    "rigid_body_model", "pd_plus_model", "rigid_body_rhs", "pd_plus_rhs", "Linearization", "linearize",
    "terminal_lq", "TerminalLQ", "LQTerms", "lq_terms", "closed_loop_gramians",
]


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
