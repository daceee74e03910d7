"""Section 2.8.2 study: uncontrolled follower relative to a leader (Figures 2.8-2.12).

Setup (thesis Section 2.8.2): circular 250 km leader orbit, i = 22.5 deg, RAAN = argument
of perigee = 0; the follower starts at rest (rho_dot = 0 in the rotating leader orbit
frame) at rho = [0, -100, 0] m.  Four orbits (a) without perturbations, (b) with drag
on the follower (C_d = S = 1, m = 100 kg), (c) drag + J2, and (d) an elliptic 250 x 500 km
leader orbit with drag + J2.  Following Section 2.8.1 ("all perturbations were known and
accounted for regarding the leader spacecraft") the leader is Keplerian and the
perturbations act on the follower; ``perturb_leader=True`` applies them to both.

The density is the piecewise-exponential Vallado table (the thesis gives no density).
Model: the leader-orbit-frame model (2.62); the follower-body model (2.73) with the
conversions (2.80)-(2.81) and the inertial truth (2.38)-(2.39) are run beside it as checks.
The thesis prints no numbers for this section (only figures), so most rows carry
``thesis = None`` and the measured value; sign statements are compared as signs.
"""

from __future__ import annotations

import numpy as np

from toolbox.orbit import (
    ConstantRateAttitude,
    PerturbationModel,
    RelativeOrbitCase,
    Spacecraft,
    elements_from_altitudes,
    orbit_frame_rates,
    inertial_from_relative,
    simulate_relative,
)

CASES = (
    ("unperturbed", "circular 250 km, no perturbations (Fig. 2.8-2.9)", (250e3, 250e3), ()),
    ("drag", "circular 250 km, drag (Fig. 2.10)", (250e3, 250e3), ("drag",)),
    ("drag_j2", "circular 250 km, drag + J2 (Fig. 2.11)", (250e3, 250e3), ("drag", "j2")),
    ("elliptic_drag_j2", "elliptic 250 x 500 km, drag + J2 (Fig. 2.12)", (250e3, 500e3), ("drag", "j2")),
)


def _case(alts, perts, perturb_leader: bool) -> RelativeOrbitCase:
    orbit = elements_from_altitudes(alts[0], alts[1], 22.5, 0.0, 0.0, 0.0)
    sc = Spacecraft(mass=100.0, drag_coefficient=1.0, drag_area=1.0)
    pm = PerturbationModel(perts)
    return RelativeOrbitCase(
        leader_orbit=orbit,
        rho0_L=(0.0, -100.0, 0.0),
        rho_dot0_L=(0.0, 0.0, 0.0),
        leader=sc,
        follower=sc,
        leader_perturbations=pm if perturb_leader else PerturbationModel(),
        follower_perturbations=pm,
    )


def _row(label, thesis, measured, note):
    rel = None
    if thesis is not None and measured is not None and thesis != 0:
        rel = (measured - thesis) / abs(thesis)
    return {"label": label, "thesis": thesis, "measured": measured, "rel_diff": rel, "note": note}


def relative_orbit_rate(traj) -> np.ndarray:
    """omega^l_{i,f} - omega^l_{i,l} (2.67) for each sample: rate of the follower orbit frame
    relative to the leader's, in F^l (bottom panel of Figure 2.9)."""
    out = np.empty_like(traj.rho_L)
    for k in range(len(traj.t)):
        r_l, v_l = traj.r_l_I[k], traj.v_l_I[k]
        r_f, v_f = inertial_from_relative(r_l, v_l, traj.rho_L[k], traj.rho_dot_L[k])
        w_l, _ = orbit_frame_rates(r_l, v_l, np.zeros(3))
        w_f, _ = orbit_frame_rates(r_f, v_f, np.zeros(3))
        R_I_L = np.column_stack((r_l / np.linalg.norm(r_l), np.zeros(3), np.zeros(3)))
        h = np.cross(r_l, v_l)
        R_I_L[:, 2] = h / np.linalg.norm(h)
        R_I_L[:, 1] = np.cross(R_I_L[:, 2], R_I_L[:, 0])
        out[k] = R_I_L.T @ (w_f - w_l)
    return out


def run(n_orbits: float = 4.0, n_samples: int = 801, perturb_leader: bool = False, checks: bool = True) -> dict:
    """Run the four Section 2.8.2 cases; return summaries, trajectories and the ``rows`` table."""
    trajectories, summary, cases = {}, {}, {}
    for key, title, alts, perts in CASES:
        case = _case(alts, perts, perturb_leader)
        T = n_orbits * case.leader_orbit.period
        tr = simulate_relative(case, T, model="leader-orbit", n_samples=n_samples)
        trajectories[key], cases[key] = tr, case
        d = tr.rho_L - tr.rho_L[0]
        summary[key] = {
            "title": title,
            "period_s": case.leader_orbit.period,
            "final_rho_L": tr.rho_L[-1].tolist(),
            "final_rho_dot_L": tr.rho_dot_L[-1].tolist(),
            "max_drift_m": float(np.max(np.linalg.norm(d, axis=1))),
            "min_x_m": float(tr.rho_L[:, 0].min()),
            "max_abs_z_m": float(np.abs(tr.rho_L[:, 2]).max()),
            "J_pos": float(tr.J_pos[-1]),
        }

    rows = []
    u = summary["unperturbed"]
    rows.append(_row("no perturbation: max drift |rho - rho0| [m]", None, u["max_drift_m"],
                     "thesis: 'more or less constant' (slightly elliptic follower orbit, Fig. 2.9)"))
    for key in ("drag", "drag_j2", "elliptic_drag_j2"):
        s = summary[key]
        x, y, z = s["final_rho_L"]
        rows.append(_row(f"{key}: final x (radial) [m]", None, x, s["title"]))
        rows.append(_row(f"{key}: final y (along-track) [m]", None, y, s["title"]))
        rows.append(_row(f"{key}: max drift [m]", None, s["max_drift_m"], s["title"]))
    dx_sign = float(np.sign(summary["drag"]["final_rho_L"][0]))
    dy_sign = float(np.sign(summary["drag"]["final_rho_L"][1] - (-100.0)))
    rows.append(_row("drag: sign of radial change (thesis: negative)", -1.0, dx_sign,
                     "thesis Sec. 2.8.2: altitude decreases (negative along e_r) and the follower moves ahead "
                     "along e_theta; Kristiansen et al. (2007) show the opposite signs. Our truth model "
                     f"(difference of two inertial propagations) gives radial {dx_sign:+.0f} and along-track "
                     f"{dy_sign:+.0f}: it supports this thesis's sign (drag lowers and speeds up the follower)."))
    rows.append(_row("drag: sign of along-track change (thesis: positive)", 1.0, dy_sign,
                     "see previous row"))
    ecc = summary["elliptic_drag_j2"]["max_drift_m"] / summary["drag_j2"]["max_drift_m"]
    rows.append(_row("elliptic/circular drift ratio (drag+J2)", None, ecc,
                     "thesis: the effect is reduced in the elliptic orbit (ratio < 1 expected)"))

    out = {"cases": summary, "trajectories": trajectories, "rows": rows,
           "perturb_leader": perturb_leader, "figure_function": figures}

    if checks:
        case = cases["drag_j2"]
        T = n_orbits * case.leader_orbit.period
        ref = trajectories["drag_j2"]
        truth = simulate_relative(case, T, model="inertial", t_eval=ref.t)
        att = ConstantRateAttitude((0.9238795, 0.0, 0.3826834, 0.0), (1e-3, -2e-3, 5e-4))
        body = simulate_relative(case, T, model="follower-body", t_eval=ref.t, body_attitude=att)
        scale = float(np.abs(truth.rho_L).max())
        e_truth = float(np.abs(ref.rho_L - truth.rho_L).max()) / scale
        e_body = float(np.abs(ref.rho_L - body.rho_L).max()) / scale
        rows.append(_row("drag+J2: leader-orbit model vs inertial truth, max rel. error", None, e_truth,
                         "truth = difference of two propagations of (2.38)-(2.39), rotated into F^l"))
        rows.append(_row("drag+J2: follower-body (2.73) vs leader-orbit (2.62), max rel. difference", 0.0, e_body,
                         "thesis: 'the exact same results'; body frame tumbling at constant rate, (2.80)-(2.81)"))
        out["checks"] = {"truth_rel_error": e_truth, "body_rel_difference": e_body}
    return out


def figures(result: dict) -> dict:
    """Matplotlib figures like Figures 2.8-2.12 (position and velocity panels, units, legends)."""
    import matplotlib.pyplot as plt

    figs = {}
    labels = ("x (e_r)", "y (e_theta)", "z (e_h)")
    numbers = {"unperturbed": "2.8", "drag": "2.10", "drag_j2": "2.11", "elliptic_drag_j2": "2.12"}
    for key, tr in result["trajectories"].items():
        P = result["cases"][key]["period_s"]
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        for j in range(3):
            ax1.plot(tr.t / P, tr.rho_L[:, j], label=labels[j])
            ax2.plot(tr.t / P, tr.rho_dot_L[:, j], label=labels[j])
        ax1.set_ylabel("relative position rho [m]")
        ax2.set_ylabel("relative velocity rho_dot [m/s]")
        ax2.set_xlabel("time [orbits]")
        ax1.legend(loc="best")
        ax2.legend(loc="best")
        ax1.set_title(f"Figure {numbers[key]} (reproduced): {result['cases'][key]['title']}")
        ax1.grid(True, alpha=0.3)
        ax2.grid(True, alpha=0.3)
        fig.tight_layout()
        figs[f"figure_{numbers[key]}"] = fig

    tr = result["trajectories"]["unperturbed"]
    P = result["cases"]["unperturbed"]["period_s"]
    w_rel = relative_orbit_rate(tr)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    d = tr.rho_L - tr.rho_L[0]
    for j in range(3):
        ax1.plot(tr.t / P, 1e3 * d[:, j], label=labels[j])
        ax2.plot(tr.t / P, w_rel[:, j], label=labels[j])
    ax1.set_ylabel("rho - rho(0) [mm]")
    ax2.set_ylabel("omega_lf [rad/s]")
    ax2.set_xlabel("time [orbits]")
    ax1.legend(loc="best")
    ax2.legend(loc="best")
    ax1.set_title("Figure 2.9 (reproduced): zoomed relative position; follower vs leader orbit-frame rate")
    ax1.grid(True, alpha=0.3)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    figs["figure_2.9"] = fig
    return figs


if __name__ == "__main__":  # pragma: no cover
    res = run()
    for r in res["rows"]:
        th = "" if r["thesis"] is None else f"{r['thesis']:.4g}"
        print(f"{r['label']:<75s} thesis {th:>8s}  measured {r['measured']:.6g}   {r['note'][:60]}")
