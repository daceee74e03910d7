"""Table 6.3 / Figures 6.6-6.7: the I^2 law (6.23) with and without integral action (k_i = k_xi = 0).

Protocol: p(t0) = [20, -80, 0] m, p_dot(t0) = 0, p_d = [10, 20, -30] m; Section 2.8.1 follower
perturbations (J2 + drag, leader compensated) on the 600 x 750 km orbit.  The thesis does not
give the Table 6.3 gains; we use the Table 6.4 set (k_p = 0.1, k_d = 10, k1 = 1e-4, k2 = 1e-2) with
gamma = 1e-3, and for the I^2 law k_i = 1e-3, k_xi = 1 (so gamma = k_i/k_xi is the same 1e-3).
The comparison (slower response, smaller residual) is what is reproduced, not the numbers.
"""

from __future__ import annotations

import numpy as np

from toolbox.formation.translational import TranslationalCase, TranslationalGains, simulate_translational
from toolbox.orbit.perturbations import PerturbationModel

from ._common import provenance, row

THESIS = {"i2": (3.43e5, 133.0, 5803.0), "no-int": (2.40e5, 159.0, 5551.0)}
COMMON = dict(K_p=0.1, K_d=10.0, k1=1e-4, k2=1e-2)


def runs(quick: bool = False):
    T = 6000.0 if quick else 2 * 5928.0
    case = TranslationalCase(rho0=[20.0, -80.0, 0.0], rho_d=[10.0, 20.0, -30.0],
                             perturbations=PerturbationModel(include=["j2", "drag"]))
    gi = TranslationalGains("i2-exp", k_i=1e-3, k_xi=1.0, **COMMON)
    g0 = TranslationalGains("i2-exp", gamma=1e-3, **COMMON)
    return {"i2": simulate_translational(case, gi, T, n_samples=1201, rtol=1e-9, atol=1e-9),
            "no-int": simulate_translational(case, g0, T, n_samples=1201, rtol=1e-9, atol=1e-9)}


def run(quick: bool = False) -> dict:
    R = runs(quick)
    rows = []
    for k, tr in R.items():
        f = tr.functionals()
        for i, name in enumerate(("J_pos", "J_vel", "J_pow")):
            rows.append(row(f"Table 6.3 {k} {name}", THESIS[k][i], f[name], "gains not given in the thesis; see module doc"))
        late = tr.t > 0.75 * tr.t[-1]
        rows.append(row(f"Table 6.3 {k} residual max|p~| (last quarter) [m]", None, np.abs(tr.p_err[late]).max(),
                        "Fig. 6.7: I^2 shrinks the residual"))
    return {"rows": rows, "runs": R, "provenance": provenance(quick=quick)}


def plot_figure_6_7(R):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a, k in zip(ax, ("i2", "no-int")):
        a.plot(R[k].t, R[k].p_err)
        a.set_ylabel(f"{k}: p~ [m]")
        a.legend(["x", "y", "z"], fontsize=7)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle("Figure 6.7: relative position error with / without I^2 action")
    return fig
