"""Table 3.5: static PD+ (3.15) against variable-gain PD+ (3.21), 50 s manoeuvre.

Section 3.5.2: kp = 1.8, kw = 3 for (3.15); alpha = beta = cosh(k1 |x|^2),
nu = 1 - tanh(k2 |x|^2), kp = 0.7, kd = 2.3, k1 = k2 = 1 for (3.21).

Initial state: the text says "the same initial conditions as in Section 3.5.1", but with the
Section 3.5.1 quaternion (eta(0) = -0.3772) no horizon, equilibrium or gain reading fits (static
J_p 2.07, J_q 5.64).  The printed functionals are reproduced (< 1 %) by eta(0) = +0.3772, the
quaternion printed for Section 3.5.3 (line 2901), with w0 = [0.1, -0.3, 0.2] and the shortest
(here positive) equilibrium.  The static row is self-consistent with kp = 1.8, kd = 3 in (3.15):
J_w = V(0)/kd and J_p ~ kp^2/4 J_q + kd^2 J_w - 2 kp kd (1 - |eta0|).
"""

from toolbox.control.gains import DecayFunction, GainFunction, NonlinearGains, PDPlusGains
from toolbox.control.law import Controller

from ._section_3_5 import Q0_352, study

CONTROLLERS = {
    "Static PD+": Controller("pd+", PDPlusGains(1.8, 3.0)),
    "Variable PD+": Controller(
        "pd+nonlinear",
        NonlinearGains(0.7, 2.3, GainFunction("cosh", 1.0), GainFunction("cosh", 1.0), DecayFunction("1-tanh", 1.0)),
    ),
}
THESIS = {"Static PD+": (0.839, 4.147, 0.468), "Variable PD+": (0.833, 4.151, 0.822)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    res = study("table-3.5", "Table 3.5: static vs variable-gain PD+, 50 s", CONTROLLERS, THESIS, 50.0,
                seeds or (3 if quick else 20), q0=Q0_352)
    for r in res["rows"]:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05 and "noise +" in r["label"]:
            r["note"] += ("; the Section 2.8.1 noise adds more J_p in 50 s than the thesis's noise did (its value is "
                          "within 1 % of our noise-free one)")
    return res
