r"""Table 3.7: static PD+ (3.15) versus nonlinear-gain PD+ (3.19), 10,000 random runs.

Thesis setup (Section 3.5.2, last paragraph), OCR: "alpha(|e_q|^2) =
log(c+e_q^T e_q), beta(|e_w|^2) = 2^(..) and nu(|e_q|) = cos((pi/2)
tanh(e_q^T e_q)) with controller gains k_1 = k_p = 3, k_w = k_d = 1 for both
(3.15) and (3.19)".  **Readings**:

* alpha(r) = ln(e + r): Table 3.1's ``log`` function, ``GainFunction("log", 1)``
  (the "c" is Euler's e so that alpha(0) = 1);
* beta(r) = 2^r: the exponent is lost in the OCR; Table 3.1's ``power``
  function with base a = 2 and k = 1, ``GainFunction("power", 1, a=2)``
  (evaluated at r = |e_w|^2, like every beta);
* nu(r) = cos(pi/2 tanh(r)): ``DecayFunction("cos-tanh", 1)``;
* gains: both proportional gains 3 and both derivative gains 1 (k_p of the
  static law and of (3.19); k_w of the static law, k_d of (3.19)).

No disturbance or noise, so the unknown- and known-disturbance forms coincide.
Initial states as Table 3.4 (random quaternions, w sd stepped 0.01 -> 0.5
rad/s); t_f = 50 s, the manoeuvre length of Section 3.5.2 (the Monte Carlo
paragraph does not restate it); equilibrium ``shortest`` (not stated; see
:mod:`analysis.table_3_4`).  Sensitivity to the quaternion distribution as
there.

Under Haar-uniform attitudes all three functionals are about 2x the thesis's.  The
energy identity (:mod:`analysis._random_attitudes`) explains it: the static row's
J_w = 1.1596 implies E[1 - |eta_0|] = 0.2116 for the thesis's draw, against 0.576 for
Haar.  On a draw calibrated to that one number (angle uniform in [0, 2.33]), the other
five functionals are predictions; the rows show them.  The same calibration reproduces
Table 3.4's static row under its gain reading (A) (:mod:`analysis.table_3_4`).
"""

from __future__ import annotations

from toolbox.batch import run_campaign
from toolbox.batch.spec import controller_from_dict

from .table_3_4 import QUICK_RUNS, THESIS_RUNS, explain_rows, identity_rows, mild_rows, rows_from

THESIS = {  # Table 3.7, columns J_p | J_q | J_w
    "static": {"J_p": 3.6435, "J_q": 1.6795, "J_w": 1.1596},
    "variable": {"J_p": 4.2109, "J_q": 1.3939, "J_w": 1.0880},
}


def spec(runs: int = 10000, seed: int = 37, q: str = "uniform", t_final: float = 50.0) -> dict:
    return {
        "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
        "controller": {"law": "pd+", "kp": 3.0, "kd": 1.0, "equilibrium": "shortest"},
        "simulation": {"t_final": t_final, "solver": "rk4", "dt": 0.01},
        "campaign": {
            "runs": runs, "seed": seed, "q": q, "w_sd": [0.01, 0.5],
            "compare": [
                {"name": "static", "law": "pd+", "kp": 3.0, "kd": 1.0},
                {"name": "variable", "law": "pd+nonlinear", "kp": 3.0, "kd": 1.0,
                 "alpha": {"kind": "log", "k": 1.0}, "beta": {"kind": "power", "k": 1.0, "a": 2.0},
                 "nu": {"kind": "cos-tanh", "k": 1.0}},
            ],
        },
    }


def run(quick: bool = False, runs: int | None = None, seed: int = 37, q: str = "uniform", sensitivity: bool = True,
        t_final: float = 50.0, **kw) -> dict:
    """The table at the thesis's 10,000 runs, or :data:`QUICK_RUNS` with ``quick``; ``runs`` overrides both."""
    runs = int(runs) if runs is not None else (QUICK_RUNS if quick else THESIS_RUNS)
    main = run_campaign(spec(runs, seed, q, t_final), **kw)
    rows = rows_from(main, THESIS, note=f"mean over {runs} runs, q={q}, t_f={t_final:g} s")
    rows += identity_rows(THESIS["static"]["J_w"], 3.0, 1.0, "static row (the mild draw's calibration)")
    laws = {c["name"]: controller_from_dict({k: v for k, v in c.items() if k != "name"} | {"equilibrium": "shortest"})
            for c in spec(runs, seed, q, t_final)["campaign"]["compare"]}
    mild, theta = mild_rows(laws, THESIS, t_final, runs, seed)
    rows += mild
    out = {"table": "3.7", "quick": bool(quick), "runs": runs, "seed": seed, "q": q, "t_final": t_final,
           "equilibrium": "shortest", "mild_theta_max": theta, "rows": rows, "summary": main.summary(), "wall_s": main.wall_s}
    explain_rows(rows)
    if sensitivity:
        alt = "uniform-angle" if q != "uniform-angle" else "uniform"
        other = run_campaign(spec(runs, seed, alt, t_final), **kw)
        out["sensitivity"] = {"q": alt, "rows": rows_from(other, THESIS, note=f"q={alt}")}
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps({k: v for k, v in run().items() if k != "summary"}, indent=1))
