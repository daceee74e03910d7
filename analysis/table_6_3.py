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

FINDINGS = """Table 6.3: the gains are not given; readings tried and a forced lower bound on J_pow.

J_pow: the leader is Keplerian (its perturbations are compensated, Section 2.8.1) and the follower
feels J2 in full, so holding it at p_d costs about int (m |a_J2|)^2 dt = 1.07e4 N^2 s per orbit of
the 600 x 750 km, i = 71 deg orbit (a_J2 of (2.107) along the Kepler orbit, m = 100 kg), whatever
the gains; drag adds ~1e-6 N.  The printed 5803 and 5551 are about half of that: they fit a horizon
of about half an orbit or half our J2 load, not one orbit; the horizon is not stated.

Readings (J_pos / J_vel / J_pow, I^2 then without integral action; thesis 3.43e5/133/5803 and
2.40e5/159/5551):

* Table 6.4's gains K_p = 0.1, K_d = 10, k1 = 1e-4, k2 = 1e-2 with (k_i, k_xi) = (1e-3, 1) (the rows):
  one orbit 4.8e6/28/1.46e4 and 1.2e6/98/1.42e4; two orbits 4.9e6/28/2.5e4 and 2.1e6/101/2.5e4;
  (1e-4, 1): 3.1e7/23/1.44e4 and 1.4e6/94/1.40e4; (1e-3, 0.1): 3.9e5/115/1.64e4 and 5.3e5/134/1.64e4;
* the same without the exponential terms (k1 = k2 = 0): (1e-3, 1) 5.0e6/11/1.15e4 and
  1.4e6/63/1.15e4; (1e-4, 1) 3.3e7/5.6/1.14e4 and 1.6e6/59/1.15e4; (1e-3, 0.1) 4.5e5/88/1.28e4 and
  6.2e5/101/1.28e4;
* Section 6.5.2's K_p = 0.1, K_d = 2 with (1e-3, 1): one orbit 5.0e6/32/1.38e4 and 1.4e6/278/1.37e4;
* horizons 1000-4000 s with Table 6.4's gains: J_pow 4.6e3-1.2e4 (the transient alone costs
  4.6e3-6.9e3 in the first 1000 s).

(k_i, k_xi) = (1e-3, 0.1) puts J_vel within 16 % and the I^2 J_pos within 14 %, but the other J_pos
is 2.2x and the I^2 law then has the smaller J_pos, the opposite of the table; with k_xi = 1 the I^2 J_pos is 4-20x the other.  The
qualitative result (I^2 slower, smaller residual: 1.2 m against 15.8 m) is reproduced.  Cause of
the numbers not found; nothing is tuned."""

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
            rows.append(row(f"Table 6.3 {k} {name}", THESIS[k][i], f[name],
                            "gains not given in the thesis; Table 6.4 gains used; 3 gain sets x 3 (k_i, k_xi) x horizons "
                            "tried, none fits; J_pow >= ~1.07e4 N^2 s per orbit is forced by J2 (FINDINGS); cause not found"))
        late = tr.t > 0.75 * tr.t[-1]
        rows.append(row(f"Table 6.3 {k} residual max|p~| (last quarter) [m]", None, np.abs(tr.p_err[late]).max(),
                        "Fig. 6.7: I^2 shrinks the residual"))
    return {"rows": rows, "findings": FINDINGS, "runs": R, "provenance": provenance(quick=quick)}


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
