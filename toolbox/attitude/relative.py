r"""Relative attitude of a follower with respect to a leader (thesis Section 2.6.3, (2.86)-(2.92)).

Notation (the OCR of the thesis loses hats, signs and sub/superscripts; each equation below is
our reading, checked against its neighbours and re-derived from (2.82)-(2.83)):

* ``q_l = q_{i,lb}`` and ``q_f = q_{i,fb}``: leader and follower body attitudes relative to the
  inertial frame; ``omega_l = omega^{lb}_{i,lb}``, ``omega_f = omega^{fb}_{i,fb}`` their body rates.
* Relative attitude (2.86): ``q = q_{lb,fb} = q_l^* (x) q_f``, so ``R(q) = R^{lb}_{fb}`` and
  ``R := R^{fb}_{lb} = R(q)^T`` (the package convention ``R(q_ab) = R^a_b``).
* Relative rate (2.88): ``omega = omega^{fb}_{lb,fb} = omega_f - R omega_l``, in the follower body
  frame.
* Relative kinematics: (2.82) applied to the relative quaternion, ``q_dot = T(q) omega``.
* Relative dynamics (2.87), with ``W = R omega_l`` (the leader's rate in the follower body frame):

  .. math:: J_f\dot\omega + J_f S(W)\omega - J_f R J_l^{-1} S(\omega_l) J_l \omega_l
            + S(\omega + W) J_f (\omega + W) = \Upsilon_d + \Upsilon_a

  It follows from (2.83) for both bodies and ``dR/dt = -S(omega) R``:
  ``omega_dot = omega_f_dot + S(omega) W - R omega_l_dot``.
* Relative torques (2.89): ``Upsilon_d = tau_f^d - J_f R J_l^{-1} tau_l^d`` and
  ``Upsilon_a = tau_f^a - J_f R J_l^{-1} tau_l^a``.
* Compact form (2.90): ``J_f omega_dot + C_r(omega) omega + n_r(omega) = Upsilon_d + Upsilon_a``, with

  .. math:: C_r(\omega) = J_f S(W) + S(W) J_f - S\big(J_f(\omega + W)\big) \qquad (2.91)

  skew-symmetric (each of its two parts is), and

  .. math:: n_r(\omega) = S(W) J_f W - J_f R J_l^{-1} S(\omega_l) J_l \omega_l \qquad (2.92)

  Expanding ``S(omega + W) J_f (omega + W)`` shows that (2.90)-(2.92) is (2.87) term by term.

The model needs the leader's body rate ``omega_l(t)`` and torque ``tau_l`` as inputs; the
leader's attitude enters only through ``R = R(q)^T``.  :func:`leader_relative_rhs` closes it with
the leader's own Euler equation (2.83) for ``omega_l``.
"""

from __future__ import annotations

import numpy as np

from ..validate import unit_quaternion, vector
from ..errors import ToolboxInputError
from .dynamics import RigidBody
from ..core.quaternion import (
    kinematics as _kinematics,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
    skew as _skew,
)

__all__ = [
    "relative_attitude",
    "relative_rate",
    "relative_state",
    "absolute_follower_state",
    "relative_torque",
    "coriolis_matrix",
    "nonlinear_term",
    "relative_acceleration",
    "relative_rhs",
    "leader_relative_rhs",
]


def _as_body(b) -> RigidBody:
    return b if isinstance(b, RigidBody) else RigidBody(b)


def _R_fb_lb(q) -> np.ndarray:
    """``R^{fb}_{lb} = R(q)^T`` of the direction of q (an integrated q may leave |q| = 1 by rounding,
    and a solver's trial stages by more; the rotation is that of q/|q|)."""
    q = vector(q, "q", 4)
    n = float(np.linalg.norm(q))
    if not n > 0.0:
        raise ToolboxInputError("q", "must be nonzero")
    return _rotation_matrix(q / n).T


def relative_attitude(q_l, q_f) -> np.ndarray:
    """Relative attitude (2.86): ``q_{lb,fb} = q_{i,lb}^* (x) q_{i,fb}``.

    Parameters
    ----------
    q_l, q_f : array_like, shape (4,)
        Leader and follower body attitudes relative to the inertial frame (scalar first, unit).

    Returns
    -------
    numpy.ndarray, shape (4,)
        The follower body frame relative to the leader body frame.
    """
    return _qmul(_qconj(unit_quaternion(q_l, "q_l")), unit_quaternion(q_f, "q_f"))


def relative_rate(q_l, omega_l, q_f, omega_f) -> np.ndarray:
    """Relative angular velocity (2.88): ``omega = omega_f - R^{fb}_{lb} omega_l`` (follower body frame).

    Parameters
    ----------
    q_l, omega_l : array_like
        Leader attitude (4,) and body rate ``omega^{lb}_{i,lb}`` (3,) [rad/s].
    q_f, omega_f : array_like
        Follower attitude (4,) and body rate ``omega^{fb}_{i,fb}`` (3,) [rad/s].

    Returns
    -------
    numpy.ndarray, shape (3,)
        ``omega^{fb}_{lb,fb}`` [rad/s].
    """
    q = relative_attitude(q_l, q_f)
    return vector(omega_f, "omega_f", 3) - _rotation_matrix(q).T @ vector(omega_l, "omega_l", 3)


def relative_state(x_l, x_f) -> np.ndarray:
    """``[q, omega]`` of (2.86) and (2.88) from the absolute states ``x_s = [q_{i,sb}, omega^{sb}_{i,sb}]``."""
    x_l, x_f = vector(x_l, "x_l", 7), vector(x_f, "x_f", 7)
    return np.concatenate((relative_attitude(x_l[0:4], x_f[0:4]), relative_rate(x_l[0:4], x_l[4:7], x_f[0:4], x_f[4:7])))


def absolute_follower_state(x_l, x_rel) -> np.ndarray:
    """Inverse of :func:`relative_state`: ``q_f = q_l (x) q`` (2.86) and ``omega_f = omega + R^{fb}_{lb} omega_l`` (2.88)."""
    x_l, x_rel = vector(x_l, "x_l", 7), vector(x_rel, "x_rel", 7)
    q = unit_quaternion(x_rel[0:4], "q")
    return np.concatenate((_qmul(unit_quaternion(x_l[0:4], "q_l"), q), x_rel[4:7] + _rotation_matrix(q).T @ x_l[4:7]))


def relative_torque(q, tau_l, tau_f, leader, follower) -> np.ndarray:
    """Relative torque (2.89): ``Upsilon = tau_f - J_f R^{fb}_{lb} J_l^{-1} tau_l``.

    The same map gives the perturbation ``Upsilon_d`` from the disturbance torques and the
    actuator part ``Upsilon_a`` from the actuator torques; it is linear in the torques.

    Parameters
    ----------
    q : array_like, shape (4,)
        Relative attitude (2.86).
    tau_l, tau_f : array_like, shape (3,)
        Leader torque in the leader body frame and follower torque in the follower body frame [N m].
    leader, follower : RigidBody or inertia
        The two bodies (``J_l``, ``J_f``).
    """
    Jl, Jf = _as_body(leader), _as_body(follower)
    R = _R_fb_lb(q)
    return vector(tau_f, "tau_f", 3) - Jf.J_B @ (R @ (Jl.J_inv @ vector(tau_l, "tau_l", 3)))


def coriolis_matrix(q, omega, omega_l, follower) -> np.ndarray:
    """``C_r(omega)`` of (2.91): ``J_f S(W) + S(W) J_f - S(J_f (omega + W))`` with ``W = R^{fb}_{lb} omega_l``.

    Skew-symmetric, so ``omega^T C_r(omega) omega = 0``.
    """
    Jf = _as_body(follower).J_B
    W = _R_fb_lb(q) @ vector(omega_l, "omega_l", 3)
    SW = _skew(W)
    return Jf @ SW + SW @ Jf - _skew(Jf @ (vector(omega, "omega", 3) + W))


def nonlinear_term(q, omega_l, leader, follower) -> np.ndarray:
    """``n_r`` of (2.92): ``S(W) J_f W - J_f R^{fb}_{lb} J_l^{-1} S(omega_l) J_l omega_l``, ``W = R^{fb}_{lb} omega_l``.

    It does not depend on the relative rate ``omega`` (the thesis's argument notwithstanding).
    """
    Jl, Jf = _as_body(leader), _as_body(follower)
    R = _R_fb_lb(q)
    wl = vector(omega_l, "omega_l", 3)
    W = R @ wl
    return np.cross(W, Jf.J_B @ W) - Jf.J_B @ (R @ (Jl.J_inv @ np.cross(wl, Jl.J_B @ wl)))


def relative_acceleration(q, omega, omega_l, upsilon, leader, follower) -> np.ndarray:
    """``omega_dot`` from (2.90): ``J_f^{-1} (Upsilon - C_r(omega) omega - n_r)``.

    Parameters
    ----------
    q, omega : array_like
        Relative attitude (2.86) and rate (2.88).
    omega_l : array_like, shape (3,)
        Leader body rate ``omega^{lb}_{i,lb}``.
    upsilon : array_like, shape (3,)
        Total relative torque ``Upsilon_d + Upsilon_a`` (2.89) [N m].
    leader, follower : RigidBody or inertia
    """
    Jf = _as_body(follower)
    Cr = coriolis_matrix(q, omega, omega_l, Jf)
    nr = nonlinear_term(q, omega_l, leader, Jf)
    return Jf.J_inv @ (vector(upsilon, "upsilon", 3) - Cr @ vector(omega, "omega", 3) - nr)


def relative_rhs(x_rel, omega_l, upsilon, leader, follower) -> np.ndarray:
    """Right-hand side of the relative model: ``q_dot = T(q) omega`` (2.82) and (2.90).

    Parameters
    ----------
    x_rel : array_like, shape (7,)
        ``[q, omega]`` of (2.86), (2.88).
    omega_l : array_like, shape (3,)
        Leader body rate at this instant (an input of the model).
    upsilon : array_like, shape (3,)
        Relative torque (2.89).
    leader, follower : RigidBody or inertia

    Returns
    -------
    numpy.ndarray, shape (7,)
    """
    x = vector(x_rel, "x_rel", 7)
    out = np.empty(7)
    out[0:4] = _kinematics(x[0:4], x[4:7])
    out[4:7] = relative_acceleration(x[0:4], x[4:7], omega_l, upsilon, leader, follower)
    return out


def leader_relative_rhs(x, tau_l, tau_f, leader, follower) -> np.ndarray:
    """The relative model closed with the leader's rate: state ``[q, omega, omega_l]`` (10,).

    ``omega_l_dot`` from (2.83), ``J_l omega_l_dot = -S(omega_l) J_l omega_l + tau_l``, and the relative
    part from :func:`relative_rhs` with ``Upsilon`` of (2.89).  ``tau_l`` is in the leader body frame,
    ``tau_f`` in the follower body frame (total torques: actuator plus disturbance).
    """
    x = vector(x, "x", 10)
    Jl, Jf = _as_body(leader), _as_body(follower)
    wl = x[7:10]
    tl = vector(tau_l, "tau_l", 3)
    ups = relative_torque(x[0:4], tl, tau_f, Jl, Jf)
    out = np.empty(10)
    out[0:7] = relative_rhs(x[0:7], wl, ups, Jl, Jf)
    out[7:10] = Jl.J_inv @ (tl - np.cross(wl, Jl.J_B @ wl))
    return out
