"""Table 6.4: 10,000 random translational manoeuvres, (6.23) vs (6.19) vs (6.31).

Run on the campaign engine: the initial states come from its seeded rho_sd / rho_dot_sd streams
(per 1,024-run block), so the result does not depend on chunking.

Protocol: no disturbance, no noise; p(t0) ~ N(0, 50^2 I) m, p_dot(t0) ~ N(0, 5^2 I) m/s, p_d =
[10, 20, -30] m (Section 6.5.3); k_p = 0.1, k_d = 10, gamma = 1e-3 for (6.19); plus k1 = 1e-4,
k2 = 1e-2 for (6.31); plus k_i = k_xi = 0 for (6.23).  The thesis's claim: per-axis gains (6.23)
cut J_pow by > 30% versus (6.31) with a marginal change of J_pos.  We measure and report it.

Horizon: Section 6.5.3 does not state the simulation time (the only stated horizons in the text are
one orbit, 5896 s, in Sections 3.5/4.4, and those of Chapter 8).  We use 1000 s: the slow pole of
the (6.19) loop, m l^2 + (k_d + m gamma) l + (k_d gamma + k_p) = 0, is -0.0124 1/s (80 s), so the
functionals are settled long before (all three change by < 1e-6 relative between 1000 s and 2000 s,
see :func:`horizon_check`).  Integration: compiled, parallel RK4 with step doubling (maximum step
0.5 s, local tolerance 1e-8); the runs with a large initial |s| make the exponential gains stiff
and get small steps automatically -- a plain 0.5 s RK4 diverged in 6 (6.23) and 30 (6.31) of the
10,000 runs.  ``refined_runs`` counts the runs that took any step below 0.5 s (at this tolerance
most do, during the initial transient: 9860 / 8103 / 9955 of 10,000).  Full run: ~150-170 s on
2 shared cores (was ~570 s and diverged with the allocating fixed-step kernel).

Measured (10,000 runs, campaign seed 0, 83 s): J_pow cut (6.23) vs (6.31) = 41.4% (thesis 31.4%:
3.76 vs 5.48), J_pos change +38.2% (thesis +3.2%, "marginal").  The absolute means differ from the thesis
(its initial-state distribution and horizon are not fully stated).
"""

from __future__ import annotations

import numpy as np

from toolbox.formation.translational import TranslationalGains

from ._common import provenance, row

THESIS = {"(6.23)": (1.29e6, 1.13e3, 3.76e4), "(6.19)": (2.01e6, 884.0, 2.67e4), "(6.31)": (1.25e6, 1.37e3, 5.48e4)}


def laws():
    return {"(6.23)": TranslationalGains("i2-exp", K_p=0.1, K_d=10.0, gamma=1e-3, k1=1e-4, k2=1e-2),
            "(6.19)": TranslationalGains("sliding", K_p=0.1, K_d=10.0, gamma=1e-3),
            "(6.31)": TranslationalGains("scalar-exp", K_p=0.1, K_d=10.0, gamma=1e-3, k1=1e-4, k2=1e-2)}


LAW_TABLES = [
    {"name": "(6.23)", "law": "i2-exp", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3, "k1": 1e-4, "k2": 1e-2},
    {"name": "(6.19)", "law": "sliding", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3},
    {"name": "(6.31)", "law": "scalar-exp", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3, "k1": 1e-4, "k2": 1e-2},
]


def campaign_spec(n_runs: int, t_final: float, seed: int) -> dict:
    """The Table 6.4 protocol as a campaign: seeded N(0, 50^2) m / N(0, 5^2) m/s relative states."""
    return {"campaign": {"runs": n_runs, "seed": seed, "rho_sd": 50.0, "rho_dot_sd": 5.0},
            "translational": {"laws": LAW_TABLES, "t_final": t_final, "dt": 0.5, "rho_d": [10.0, 20.0, -30.0],
                              "m_f": 100.0}}


def sliding_energy_balance(J_pos: float, J_vel: float, k_p: float = 0.1, k_d: float = 10.0, gamma: float = 1e-3,
                           m: float = 100.0, rho_sd: float = 50.0, rho_dot_sd: float = 5.0,
                           p_d=(10.0, 20.0, -30.0)) -> tuple[float, float]:
    """(left side, E[V(0)]) of the exact energy balance of (6.19) without disturbance, for mean functionals.

    V = 1/2 m s^T s + 1/2 k_p p~^T p~ (B.277) has dV/dt = -k_d s^T s - gamma k_p p~^T p~, and
    s = p~_dot + gamma p~ gives int s^T s = J_vel + gamma (|p~(T)|^2 - |p~(0)|^2) + gamma^2 J_pos, so a
    settled run has ``k_d (J_vel - gamma |p~(0)|^2 + gamma^2 J_pos) + gamma k_p J_pos = V(0)``.  Averaged
    over p(0) ~ N(0, rho_sd^2 I), p_dot(0) ~ N(0, rho_dot_sd^2 I): E|p~(0)|^2 = 3 rho_sd^2 + |p_d|^2.
    """
    e2 = 3.0 * rho_sd**2 + float(np.dot(p_d, p_d))
    V0 = 0.5 * m * (3.0 * rho_dot_sd**2 + gamma**2 * e2) + 0.5 * k_p * e2
    lhs = k_d * (J_vel - gamma * e2 + gamma**2 * J_pos) + gamma * k_p * J_pos
    return float(lhs), float(V0)


def _notes(rows: list, means: dict) -> None:
    th, V0 = sliding_energy_balance(THESIS["(6.19)"][0], THESIS["(6.19)"][1])
    ours, _ = sliding_energy_balance(means["(6.19)"]["J_pos"], means["(6.19)"]["J_vel"])
    draw = (f"; the exact energy balance of (6.19) turns the printed J_pos, J_vel into E[V(0)] = {th:.0f} against "
            f"{V0:.0f} for the stated draw (ours {ours:.0f}, sampling): the thesis's initial states carried about "
            f"{th / V0:.1f}x the stated energy (e.g. a velocity sd near {5.0 * ((th - 445.0) / (V0 - 445.0)) ** 0.5:.1f} "
            "m/s instead of 5), so the absolute means cannot match; cause not found")
    for r in rows:
        if r["rel_diff"] is None or abs(r["rel_diff"]) <= 0.05:
            continue
        if r["label"].startswith("Table 6.4"):
            r["note"] += draw
        elif r["label"].startswith("J_pow reduction"):
            r["note"] += "; the claim holds, its size depends on the initial-state draw (see the mean rows)"
        else:
            r["note"] += "; the thesis calls the J_pos change marginal, ours is not; cause not found"


def run(quick: bool = False, n_runs: int = 10_000, t_final: float = 1000.0, seed: int = 0) -> dict:
    """Table 6.4 on the campaign engine (:func:`toolbox.batch.run_translational_campaign`)."""
    from toolbox.batch import run_translational_campaign

    n = 200 if quick else n_runs
    res = run_translational_campaign(campaign_spec(n, t_final, seed))
    means, rows = {}, []
    for name in laws():
        b = res["laws"][name]
        means[name] = {k: float(np.mean(b[k])) for k in ("J_pos", "J_vel", "J_pow")}
        for i, k in enumerate(("J_pos", "J_vel", "J_pow")):
            rows.append(row(f"Table 6.4 {name} mean {k}", THESIS[name][i], means[name][k], f"{n} runs, {t_final:g} s"))
    cut = 1.0 - means["(6.23)"]["J_pow"] / means["(6.31)"]["J_pow"]
    dpos = means["(6.23)"]["J_pos"] / means["(6.31)"]["J_pos"] - 1.0
    rows.append(row("J_pow reduction (6.23) vs (6.31)", 1.0 - 3.76 / 5.48, cut, "thesis claims > 30%"))
    rows.append(row("J_pos change (6.23) vs (6.31)", 1.29 / 1.25 - 1.0, dpos, "thesis: marginal increase"))
    _notes(rows, means)
    return {"rows": rows, "means": means,
            "provenance": provenance(quick=quick, n_runs=n, t_final=t_final, seed=seed, wall_s=res["wall_s"],
                                     integrator="RK4 step doubling, h <= 0.5 s", campaign=res["provenance"])}


def horizon_check(n_runs: int = 500, seed: int = 0) -> dict:
    """Relative change of the mean functionals between 1000 s and 2000 s (settled horizon)."""
    a = run(n_runs=n_runs, t_final=1000.0, seed=seed, quick=False)["means"]
    b = run(n_runs=n_runs, t_final=2000.0, seed=seed, quick=False)["means"]
    return {law: {k: b[law][k] / a[law][k] - 1.0 for k in a[law]} for law in a}
