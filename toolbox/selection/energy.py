r"""Energetic choice of equilibrium (thesis future work, Section 9.2.1).

"... utilizing an energetic function based on e.g. potential and kinetic
energy to improve the accuracy of estimating the preferable equilibrium point."

Variant ``"lyapunov"`` (default): the PD+ Lyapunov function
---------------------------------------------------------------------
Along PD+ (3.14) the function (B.10)

.. math::  V_\pm = \tfrac12 \tilde\omega^T J \tilde\omega + \tfrac{k_p}{2} e_{q\pm}^T e_{q\pm},
           \qquad e_{q\pm} = [1 \mp \tilde\eta,\ \tilde\epsilon^T]^T,

satisfies ``dV/dt = -kd |w~|^2`` (B.10)-(B.12): it is the mechanical energy
(kinetic plus the controller's spring potential) that the closed loop must
dissipate.  Choose the equilibrium with the smaller ``V(t0)``.  Because
``|e_q+-|^2 = (1 -+ eta)^2 + |eps|^2 = 2 -+ 2 eta`` for a unit quaternion,

.. math::  V_+ - V_- = -2 k_p \tilde\eta ,

the kinetic energy is the same at both equilibria and cancels exactly: this
rule *is* the shortest-path rule sgn(eta) (ties at eta = 0 go to the sign of
eta_dot, then to +1).  It cannot see the initial rate.

Variant ``"turning_point"``: kinetic energy projected on the eta_dot direction
------------------------------------------------------------------------------
Reduce the motion to the eigen-axis rotation that changes eta.  With
``theta = 2 acos(eta~) in [0, 2 pi]`` and axis ``k = eps/|eps|``, the kinematics
(2.82) give ``eta_dot = -1/2 sin(theta/2) theta_dot`` with ``theta_dot = k^T w``;
the kinetic energy of that motion is ``T_par = 1/2 (k^T J k) theta_dot^2`` (the
part of ``1/2 w^T J w`` that moves the body toward or away from the
equilibria; the rest rotates about axes that do not change eta).  The
controller's potential is ``U+ = kp (1 - eta)`` (minimum at theta = 0) and
``U- = kp (1 + eta)`` (minimum at theta = 2 pi).

If the body moves *toward* the chosen equilibrium its kinetic energy is
carried into the target and only has to be dissipated; if it moves *away*, the
controller must first stop it, and without damping (an upper bound) the
body climbs the potential until ``U(theta_turn) = U(theta0) + T_par``.  The
peak potential the controller must build up is therefore

.. math::  U^{peak}_+ = k_p(1-\eta) + [\dot\eta < 0]\,T_\parallel, \qquad
           U^{peak}_- = k_p(1+\eta) + [\dot\eta > 0]\,T_\parallel,

and the restoring torque ``kp |eps|/2`` and its cost grow with it.  Choose the
smaller peak: equivalently ``e_q+`` iff ``2 kp eta + sgn(eta_dot) T_par > 0``.
This is the energetic analogue of (5.13), ``k_eta eta + k_eta_dot eta_dot``, with
a rate term that is quadratic (energy) instead of linear.  At eps = 0 the axis
is taken along w (every rotation moves away from the near equilibrium).  Ties go
to the sign of eta, then +1.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ..validate import inertia as _inertia, positive
from ..errors import ToolboxInputError
from ._common import error_state, eta_dot
from .result import SelectionResult

__all__ = ["EnergyVariant", "energy_rule", "lyapunov_energies"]


class EnergyVariant(str, Enum):
    """Which energy the rule of Section 9.2.1 compares: the Lyapunov function (B.10) or the turning point."""

    LYAPUNOV = "lyapunov"
    TURNING_POINT = "turning_point"


def lyapunov_energies(q, w, J, kp) -> tuple[float, float]:
    """(V+, V-) of (B.10) at the two equilibria for the error state (q, w)."""
    kin = 0.5 * float(w @ J @ w)
    ep = np.concatenate(([1.0 - q[0]], q[1:]))
    em = np.concatenate(([1.0 + q[0]], q[1:]))
    return kin + 0.5 * kp * float(ep @ ep), kin + 0.5 * kp * float(em @ em)


def energy_rule(q0, w0, inertia=(4.35, 4.33, 3.664), kp: float = 1.0, *,
                variant: EnergyVariant | str = "lyapunov", q_d=None) -> SelectionResult:
    """Energetic equilibrium choice (Section 9.2.1); see the module docstring.

    ``q0`` / ``w0``: initial error quaternion and angular-velocity error (body frame);
    ``inertia``: J; ``kp``: PD+ attitude gain (the spring of the potential).
    """
    q, w = error_state(q0, w0, q_d)
    J = _inertia(inertia, "inertia")
    kp = positive(kp, "kp")
    try:
        var = EnergyVariant(variant)
    except ValueError:
        raise ToolboxInputError("variant", f"unknown value {variant!r}; expected one of "
                                           f"{[v.value for v in EnergyVariant]}") from None
    eta = float(q[0])
    etad = eta_dot(q, w)
    vp, vm = lyapunov_energies(q, w, J, kp)
    ev = {"eta": eta, "eta_dot": etad, "V_plus": vp, "V_minus": vm, "variant": var.value}
    if var is EnergyVariant.LYAPUNOV:
        a, b = vp, vm
    else:
        s = float(np.linalg.norm(q[1:]))
        wn = float(np.linalg.norm(w))
        if s > 1e-12:
            k = q[1:] / s
            toward_plus = etad > 0.0
            away_plus = etad < 0.0
        elif wn > 0.0:
            k = w / wn
            toward_plus, away_plus = (False, True) if eta > 0 else (True, False)
        else:
            k = np.array([1.0, 0.0, 0.0])
            toward_plus = away_plus = False
        theta_dot = float(k @ w)
        t_par = 0.5 * float(k @ J @ k) * theta_dot**2
        a = kp * (1.0 - eta) + (t_par if away_plus else 0.0)
        b = kp * (1.0 + eta) + (t_par if toward_plus else 0.0)
        ev.update(T_par=t_par, theta_dot=theta_dot, peak_plus=a, peak_minus=b)
    if a < b:
        choice = 1
    elif b < a:
        choice = -1
    else:
        choice = 1 if (eta > 0 or (eta == 0 and etad >= 0)) else -1
    return SelectionResult(choice, f"energy/{var.value}", ev)
