"""Table 3.6: the Table 3.5 laws over one orbital period (5896 s), from the Table 3.5 initial state.

The noise-free functionals match; the printed increments over the orbit (J_p +0.166 static,
+0.017 variable) are 26x and 72x smaller than the Section 2.8.1 noise gives (the default box
noise, quick mode, one seed: +4.29 and +1.23; 55x and 160x with the ball-uniform noise), and their ratio
(~10) exceeds what any white measurement noise can give with these gains ((1.8/0.7)^2 = 6.6 at
most), so the noisy rows are expected to disagree.
"""

from ._section_3_5 import ORBIT_PERIOD, Q0_352, study
from .table_3_5 import CONTROLLERS

THESIS = {"Static PD+": (1.005, 4.149, 0.469), "Variable PD+": (0.850, 4.152, 0.822)}


#: The thesis's J_p increments over the orbit, Table 3.6 minus Table 3.5.
INCREMENT = {"Static PD+": 1.005 - 0.839, "Variable PD+": 0.850 - 0.833}


def _reason(label: str, r: dict, raw: dict) -> str:
    law = "Static PD+" if label.startswith("Static") else "Variable PD+"
    if "noise-free" in label and "J_p" in label:
        return (f"; without noise the orbit adds nothing after convergence, so this is Table 3.5's noise-free J_p; the "
                f"thesis's value includes a noise-driven increment of +{INCREMENT[law]:.3f} over Table 3.5")
    if "J_p" in label:
        clean = raw[law]["noise_free"]["J_p"] if raw[law]["noise_free"] else None
        if clean is None:
            return ""
        ratio = (r["measured"] - clean) / INCREMENT[law]
        return (f"; the Section 2.8.1 noise adds {r['measured'] - clean:.3g} over the orbit, {ratio:.0f}x the thesis's "
                "increment; the two printed increments differ by 10x, more than white noise can give with these gains "
                "((1.8/0.7)^2 = 6.6), so no noise level fits both rows (module docstring)")
    return ""


def run(quick: bool = False, seeds: int | None = None) -> dict:
    res = study("table-3.6", "Table 3.6: static vs variable-gain PD+ over one orbit (5896 s)", CONTROLLERS, THESIS,
                ORBIT_PERIOD, seeds or (1 if quick else 5), q0=Q0_352)
    for r in res["rows"]:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
            r["note"] += _reason(r["label"], r, res["raw"])
    return res
