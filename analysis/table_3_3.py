"""Table 3.3: the Table 3.2 laws over one orbital period (5896 s), where noise dominates.

The thesis says only that the Section 2.8.1 noise lies in sigma B^n.  The default noise, per
component uniform in [-sigma/2, sigma/2] (what a Simulink uniform block or
``sigma*(rand(n,1) - 0.5)`` gives; it stays inside sigma B^4), gives static J_p within 3 %.
Uniform in the ball sigma B^n, which has twice the quaternion-noise variance and 2.4x the
rate-noise variance, J_p over the orbit is 72 % above the thesis's (static 11.15 against
6.476); the ``ball`` rows show it.  The J_q and J_w increments over the orbit (+0.29, +0.08 in the
thesis) are about 50x and 30x what the Section 2.8.1 noise gives, while the same noise puts
Table 4.3's hybrid PD+ J_q and J_w within 1 %.  The two loops filter measurement noise alike:
linearised, no noise with uncorrelated components, at any spectrum, gives static PD+ more
than 1.77 times the increments of hybrid PD+ (:func:`noise_gain_ratio_bound`), and the
thesis's ratios are 22 (J_q) and 17 (J_w).  So no one noise model fits both tables; noise
held for 0.35 s fits Table 3.3 alone and moves Table 4.3's hybrid PD+ J_w by +24 %.

The exponential law as printed, (3.20), carries the exponent offset of Table 3.2
(:mod:`analysis.table_3_2`).  With the exponent on eps~^T eps~, the reading that puts Table
3.2's exponential row within 0.5 %, the default noise puts all three of its one-orbit values
within 5 % (J_p +1.4 %, J_q -3.8 %, J_w -4.1 %).
"""

import numpy as np
from scipy.optimize import minimize_scalar

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.simulate import ClosedLoop, simulate

from ._common import mean_sd, row
from ._section_3_5 import ORBIT_PERIOD, Q0, W0, HeldNoise, functional_rows, study
from .table_3_2 import CONTROLLERS, INERTIA, exp_eps_variant
from .table_4_2 import LAWS as LAWS_4, THESIS_42, THESIS_43

THESIS = {"Static PD+": (6.476, 4.489, 0.850), "Exponential PD+": (3.961, 4.171, 0.797)}
#: Table 3.2 (30 s, noise-free, converged): the base the one-orbit increments are counted from
THESIS_32 = {"Static PD+": (2.409, 4.202, 0.767), "Exponential PD+": (2.719, 4.015, 0.765)}
#: the two PD+ loops compared: static (3.15) kp = kd = 2, and Table 4.3's hybrid PD+ (4.9) kp = 4, kd = 5
STATIC_PD, HYBRID_PD = (2.0, 2.0), (4.0, 5.0)
#: the hold of the low-frequency reading: about the one that puts static J_w on Table 3.3's 0.850
HOLD_STEPS = 35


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
    out["rows"] += exp_eps_rows(n)  # their notes say what they are
    spectrum, out["noise_spectrum"] = noise_spectrum_rows(1000.0 if quick else ORBIT_PERIOD, holds=not quick)
    out["rows"] += spectrum
    return out


def exp_eps_rows(seeds: int) -> list:
    """Table 3.3's exponential row under the reading that reproduces Table 3.2 (exponent on eps~^T eps~,
    :func:`analysis.table_3_2.exp_eps_variant`), with the default noise over the orbit.

    Without the orbital disturbance torques: at about 1e-6 N m they move the one-orbit functionals of the
    static law by less than 1e-6 (the rows above carry them).
    """
    runs = [exp_eps_variant(t_final=ORBIT_PERIOD, noise=MeasurementNoise(seed=seed)) for seed in range(seeds)]
    rows = []
    for key, th in zip(("J_p", "J_q", "J_w"), THESIS["Exponential PD+"]):
        m, sd = mean_sd([r[key] for r in runs])
        rows.append(row(f"Exponential PD+ {key}, exponent on eps~^T eps~ (noise, {seeds} seeds)", th, m,
                        f"mean, sd {sd:.3g}; noise per component U(-sigma/2, sigma/2), RK4 at 0.01 s; a reading of "
                        "the thesis's simulation, not (3.20): the one that puts Table 3.2's exponential row within "
                        "0.5 % (analysis.table_3_2)"))
    return rows


def noise_gain(w, J: float, kp: float, kd: float, path: int):
    """|H(i w)|^2 from one measurement-noise component to y = s eps of one axis of PD+ tau = -kp T^T e_q - kd omega
    ((3.15), (4.9); T^T e_q = s eps/2), linearised at its equilibrium eta = s, with y = s eps and omega = 2 dy/dt::

        2 J y'' + 2 kd y' + (kp/2) y = -(kp/2) s n_eps - kd n_w

    ``path`` 0: from n_eps (a component of the quaternion noise's vector part), 1: from n_w.  The gain to omega
    is this times 4 w^2.
    """
    g = (kp / 2.0, kd)[path]
    return g * g / np.abs(-2.0 * J * w * w + 2j * kd * w + kp / 2.0) ** 2


def white_noise_increments(kp: float, kd: float, duration: float, noise: MeasurementNoise = MeasurementNoise(),
                           dt: float = 0.01, inertia=INERTIA) -> dict:
    """What the noise adds to J_q and J_w over ``duration`` once the loop has settled, by the linearisation of
    :func:`noise_gain`: each component held over one step dt is, well below 1/dt, white with the two-sided
    density var dt / (2 pi) (var: :meth:`~toolbox.sim.noise.MeasurementNoise.variances`), so
    E[y_i^2] = sum over the paths of var dt/(2 pi) int |H|^2 dw."""
    from scipy.integrate import quad

    var = noise.variances()
    out = {"J_q": 0.0, "J_w": 0.0}
    for J in inertia:
        for path in (0, 1):
            density = var[path] * dt / (2.0 * np.pi)
            out["J_q"] += density * quad(lambda w: noise_gain(w, J, kp, kd, path), -np.inf, np.inf, limit=400)[0]
            out["J_w"] += density * quad(lambda w: 4.0 * w * w * noise_gain(w, J, kp, kd, path), -np.inf, np.inf,
                                         limit=400)[0]
    return {k: v * duration for k, v in out.items()}


def noise_gain_ratio_bound(a=STATIC_PD, b=HYBRID_PD, inertia=INERTIA) -> float:
    """The largest ratio of the noise-driven increments of J_q (or of J_w) of PD+ loop ``a`` over loop ``b``
    (each a (kp, kd) pair) that any measurement noise with mutually uncorrelated components can give, whatever
    its spectrum.

    For noise of spectra S_eps, S_w >= 0 the increment of J_q is sum_i int (|H^eps_i|^2 S_eps + |H^w_i|^2 S_w) dw
    (:func:`noise_gain`), and that of J_w has the same integrand times 4 w^2; so the ratio of two loops'
    increments is at most the largest |H_a / H_b|^2 over the axes, the frequencies and the two paths.  Found on
    a log grid of 1e-4..1e4 rad/s (and w = 0), refined by a bounded scalar search.
    """

    def ratio(w, J, path):
        return noise_gain(w, J, *a, path) / noise_gain(w, J, *b, path)

    best = 0.0
    grid = np.logspace(-4, 4, 8001)
    for J in inertia:
        for path in (0, 1):
            r = ratio(grid, J, path)
            i = int(np.argmax(r))
            lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
            res = minimize_scalar(lambda w: -ratio(w, J, path), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12})
            best = max(best, float(r[i]), float(ratio(0.0, J, path)), -float(res.fun))
    return best


#: s after which both loops have converged: noise-free, J_q, J_w and J_p accrue less than 1e-8 after it
SETTLED = 60.0
_COLUMNS = {"J_q": 11, "J_w": 12, "J_p": 13}


def _noisy_runs(t_final: float, noise) -> dict:
    """Static PD+ (3.15) and Table 4.3's hybrid PD+ under ``noise`` (no orbital torques): the functionals at
    t_final, and what they accrue after :data:`SETTLED`, where the noise alone drives the loops."""
    spec = law_spec(*LAWS_4["PD+"])
    runs = (simulate(ClosedLoop(controller=CONTROLLERS["Static PD+"], noise=noise), Q0, W0, t_final, record_every=1000),
            simulate_hybrid_attitude(RigidBody(), spec, Q0, W0, t_final, noise=noise, record_every=1000))
    out = {}
    for law, tr in zip(("Static PD+", "Hybrid PD+"), runs):
        t, x = np.asarray(tr.t), np.asarray(tr.x)
        i = int(np.argmin(np.abs(t - SETTLED)))
        out[law] = {"final": {k: float(x[-1, c]) for k, c in _COLUMNS.items()},
                    "settled": {k: float(x[-1, c] - x[i, c]) for k, c in _COLUMNS.items()}}
    return out


def noise_spectrum_rows(t_final: float = ORBIT_PERIOD, holds: bool = True) -> tuple[list, dict]:
    """Can one measurement noise give both Table 3.3's and Table 4.3's noise-driven increments?

    The thesis's one-orbit increments (Table 3.3 minus 3.2, Table 4.3 minus 4.2): static PD+ J_q +0.287,
    J_w +0.083; hybrid PD+ J_q +0.013, J_w +0.005; ratios 22 and 17.  The Section 2.8.1 noise, one sample
    per step, puts hybrid PD+ within 1 % of Table 4.3, and adds to static PD+ over the orbit about 0.005
    (J_q) and 0.003 (J_w), 1/50 and 1/30 of Table 3.3's increments (:func:`white_noise_increments`, which
    the runs confirm).  :func:`noise_gain_ratio_bound` shows that no noise with uncorrelated components,
    at any spectrum, gives a ratio above 1.77, so the two tables cannot share one noise model.  With
    ``holds``, the noise held for :data:`HOLD_STEPS` steps (most of its power below 3 rad/s) puts static
    J_w on Table 3.3 and moves hybrid PD+ off Table 4.3; those rows compare one-orbit values, so
    ``t_final`` must then be the orbit.
    """
    th = {"Static PD+": [t - b for t, b in zip(THESIS["Static PD+"], THESIS_32["Static PD+"])],
          "Hybrid PD+": [THESIS_43["PD+"][i] - THESIS_42["PD+"][i] for i in (2, 0, 1)]}
    bound = noise_gain_ratio_bound()
    pred = {law: white_noise_increments(*gains, t_final - SETTLED)
            for law, gains in (("Static PD+", STATIC_PD), ("Hybrid PD+", HYBRID_PD))}
    raw = {"t_final": t_final, "bound": bound, "thesis_increments": th, "prediction": pred,
           "hold_1": _noisy_runs(t_final, MeasurementNoise(seed=0))}
    rows = []
    for i, key in ((1, "J_q"), (2, "J_w")):
        thesis_ratio = th["Static PD+"][i] / th["Hybrid PD+"][i]
        inc = {law: raw["hold_1"][law]["settled"][key] for law in ("Static PD+", "Hybrid PD+")}
        rows.append(row(f"noise-driven {key} increment, static PD+ (Table 3.3) / hybrid PD+ (Table 4.3), "
                        f"{SETTLED:g}-{t_final:g} s, seed 0", thesis_ratio, inc["Static PD+"] / inc["Hybrid PD+"],
                        f"what the noise adds after the loops settle: ours {inc['Static PD+']:.3g} / "
                        f"{inc['Hybrid PD+']:.3g} over {t_final - SETTLED:g} s (linearised, white: "
                        f"{pred['Static PD+'][key]:.3g} / {pred['Hybrid PD+'][key]:.3g}); the thesis's one-orbit "
                        f"increments {th['Static PD+'][i]:.3f} / {th['Hybrid PD+'][i]:.3f} (3-digit tables); any noise with "
                        f"uncorrelated components gives at most {bound:.2f} (linearised loops, every spectrum), so "
                        "no one noise model gives both tables' increments"))
    rows.append(row("largest increment ratio static / hybrid PD+ of any uncorrelated measurement noise (J_q or J_w)",
                    th["Static PD+"][1] / th["Hybrid PD+"][1], bound,
                    "the J_q and J_w increments' ratio can reach it only with all the noise power at the worst "
                    "frequency; the thesis's J_q ratio (shown) is beyond it, as is its J_w ratio"))
    if holds:
        held = HeldNoise(seed=0, hold_steps=HOLD_STEPS)
        raw[f"hold_{HOLD_STEPS}"] = res = _noisy_runs(t_final, held)
        for law, th_value in (("Static PD+", THESIS["Static PD+"][2]), ("Hybrid PD+", THESIS_43["PD+"][1])):
            rows.append(row(f"{law} J_w, the noise held {HOLD_STEPS} steps ({HOLD_STEPS * 0.01:g} s), seed 0",
                            th_value, res[law]["final"]["J_w"],
                            f"{res[law]['settled']['J_w']:.3g} of it accrues after {SETTLED:g} s; low-frequency noise "
                            "that puts static PD+ on Table 3.3 moves hybrid PD+ off Table 4.3; no orbital torques"))
    return rows, raw


def _reason(label: str) -> str:
    """Why a Table 3.3 row differs by more than 5 % (module docstring)."""
    if label.startswith("Exponential"):
        within = "" if "ball" in label else ("; with that exponent and the default noise, Table 3.3's row is within "
                                             "5 %: rows 'exponent on eps~^T eps~ (noise'")
        why = ("carries the (3.20) exponent offset of Table 3.2 (the thesis's run matches the exponent on "
               f"eps~^T eps~, analysis.table_3_2{within})")
        return why + (", plus the noise-driven J_p" if "J_p" in label and "noise-free" not in label else "")
    if "J_p" in label:
        if "noise-free" in label:
            return "noise-free nothing accrues after convergence; the thesis's one-orbit J_p is mostly noise-driven"
        if "ball" in label:
            return "noise uniform in the ball; the default per-component box noise gives static J_p within 3 %"
        return "the noise-driven J_p of one realisation of the box noise (the thesis's cannot be recreated)"
    return ("the thesis's increments over the orbit (J_q +0.29, J_w +0.08 above Table 3.2) are about 50x and 30x what "
            "the Section 2.8.1 noise gives, while Table 4.3's hybrid PD+ comes within 1 % with that noise; no noise "
            "spectrum gives both (rows 'noise-driven ... increment')")
