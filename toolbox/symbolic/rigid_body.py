r"""The rigid body (2.82)-(2.85) in CasADi.

* :func:`body_rate_dot` -- Euler's equation (2.83), :math:`J\dot\omega = -S(\omega)J\omega + \tau`;
* :func:`rigid_body_rhs` -- the state equation (2.82)-(2.83) of ``x = [q (4), omega (3)]``;
* :func:`orbit_relative_rate` and :func:`orbit_relative_rate_dot` -- the orbit-relative form (2.84)-(2.85);
* :func:`rigid_body_model` and :func:`orbit_relative_model` -- the same as ``ca.Function`` objects with their
  Jacobians, built once per process.
"""

from __future__ import annotations

import functools

import casadi as ca

from .quaternion import quat_kinematics, rotation_matrix

__all__ = [
    "body_rate_dot",
    "rigid_body_rhs",
    "orbit_relative_rate",
    "orbit_relative_rate_dot",
    "rigid_body_model",
    "orbit_relative_model",
]


def body_rate_dot(w, tau, J):
    r"""Angular acceleration from Euler's equation (2.83).

    Parameters
    ----------
    w : casadi vector (3,), :math:`\omega^b_{i,b}`
    tau : casadi vector (3,), total torque :math:`\tau^a + \tau^d`
    J : casadi matrix (3, 3), symmetric positive definite inertia

    Returns
    -------
    casadi vector (3,)
        :math:`\dot\omega = J^{-1}(\tau - S(\omega) J \omega)`.
    """
    return ca.solve(J, tau - ca.cross(w, ca.mtimes(J, w)))


def rigid_body_rhs(q, w, tau, J):
    r"""Right-hand side of the rigid body (2.82)-(2.83) for ``x = [q, omega]``.

    Parameters
    ----------
    q : casadi vector (4,), attitude :math:`q_{ib}`
    w : casadi vector (3,), :math:`\omega^b_{i,b}`
    tau : casadi vector (3,), total torque
    J : casadi matrix (3, 3)

    Returns
    -------
    casadi vector (7,)
        :math:`[T(q)\omega;\ J^{-1}(\tau - S(\omega)J\omega)]`.
    """
    return ca.vertcat(quat_kinematics(q, w), body_rate_dot(w, tau, J))


def orbit_relative_rate(q_ob, w_ib, w_io_o):
    r"""Orbit-relative angular velocity :math:`\omega^b_{o,b} = \omega^b_{i,b} - R^b_o\,\omega^o_{i,o}` (2.84).

    Parameters
    ----------
    q_ob : casadi vector (4,), attitude of the body relative to the orbit frame
    w_ib : casadi vector (3,), inertial angular velocity in the body frame
    w_io_o : casadi vector (3,), orbit-frame angular velocity in the orbit frame

    Returns
    -------
    casadi vector (3,)
    """
    return w_ib - ca.mtimes(rotation_matrix(q_ob).T, w_io_o)


def orbit_relative_rate_dot(q_ob, w_ob, w_io_o, wdot_io_o, tau, J):
    r"""Orbit-relative angular acceleration of (2.85).

    .. math:: J\dot\omega^b_{o,b} = -S(\omega^b_{i,b}) J \omega^b_{i,b}
              + J S(\omega^b_{o,b}) R^b_o \omega^o_{i,o} - J R^b_o \dot\omega^o_{i,o} + \tau,
              \qquad \omega^b_{i,b} = \omega^b_{o,b} + R^b_o\omega^o_{i,o}.

    Parameters
    ----------
    q_ob : casadi vector (4,)
    w_ob : casadi vector (3,), :math:`\omega^b_{o,b}`
    w_io_o, wdot_io_o : casadi vectors (3,), orbit rate and its derivative, orbit frame
    tau : casadi vector (3,), total torque
    J : casadi matrix (3, 3)

    Returns
    -------
    casadi vector (3,)
    """
    R_bo = rotation_matrix(q_ob).T
    w_io_b = ca.mtimes(R_bo, w_io_o)
    w_ib = w_ob + w_io_b
    rhs = (-ca.cross(w_ib, ca.mtimes(J, w_ib)) + ca.mtimes(J, ca.cross(w_ob, w_io_b))
           - ca.mtimes(J, ca.mtimes(R_bo, wdot_io_o)) + tau)
    return ca.solve(J, rhs)


@functools.lru_cache(maxsize=None)
def rigid_body_model() -> dict:
    r"""The rigid body (2.82)-(2.83) with torque input, as named ``ca.Function`` objects.

    This is also the open-loop model (5.20)-(5.21) of the Chapter 5 optimal rule.

    Returns
    -------
    dict of casadi.Function, inputs ``(x[7], tau[3], J[3x3])``
        ``"f"`` (``rigid_body_f`` -> ``xdot``), ``"A"`` (``rigid_body_A`` -> ``A = df/dx``, 7x7) and
        ``"B"`` (``rigid_body_B`` -> ``B = df/dtau``, 7x3).  Built once (cached).
    """
    x = ca.SX.sym("x", 7)
    tau = ca.SX.sym("tau", 3)
    J = ca.SX.sym("J", 3, 3)
    f = rigid_body_rhs(x[0:4], x[4:7], tau, J)
    ins, names = [x, tau, J], ["x", "tau", "J"]
    return {
        "f": ca.Function("rigid_body_f", ins, [f], names, ["xdot"]),
        "A": ca.Function("rigid_body_A", ins, [ca.jacobian(f, x)], names, ["A"]),
        "B": ca.Function("rigid_body_B", ins, [ca.jacobian(f, tau)], names, ["B"]),
    }


@functools.lru_cache(maxsize=None)
def orbit_relative_model() -> dict:
    r"""The orbit-relative rigid body (2.82), (2.85) for ``x = [q_ob (4), omega_ob (3)]``, built once.

    Returns
    -------
    dict of casadi.Function, inputs ``(x[7], tau[3], J[3x3], w_io[3], wdot_io[3])``
        ``"f"`` (``orbit_relative_f`` -> ``xdot``), ``"A"`` (``orbit_relative_A``) and
        ``"B"`` (``orbit_relative_B``).
    """
    x = ca.SX.sym("x", 7)
    tau = ca.SX.sym("tau", 3)
    J = ca.SX.sym("J", 3, 3)
    w_io = ca.SX.sym("w_io", 3)
    wdot_io = ca.SX.sym("wdot_io", 3)
    q, w = x[0:4], x[4:7]
    f = ca.vertcat(quat_kinematics(q, w), orbit_relative_rate_dot(q, w, w_io, wdot_io, tau, J))
    ins, names = [x, tau, J, w_io, wdot_io], ["x", "tau", "J", "w_io", "wdot_io"]
    return {
        "f": ca.Function("orbit_relative_f", ins, [f], names, ["xdot"]),
        "A": ca.Function("orbit_relative_A", ins, [ca.jacobian(f, x)], names, ["A"]),
        "B": ca.Function("orbit_relative_B", ins, [ca.jacobian(f, tau)], names, ["B"]),
    }
