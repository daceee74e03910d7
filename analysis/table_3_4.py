r"""Table 3.4: static PD+ (3.14) versus exponential-gain PD+ (3.18), 10,000 random runs.

Thesis setup (Section 3.5.1, last paragraph): rigid body without disturbances
or noise, "controller gains k; = k, = 2, kyw = kq = 1 for (3.14) and (3.18)"
(OCR).  **Reading** (B): ``k_p = k_w = 2, k_1 = k_2 = 1``, i.e. the gains of
the section's single manoeuvre: static PD+ kp = kd (= k_w) = 2, exponential
PD+ kp = 1, kd = 1.6 with k1 = k2 = 1.  The literal alternative (A: kp = 2,
kd = 1 for both laws, k1 = k2 = 1) gives J_p = 3.01 / 11.1, far from the
printed 2.140 / 4.174, while (B) gives 2.13 / 4.27 (3,000-run check), so (B)
is used; ``gains="A"`` runs the other reading.  Random initial quaternions;
initial angular velocity normal with sd stepped evenly from 0.01 to 0.5 rad/s
over the 10,000 runs; t_f = 30 s (the section's manoeuvre length); J =
diag(4.35, 4.33, 3.664).  The text does not say which equilibrium; we use
``shortest`` (sign of eta~(t0)), the choice the single manoeuvres of Section
3.5 make (Table 3.2 reproduces with it); fixed ``+`` gives J_p = 16 for the
exponential law, far off.

Integrator: batched RK4 at dt = 0.01 s (the thesis used ODE45 at 1e-9 without
noise; the campaign's accuracy check bounds the difference, ~1e-11 relative).

Random quaternions: ``q = "uniform"`` (Haar, normalised Gaussian) is our
choice; ``"uniform-angle"`` (angle uniform in [0, 2 pi), random axis) is run as
the sensitivity case and reported in ``sensitivity``.
"""

from __future__ import annotations

from toolbox.batch import run_campaign

THESIS = {  # Table 3.4, columns J_p | J_q | J_w
    "static": {"J_p": 2.140, "J_q": 2.060, "J_w": 0.947},
    "exponential": {"J_p": 4.174, "J_q": 1.382, "J_w": 0.916},
}


GAINS = {
    "B": ({"kp": 2.0, "kd": 2.0}, {"kp": 1.0, "kd": 1.6, "k1": 1.0, "k2": 1.0}),
    "A": ({"kp": 2.0, "kd": 1.0}, {"kp": 2.0, "kd": 1.0, "k1": 1.0, "k2": 1.0}),
}


def spec(runs: int = 10000, seed: int = 34, q: str = "uniform", gains: str = "B") -> dict:
    static, expo = GAINS[gains]
    return {
        "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
        "controller": {"law": "pd+", **static, "equilibrium": "shortest"},
        "simulation": {"t_final": 30.0, "solver": "rk4", "dt": 0.01},
        "campaign": {
            "runs": runs, "seed": seed, "q": q, "w_sd": [0.01, 0.5],
            "compare": [
                {"name": "static", "law": "pd+", **static},
                {"name": "exponential", "law": "pd+exp", **expo},
            ],
        },
    }


def rows_from(result, thesis=THESIS, note="") -> list:
    rows = []
    for name, ref in thesis.items():
        v = result.variants[name]
        for f in ("J_p", "J_q", "J_w"):
            m = float(v[f].mean())
            rows.append({"label": f"{name} {f}", "thesis": ref[f], "measured": m,
                         "rel_diff": (m - ref[f]) / ref[f], "note": note})
    return rows


def run(runs: int = 10000, seed: int = 34, q: str = "uniform", sensitivity: bool = True, gains: str = "B",
        **kw) -> dict:
    main = run_campaign(spec(runs, seed, q, gains), **kw)
    out = {"table": "3.4", "runs": runs, "seed": seed, "q": q, "equilibrium": "shortest", "gains": gains,
           "rows": rows_from(main, note=f"mean over {runs} runs, q={q}"),
           "summary": main.summary(), "wall_s": main.wall_s}
    if sensitivity:
        alt = "uniform-angle" if q != "uniform-angle" else "uniform"
        other = run_campaign(spec(runs, seed, alt, gains), **kw)
        out["sensitivity"] = {"q": alt, "rows": rows_from(other, note=f"mean over {runs} runs, q={alt}")}
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps({k: v for k, v in run().items() if k != "summary"}, indent=1))
