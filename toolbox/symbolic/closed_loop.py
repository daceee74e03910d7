r"""Regulation closed loops of the Chapter 3 laws (``q_d = 1``, ``w_d = 0``) as ``ca.Function`` objects.

The full state is ``x = [q (4), w (3)]`` of (2.82)-(2.83).  Near the equilibrium
``q = [s, 0]`` the models are also given in the sphere chart ``z = [eps (3), w (3)]``,
``eta = s sqrt(1 - |eps|^2)``: there the eta row of the full Jacobian vanishes ("a loss of
eta", (5.22)) and ``d eta / d eps = 0``, so the chart linearization is the full one with the
eta row and column dropped, and the Hessians of the proofs' functions are those of the chart.
Noise-free, the law sees the state itself (no renormalisation), as in the compiled engine.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from .laws import LAW_PD, P_SIZE, error_torque
from .lyapunov import proof_function
from .rigid_body import rigid_body_rhs

__all__ = ["closed_loop_model", "pd_plus_model", "chart_state"]

_ZERO3 = ca.DM.zeros(3)


def chart_state(z, s):
    r"""Unit quaternion and rate of the chart point ``z = [eps, w]``: ``q = [s sqrt(1 - |eps|^2), eps]``.

    Parameters
    ----------
    z : casadi vector (6,)
    s : +1 or -1

    Returns
    -------
    (casadi vector (4,), casadi vector (3,))
        ``(q, w)`` on the hemisphere of the equilibrium ``[s, 0]`` (the attitude (2.26) with unit norm).
    """
    eps = z[0:3]
    return ca.vertcat(s * ca.sqrt(1.0 - ca.sumsqr(eps)), eps), z[3:6]


@functools.lru_cache(maxsize=None)
def closed_loop_model(law: int, codes: tuple) -> dict:
    r"""Regulation closed loop of a Chapter 3 law, (2.82)-(2.83) with (3.15)/(3.17)/(3.20)/(3.21), built once.

    Parameters
    ----------
    law : int, law family code (``LAW_PD`` or ``LAW_SLIDING``)
    codes : tuple of 3 ints, Table 3.1 codes of (alpha, beta, nu)

    Returns
    -------
    dict of casadi.Function
        Inputs ``p`` (packed parameters of :meth:`toolbox.control.law.Controller.packed`),
        ``s`` (equilibrium sign) and ``J`` (3x3), after the state:

        * ``f(x, p, s, J)`` (``closed_loop_f``), its Jacobian ``A`` (``closed_loop_A``) and
          ``tau(x, p, s, J)`` (``closed_loop_tau``, unsaturated);
        * in the chart ``z``: ``f_z``, ``A_z = d f_z/dz``, ``K_z = -d tau/dz``;
        * the proof's function (:func:`toolbox.symbolic.lyapunov.proof_function`)
          ``V(z, p, s, J, lam)``, ``Vdot = grad V . f_z``, and their Hessians ``H_V``, ``H_Vdot``.
    """
    law, codes = int(law), tuple(int(c) for c in codes)
    x = ca.SX.sym("x", 7)
    p = ca.SX.sym("p", P_SIZE)
    s = ca.SX.sym("s")
    J = ca.SX.sym("J", 3, 3)
    lam = ca.SX.sym("lam")
    q, w = x[0:4], x[4:7]
    tau = error_torque(law, codes, p, s, J, q, w, _ZERO3, _ZERO3)
    f = rigid_body_rhs(q, w, tau, J)
    ins, names = [x, p, s, J], ["x", "p", "s", "J"]
    out = {
        "f": ca.Function("closed_loop_f", ins, [f], names, ["xdot"]),
        "A": ca.Function("closed_loop_A", ins, [ca.jacobian(f, x)], names, ["A"]),
        "tau": ca.Function("closed_loop_tau", ins, [tau], names, ["tau"]),
    }
    z = ca.SX.sym("z", 6)
    qz, wz = chart_state(z, s)
    tau_z = error_torque(law, codes, p, s, J, qz, wz, _ZERO3, _ZERO3)
    f_z = rigid_body_rhs(qz, wz, tau_z, J)[1:7]
    V = proof_function(law, codes, p, s, J, qz, wz, lam)
    Vdot = ca.dot(ca.gradient(V, z), f_z)
    zi, zn = [z, p, s, J], ["z", "p", "s", "J"]
    zl, zln = zi + [lam], zn + ["lam"]
    out.update(
        f_z=ca.Function("closed_loop_f_z", zi, [f_z], zn, ["zdot"]),
        A_z=ca.Function("closed_loop_A_z", zi, [ca.jacobian(f_z, z)], zn, ["A"]),
        K_z=ca.Function("closed_loop_K_z", zi, [-ca.jacobian(tau_z, z)], zn, ["K"]),
        V=ca.Function("proof_V", zl, [V], zln, ["V"]),
        Vdot=ca.Function("proof_Vdot", zl, [Vdot], zln, ["Vdot"]),
        H_V=ca.Function("proof_H_V", zl, [ca.hessian(V, z)[0]], zln, ["H"]),
        H_Vdot=ca.Function("proof_H_Vdot", zl, [ca.hessian(Vdot, z)[0]], zln, ["H"]),
    )
    return out


@functools.lru_cache(maxsize=None)
def pd_plus_model() -> dict:
    r"""PD+ (3.15) for regulation in closed loop with (2.82)-(2.83), parametrised by the gains, built once.

    ``tau = -kp s eps/2 - kd w`` (``s = +1`` for ``e_q+``, ``-1`` for ``e_q-``): the PD-family entry of
    :func:`closed_loop_model` with constant Table 3.1 functions, composed symbolically.

    Returns
    -------
    dict of casadi.Function, inputs ``(x[7], J[3x3], kp, kd, s)``
        ``"f"`` (``pd_plus_f`` -> ``xdot``), ``"A"`` (``pd_plus_A`` -> ``A``) and ``"tau"`` (``pd_plus_tau``).
    """
    x = ca.SX.sym("x", 7)
    J = ca.SX.sym("J", 3, 3)
    kp, kd, s = ca.SX.sym("kp"), ca.SX.sym("kd"), ca.SX.sym("s")
    p = ca.vertcat(kp, kd, ca.DM.zeros(P_SIZE - 3), math.inf)
    m = closed_loop_model(LAW_PD, (5, 5, 5))
    f = m["f"](x, p, s, J)
    tau = m["tau"](x, p, s, J)
    ins, names = [x, J, kp, kd, s], ["x", "J", "kp", "kd", "s"]
    return {
        "f": ca.Function("pd_plus_f", ins, [f], names, ["xdot"]),
        "A": ca.Function("pd_plus_A", ins, [ca.jacobian(f, x)], names, ["A"]),
        "tau": ca.Function("pd_plus_tau", ins, [tau], names, ["tau"]),
    }
