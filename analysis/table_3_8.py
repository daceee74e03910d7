"""Tables 3.8 and 3.9: output-feedback PD+ with static (3.30)-(3.32) vs variable (3.27)-(3.29) gains.

Section 3.5.3: q0 = q_e0 = [0.3772, -0.4329, 0.6645, 0.4783] (normalised), w0 = [0.1, 0.2, -0.3],
z0 = 0, sinusoid reference (3.34), noise sigma_q = sigma_w = 0.01; static kp = 49, kd = 11, lp = 240,
ld = 150; variable kp = 10, kd = 7, lp = 100, ld = 75, k1 = k2 = k3 = 1.  Columns J_p | J_q | J_eq
(J_eq = int e_eq^T e_eq, (3.33)).  Table 3.8: 15 s; Table 3.9: one orbit (5896 s).

Measured: noise-free runs reproduce Table 3.8 to 1-3 %.  With the noise as we model it (the default
per-component box, uniform in [-sigma/2, sigma/2], a new sample every 0.01 s step, fed to the
observer through the high gain l_d), J_p grows by ~4.3 /s (static) and ~0.43 /s (variable; quick
mode, 15 s to 600 s; ~8.6 /s and ~0.87 /s uniform in the ball), far more than the thesis's
0.024 /s and 0.010 /s implied by Tables 3.8 -> 3.9; the thesis's noise reached the law much more
weakly than this model (a lower effective amplitude or a filtered signal). The ordering (variable
gains less noise-sensitive) reproduces.
"""

from __future__ import annotations

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec
from toolbox.sim.hybrid import check_solution
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference

from ._common import mean_sd, provenance, row, thesis_q

Q0 = thesis_q([0.3772, -0.4329, 0.6645, 0.4783])
W0 = np.array([0.1, 0.2, -0.3])
LAWS = {"Static gains": "output-feedback", "Variable gains": "output-feedback-exp"}
THESIS_38 = {"Static gains": (96.3, 0.778, 0.013), "Variable gains": (96.1, 0.800, 0.013)}
THESIS_39 = {"Static gains": (236.9, 0.785, 0.014), "Variable gains": (156.7, 0.803, 0.013)}
KEYS = ("J_p", "J_q", "J_eq")


def simulate(law, t_final, noise=None, record_every=1):
    return simulate_hybrid_attitude(RigidBody(), law_spec(law), Q0, W0, t_final, reference=Reference.sinusoid(),
                                    noise=noise, record_every=record_every)


def run(t_short: float = 15.0, t_orbit: float = 5896.0, seeds=(0, 1), sigma_noise: float = 0.01,
        quick: bool = False) -> dict:
    """Tables 3.8 (15 s) and 3.9 (one orbit), static vs variable gains; ``quick``: one seed, 600 s orbit stand-in."""
    if quick:
        seeds, t_orbit = tuple(seeds)[:1], 600.0
    rows, runs = [], {}
    for name, law in LAWS.items():
        tr = simulate(law, t_short)
        assert check_solution(tr.system, tr.solution).ok
        runs[(name, "noise-free")] = tr
        for k, key in enumerate(KEYS):
            rows.append(row(f"Table 3.8 {name} {key} (noise-free)", THESIS_38[name][k], getattr(tr, key)))
        for label, tf, thesis in (("Table 3.8", t_short, THESIS_38), ("Table 3.9", t_orbit, THESIS_39)):
            vals = {key: [] for key in KEYS}
            for seed in seeds:
                trn = simulate(law, tf, MeasurementNoise(sigma_noise, sigma_noise, seed), record_every=100)
                assert check_solution(trn.system, trn.solution).ok
                runs[(name, label, seed)] = trn
                for key in KEYS:
                    vals[key].append(getattr(trn, key))
            for k, key in enumerate(KEYS):
                m, sd = mean_sd(vals[key])
                th = thesis[name][k] if (label == "Table 3.8" or tf == 5896.0) else None
                r = row(f"{label} {name} {key} (noise {sigma_noise})", th, m,
                        f"mean of {len(seeds)} seeds, sd {sd:.3g}, t_f = {tf} s")
                if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
                    r["note"] += ("; box noise, a new sample each 0.01 s step, reaches the torque through "
                                  "the high observer gain l_d: J_p grows far faster than the thesis's (module "
                                  "docstring); the thesis's noise reached the law much more weakly; cause not found")
                rows.append(r)
    return {"name": "table-3.8-3.9", "rows": rows, "runs": runs,
            "note": "Noise-free Table 3.8 reproduces; the noise effect on J_p is model-dependent (see docstring).",
            "provenance": provenance(t_short=t_short, t_orbit=t_orbit, seeds=list(seeds), sigma_noise=sigma_noise)}
