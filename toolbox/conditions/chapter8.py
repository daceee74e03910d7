r"""Chapter 8, null-space-based formation control with collision avoidance ((8.50)-(8.60)).

* (8.55): without conflicting tasks ``V_dot = -x^T P x``, ``P = diag{Gamma K_p, K_d, lambda_o lambda_1, lambda_o lambda_2}``.
* (8.56)-(8.57): with the collision-avoidance task active, ``q33 = lambda_o lambda_1``,
  ``q34 = lambda_o lambda_2 J_f J_o^+`` (``||J_f J_o^+|| = 1``), and ``q44,m = 0`` (control of the
  secondary task is lost, reported); ``q33,m >= 2 q34,M`` needs ``lambda_1 > 2 lambda_2``.
* (8.58)-(8.60): the variable task gain must exceed the positive root of
  ``a lambda^2 - b lambda - c = 0`` (8.59), ``lambda_o* = (b + sqrt(b^2 + 4 a c)) / (2 a)`` with
  ``a = k_dm s^2``, ``b = 2 k_dM s (|p~| + |p~_dot|)``,
  ``c = k_dM |p~_dot|^2 + 2 k_dM |p~_dot||p~| + gamma (k_pM + gamma k_dM) |p~|^2`` (reading of the OCR;
  ``s = |sigma~_o|``, ``bounds.task_err``; ``|p~|``, ``|p~_dot|`` are ``bounds.pos_err``, ``bounds.vel_err``;
  ``k_dm, k_dM, k_pM`` are ``kd, kd_max, kp_max``).  ``lambda_o >= lambda_o*`` iff the
  quadratic (8.59) is nonnegative at ``lambda_o``.
"""

from __future__ import annotations

import math

from .chapter3 import _gd
from .params import Bounds, NSBGains
from .verdict import Condition, Verdict

__all__ = ["theorem_8", "lambda_o_star", "quadratic_8_59"]


def _abc(g: NSBGains, b: Bounds):
    s, p, v = b.task_err, b.pos_err, b.vel_err
    a = g.kd * s * s
    bb = 2 * g.kd_max * s * (p + v)
    c = g.kd_max * v * v + 2 * g.kd_max * v * p + g.gamma * (g.kp_max + g.gamma * g.kd_max) * p * p
    return a, bb, c


def quadratic_8_59(lam_o, g: NSBGains, b: Bounds) -> float:
    """Left minus right side of (8.59) at ``lam_o``: ``a lam^2 - b lam - c`` (>= 0 wanted)."""
    a, bb, c = _abc(g, b)
    return a * lam_o * lam_o - bb * lam_o - c


def lambda_o_star(g: NSBGains, b: Bounds) -> float:
    """(8.60): the positive root of (8.59); inf if the task error bound ``s`` is 0."""
    a, bb, c = _abc(g, b)
    if a == 0:
        return math.inf if (bb > 0 or c > 0) else 0.0
    return (bb + math.sqrt(bb * bb + 4 * a * c)) / (2 * a)


def theorem_8(gains: NSBGains, bounds: Bounds) -> Verdict:
    g, b = gains, bounds
    lo = lambda_o_star(g, b)
    conds = [
        Condition("P positive definite", "8.55", min(g.gamma * g.kp, g.kd, g.lam_o * g.lam1, g.lam_o * g.lam2), 0.0,
                  "lower", note="P = diag{Gamma K_p, K_d, lambda_o lambda_1, lambda_o lambda_2}"),
        Condition("lambda_1 above 2 lambda_2 (collision avoidance active)", "8.57", g.lam1, 2 * g.lam2, "lower",
                  note="q33,m >= 2 q34,M with ||J_f J_o^+|| = 1"),
        Condition("task gain above lambda_o*", "8.60", g.lam_o, lo, "lower", strict=False),
        Condition("secondary task block while conflicting", "8.57", 0.0, 0.0, "lower", strict=False, required=False,
                  note="q44,m = 0: the formation task is not controlled while the avoidance task is active"),
    ]
    return Verdict("8", "NSB formation control with collision avoidance", tuple(conds), gains=_gd(g),
                   bounds=b.to_dict(), notes=(f"lambda_o* = {lo:.6g} (8.60); margin delta_L = {g.lam_o - lo:.6g}",))
