"""Table 3.2: static PD+ (3.15) against exponential-gain PD+ (3.20), 30 s manoeuvre.

Section 3.5.1: kp = kw = 2 for (3.15); kp = 1, kd = 1.6, k1 = k2 = 1 for (3.20);
q0 = [-0.3772, -0.4329, 0.6645, 0.4783], w0 = [0.1, -0.3, 0.2].  eta(0) < 0, so
the shortest-rotation rule picks the negative equilibrium.  Columns J_p | J_q | J_w.
"""

from toolbox.control.gains import ExpGains, PDPlusGains
from toolbox.control.law import Controller

from ._section_3_5 import study

CONTROLLERS = {
    "Static PD+": Controller("pd+", PDPlusGains(2.0, 2.0)),
    "Exponential PD+": Controller("pd+exp", ExpGains(1.0, 1.6, 1.0, 1.0)),
}
THESIS = {"Static PD+": (2.409, 4.202, 0.767), "Exponential PD+": (2.719, 4.015, 0.765)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    return study("table-3.2", "Table 3.2: static vs exponential PD+, 30 s", CONTROLLERS, THESIS, 30.0,
                 seeds or (3 if quick else 20))
