"""Table 3.2: static PD+ (3.15) against exponential-gain PD+ (3.20), 30 s manoeuvre.

Section 3.5.1: kp = kw = 2 for (3.15); kp = 1, kd = 1.6, k1 = k2 = 1 for (3.20);
q0 = [-0.3772, -0.4329, 0.6645, 0.4783], w0 = [0.1, -0.3, 0.2].  eta(0) < 0, so
the shortest-rotation rule picks the negative equilibrium.  Columns J_p | J_q | J_w.

The exponential row does not reproduce with (3.20) as printed, whose proportional gain is
kp exp(k1 e_q^T e_q) with e_q^T e_q = 2 (1 - s eta~) (3.5): 4.020 / 3.314 / 0.846.  With the
exponent on eps~^T eps~ instead, the same gains give 2.707 / 4.011 / 0.765 noise-free, within
0.5 % of the printed 2.719 / 4.015 / 0.765.  So the thesis's simulation most likely used
eps~^T eps~ = 1 - eta~^2 in the exponent.  That is a different law from (3.20): as a function
of |e_q|^2 = r its gain is exp(k1 (r - r^2/4)), which falls again for r > 2, outside
Table 3.1's class and the proofs.  So it is not a toolbox law; :func:`exp_eps_variant`
integrates it here (SciPy DOP853 at 1e-10, noise-free) to explain the table, and its rows
are labelled as that reading.
"""

import numpy as np
from scipy.integrate import solve_ivp

from toolbox.control.gains import ExpGains, PDPlusGains
from toolbox.control.law import Controller

from ._common import row
from ._section_3_5 import Q0, W0, study

INERTIA = (4.35, 4.33, 3.664)


def exp_eps_variant(kp=1.0, kd=1.6, k1=1.0, k2=1.0, q0=Q0, w0=W0, t_final=30.0) -> dict:
    """(J_p, J_q, J_w) of PD+ with the exponent on eps~^T eps~ (not (3.20)), regulation, noise-free.

    tau = -kp exp(k1 eps^T eps) s eps/2 - kd exp(k2 |w|^2) w, with the shortest equilibrium
    s = sign(eta(0)); plant (2.82)-(2.83) with J = diag(4.35, 4.33, 3.664); functionals (2.124).
    """
    J = np.array(INERTIA)
    s = 1.0 if q0[0] >= 0 else -1.0

    def f(t, x):
        eta, eps, w = x[0], x[1:4], x[4:7]
        tau = -kp * np.exp(k1 * (eps @ eps)) * s * eps / 2 - kd * np.exp(k2 * (w @ w)) * w
        return np.concatenate(([-0.5 * eps @ w], 0.5 * (eta * w + np.cross(eps, w)),
                               (tau - np.cross(w, J * w)) / J, [tau @ tau, eps @ eps, w @ w]))

    sol = solve_ivp(f, (0.0, t_final), np.concatenate((q0, w0, np.zeros(3))), method="DOP853",
                    rtol=1e-10, atol=1e-10)
    return dict(zip(("J_p", "J_q", "J_w"), (float(v) for v in sol.y[7:10, -1])))

CONTROLLERS = {
    "Static PD+": Controller("pd+", PDPlusGains(2.0, 2.0)),
    "Exponential PD+": Controller("pd+exp", ExpGains(1.0, 1.6, 1.0, 1.0)),
}
THESIS = {"Static PD+": (2.409, 4.202, 0.767), "Exponential PD+": (2.719, 4.015, 0.765)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    out = study("table-3.2", "Table 3.2: static vs exponential PD+, 30 s", CONTROLLERS, THESIS, 30.0,
                seeds or (3 if quick else 20))
    variant = exp_eps_variant()
    for key, thesis_value in zip(("J_p", "J_q", "J_w"), THESIS["Exponential PD+"]):
        note = ("no noise, no disturbance; a reading of the thesis's simulation, not (3.20): "
                "kp exp(k1 eps~^T eps~) instead of kp exp(k1 e_q^T e_q); SciPy DOP853 1e-10")
        out["rows"].append(row(f"Exponential PD+ {key}, exponent on eps~^T eps~ (noise-free)", thesis_value,
                               variant[key], note))
    out["exp_eps_variant"] = variant
    for r in out["rows"]:
        if r["label"].startswith("Exponential PD+ J_") and abs(r["rel_diff"]) > 0.05:
            r["note"] += ("; (3.20) as printed: its gain kp exp(k1 e_q^T e_q) = 3.5 kp at t0; the thesis's values come "
                          "back within 0.5 % with the exponent on eps~^T eps~ (rows 'exponent on eps~^T eps~')")
    return out
