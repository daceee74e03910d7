"""Table 3.3: the Table 3.2 laws over one orbital period (5896 s), where noise dominates.

The thesis says only that the Section 2.8.1 noise lies in sigma B^n.  The default noise, per
component uniform in [-sigma/2, sigma/2] (what a Simulink uniform block or
``sigma*(rand(n,1) - 0.5)`` gives; it stays inside sigma B^4), gives static J_p within 3 %.
Uniform in the ball sigma B^n, which has twice the quaternion-noise variance and 2.4x the
rate-noise variance, J_p over the orbit is 72 % above the thesis's (static 11.15 against
6.476); the ``ball`` rows show it.  The J_q and J_w increments over the orbit (+0.29, +0.08 in the
thesis) stay about 20x larger than any white measurement noise gives with these gains, so
they remain a reported discrepancy.  The exponential law's J_p carries the (3.20) exponent
offset of Table 3.2 (:mod:`analysis.table_3_2`).
"""

from ._section_3_5 import ORBIT_PERIOD, functional_rows, study
from .table_3_2 import CONTROLLERS

THESIS = {"Static PD+": (6.476, 4.489, 0.850), "Exponential PD+": (3.961, 4.171, 0.797)}


def run(quick: bool = False, seeds: int | None = None) -> dict:
    n = seeds or (1 if quick else 5)
    out = study("table-3.3", "Table 3.3: static vs exponential PD+ over one orbit (5896 s)", CONTROLLERS, THESIS,
                ORBIT_PERIOD, n)
    rows, raw = functional_rows(CONTROLLERS, THESIS, ORBIT_PERIOD, n, distribution="ball", noise_free=False)
    out["rows"] += rows
    out["raw_ball_noise"] = raw
    for r in out["rows"]:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
            r["note"] += "; " + _reason(r["label"])
    return out


def _reason(label: str) -> str:
    """Why a Table 3.3 row differs by more than 5 % (module docstring)."""
    if label.startswith("Exponential"):
        why = ("carries the (3.20) exponent offset of Table 3.2 (the thesis's run matches the exponent on "
               "eps~^T eps~, analysis.table_3_2)")
        return why + (", plus the noise-driven J_p" if "J_p" in label and "noise-free" not in label else "")
    if "J_p" in label:
        if "noise-free" in label:
            return "noise-free nothing accrues after convergence; the thesis's one-orbit J_p is mostly noise-driven"
        if "ball" in label:
            return "noise uniform in the ball; the default per-component box noise gives static J_p within 3 %"
        return "the noise-driven J_p of one realisation of the box noise (the thesis's cannot be recreated)"
    return ("the thesis's increments over the orbit (J_q +0.29, J_w +0.08 above Table 3.2) are about 20x what white "
            "measurement noise gives with these gains; reported, not explained")
