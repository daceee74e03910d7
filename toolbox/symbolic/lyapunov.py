r"""The Appendix B Lyapunov functions and their derivatives along the closed loops, in CasADi.

On the error state ``(q~, e_w)`` of equilibrium ``s`` (``e_q`` of (3.5), ``T_e`` of (3.6)):

* PD family, (B.10) / (B.69): ``V = 1/2 e_w^T J e_w + kp/2 xi(|e_q|^2)`` (``xi(r) = r`` for PD+),
  with the closed-form derivative (B.12) / (B.73) ``V_dot = -kd beta(|e_w|^2) nu(|e_q|^2) |e_w|^2``;
* the auxiliary function (B.13) / (B.63) / (B.76) ``W = e_q^T T_e J e_w`` and the strict function
  (B.83) / (B.101) ``Y = V + lambda W``;
* sliding surface, (B.31): ``V = 1/2 s^T J s + kq/2 e_q^T e_q``, ``s = e_w + gamma T_e^T e_q``,
  with (B.35) ``V_dot = -kw |s|^2 - gamma kq |T_e^T e_q|^2``.

:func:`error_dynamics` is the closed loop of (2.82)-(2.83) with a law in the error coordinates of
the tracking problem; :func:`lyapunov_model` differentiates the functions along it with
``casadi.gradient`` (the chain rule, independent of the closed forms it is compared with).
"""

from __future__ import annotations

import functools

import casadi as ca

from .gain_functions import alpha, nu, xi
from .laws import LAW_SLIDING, P_SIZE, error_torque, te_eq
from .quaternion import error_function, error_kinematics_matrix, quat_kinematics
from .rigid_body import body_rate_dot

__all__ = [
    "pd_lyapunov",
    "auxiliary_function",
    "sliding_lyapunov",
    "proof_function",
    "proof_derivative",
    "error_dynamics",
    "lyapunov_model",
]


def pd_lyapunov(codes, p, s, J, q_err, e_w):
    r"""PD-family Lyapunov function (B.10) / (B.69).

    .. math:: V = \tfrac12 e_\omega^T J e_\omega + \tfrac{k_p}{2}\,\xi(|e_q|^2),
              \qquad \xi' = \alpha,\ \xi(r) = r \text{ for PD+ (B.10)}.

    Parameters
    ----------
    codes : tuple of 3 ints (Table 3.1 codes; ``codes[0]`` selects xi)
    p : casadi vector (10,), packed parameters
    s : +1 or -1
    J : casadi matrix (3, 3)
    q_err, e_w : error quaternion and angular-velocity error

    Returns
    -------
    casadi scalar
    """
    e_q = error_function(q_err, s)
    return 0.5 * ca.bilin(J, e_w, e_w) + 0.5 * p[0] * xi(codes[0], p[2], p[3], ca.sumsqr(e_q))


def auxiliary_function(s, J, q_err, e_w):
    r"""Cross term :math:`W = e_q^T T_e J e_\omega` of (B.13) / (B.63) / (B.76).

    Parameters
    ----------
    s : +1 or -1
    J : casadi matrix (3, 3)
    q_err, e_w : error quaternion and angular-velocity error

    Returns
    -------
    casadi scalar
    """
    Te = error_kinematics_matrix(q_err, s)
    return ca.dot(ca.mtimes(Te.T, error_function(q_err, s)), ca.mtimes(J, e_w))


def sliding_lyapunov(p, s, J, q_err, e_w):
    r"""Sliding-surface Lyapunov function (B.31).

    .. math:: V = \tfrac12 s^T J s + \tfrac{k_q}{2} e_q^T e_q,\qquad s = e_\omega + \gamma T_e^T e_q .

    Parameters
    ----------
    p : casadi vector (10,), packed parameters (kq at 0, gamma at 8)
    s : +1 or -1
    J : casadi matrix (3, 3)
    q_err, e_w : error quaternion and angular-velocity error

    Returns
    -------
    casadi scalar
    """
    sv = e_w + p[8] * te_eq(q_err, s)
    return 0.5 * ca.bilin(J, sv, sv) + 0.5 * p[0] * ca.sumsqr(error_function(q_err, s))


def proof_function(law, codes, p, s, J, q_err, e_w, lam=0.0):
    r"""The proof's function of a law: (B.31) for the sliding surface, :math:`Y = V + \lambda W` (B.83)/(B.101) otherwise.

    Parameters
    ----------
    law : int, law family code
    codes, p, s, J, q_err, e_w : as :func:`pd_lyapunov`
    lam : number or casadi scalar, the proofs' :math:`\lambda` (0 gives V of (B.10)/(B.69))

    Returns
    -------
    casadi scalar
    """
    if law == LAW_SLIDING:
        return sliding_lyapunov(p, s, J, q_err, e_w)
    return pd_lyapunov(codes, p, s, J, q_err, e_w) + lam * auxiliary_function(s, J, q_err, e_w)


def proof_derivative(law, codes, p, s, J, q_err, e_w):
    r"""The proofs' closed-form derivative: (B.12) / (B.73) for the PD family, (B.35) for the sliding surface.

    .. math:: \dot V = -k_d\beta(|e_\omega|^2)\nu(|e_q|^2)|e_\omega|^2 \quad\text{or}\quad
              \dot V = -k_w|s|^2 - \gamma k_q |T_e^T e_q|^2 .

    Parameters
    ----------
    law : int, law family code
    codes, p, s, J, q_err, e_w : as :func:`pd_lyapunov`

    Returns
    -------
    casadi scalar (disturbance-free closed loop)
    """
    t = te_eq(q_err, s)
    if law == LAW_SLIDING:
        sv = e_w + p[8] * t
        return -p[1] * ca.sumsqr(sv) - p[8] * p[0] * ca.sumsqr(t)
    r_q = ca.sumsqr(error_function(q_err, s))
    r_w = ca.sumsqr(e_w)
    return -p[1] * alpha(codes[1], p[4], p[5], r_w) * nu(codes[2], p[6], p[7], r_q) * r_w


def error_dynamics(law, codes, p, s, J, q_err, e_w, w_d, wdot_d, tau_d):
    r"""Closed-loop error dynamics of (2.82)-(2.83) with a Chapter 3 law (unsaturated).

    .. math:: \dot{\tilde q} = T(\tilde q)\,e_\omega,\qquad
              \dot e_\omega = J^{-1}\big(\tau + \tau_d - S(\omega)J\omega\big) - \dot\omega_d,
              \qquad \omega = e_\omega + \omega_d,

    with the body-frame reference rate :math:`\omega_d` and its derivative as inputs
    (:func:`~toolbox.symbolic.laws.tracking_errors`).

    Parameters
    ----------
    law, codes, p, s, J : the law
    q_err, e_w : error state
    w_d, wdot_d : casadi vectors (3,), body-frame reference rate and its derivative
    tau_d : casadi vector (3,), disturbance torque

    Returns
    -------
    casadi vector (7,)
    """
    tau = error_torque(law, codes, p, s, J, q_err, e_w, w_d, wdot_d)
    return ca.vertcat(quat_kinematics(q_err, e_w), body_rate_dot(e_w + w_d, tau + tau_d, J) - wdot_d)


@functools.lru_cache(maxsize=None)
def lyapunov_model(law: int, codes: tuple) -> dict:
    r"""The proof's function of one law and its derivatives as ``ca.Function`` objects, built once.

    Parameters
    ----------
    law : int, law family code
    codes : tuple of 3 ints, Table 3.1 codes

    Returns
    -------
    dict of casadi.Function
        * ``"V"``: ``proof_function(x, p, s, J, lam) -> V`` with ``x = [q~ (4), e_w (3)]``
          (:func:`proof_function`; ``lam = 0`` gives (B.10)/(B.31)/(B.69));
        * ``"Vdot"``: ``proof_function_dot(x, w_d, wdot_d, tau_d, p, s, J, lam) -> Vdot``, the chain rule
          ``grad V . f`` along :func:`error_dynamics`;
        * ``"Vdot_proof"``: ``proof_function_dot_closed_form(x, p, s, J) -> Vdot``, (B.12)/(B.35)/(B.73).
    """
    law, codes = int(law), tuple(int(c) for c in codes)
    x = ca.SX.sym("x", 7)
    w_d, wdot_d, tau_d = ca.SX.sym("w_d", 3), ca.SX.sym("wdot_d", 3), ca.SX.sym("tau_d", 3)
    p, s, J, lam = ca.SX.sym("p", P_SIZE), ca.SX.sym("s"), ca.SX.sym("J", 3, 3), ca.SX.sym("lam")
    q_err, e_w = x[0:4], x[4:7]
    V = proof_function(law, codes, p, s, J, q_err, e_w, lam)
    f = error_dynamics(law, codes, p, s, J, q_err, e_w, w_d, wdot_d, tau_d)
    Vdot = ca.dot(ca.gradient(V, x), f)
    closed = proof_derivative(law, codes, p, s, J, q_err, e_w)
    return {
        "V": ca.Function("proof_function", [x, p, s, J, lam], [V], ["x", "p", "s", "J", "lam"], ["V"]),
        "Vdot": ca.Function("proof_function_dot", [x, w_d, wdot_d, tau_d, p, s, J, lam], [Vdot],
                            ["x", "w_d", "wdot_d", "tau_d", "p", "s", "J", "lam"], ["Vdot"]),
        "Vdot_proof": ca.Function("proof_function_dot_closed_form", [x, p, s, J], [closed],
                                  ["x", "p", "s", "J"], ["Vdot"]),
    }
