r"""The Chapter 3 state-feedback torques in CasADi.

Each law is written once, on the error state, with the packed parameters ``p``
of :meth:`toolbox.control.law.Controller.packed` (the layout of
:mod:`toolbox.core.laws`: ``p[0]`` kp/kq, ``p[1]`` kd/kw, ``p[2:8]`` the
Table 3.1 function parameters, ``p[8]`` gamma, ``p[9]`` the per-axis torque
limit) and Table 3.1 function codes ``codes = (alpha, beta, nu)``:

* :func:`pd_torque` -- PD+ (3.14)/(3.15), with exponential gains (3.18)/(3.20), with
  nonlinear gains (3.19)/(3.21);
* :func:`sliding_torque` -- the sliding surface (3.16)/(3.17);
* :func:`error_torque` -- either, by law family code;
* :func:`law_torque` -- from the attitude, the desired attitude and the reference rates
  (through :func:`tracking_errors`), with the known disturbance and the saturation;
* :func:`torque_model` -- :func:`law_torque` as a ``ca.Function``, built once per law.

``s`` is the chosen equilibrium (+1 or -1), so that ``T_e^T e_q = s eps~/2`` and
``|e_q|^2 = 2 (1 - s eta~)`` ((3.5)-(3.6)).
"""

from __future__ import annotations

import functools

import casadi as ca

from ..core.laws import LAW_PD, LAW_SLIDING, P_SIZE
from .gain_functions import alpha, nu
from .quaternion import error_quaternion, rotation_matrix

__all__ = [
    "LAW_PD",
    "LAW_SLIDING",
    "P_SIZE",
    "tracking_errors",
    "te_eq",
    "pd_torque",
    "sliding_torque",
    "error_torque",
    "law_torque",
    "torque_model",
]


def tracking_errors(q, w, q_d, w_d_D, wdot_d_D):
    r"""Error state of the tracking problem (Section 3.1, (3.2)) and the reference rates in the body frame.

    Parameters
    ----------
    q, q_d : casadi vectors (4,), attitude and desired attitude
    w : casadi vector (3,), angular velocity (body frame)
    w_d_D, wdot_d_D : casadi vectors (3,), desired rate and its derivative in the desired frame

    Returns
    -------
    tuple of casadi expressions
        ``(q_err, w_d, e_w, wdot_d)`` with :math:`\tilde q = q_d^{-1}\otimes q`,
        :math:`\omega_d = R(\tilde q)^T\omega_d^D`, :math:`e_\omega = \omega - \omega_d` and its
        body-frame derivative :math:`\dot\omega_d = R(\tilde q)^T\dot\omega_d^D - S(e_\omega)\omega_d`.
    """
    q_err = error_quaternion(q_d, q)
    Rt = rotation_matrix(q_err).T
    w_d = ca.mtimes(Rt, w_d_D)
    e_w = w - w_d
    wdot_d = ca.mtimes(Rt, wdot_d_D) - ca.cross(e_w, w_d)
    return q_err, w_d, e_w, wdot_d


def te_eq(q_err, s):
    r""":math:`T_e^T(e_{q\pm})\,e_{q\pm} = \pm\tilde\epsilon/2`, from (3.5)-(3.6).

    Parameters
    ----------
    q_err : casadi vector (4,)
    s : +1 or -1 (number or casadi scalar)

    Returns
    -------
    casadi vector (3,)
    """
    return s * q_err[1:4] / 2.0


def pd_torque(codes, p, s, J, q_err, e_w, w_d, wdot_d):
    r"""PD+ family torque (3.19)/(3.21) without the disturbance term.

    .. math:: \tau = J\dot\omega_d - S(J\omega)\omega_d
              - k_p\alpha(|e_q|^2) T_e^T e_q - k_d\beta(|e_\omega|^2)\nu(|e_q|^2) e_\omega,
              \qquad \omega = e_\omega + \omega_d .

    Constant functions (codes 5) give PD+ (3.14)/(3.15); exponential alpha and nu
    (:class:`~toolbox.control.gains.ExpGains`) give (3.18)/(3.20).

    Parameters
    ----------
    codes : tuple of 3 ints, Table 3.1 codes of (alpha, beta, nu)
    p : casadi vector (10,), packed parameters
    s : +1 or -1
    J : casadi matrix (3, 3)
    q_err, e_w, w_d, wdot_d : error state and body-frame reference rates (:func:`tracking_errors`)

    Returns
    -------
    casadi vector (3,)
    """
    t = te_eq(q_err, s)
    r_q = 2.0 * (1.0 - s * q_err[0])
    r_w = ca.sumsqr(e_w)
    gp = p[0] * alpha(codes[0], p[2], p[3], r_q)
    gd = p[1] * alpha(codes[1], p[4], p[5], r_w) * nu(codes[2], p[6], p[7], r_q)
    Jw = ca.mtimes(J, e_w + w_d)
    return ca.mtimes(J, wdot_d) - ca.cross(Jw, w_d) - gp * t - gd * e_w


def sliding_torque(p, s, J, q_err, e_w, w_d, wdot_d):
    r"""Sliding-surface torque (3.16)/(3.17) without the disturbance term.

    .. math:: \omega_r = \omega_d - \gamma T_e^T e_q,\quad s = e_\omega + \gamma T_e^T e_q,\quad
              \dot\omega_r = \dot\omega_d \mp \frac{\gamma}{4}[\tilde\eta I + S(\tilde\epsilon)] e_\omega,

    .. math:: \tau = J\dot\omega_r - S(J\omega)\omega_r - k_q T_e^T e_q - k_w s .

    Parameters
    ----------
    p : casadi vector (10,), packed parameters (kq, kw, gamma at 0, 1, 8)
    s : +1 or -1
    J : casadi matrix (3, 3)
    q_err, e_w, w_d, wdot_d : error state and body-frame reference rates (:func:`tracking_errors`)

    Returns
    -------
    casadi vector (3,)
    """
    kq, kw, g = p[0], p[1], p[8]
    eta, eps = q_err[0], q_err[1:4]
    t = te_eq(q_err, s)
    w_r = w_d - g * t
    sv = e_w + g * t
    wdot_r = wdot_d - (0.25 * s * g) * (eta * e_w + ca.cross(eps, e_w))
    Jw = ca.mtimes(J, e_w + w_d)
    return ca.mtimes(J, wdot_r) - ca.cross(Jw, w_r) - kq * t - kw * sv


def error_torque(law, codes, p, s, J, q_err, e_w, w_d, wdot_d):
    """The unsaturated torque of law family ``law`` (0 PD family, 1 sliding) on the error state.

    Parameters
    ----------
    law : int, ``LAW_PD`` ((3.14)/(3.15), (3.18)-(3.21)) or ``LAW_SLIDING`` ((3.16)/(3.17))
    codes, p, s, J, q_err, e_w, w_d, wdot_d : as :func:`pd_torque`

    Returns
    -------
    casadi vector (3,)
    """
    if law == LAW_SLIDING:
        return sliding_torque(p, s, J, q_err, e_w, w_d, wdot_d)
    return pd_torque(codes, p, s, J, q_err, e_w, w_d, wdot_d)


def law_torque(law, codes, p, s, J, q, w, q_d, w_d_D, wdot_d_D, tau_known, *, saturate=True):
    r"""Actuator torque of a Chapter 3 law from the measured state ((3.14)-(3.21)).

    The known-disturbance laws (3.14), (3.16), (3.18), (3.19) subtract ``tau_known``;
    the unknown-disturbance variants (3.15), (3.17), (3.20), (3.21) have ``tau_known = 0``.
    With ``saturate`` each component is clipped to ``|tau_i| <= p[9]``, as the actuators.

    Parameters
    ----------
    law : int, law family code
    codes : tuple of 3 ints, Table 3.1 codes
    p : casadi vector (10,)
    s : +1 or -1
    J : casadi matrix (3, 3)
    q, w : attitude and angular velocity
    q_d, w_d_D, wdot_d_D : desired attitude, desired rate and its derivative (desired frame)
    tau_known : casadi vector (3,), the disturbance the law cancels
    saturate : bool

    Returns
    -------
    casadi vector (3,)
    """
    q_err, w_d, e_w, wdot_d = tracking_errors(q, w, q_d, w_d_D, wdot_d_D)
    tau = error_torque(law, codes, p, s, J, q_err, e_w, w_d, wdot_d) - tau_known
    if saturate:
        tau = ca.fmin(ca.fmax(tau, -p[9]), p[9])
    return tau


@functools.lru_cache(maxsize=None)
def torque_model(law: int, codes: tuple) -> ca.Function:
    """:func:`law_torque` of one law (family ``law``, Table 3.1 ``codes``) as a ``ca.Function``, built once.

    Parameters
    ----------
    law : int, law family code (``LAW_PD`` or ``LAW_SLIDING``)
    codes : tuple of 3 ints

    Returns
    -------
    casadi.Function
        ``law_torque(q, w, q_d, w_d, wdot_d, tau_known, p, s, J) -> (tau, tau_unsaturated)``,
        the arguments of :func:`law_torque` (reference rates in the desired frame).
    """
    law, codes = int(law), tuple(int(c) for c in codes)
    q, q_d = ca.SX.sym("q", 4), ca.SX.sym("q_d", 4)
    w, w_d, wdot_d, tk = (ca.SX.sym(n, 3) for n in ("w", "w_d", "wdot_d", "tau_known"))
    p, s, J = ca.SX.sym("p", P_SIZE), ca.SX.sym("s"), ca.SX.sym("J", 3, 3)
    free = law_torque(law, codes, p, s, J, q, w, q_d, w_d, wdot_d, tk, saturate=False)
    sat = ca.fmin(ca.fmax(free, -p[9]), p[9])
    ins = [q, w, q_d, w_d, wdot_d, tk, p, s, J]
    names = ["q", "w", "q_d", "w_d", "wdot_d", "tau_known", "p", "s", "J"]
    return ca.Function("law_torque", ins, [sat, free], names, ["tau", "tau_unsaturated"])
