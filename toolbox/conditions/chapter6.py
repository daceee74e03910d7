r"""Chapter 6 (leader-follower cascades, proofs B.19-B.23), as far as the conditions are algebraic.

* Theorems 6.1/6.2: cascade of the attitude loop (Theorem 3.3 / 3.5) and the translational loop.
  Checked: each subsystem's condition (positive gains, P > 0), Assumption A.x linear growth of the
  interconnection (B.248) (a bound exists for bounded gains: reported, always true), and, with
  disturbances, the practical residuals.  Not checkable algebraically: the integrability
  conditions of the cascade theorems (A.5) beyond the growth bound.
* Theorem 6.4: translational sliding law (6.19), ``V_dot <= -p_m |x|^2 + sigma |x|`` (B.281) with
  ``P = diag{K_d, gamma K_p}``; ``delta = sigma/p_m`` and the sandwich ratio
  ``max{m_f, k_pM}/min{m_f, k_pm}`` of (B.282).  ``sigma`` is the force-disturbance bound
  (``bounds.force``, [N]).
* Theorem 6.5: (6.23) with the integral state (B.283); same P structure (reported like 6.4).
"""

from __future__ import annotations

import math

from ..control.gains import PDPlusGains, SlidingGains
from .chapter3 import _gd, _residual_target, theorem_3_5
from .params import Bounds, CascadeGains
from .verdict import Condition, Verdict

__all__ = ["theorem_6_1", "theorem_6_2", "theorem_6_4", "theorem_6_5"]


def _translational(g: CascadeGains, b: Bounds, eq="B.281"):
    p_m = min(g.kdt, g.gamma_t * g.kpt)
    delta = b.force / p_m
    ratio = max(g.m_f, g.kpt) / min(g.m_f, g.kpt)
    R = math.sqrt(ratio) * delta
    conds = [
        Condition("translational P positive definite", eq, p_m, 0.0, "lower", note="P = diag{K_d, gamma K_p}"),
        Condition("translational ultimate bound in position region", "B.282", R, b.pos_err, "upper",
                  note="sqrt(max{m_f, k_p}/min{m_f, k_p}) delta < |p~| region"),
    ]
    return conds, delta


def theorem_6_1(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.1: cascade of PD+ attitude (Theorem 3.3, UES) and translational PD-sliding (B.19)."""
    g, b = gains, bounds
    conds = [Condition("attitude PD+ gains positive (Theorem 3.3)", "B.17", min(g.kp, g.kd), 0.0, "lower"),
             Condition("interconnection linear growth (Assumption A.x)", "B.248",
                       0.5 * (g.kpt + 4 * g.kdt), math.inf, "upper", note="|g(x)| <= c |x|, c finite")]
    t, delta = _translational(g, b)
    conds += t
    return Verdict("6.1", "leader-follower cascade, PD+ attitude", tuple(conds), delta=delta, delta_equation="B.281",
                   gains=_gd(g), bounds=b.to_dict(), notes=("integrability conditions of the cascade theorem not checked",))


def theorem_6_2(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.2: cascade with the sliding attitude loop of Theorem 3.5 (practical) (B.20), (B.254)."""
    g, b = gains, bounds
    va = theorem_3_5(SlidingGains(g.kp, g.kd, 1.0), b)
    conds = [c for c in va.conditions]
    t, delta = _translational(g, b)
    conds += t
    return Verdict("6.2", "leader-follower cascade, sliding attitude", tuple(conds), delta=max(va.delta, delta),
                   delta_equation="B.254", gains=_gd(g), bounds=b.to_dict(),
                   notes=("attitude gains read as kq = kp, kw = kd, gamma = 1",))


def theorem_6_4(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.4: translational sliding law with disturbance, (B.276)-(B.282)."""
    t, delta = _translational(gains, bounds)
    conds = t + _residual_target(delta, bounds, "B.281")
    return Verdict("6.4", "translational sliding surface, unknown disturbance (6.19)", tuple(conds), delta=delta,
                   delta_equation="B.281", gains=_gd(gains), bounds=bounds.to_dict())


def theorem_6_5(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.5: (6.23) after the change of coordinates (B.283); P structure as in 6.4."""
    v = theorem_6_4(gains, bounds)
    return Verdict("6.5", "translational law with integral action (6.23)", v.conditions, delta=v.delta,
                   delta_equation="B.284", gains=v.gains, bounds=v.bounds,
                   notes=("the integral-state bound of (B.283) is not checked",))
