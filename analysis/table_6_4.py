"""Table 6.4: 10,000 random translational manoeuvres, (6.23) vs (6.19) vs (6.31).

Protocol: no disturbance, no noise; p(t0) ~ N(0, 50^2 I) m, p_dot(t0) ~ N(0, 5^2 I) m/s, p_d =
[10, 20, -30] m (Section 6.5.3); k_p = 0.1, k_d = 10, gamma = 1e-3 for (6.19); plus k1 = 1e-4,
k2 = 1e-2 for (6.31); plus k_i = k_xi = 0 for (6.23).  Horizon (not stated) 1000 s, RK4 at 0.5 s
(compiled, parallel batch).  The thesis's claim: per-axis gains (6.23) cut J_pow by > 30% versus
(6.31) with a marginal change of J_pos.  We measure and report it.
"""

from __future__ import annotations

import numpy as np

from toolbox.formation.translational import TranslationalGains, batch_translational

from ._common import provenance, row

THESIS = {"(6.23)": (1.29e6, 1.13e3, 3.76e4), "(6.19)": (2.01e6, 884.0, 2.67e4), "(6.31)": (1.25e6, 1.37e3, 5.48e4)}


def laws():
    return {"(6.23)": TranslationalGains("i2-exp", K_p=0.1, K_d=10.0, gamma=1e-3, k1=1e-4, k2=1e-2),
            "(6.19)": TranslationalGains("sliding", K_p=0.1, K_d=10.0, gamma=1e-3),
            "(6.31)": TranslationalGains("scalar-exp", K_p=0.1, K_d=10.0, gamma=1e-3, k1=1e-4, k2=1e-2)}


def run(quick: bool = False, n_runs: int = 10_000, t_final: float = 1000.0, seed: int = 0) -> dict:
    n = 200 if quick else n_runs
    rng = np.random.default_rng(seed)
    p0 = rng.normal(0.0, 50.0, size=(n, 3))
    v0 = rng.normal(0.0, 5.0, size=(n, 3))
    means, rows = {}, []
    for name, g in laws().items():
        b = batch_translational(g, p0, v0, t_final=t_final, dt=0.5)
        means[name] = {k: float(np.mean(b[k])) for k in ("J_pos", "J_vel", "J_pow")}
        for i, k in enumerate(("J_pos", "J_vel", "J_pow")):
            rows.append(row(f"Table 6.4 {name} mean {k}", THESIS[name][i], means[name][k], f"{n} runs, {t_final:g} s"))
    cut = 1.0 - means["(6.23)"]["J_pow"] / means["(6.31)"]["J_pow"]
    dpos = means["(6.23)"]["J_pos"] / means["(6.31)"]["J_pos"] - 1.0
    rows.append(row("J_pow reduction (6.23) vs (6.31)", 1.0 - 3.76 / 5.48, cut, "thesis claims > 30%"))
    rows.append(row("J_pos change (6.23) vs (6.31)", 1.29 / 1.25 - 1.0, dpos, "thesis: marginal increase"))
    return {"rows": rows, "means": means, "provenance": provenance(quick=quick, n_runs=n)}
