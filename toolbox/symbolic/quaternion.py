r"""Quaternion algebra and error kinematics as CasADi expressions.

The conventions are those of :mod:`toolbox.attitude.quaternion`: scalar first,
``q = [eta, eps]``, Hamilton product, ``R(q_ab) = R^a_b``.  Every function takes
CasADi ``SX``/``MX``/``DM`` column vectors (or anything ``casadi`` converts) and
returns an expression of the same kind, so the same code serves symbolic
models, Jacobians and numeric evaluation.
"""

from __future__ import annotations

import casadi as ca

__all__ = [
    "skew",
    "quat_product",
    "quat_conjugate",
    "rotation_matrix",
    "kinematics_matrix",
    "quat_kinematics",
    "error_quaternion",
    "error_function",
    "error_kinematics_matrix",
]


def skew(v):
    r"""Cross-product operator :math:`S(v)`, with :math:`S(a)b = a \times b` (Section 2.1).

    Parameters
    ----------
    v : casadi vector of length 3

    Returns
    -------
    casadi matrix (3, 3)
        :math:`S(v) = -S(v)^T`, the skew-symmetric matrix used in (2.27), (2.82) and (2.83).
    """
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def quat_product(q1, q2):
    r"""Quaternion product :math:`q_1 \otimes q_2` (2.28).

    Parameters
    ----------
    q1, q2 : casadi vectors of length 4, scalar first

    Returns
    -------
    casadi vector (4,)
        :math:`[\eta_1\eta_2 - \epsilon_1^T\epsilon_2,\;
        \eta_1\epsilon_2 + \eta_2\epsilon_1 + S(\epsilon_1)\epsilon_2]`;
        composition follows the frame chain (2.29).
    """
    e1, v1 = q1[0], q1[1:4]
    e2, v2 = q2[0], q2[1:4]
    return ca.vertcat(e1 * e2 - ca.dot(v1, v2), e1 * v2 + e2 * v1 + ca.cross(v1, v2))


def quat_conjugate(q):
    r"""Conjugate :math:`[\eta, -\epsilon]`, the inverse rotation of a unit quaternion (2.28).

    Parameters
    ----------
    q : casadi vector of length 4

    Returns
    -------
    casadi vector (4,)
    """
    return ca.vertcat(q[0], -q[1:4])


def rotation_matrix(q):
    r"""Rotation matrix :math:`R(q) = I + 2\eta S(\epsilon) + 2 S(\epsilon)^2` (2.27).

    Parameters
    ----------
    q : casadi vector of length 4 (unit)

    Returns
    -------
    casadi matrix (3, 3)
        :math:`R(q_{ab}) = R^a_b`.
    """
    S = skew(q[1:4])
    return ca.DM.eye(3) + 2.0 * q[0] * S + 2.0 * ca.mtimes(S, S)


def kinematics_matrix(q):
    r"""Kinematics matrix :math:`T(q) = \frac12 [-\epsilon^T;\ \eta I + S(\epsilon)]` of (2.82).

    Parameters
    ----------
    q : casadi vector of length 4

    Returns
    -------
    casadi matrix (4, 3)
        :math:`\dot q = T(q)\,\omega` (2.82).
    """
    eta, eps = q[0], q[1:4]
    return 0.5 * ca.vertcat(-eps.T, eta * ca.DM.eye(3) + skew(eps))


def quat_kinematics(q, w):
    r"""Quaternion kinematics :math:`\dot q = T(q)\,\omega` (2.82).

    Parameters
    ----------
    q : casadi vector of length 4
    w : casadi vector of length 3, the angular velocity of the body in its own frame

    Returns
    -------
    casadi vector (4,)
        :math:`[-\frac12\epsilon^T\omega,\ \frac12(\eta\omega + \epsilon\times\omega)]`.
    """
    eta, eps = q[0], q[1:4]
    return ca.vertcat(-0.5 * ca.dot(eps, w), 0.5 * (eta * w + ca.cross(eps, w)))


def error_quaternion(q_d, q):
    r"""Attitude error :math:`\tilde q = q_d^{-1} \otimes q` (Section 3.1, before (3.2)).

    Parameters
    ----------
    q_d : casadi vector of length 4, the desired attitude (unit)
    q : casadi vector of length 4, the attitude

    Returns
    -------
    casadi vector (4,)
        :math:`[\tilde\eta, \tilde\epsilon]`.
    """
    return quat_product(quat_conjugate(q_d), q)


def error_function(q_err, s):
    r"""Error function :math:`e_{q\pm} = [1 \mp \tilde\eta,\ \tilde\epsilon]` (Section 3.1, before (3.5)).

    Parameters
    ----------
    q_err : casadi vector of length 4, the error quaternion
    s : +1 or -1 (a number or a casadi scalar), the equilibrium :math:`\tilde q = [s, 0]`

    Returns
    -------
    casadi vector (4,)
        :math:`|e_{q\pm}|^2 = 2(1 \mp \tilde\eta)` for a unit :math:`\tilde q`.
    """
    return ca.vertcat(1.0 - s * q_err[0], q_err[1:4])


def error_kinematics_matrix(q_err, s):
    r"""Error kinematics matrix :math:`T_e(e_{q\pm}) = \frac12[\pm\tilde\epsilon^T;\ \tilde\eta I + S(\tilde\epsilon)]` (3.6).

    Parameters
    ----------
    q_err : casadi vector of length 4, the error quaternion
    s : +1 or -1 (a number or a casadi scalar), the equilibrium

    Returns
    -------
    casadi matrix (4, 3)
        :math:`\dot e_{q\pm} = T_e(e_{q\pm})\, e_\omega` (3.5), and
        :math:`T_e^T e_{q\pm} = \pm\tilde\epsilon/2`.
    """
    eta, eps = q_err[0], q_err[1:4]
    return 0.5 * ca.vertcat(s * eps.T, eta * ca.DM.eye(3) + skew(eps))
