r"""Table 5.1: how often each equilibrium-selection rule picks the cheaper equilibrium.

Protocol (Section 5.4.1, with the Section 5.2 set-up)
-----------------------------------------------------
PD+ (3.14), kp = 1, kd = 2, regulation to the identity, 30 s, no disturbance or
noise, Section 2.8.1 inertia.  Random initial quaternion (``q``, see below) and
initial angular velocity omega(0) ~ N(0, sd^2 I): sd = 0.01, 0.1 and 1 rad/s
(10,000 runs each, "case 1-3") and sd stepped evenly from 0.01 to 1.5 rad/s
over 100,000 consecutive runs ("total").  Every initial state is rolled out
**toward both equilibria** with the batched engine (classical RK4 at dt = 0.01,
the thesis's ODE4 step); the truth is the cheaper one by
P+- = int_0^30 tau^T tau dt (5.12) (+1 on an exact tie).

Each rule is scored by

* hit rate: the fraction of runs where it chose the cheaper equilibrium;
* energy regret: P_chosen / P_best - 1 per run (0 on a hit), mean and 95th
  percentile (most runs are hits, so the 95th percentile is often 0; the
  mean and the conditional regret of the misses are reported too).

Rules (all vectorised in :mod:`toolbox.selection.batched`, identical choices to
the scalar rules): ``shortest`` (sgn eta), ``statistical`` ((5.13)-(5.17),
k_eta = 1, k_eta_dot = 70, w_c1 = 0.1, w_c2 = 0.4), ``optimal`` ((5.33)-(5.34),
Q = R = I, tf = 30, both readings ``angle`` and ``eps`` of the initial error),
``optimal/pd_plus`` (our linearised closed-loop energy prediction -- an
addition, not the thesis's rule), ``energy`` (both Section 9.2.1 variants) and
``rollout`` (the batched rollouts themselves: 100 % by construction, the bound
no rule can beat).  Only the statistical rule has a thesis value
(99.7 / 85.5 / 92.0 / 89.2 %).

Findings (full study, seed 1; see :data:`FINDINGS`)
--------------------------------------------------
The statistical rule reproduces case 1 (99.1 % Haar, 99.4 % uniform-angle,
thesis 99.7 %; near ties explain the rest).  It is 8-11 points *better* than
the thesis in case 2 and 6-16 points *worse* in case 3 and the total.  The
attitude distribution moves cases 2 and 3 in opposite directions, and tie
counting moves them by at most 1.3 points, so neither explains the split.
The optimal rule's two readings win in different regimes: ``angle`` at small
rates (92 % vs 65 %), ``eps`` by 1-2 points at medium and large rates.
"""

from __future__ import annotations

import time

import numpy as np

from toolbox.batch.distributions import initial_states
from toolbox.selection import batched as B

from ._common import provenance, row

#: label, sd (a, b), thesis runs, thesis hit rate of the statistical rule [%]
CASES = (
    ("case 1 (sd 0.01)", (0.01, 0.01), 10000, 99.7),
    ("case 2 (sd 0.1)", (0.1, 0.1), 10000, 85.5),
    ("case 3 (sd 1)", (1.0, 1.0), 10000, 92.0),
    ("total (sd 0.01..1.5)", (0.01, 1.5), 100000, 89.2),
)
#: quick mode: 2,000 trials in all
QUICK_RUNS = (250, 250, 250, 1250)
#: relative |P+ - P-| / min(P+, P-) below which a run counts as a near tie
TIE_TOLS = (1e-3, 1e-2)

INERTIA = (4.35, 4.33, 3.664)
KP, KD, T_FINAL, DT = 1.0, 2.0, 30.0, 0.01


def _rules():
    """name -> (function (q, w) -> choices, description).  Order = table order."""
    return {
        "shortest": (lambda q, w: B.shortest_choices(q), "sgn eta~(t0) (Section 3.1)"),
        "statistical": (lambda q, w: B.statistical_choices(q, w),
                        "(5.13)-(5.17), k_eta = 1, k_eta_dot = 70, w_c1 = 0.1, w_c2 = 0.4"),
        "optimal/angle": (lambda q, w: B.optimal_choices(q, w, INERTIA, kp=KP, kd=KD, t_final=T_FINAL,
                                                         error_reading="angle"),
                          "(5.33)-(5.34), Q = R = I, tf = 30, e0+- = (theta or theta - 2 pi)/2 k"),
        "optimal/eps": (lambda q, w: B.optimal_choices(q, w, INERTIA, kp=KP, kd=KD, t_final=T_FINAL,
                                                       error_reading="eps"),
                        "(5.33)-(5.34), Q = R = I, tf = 30, e0+- = +-eps~ (printed reading)"),
        "optimal/pd_plus": (lambda q, w: B.optimal_choices(q, w, INERTIA, kp=KP, kd=KD, t_final=T_FINAL,
                                                           model="pd_plus"),
                            "addition: linearised PD+ energy prediction, angle reading"),
        "energy/lyapunov": (lambda q, w: B.energy_choices(q, w, INERTIA, KP, variant="lyapunov"),
                            "Section 9.2.1, V(t0) of (B.10); equals sgn eta"),
        "energy/turning_point": (lambda q, w: B.energy_choices(q, w, INERTIA, KP, variant="turning_point"),
                                 "Section 9.2.1, turning-point variant"),
        "rollout": (None, "cheaper of the two batched RK4 rollouts (the truth itself)"),
    }


RULES = tuple(_rules())

FINDINGS = (
    "Statistical rule against Table 5.1 (full study, seed 1): a uniform (Haar) q gives 99.1 / 96.5 / 76.1 / "
    "77.3 %, and a uniform-angle q gives 99.4 / 93.6 / 85.6 / 84.0 %. The thesis prints 99.7 / 85.5 / 92.0 / "
    "89.2 %. (1) Case 1 agrees to 0.3-0.6 pt. Near ties (|P+ - P-| < 1 % of P_best: 2.6 % of the Haar runs, "
    "1.2 % of the uniform-angle runs) explain the rest: counted as hits, they give 99.8 %. (2) Case 2 beats the "
    "thesis by 8-11 pt under every attitude distribution tried (Haar, uniform-angle, cube, euler: 93.6-97.3 %). "
    "Binned by |eta|, its hit rate never falls below 91 %, so no attitude distribution gives 85.5 %. (3) Case 3 "
    "and the total fall 6-16 pt short (about 80 % of the stepped-sd runs are in rule case 3, so the total follows "
    "case 3). The case-3 hit rate rises with |eta| (55 % at |eta| < 0.1, 98 % above 0.9). uniform-angle "
    "over-weights |eta| near 1 and so comes closer (85.6 / 84.0 %). Only an attitude distribution concentrated "
    "harder at |eta| = 1 could give 92 %, and that would push case 2 further from 85.5 %. uniform-angle is the "
    "closer of the two readings in all four cases. (4) Ties: exact ties have probability zero. Near "
    "ties (< 1 %) are 0.9-2.7 % of runs, and counting them as hits moves the rates by 0.4-1.3 pt. Ties account "
    "for the case-1 residual but not for cases 2-3. (5) The truth is sound: batched RK4 at dt = 0.01 matches the "
    "adaptive rollout rule (DOP853, 1e-9) to 1e-6 in J_p on a sample (tests/selection/test_table_5_1.py), and "
    "Table 5.2 is reproduced (analysis/table_5_2.py). We cannot reproduce the 85.5 / 92.0 split with the "
    "printed constants (k_eta = 1, k_eta_dot = 70, w_c1 = 0.1, w_c2 = 0.4). Some protocol detail the text does "
    "not give (the generator of q or w, or how hits were counted) must differ; we tuned nothing to close the gap."
)


def _regret(chosen_plus, Pp, Pm, Pbest):
    chosen = np.where(chosen_plus, Pp, Pm)
    return chosen / Pbest - 1.0


def score(choice, best, Pp, Pm) -> dict:
    """Hit rate and regret statistics of one rule's ``choice`` against the rollouts."""
    Pbest = np.minimum(Pp, Pm)
    hit = choice == best
    reg = _regret(choice > 0, Pp, Pm, Pbest)
    rel = np.abs(Pp - Pm) / Pbest
    n = len(choice)
    d = {
        "runs": int(n), "hits": int(hit.sum()), "hit_rate": float(hit.mean()),
        "hit_rate_se": float(np.sqrt(hit.mean() * (1 - hit.mean()) / n)),
        "regret_mean": float(reg.mean()), "regret_p95": float(np.percentile(reg, 95)),
        "regret_p99": float(np.percentile(reg, 99)), "regret_max": float(reg.max()),
        "regret_mean_of_misses": float(reg[~hit].mean()) if np.any(~hit) else 0.0,
        "plus_fraction": float(np.mean(choice > 0)),
    }
    for tol in TIE_TOLS:
        d[f"hit_rate_ties_{tol:g}"] = float(np.mean(hit | (rel < tol)))
    return d


def case_study(sd, runs: int, seed: int, q: str = "uniform", threads=None) -> dict:
    """One Table 5.1 case: draws, rollouts toward both equilibria, and every rule's score."""
    st = initial_states(seed, 0, runs, runs, q, list(sd))
    q0, w0 = st["q0"], st["w0"]
    t0 = time.perf_counter()
    best, Pp, Pm = B.rollout_choices(q0, w0, t_final=T_FINAL, dt=DT, threads=threads)
    t_roll = time.perf_counter() - t0
    t0 = time.perf_counter()
    choices = {}
    for name, (fn, _) in _rules().items():
        choices[name] = best if fn is None else fn(q0, w0)
    t_rules = time.perf_counter() - t0
    Pbest = np.minimum(Pp, Pm)
    rel = np.abs(Pp - Pm) / Pbest
    _, cases = B.statistical_choices(q0, w0, return_case=True)
    return {
        "q0": q0, "w0": w0, "P_plus": Pp, "P_minus": Pm, "best": best, "choices": choices,
        "scores": {n: score(c, best, Pp, Pm) for n, c in choices.items()},
        "plus_cheaper_fraction": float(np.mean(best > 0)),
        "near_tie_fraction": {f"{tol:g}": float(np.mean(rel < tol)) for tol in TIE_TOLS},
        "statistical_case_counts": {int(c): int(np.sum(cases == c)) for c in (1, 2, 3)},
        "seconds": {"rollouts": t_roll, "rules": t_rules},
    }


def run(quick: bool = False, runs=None, seed: int = 1, q: str = "uniform", threads=None,
        keep_arrays: bool = False) -> dict:
    """Table 5.1 for every rule.

    ``quick``: 2,000 trials in all (250 / 250 / 250 / 1,250).  ``runs``: one
    count for every case instead (overrides ``quick``).  Case ``i`` uses seed
    ``seed + i``.  ``q``: the attitude distribution ("uniform" = Haar, or
    "uniform-angle", "cube", "euler"; :mod:`toolbox.batch.distributions`).
    ``keep_arrays``: also return the per-run arrays (for the notebook's figures).
    """
    from toolbox.batch import simulate_batch
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop

    t_start = time.perf_counter()
    loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(KP, KD)))
    simulate_batch(loop, np.array([[1.0, 0, 0, 0]]), np.zeros((1, 3)), DT, dt=DT, sign=1)  # JIT / cache load
    t_warm = time.perf_counter() - t_start
    rules = _rules()
    rows, cases = [], {}
    for i, (label, sd, n_thesis, thesis) in enumerate(CASES):
        n = int(runs) if runs is not None else (QUICK_RUNS[i] if quick else n_thesis)
        cs = case_study(sd, n, seed + i, q, threads)
        for name in RULES:
            s = cs["scores"][name]
            th = thesis if name == "statistical" else None
            note = (f"{s['hits']}/{n} hits (+-{100 * s['hit_rate_se']:.2f} pt s.e.); with near ties "
                    f"(|dP| < 1 %) as hits {100 * s['hit_rate_ties_0.01']:.1f} %; {rules[name][1]}")
            if name == "statistical":
                note += f"; thesis {thesis} % ({q} q)"
                if abs(100.0 * s["hit_rate"] / thesis - 1.0) > 0.05:
                    note += ("; not reproduced: neither uniform-angle attitudes nor counting near ties closes the gap "
                             "(FINDINGS); cause not found")
            rows.append(row(f"{label}: {name} hit rate [%]", th, 100.0 * s["hit_rate"], note))
            rows.append(row(f"{label}: {name} regret mean [%]", None, 100.0 * s["regret_mean"],
                            f"mean of P_chosen/P_best - 1; misses alone {100 * s['regret_mean_of_misses']:.2f} %"))
            rows.append(row(f"{label}: {name} regret p95 [%]", None, 100.0 * s["regret_p95"],
                            f"95th percentile of P_chosen/P_best - 1; p99 {100 * s['regret_p99']:.2f} %, "
                            f"max {100 * s['regret_max']:.1f} %"))
        keep = {k: cs[k] for k in ("scores", "plus_cheaper_fraction", "near_tie_fraction",
                                    "statistical_case_counts", "seconds")}
        keep["runs"] = n
        keep["sd"] = list(sd)
        keep["seed"] = seed + i
        if keep_arrays:
            keep.update({k: cs[k] for k in ("q0", "w0", "P_plus", "P_minus", "best", "choices")})
        cases[label] = keep
    wall = time.perf_counter() - t_start
    better = {lab: ("angle" if c["scores"]["optimal/angle"]["hit_rate"] > c["scores"]["optimal/eps"]["hit_rate"]
                    else "eps") for lab, c in cases.items()}
    per = "; ".join(f"{lab}: {100 * c['scores']['optimal/angle']['hit_rate']:.1f} % angle vs "
                    f"{100 * c['scores']['optimal/eps']['hit_rate']:.1f} % eps" for lab, c in cases.items())
    notes = [
        FINDINGS,
        f"optimal rule, which error reading predicts better: {per}. With w0 != 0, 'eps' ignores eta: "
        "|e_f+|^2 - |e_f-|^2 = 2 tf eps^T H^-2 w0, a weighted eta_dot, so it is the case-2 rule. It fails at "
        "small rates and wins by 1-2 pt at medium and large ones, where the rotation already under way decides. "
        "'angle' sees the path length and is the better reading where the shortest path matters (sd 0.01).",
        "regret: " + "; ".join(f"{lab}: statistical {100 * c['scores']['statistical']['regret_mean']:.2f} %, "
                               f"optimal/angle {100 * c['scores']['optimal/angle']['regret_mean']:.2f} %, "
                               f"optimal/eps {100 * c['scores']['optimal/eps']['regret_mean']:.2f} % mean"
                               for lab, c in cases.items())
        + ". Hit rate and regret rank the rules differently. In case 3 the statistical rule hits more often "
        "than the optimal rule (76 % against 73-74 % in the full study), yet its mean regret is about twice as "
        "large, and over the total the optimal rule wins on both. The optimal rule's misses fall where P+ ~ P- "
        "(Remark 5.3); the statistical rule's case-3 misses are expensive.",
        "energy/lyapunov is sgn(eta) exactly (V+ - V- = -2 kp eta); energy/turning_point equals it whenever "
        "the rate-energy term is negligible against 2 kp |eta|, so both are no better than shortest at small sd.",
    ]
    return {
        "id": "table-5.1",
        "title": "Table 5.1: equilibrium-selection hit rates and energy regret over random campaigns",
        "q": q, "quick": bool(quick), "rules": {n: d for n, (_, d) in rules.items()},
        "rows": rows, "cases": cases, "notes": notes, "better_error_reading": better,
        "seconds": {"wall": wall, "warmup": t_warm},
        "provenance": provenance(solver="RK4 (batched)", dt=DT, kp=KP, kd=KD, t_final=T_FINAL, seed=seed, q=q,
                                 runs=[c["runs"] for c in cases.values()]),
    }


def summary_table(result: dict) -> str:
    """Markdown table: hit rate / regret mean / regret p95 per rule and case."""
    labels = list(result["cases"])
    head = "| rule | " + " | ".join(labels) + " |\n|---|" + "---|" * len(labels) + "\n"
    lines = []
    for name in RULES:
        cells = []
        for lab in labels:
            s = result["cases"][lab]["scores"][name]
            cells.append(f"{100 * s['hit_rate']:.1f} % / {100 * s['regret_mean']:.2f} % / {100 * s['regret_p95']:.2f} %")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    thesis = " | ".join(f"{t} %" for *_, t in CASES)
    lines.append(f"| thesis (statistical) | {thesis} |")
    return head + "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    import sys

    res = run(quick="--quick" in sys.argv, q=next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--q=")),
                                                  "uniform"))
    print("hit rate / regret mean / regret p95\n" + summary_table(res))
    print(f"wall {res['seconds']['wall']:.1f} s")
    for n in res["notes"]:
        print("-", n)
