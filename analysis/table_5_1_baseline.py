r"""Table 5.1 baseline: how often the ``shortest`` rule picks the cheaper equilibrium.

Section 5.4.1: PD+ (3.14) with kp = 1, kd = 2, 30 s, no disturbance or noise;
random initial quaternion; normal initial angular velocity with sd 0.01, 0.1,
1 rad/s (cases 1-3, 10,000 runs each) and sd stepped evenly from 0.01 to 1.5
rad/s over 100,000 runs ("total").  Every initial state is rolled out to
**both** equilibria (``compare = "equilibria"``), the cheaper one by
P+- = J_p = int tau^T tau dt (5.12) is the truth, and a hit is a rule choosing
it.

The thesis's 99.7 / 85.5 / 92.0 / 89.2 % are for its *statistical* rule
(5.13)-(5.15); this module reports the **shortest-rule baseline**
(s = sgn eta~(t0), +1 at 0), which the statistical rule should beat.  The
``thesis`` column is that statistical rule's rate, shown for reference only.
Random quaternions: "uniform" (Haar); pass ``q="uniform-angle"`` for the
sensitivity case.
"""

from __future__ import annotations

from toolbox.batch import run_campaign

from .table_5_1 import QUICK_RUNS

CASES = (  # label, sd, runs, thesis hit rate of the statistical rule [%]
    ("case 1 (sd 0.01)", 0.01, 10000, 99.7),
    ("case 2 (sd 0.1)", 0.1, 10000, 85.5),
    ("case 3 (sd 1)", 1.0, 10000, 92.0),
    ("total (sd 0.01..1.5)", [0.01, 1.5], 100000, 89.2),
)


def spec(sd, runs: int, seed: int, q: str = "uniform") -> dict:
    return {
        "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
        "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "equilibrium": "shortest"},
        "simulation": {"t_final": 30.0, "solver": "rk4", "dt": 0.01},
        "campaign": {"runs": runs, "seed": seed, "q": q, "w_sd": sd, "compare": "equilibria"},
    }


def run(quick: bool = False, runs=None, seed: int = 51, q: str = "uniform", **kw) -> dict:
    """``quick``: the case counts of Table 5.1's quick mode (:data:`analysis.table_5_1.QUICK_RUNS`, 2,000
    in all); ``runs``: one count for every case instead (overrides ``quick``); else the thesis counts."""
    rows = []
    details = {}
    for i, (label, sd, n, thesis) in enumerate(CASES):
        n = int(runs) if runs is not None else (QUICK_RUNS[i] if quick else n)
        res = run_campaign(spec(sd, n, seed + i, q), **kw)
        sel = res.summary()["selector"]
        measured = 100.0 * sel["hit_rate"]
        rows.append({"label": label, "thesis": thesis, "measured": measured, "rel_diff": None,
                     "note": f"shortest-rule hits {sel['hits']}/{n}; thesis value is the statistical rule's"})
        details[label] = sel
    return {"table": "5.1 (baseline)", "rule": "shortest", "q": q, "quick": bool(quick), "rows": rows,
            "selector": details}


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=1))
