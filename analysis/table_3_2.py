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
integrates it here (SciPy DOP853 at 1e-10 noise-free; with the Section 2.8.1 noise, RK4 at
0.01 s, for Table 3.3) to explain the tables, and its rows are labelled as that reading.
"""

import math

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from toolbox.control.gains import ExpGains, PDPlusGains
from toolbox.control.law import Controller
from toolbox.core.quaternion import measured_q_s
from toolbox.sim.engine import plant_rates_s
from toolbox.sim.integrate import rk4_run

from ._common import row
from ._section_3_5 import Q0, W0, study

INERTIA = (4.35, 4.33, 3.664)


@njit(cache=True)
def _exp_eps_flow(t, x, k, stage, P):
    """(dx, tau) of the exponent-on-eps~ reading: regulation (q_d = [1, 0, 0, 0] in x[7:11], omega_d = 0)
    on the toolbox's one scalar plant (2.82)-(2.83) with the functionals (2.124) in x[11:14]
    (:func:`toolbox.sim.engine.plant_rates_s`).

    tau = -kp exp(k1 eps_m^T eps_m) s eps_m/2 - kd exp(k2 |w_m|^2) w_m on the measured state of the
    Section 2.8.1 noise model (q_m = (q + n_q)/|q + n_q|, w_m = w + n_w), with the noise sample of
    step k held over the step (row k of ``noise``; no rows: noise-free).
    """
    kp, kd, k1, k2, s, J, J_inv, noise = P
    q0, q1, q2, q3, w0, w1, w2 = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    if noise.shape[0] > 0:
        n = noise[min(k, noise.shape[0] - 1)]
        _, e1, e2, e3 = measured_q_s(q0, q1, q2, q3, n[0], n[1], n[2], n[3])
        v0, v1, v2 = w0 + n[4], w1 + n[5], w2 + n[6]
    else:
        e1, e2, e3, v0, v1, v2 = q1, q2, q3, w0, w1, w2
    gp = -kp * math.exp(k1 * (e1 * e1 + e2 * e2 + e3 * e3)) * s * 0.5
    gd = -kd * math.exp(k2 * (v0 * v0 + v1 * v1 + v2 * v2))
    tau = np.array([gp * e1 + gd * v0, gp * e2 + gd * v1, gp * e3 + gd * v2])
    dx = np.empty(14)
    plant_rates_s(dx, q0, q1, q2, q3, w0, w1, w2, x[7], x[8], x[9], x[10], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                  tau[0], tau[1], tau[2], 0.0, 0.0, 0.0, J, J_inv)
    return dx, tau


@njit(cache=True)
def _exp_eps_rk4(x0, dt, n, P):
    """The final state of n RK4 steps of :func:`_exp_eps_flow` (the thesis's ODE4)."""
    return rk4_run(_exp_eps_flow, x0, 0.0, dt, n, n, P, 3)[1][-1]


def exp_eps_variant(kp=1.0, kd=1.6, k1=1.0, k2=1.0, q0=Q0, w0=W0, t_final=30.0, noise=None, dt=0.01) -> dict:
    """(J_p, J_q, J_w) of PD+ with the exponent on eps~^T eps~ (not (3.20)), regulation.

    tau = -kp exp(k1 eps^T eps) s eps/2 - kd exp(k2 |w|^2) w, with the shortest equilibrium
    s = sign(eta(0)); plant (2.82)-(2.83) with J = diag(4.35, 4.33, 3.664); functionals (2.124).
    Noise-free: SciPy DOP853 at 1e-10.  With ``noise`` (a :class:`~toolbox.sim.noise.MeasurementNoise`),
    RK4 at ``dt`` with one noise sample per step, as the toolbox's noisy runs.
    """
    s = 1.0 if q0[0] >= 0 else -1.0
    x0 = np.concatenate((q0, w0, [1.0, 0.0, 0.0, 0.0], np.zeros(3)))
    J = np.diag(INERTIA)
    if noise is None:
        P = (float(kp), float(kd), float(k1), float(k2), s, J, np.linalg.inv(J), np.zeros((0, 7)))
        sol = solve_ivp(lambda t, x: _exp_eps_flow(t, x, 0, 0, P)[0], (0.0, t_final), x0, method="DOP853",
                        rtol=1e-10, atol=1e-10)
        x = sol.y[:, -1]
    else:
        n = int(round(t_final / dt))
        P = (float(kp), float(kd), float(k1), float(k2), s, J, np.linalg.inv(J), noise.samples(n))
        x = _exp_eps_rk4(x0, dt, n, P)
    return {"J_p": float(x[13]), "J_q": float(x[11]), "J_w": float(x[12])}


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
