"""Section 8.5.1, formation shaping: Table 8.1 (J_pow per follower) and the minimum distances.

Protocol (Section 8.5): leader on a circular 600 km equatorial orbit; five followers
from standstill at rho(t0) to standstill at sigma_rd (THESIS_8_5_1); avoidance first,
leader rigid-formation task second (8.30); Lambda_r = 0.1, lambda_o = 0.5 (constant
gain) or (8.60) with delta = 1 (variable gain), K_p = 0.8, K_d = 1, Gamma = 1; d = 10 m
(and 5 m); k_o = 0.15; Section 8.5 noise rho + 0.1 B^3, rho_dot + 0.02 B^3 (seed 0);
J2 + drag on the followers (the leader compensates its own); RK4 at 0.01 s; 200 s.
Each configuration with and without the 27 N saturation.

Readings that the OCR leaves open (and which we measured, not tuned):

* Table 8.1's exponent is lost ("x10%").  Our saturated runs land at the printed values
  times 10^4 (follower 1, who never meets an obstacle, within 1 %), our unsaturated runs do
  not (the follower-1 value 2.125 would need 10^5 and then followers 3/4 are 6-8x off);
  so Table 8.1 is the saturated case in units of 10^4 N^2 s.
* "maximum control force 27 N for each spacecraft" is read as a per-axis limit (a Simulink
  Saturation block).  A Euclidean-norm limit gives J_pow 20-40 % lower for every follower.

Why the saturated dynamic-sphere runs dip below d (measured, then bounded).  The
avoidance task acts only once the pair's sphere (8.25) covers the follower, and with
k_o = 0.15 s/m that happens late: follower 2 closes at 3-4 m/s, saturated by the
formation task, and 27 N gives 0.27 m/s^2.  From the state at that moment (noise-free
runs, where the task switches exactly there) :func:`pair_escape_bounds` bounds the
distance that *any* control within 27 N per axis could keep, with the exact frame terms
and J2/drag propagated, and returns a control that attains it within 6 mm:
4.91 / 4.93 m for d = 5 (no law keeps 5 m from there) and 10.23 / 11.43 m for d = 10
(a law can keep 10 m; (8.7) tracking the NSB velocity reaches 9.91 m noise-free, a
shortfall of the law, not of physics).  Braking along the line of sight, the direction
(8.26) pushes, keeps d for every closing speed iff k_o >= 1/sqrt(8 a d) = 0.215 (d = 10)
or 0.304 (d = 5) s/m (:func:`toolbox.guidance.nsb.safe_k_o`, with one step of late
detection 0.2155 / 0.3048); with that ``k_o = "auto"`` the saturated runs keep d with
and without noise (rows "k_o = auto").
"""

from __future__ import annotations

from toolbox.guidance.nsb import dynamic_sphere_unsafe_band
from toolbox.guidance.reconfiguration import (
    THESIS_8_5_1,
    Member,
    ReconfigurationCase,
    pair_escape_bounds,
    simulate_reconfiguration,
)
from toolbox.guidance.reconfiguration_scenario import auto_k_o
from toolbox.orbit.perturbations import PerturbationModel

from ._common import provenance, row

#: Table 8.1, J_pow (x 10^4 N^2 s, our reading of the lost exponent), followers 1-5.
TABLE_8_1 = {
    "static-10": (2.125, 5.406, 2.721, 1.311, 2.629),
    "dynamic-10": (2.114, 5.223, 2.273, 1.162, 2.537),
    "dynamic-5": (2.114, 3.852, 1.835, 0.722, 2.185),
}
SCALE = 1e4

#: (avoidance task, d) of the four configurations.
CONFIGS = {
    "static-10": ("static", 10.0),
    "static-variable-10": ("static-variable", 10.0),
    "dynamic-10": ("dynamic", 10.0),
    "dynamic-5": ("dynamic", 5.0),
}

#: Minimum distances stated in the text of Section 8.5.1 (thesis value, wording).
TEXT_MIN = {
    ("static-10", "none"): (8.0, "'drops to about eight meters' (Figure 8.3)"),
    ("static-10", "axis"): (6.0, "'drops to about six meters' (Figure 8.4)"),
    ("static-variable-10", "none"): (None, "'instantaneously driven away' (Figure 8.5); no number"),
    ("static-variable-10", "axis"): (5.0, "'drops to about five meters' (Figure 8.6)"),
    ("dynamic-10", "none"): (10.0, "'never was below 10 m' (Figure 8.7)"),
    ("dynamic-10", "axis"): (10.0, "'never dropped below 10 meters' with saturation (Figure 8.8)"),
    ("dynamic-5", "none"): (5.0, "'never within five meters' (no figure)"),
    ("dynamic-5", "axis"): (5.0, "'never within five meters' (Table 8.1 runs)"),
}


FINDINGS = """Table 8.1, followers 2-4: why their J_pow is 10-30 % below the thesis's.

Full runs (200 s, RK4 0.01 s, 27 N per axis), J_pow / 1e4 N^2 s against the table:

* static spheres, d = 10 m: noise-free 2.051 / 4.216 / 2.225 / 0.984 / 2.680; noise seeds 0, 1, 2:
  follower 2 4.270 / 4.277 / 4.272, follower 3 2.282 / 2.294 / 2.292, follower 4 1.051 / 1.051 /
  1.047 (thesis 2.125 / 5.406 / 2.721 / 1.311 / 2.629);
* dynamic spheres, d = 10 m: noise-free 2.051 / 4.539 / 1.668 / 0.772 / 2.492; seeds 0-2: follower 2
  4.685 / 4.659 / 4.677, follower 3 1.823 / 1.816 / 1.824, follower 4 0.864 / 0.868 / 0.859
  (thesis 2.114 / 5.223 / 2.273 / 1.162 / 2.537).

The noise realisation moves each value by less than 1 %, and the noise as a whole by 3-7 %, so
neither explains the gap.  Follower 1, who meets no obstacle, is within 0.5 % and follower 5
within 5 %: the formation task, the per-axis saturation reading and the noise level fit.  The
thesis's followers 2-4 spend 0.26e4-1.14e4 N^2 s more, that is 1-5 s more of three-axis
saturation (3 x 27^2 = 2187 N^2), all of it while avoiding: the avoidance phase costs more there.

Static spheres, follower 2 (4.270 against 5.406, -21 %; dynamic 10 m is -10 %, dynamic 5 m -4 %).
Searched, each a full 200 s run with noise seed 0 (follower 2's J_pow): no J2/drag 4.227, no noise
4.216, 300 s 4.314, dt = 0.001 s 4.273, lambda_o = 0.25 / 1 / 2: 4.100 / 4.560 / 4.597, d = 11 m
4.482, K_d = 2 4.457, Gamma = 0.5 4.017, noise doubled 4.445, CLIK anti-windup 4.025, barycenter
task 1.237, formation task first 2.803, Euclidean-norm saturation 2.459 (static-variable spheres with
anti-windup reach 5.018, but follower 1 drops to 1.900).  None reaches 5.4 with
follower 1 unchanged; follower 2 saturates about 53 axis-seconds in every static run, and the thesis's
value needs about 5 more.  Cause not found.  The same search leaves the ordering: follower 2 needs
more with dynamic spheres (4.659-4.685 over seeds 0-2) than static (4.270-4.277), while the thesis has
5.223 below 5.406; summed over the five followers dynamic 10 m (12.09) stays below static (12.47),
as in the thesis (13.31 below 14.19)."""


def _reason(label: str, measured: float, thesis) -> str:
    """Why a Section 8.5.1 row differs by more than 5 %."""
    if label.startswith("Table 8.1"):
        why = ("; the noise realisation (< 1 %) and the noise (3-7 %) do not explain it, follower 1 (no obstacle) "
               "reproduces: the thesis's avoidance phase costs more (FINDINGS); cause not found")
        if "static-10 follower 2" in label:
            why += (" after varying J2/drag, noise, horizon, dt, lambda_o, d, K_d, Gamma, anti-windup, task and "
                    "saturation (FINDINGS: 2.46-4.60, none near 5.41)")
        return why
    if label.startswith("escape bound"):
        return ("; an upper bound on what any law keeps, compared with d: below d no law keeps d, above d the "
                "attaining control keeps d")
    if "anti-windup" in label:
        return "; a toolbox variant, compared with the ~5 m the thesis's wound-up loop reaches"
    if label.startswith("min distance") and thesis is not None:
        if "dynamic" in label:
            if measured >= thesis:
                return "; the thesis states a lower bound ('never below'), which this run meets"
            if "k_o = auto" in label:
                return "; k_o = auto does NOT keep d in this run: the braking bound did not carry over to (8.7)"
            if thesis >= 10.0:
                return "; below d though a 27 N-per-axis control keeps d from the sphere entry (shortfall rows)"
            return "; below d: the escape-bound rows show no 27 N-per-axis law keeps d from the sphere entry"
        return "; the thesis's value is read off its figure ('about'); the pair and time are ours"
    return ""


def make_case(config: str, saturation: str, *, quick: bool = False, noise: bool = True, seed: int = 0,
              anti_windup: bool = False, k_o=0.15) -> ReconfigurationCase:
    """The Section 8.5.1 run; ``k_o = "auto"``: :func:`toolbox.guidance.reconfiguration_scenario.auto_k_o`."""
    mode, d = CONFIGS[config]
    members = tuple(Member(a, b) for a, b in zip(THESIS_8_5_1["rho0"], THESIS_8_5_1["rho_desired"]))
    if k_o == "auto":
        k_o = auto_k_o(members, d, 27.0, 0.1, 0.02 if quick else 0.01)["k_o"]
    return ReconfigurationCase(
        members=members, avoidance=mode, d=d, k_o=k_o, saturation=saturation, f_max=27.0,
        noise=(0.1, 0.02) if noise else None, seed=seed, anti_windup=anti_windup,
        perturbations=PerturbationModel(include=("j2", "drag")),
        t_final=100.0 if quick else 200.0, dt=0.02 if quick else 0.01)


def run(quick: bool = False, keep_runs: bool = False) -> dict:
    runs = {}
    for config in CONFIGS:
        for sat in ("none", "axis"):
            runs[(config, sat)] = simulate_reconfiguration(make_case(config, sat, quick=quick))
    runs[("static-variable-10", "axis", "anti-windup")] = simulate_reconfiguration(
        make_case("static-variable-10", "axis", quick=quick, anti_windup=True))
    # the best escape any law could make from sphere entry (noise-free: the task switches there)
    bounds = {}
    for config in ("dynamic-10", "dynamic-5"):
        nf = simulate_reconfiguration(make_case(config, "axis", quick=quick, noise=False))
        bounds[config] = (nf, pair_escape_bounds(nf))
    # k_o = "auto": the braking-only k_o that keeps d, saturated, with and without noise
    auto = {}
    for config in ("dynamic-10", "dynamic-5"):
        mode, d = CONFIGS[config]
        info = auto_k_o(make_case(config, "axis").members, d, 27.0, 0.1, 0.02 if quick else 0.01)
        for noisy in (True, False):
            auto[(config, noisy)] = (info, simulate_reconfiguration(make_case(config, "axis", quick=quick, noise=noisy,
                                                                                k_o="auto")))
    # norm-bounded saturation, for the reading of "27 N"
    norm_J = {c: simulate_reconfiguration(make_case(c, "norm", quick=quick)).J_pow[-1] / SCALE for c in TABLE_8_1}

    rows = []
    for config, thesis in TABLE_8_1.items():
        J = runs[(config, "axis")].J_pow[-1] / SCALE
        for i, (th, m) in enumerate(zip(thesis, J)):
            rows.append(row(f"Table 8.1 {config} follower {i + 1} J_pow [1e4 N^2 s]", th, m,
                            "27 N per axis, noise seed 0" + ("; follower 1 meets no obstacle" if i == 0 else "")))
    for key, (th, words) in TEXT_MIN.items():
        r = runs[key]
        note = f"{words}; pair {r.min_pair[0]} - {r.min_pair[1]} at t = {r.min_time:.1f} s"
        if key == ("static-variable-10", "axis"):
            err = max(r.summary()["final_position_error"])
            note += f"; the loop winds up (references run away, final slot error {err:.3g} m)"
        rows.append(row(f"min distance {key[0]} {'saturated' if key[1] == 'axis' else 'unsaturated'} [m]", th,
                        r.min_distance, note))
    for config, (nf, bl) in bounds.items():
        for b in bl:
            pair = f"{b['pair'][0]} - {b['pair'][1]}"
            rows.append(row(f"escape bound {config} saturated, {pair} [m]", b["d"],
                            b["bound"], f"upper bound on the distance any 27 N-per-axis control keeps from the "
                            f"sphere entry at t = {b['t_entry']:.2f} s, exact frame terms (a control attains "
                            f"{b['attained']:.3f} m; adversarial-disturbance bound {b['bound_adversarial']:.3f} m; "
                            f"noise-free run: min {b['min_distance']:.3f} m); thesis: >= d"))
            if b["attained"] >= b["d"]:
                rows.append(row(f"shortfall of (8.7) {config} saturated, {pair} [m]", None,
                                b["attained"] - b["min_distance"], f"attainable {b['attained']:.3f} m minus the "
                                f"noise-free run's {b['min_distance']:.3f} m: d can be kept, (8.7) does not keep it"))
    for (config, noisy), (info, r) in auto.items():
        tag = "with noise" if noisy else "noise-free"
        rows.append(row(f"min distance {config} saturated, k_o = auto, {tag} [m]", CONFIGS[config][1], r.min_distance,
                        f"k_o = {info['k_o']:.4f} s/m (braking-only, computed before the run; margin "
                        f"{info['margin']:.4f} m, a law stepping aside {info['any_law_margin']:.2f} m more); "
                        f"pair {r.min_pair[0]} - {r.min_pair[1]}; thesis d as a lower bound with k_o = 0.15"))
        if noisy:
            for i, J in enumerate(r.J_pow[-1] / SCALE):
                rows.append(row(f"J_pow {config} saturated, k_o = auto, follower {i + 1} [1e4 N^2 s]", None, J,
                                f"k_o = {info['k_o']:.4f} s/m; Table 8.1 (k_o = 0.15): "
                                f"{TABLE_8_1[config][i]:.3f}"))
    a_f = 27.0 / 100.0
    for d in (10.0, 5.0):
        band = dynamic_sphere_unsafe_band(d, 0.15, a_f)
        rows.append(row(f"head-on unstoppable closing speeds, d = {d:g} m, k_o = 0.15 [m/s, upper end]", None,
                        band[1] if band else 0.0, "from " + (f"{band[0]:.3f} m/s" if band else "-")
                        + f"; none for k_o >= {1.0 / (8.0 * a_f * d) ** 0.5:.3f} s/m (27 N, 100 kg)"))
    r_aw = runs[("static-variable-10", "axis", "anti-windup")]
    rows.append(row("min distance static-variable-10 saturated, CLIK anti-windup [m]", 5.0, r_aw.min_distance,
                    "not in the thesis: reference held on the vehicle while saturated; no run-away"))

    # ordering of J_pow per involved follower: dynamic 5 < dynamic 10 <= static 10
    Js = {c: runs[(c, "axis")].J_pow[-1] for c in TABLE_8_1}
    involved = [i for i in range(5) if abs(Js["static-10"][i] - Js["dynamic-5"][i]) > 1e-3 * Js["static-10"][i]]
    ordering = {i + 1: {"dyn5<dyn10": bool(Js["dynamic-5"][i] < Js["dynamic-10"][i]),
                        "dyn10<=static": bool(Js["dynamic-10"][i] <= Js["static-10"][i])} for i in involved}
    thesis_order = {i + 1: {"dyn5<dyn10": TABLE_8_1["dynamic-5"][i] < TABLE_8_1["dynamic-10"][i],
                            "dyn10<=static": TABLE_8_1["dynamic-10"][i] <= TABLE_8_1["static-10"][i]} for i in range(5)}
    for r in rows:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
            r["note"] += _reason(r["label"], r["measured"], r["thesis"])
    out = {
        "rows": rows,
        "findings": FINDINGS,
        "J_pow": {f"{c}|{s}": [float(x) for x in runs[(c, s)].J_pow[-1]] for c in CONFIGS for s in ("none", "axis")},
        "J_pow_norm_saturation": {c: [float(x) for x in v] for c, v in norm_J.items()},
        "min_distance": {f"{k[0]}|{k[1]}": float(runs[k].min_distance) for k in TEXT_MIN},
        "min_pair": {f"{k[0]}|{k[1]}": list(runs[k].min_pair) for k in TEXT_MIN},
        "escape_bounds": {c: [dict(b) for b in bl] for c, (_, bl) in bounds.items()},
        "noise_free_min_distance": {f"{c}|axis": float(nf.min_distance) for c, (nf, _) in bounds.items()},
        "k_o_auto": {c: auto[(c, True)][0] for c in ("dynamic-10", "dynamic-5")},
        "auto_min_distance": {f"{c}|{'noise' if nz else 'noise-free'}": float(r.min_distance)
                              for (c, nz), (_, r) in auto.items()},
        "auto_J_pow": {c: [float(x) for x in auto[(c, True)][1].J_pow[-1]] for c in ("dynamic-10", "dynamic-5")},
        "J_pow_sum": {c: float(Js[c].sum()) for c in TABLE_8_1},
        "involved_followers": [i + 1 for i in involved],
        "ordering": ordering,
        "thesis_ordering": thesis_order,
        "provenance": provenance(quick=quick, dt=0.02 if quick else 0.01, t_final=100.0 if quick else 200.0,
                                 noise_seed=0, saturation="27 N per axis"),
    }
    if keep_runs:
        out["runs"] = runs
    return out


if __name__ == "__main__":  # pragma: no cover
    res = run()
    for r in res["rows"]:
        rel = "" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.1f}%"
        th = "-" if r["thesis"] is None else f"{r['thesis']:.3f}"
        print(f"{r['label']:70s} {th:>8s} {r['measured']:9.3f} {rel:>8s}  {r['note']}")
    print("ordering", res["ordering"])
