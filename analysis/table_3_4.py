r"""Table 3.4: static PD+ (3.14) versus exponential-gain PD+ (3.18), 10,000 random runs.

Thesis setup (Section 3.5.1, last paragraph): rigid body without disturbances
or noise, "controller gains k; = k, = 2, kyw = kq = 1 for (3.14) and (3.18)"
(OCR, line 2822).  **Reading (A), the default:** ``k_q = k_p = 2, k_w = k_d = 1``:
static PD+ (3.14), whose gains are k_q and k_w (line 2455), gets kq = 2, kw = 1, and
the exponential law (3.18) kp = 2, kd = 1, with k1 = k2 = 1 (not restated; the
Section 3.5.1 value).  Table 3.7's sentence has the same pattern ("k; = k), = 3, k, =
kq = 1", line 2871).  Reading (B), ``gains="B"``, borrows the single manoeuvre's
gains (static 2 / 2, exponential 1 / 1.6); it was our earlier default because its
numbers sit closer under Haar-uniform attitudes, which is no reason to pick a reading.

**Why (A): the energy identity.**  For static PD+, k_d J_w = E[1/2 w0^T J w0] +
k_p E[1 - |eta_0|] exactly (:mod:`analysis._random_attitudes`).  Each table's static
J_w therefore fixes what the thesis's random attitudes averaged.  Table 3.7 (gains
3 / 1 under either reading) implies E[1 - |eta_0|] = 0.2116; Table 3.4 implies 0.2111
under (A) and 0.685 under (B).  The same random-attitude code behind both tables is
consistent only with (A).  And either way the draw was much milder than Haar (0.576).

Random quaternions: ``q = "uniform"`` (Haar, normalised Gaussian) stays our stated
choice: the thesis does not say how it drew them.  The sensitivity cases are
``"uniform-angle"`` and the *inferred* mild draw: angle uniform in [0, theta_max] with
theta_max set so that E[1 - |eta_0|] = 0.2116, the value Table 3.7's static J_w
implies.  One number is fitted, from the other table, and the rows compare all six
functionals.  Initial angular velocity normal with sd stepped evenly from 0.01 to
0.5 rad/s per component over the 10,000 runs; t_f = 30 s (the section's manoeuvre
length); J = diag(4.35, 4.33, 3.664); equilibrium ``shortest`` (not stated; the
choice the single manoeuvres of Section 3.5 make; fixed ``+`` gives far larger values).

Integrator: batched RK4 at dt = 0.01 s (the thesis used ODE45 at 1e-9 without
noise; the campaign's accuracy check bounds the difference, ~1e-11 relative).
"""

from __future__ import annotations

from toolbox.batch import run_campaign
from toolbox.batch.engine import simulate_batch
from toolbox.batch.spec import controller_from_dict
from toolbox.sim.simulate import ClosedLoop

from ._common import row
from ._random_attitudes import HAAR_MEAN, implied_attitude_mean, mild_angle, mild_draw

#: runs of the thesis's campaign, and of quick mode (``toolbox reproduce --quick``)
THESIS_RUNS, QUICK_RUNS = 10000, 1000

THESIS = {  # Table 3.4, columns J_p | J_q | J_w
    "static": {"J_p": 2.140, "J_q": 2.060, "J_w": 0.947},
    "exponential": {"J_p": 4.174, "J_q": 1.382, "J_w": 0.916},
}


GAINS = {
    "B": ({"kp": 2.0, "kd": 2.0}, {"kp": 1.0, "kd": 1.6, "k1": 1.0, "k2": 1.0}),
    "A": ({"kp": 2.0, "kd": 1.0}, {"kp": 2.0, "kd": 1.0, "k1": 1.0, "k2": 1.0}),
}


def spec(runs: int = 10000, seed: int = 34, q: str = "uniform", gains: str = "A") -> dict:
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
    return [row(f"{name} {f}", ref[f], float(result.variants[name][f].mean()), note)
            for name, ref in thesis.items() for f in ("J_p", "J_q", "J_w")]


#: Table 3.7's static row (kp = 3, kd = 1, J_w = 1.1596): the calibration of the mild draw
TABLE_3_7_STATIC = (3.0, 1.0, 1.1596)


def identity_rows(thesis_static_J_w: float, kp: float, kd: float, label: str) -> list:
    """E[1 - |eta_0|]: implied by the thesis's static J_w (energy identity, its 10,000 runs) beside Haar's."""
    implied = implied_attitude_mean(kp, kd, thesis_static_J_w)
    return [row(f"E[1 - |eta0|] of the random attitudes, {label}", implied, HAAR_MEAN,
                f"thesis: implied by its static J_w via kd J_w = E[w0'Jw0/2] + kp E[1-|eta0|] "
                f"(kp = {kp:g}, kd = {kd:g}); measured: our Haar draw")]


def mild_rows(laws: dict, thesis: dict, t_final: float, runs: int, seed: int) -> tuple[list, float]:
    """The laws on the mild draw calibrated to Table 3.7's static J_w (an inference; see the docstring)."""
    theta = mild_angle(implied_attitude_mean(*TABLE_3_7_STATIC))  # the thesis's 10,000-run campaign
    q0, w0 = mild_draw(seed, runs, theta)
    rows = []
    for name, ref in thesis.items():
        r = simulate_batch(ClosedLoop(controller=laws[name]), q0, w0, t_final, sign="shortest")
        for f in ("J_p", "J_q", "J_w"):
            rows.append(row(f"{name} {f}, inferred mild draw", ref[f], float(getattr(r, f).mean()),
                            f"mean over {runs} runs; inferred draw: angle U[0, {theta:.3f}] (calibrated on "
                            "Table 3.7's static J_w), not stated in the thesis"))
    return rows, theta


def explain_rows(rows: list) -> None:
    """Append to the note of every row more than 5 % off why it is (the draw of the random attitudes)."""
    for r in rows:
        if r["rel_diff"] is None or abs(r["rel_diff"]) <= 0.05:
            continue
        if "inferred mild draw" in r["label"]:
            r["note"] += ("; one number of the draw is calibrated, this value is a prediction of it and is not tuned "
                          "further; the draw's shape is not stated")
        elif r["label"].startswith("E[1 - |eta0|]"):
            r["note"] += "; the thesis's draw was much milder than Haar-uniform (static J_w fixes this mean exactly)"
        else:
            r["note"] += ("; Haar-uniform attitudes: the thesis's draw was much milder (its static J_w implies "
                          "E[1 - |eta0|] of about 0.21 against Haar's 0.58; see the 'inferred mild draw' rows)")


def _controllers(gains: str) -> dict:
    static, expo = GAINS[gains]
    return {"static": controller_from_dict({"law": "pd+", **static, "equilibrium": "shortest"}),
            "exponential": controller_from_dict({"law": "pd+exp", **expo, "equilibrium": "shortest"})}


def run(quick: bool = False, runs: int | None = None, seed: int = 34, q: str = "uniform", sensitivity: bool = True,
        gains: str = "A", **kw) -> dict:
    """The table at the thesis's 10,000 runs, or :data:`QUICK_RUNS` with ``quick``; ``runs`` overrides both."""
    runs = int(runs) if runs is not None else (QUICK_RUNS if quick else THESIS_RUNS)
    main = run_campaign(spec(runs, seed, q, gains), **kw)
    static = GAINS[gains][0]
    rows = rows_from(main, note=f"mean over {runs} runs, q={q}, gains ({gains})")
    rows += identity_rows(THESIS["static"]["J_w"], static["kp"], static["kd"], f"gains ({gains})")
    mild, theta = mild_rows(_controllers(gains), THESIS, 30.0, runs, seed)
    rows += mild
    out = {"table": "3.4", "quick": bool(quick), "runs": runs, "seed": seed, "q": q, "equilibrium": "shortest",
           "gains": gains, "mild_theta_max": theta, "rows": rows, "summary": main.summary(), "wall_s": main.wall_s}
    explain_rows(rows)
    if sensitivity:
        alt = "uniform-angle" if q != "uniform-angle" else "uniform"
        other = run_campaign(spec(runs, seed, alt, gains), **kw)
        other_gains = "B" if gains == "A" else "A"
        og = GAINS[other_gains][0]
        out["sensitivity"] = {
            "q": alt, "rows": rows_from(other, note=f"mean over {runs} runs, q={alt}"),
            "gains": other_gains,
            "identity_other_gains": identity_rows(THESIS["static"]["J_w"], og["kp"], og["kd"],
                                                  f"gains ({other_gains})"),
            "mild_rows_other_gains": mild_rows(_controllers(other_gains), THESIS, 30.0, runs, seed)[0],
        }
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps({k: v for k, v in run().items() if k != "summary"}, indent=1))
