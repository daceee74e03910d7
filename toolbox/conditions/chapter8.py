r"""Chapter 8, null-space-based formation control with collision avoidance ((8.50)-(8.60)).

* (8.55): without conflicting tasks ``V_dot = -x^T P x``, ``P = diag{gamma K_p, K_d, lambda_o lambda_1, lambda_o lambda_2}``.
* After (8.57): with the collision-avoidance task active, ``q33,m >= 2 q34,M`` needs ``lambda_1 > 2 lambda_2``.
* (8.58)-(8.60): the variable task gain must exceed
  ``lambda_o* = (b + sqrt(b^2 + 4 a c)) / (2 a)`` with ``a = k_dm s^2``, ``b = 2 k_dM s (|p~| + |p~_dot|)``,
  ``c = k_dM |p~_dot|^2 + 2 k_dM |p~_dot||p~| + gamma (k_pM + gamma k_dM) |p~|^2`` (reading of the OCR;
  ``s = |sigma~_o|``, ``bounds.task_err``; ``|p~|``, ``|p~_dot|`` are ``bounds.pos_err``, ``bounds.vel_err``).
"""

from __future__ import annotations

import math

from .chapter3 import _gd
from .params import Bounds, NSBGains
from .verdict import Condition, Verdict

__all__ = ["theorem_8", "lambda_o_star"]


def lambda_o_star(g: NSBGains, b: Bounds) -> float:
    s, p, v = b.task_err, b.pos_err, b.vel_err
    a = g.kd * s * s
    bb = 2 * g.kd * s * (p + v)
    c = g.kd * v * v + 2 * g.kd * v * p + g.gamma * (g.kp + g.gamma * g.kd) * p * p
    return (bb + math.sqrt(bb * bb + 4 * a * c)) / (2 * a)


def theorem_8(gains: NSBGains, bounds: Bounds) -> Verdict:
    g, b = gains, bounds
    lo = lambda_o_star(g, b)
    conds = [
        Condition("P positive definite", "8.55", min(g.gamma * g.kp, g.kd, g.lam_o * g.lam1, g.lam_o * g.lam2), 0.0,
                  "lower"),
        Condition("lambda_1 above 2 lambda_2 (collision avoidance active)", "8.57", g.lam1, 2 * g.lam2, "lower"),
        Condition("task gain above lambda_o*", "8.60", g.lam_o, lo, "lower", strict=False),
    ]
    return Verdict("8", "NSB formation control with collision avoidance", tuple(conds), gains=_gd(g),
                   bounds=b.to_dict())
