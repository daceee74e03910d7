"""Table 3.5: static PD+ (3.15) against variable-gain PD+ (3.21), 50 s manoeuvre.

Section 3.5.2: kp = 1.8, kw = 3 for (3.15); alpha = beta = cosh(k1 |x|^2),
nu = 1 - tanh(k2 |x|^2), kp = 0.7, kd = 2.3, k1 = k2 = 1 for (3.21); the
Section 3.5.1 initial state.
"""

from toolbox.control.gains import DecayFunction, GainFunction, NonlinearGains, PDPlusGains
from toolbox.control.law import Controller

from ._section_3_5 import study

CONTROLLERS = {
    "Static PD+": Controller("pd+", PDPlusGains(1.8, 3.0)),
    "Variable PD+": Controller(
        "pd+nonlinear",
        NonlinearGains(0.7, 2.3, GainFunction("cosh", 1.0), GainFunction("cosh", 1.0), DecayFunction("1-tanh", 1.0)),
    ),
}
THESIS = {"Static PD+": (0.839, 4.147, 0.468), "Variable PD+": (0.833, 4.151, 0.822)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    return study("table-3.5", "Table 3.5: static vs variable-gain PD+, 50 s", CONTROLLERS, THESIS, 50.0,
                 seeds or (3 if quick else 20))
