"""Section 7.3.1 study: nadir-pointing leader, follower tracking the leader's nadir point (Figures 7.2-7.5).

Setup (thesis): circular 600 km orbit, i = 79 deg (RAAN = argument of perigee = 0, Section
2.8.1), no perturbations; follower at rest at p = [200, 100, -300] m with q = identity relative
to the leader orbit frame, commanded to p_d = [-200, 1000, -300] m; 3+3DOF PD+ with
K_p = diag{0.003 I, I}, K_d = 2 diag{I, I}; saturation 0.2 N and 0.05 N m per axis.
The leader starts on its nadir reference.  Simulated over two orbits (Figure 7.3 shows "two
consecutive orbits"); ``quick`` runs 4000 s.

The thesis prints no table for this section; the rows compare the numbers its text states
(8 s without an Earth intersection, a 3000 s transient) and report the rest with thesis = None.
"""

from __future__ import annotations

import numpy as np

from analysis._common import provenance, row

FINDINGS = """Why the follower's boresight reaches the Earth at 12 s here and at about 8 s in the thesis.

The follower starts with its boresight (body z) along the orbit normal, 90 deg from nadir; the
Earth's limb seen from 600 km is asin(R_e/(R_e + h)) = 66.1 deg from nadir, so the boresight must
turn 23.9 deg = 0.418 rad toward nadir.  Under the 0.05 N m per-axis limit the fastest any law can do it is a bang-bang turn
about the pitch axis (a turn about a diagonal axis gains torque but loses the same in the direction
that moves the boresight toward nadir): t = sqrt(2 x 0.418 / (0.05/4.33)) = 8.5 s.  The thesis's
"first eight seconds" is at that bound, so its follower turned almost straight at full torque.  The
12 s row is the first sample of the 2 s output grid with an intersection; on a 0.1 s grid the limb
is reached at 10.8 s.  Our 3+3DOF PD+ (k_p = 1, k_d = 2 as stated) saturates all three axes at
t0 (tau = [-0.05, -0.05, 0.05] N m): the desired attitude of Section 7.1 also turns about the
boresight, and the x and z torques spent on that do not bring the boresight down.  Readings
(investigation only, nothing tuned): without saturation 7.1 s; k_d = 0.5: 8.8 s; k_p = 10: 8.0 s.
The law's exact form (Kristiansen 2008) and the saturation (per axis or on the norm) are the likely
difference; which one is not found."""
from toolbox.guidance.pointing import case_from_dict, simulate_pointing

SCENARIO = {
    "kind": "pointing",
    "name": "Section 7.3.1 nadir-pointing leader",
    "reference": {"type": "nadir"},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 600e3, "inclination": 79.0},
    "follower": {"p": [200.0, 100.0, -300.0], "p_d": [-200.0, 1000.0, -300.0],
                 "q": [1.0, 0.0, 0.0, 0.0], "q_frame": "orbit", "w_frame": "orbit"},
    "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "torque_limit": 0.05,
                   "kp_translation": 0.003, "kd_translation": 2.0, "force_limit": 0.2},
    "simulation": {"t_final": 11602.0, "sample": 2.0},
}


def run(quick: bool = False) -> dict:
    case, opts = case_from_dict(SCENARIO)
    t_final = 4000.0 if quick else 2.0 * case.orbit.period
    opts.pop("t_final")
    tr = simulate_pointing(case, t_final, **opts)
    d = tr.footprint_distance()
    _, _, _, hit = tr.footprints("follower")
    first_hit = float(tr.t[np.argmax(hit)])
    e = np.linalg.norm(tr.position_error, axis=1)
    settle = float(tr.t[np.nonzero(e > 0.01 * e[0])[0][-1] + 1]) if np.any(e <= 0.01 * e[0]) else float("nan")
    wl, wf = tr.boresight_rates()
    q_rel = tr.relative_desired()
    after = tr.t >= min(3500.0, 0.8 * t_final)
    rows = [
        row("follower boresight misses the Earth until [s]", 8.0, first_hit,
            "first sample (2 s grid) with an intersection, 10.8 s on a 0.1 s grid; any law within 0.05 N m per "
            "axis needs >= 8.5 s, the thesis's ~8 s is that bound, our PD+ spends torque turning about the "
            "boresight (FINDINGS); cause not found"),
        row("translational transient: |p - p_d| < 1% of initial after [s]", 3000.0, settle,
            "thesis: references 'transient in the first 3000 s', read off Figure 7.2 without a criterion; the 1 % "
            "criterion is ours, and the last 1 % of the approach is slow"),
        row("max footprint distance after 100 s [m]", None, float(np.nanmax(d[tr.t >= 100.0])),
            "noise-free, DOP853 rtol 1e-11; thesis: 'both measuring points coincide'"),
        row("final footprint distance [m]", None, float(d[-1]), ""),
        row("max |force| per axis [N]", 0.2, float(np.abs(tr.force).max()), "saturation limit"),
        row("max |torque| per axis, follower [N m]", 0.05, float(np.abs(tr.torque_follower).max()), "saturation limit"),
        row("max boresight component of omega_ld [rad/s]", None, float(np.abs(wf[:, 2]).max()), "(7.4): zero"),
        row("spread of q_l,fd after the manoeuvre", None, float(np.ptp(q_rel[after], axis=0).max()),
            "circular orbit: the reference is constant in F^l once p is constant"),
        row("final |p - p_d| [m]", None, float(e[-1]), ""),
    ]
    return {"rows": rows, "findings": FINDINGS, "trajectory": tr, "t_final": t_final,
            "provenance": provenance(quick=quick, solver=tr.solver)}


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------
def _axes(n, title):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(n, 1, figsize=(8, 2.4 * n), sharex=True)
    fig.suptitle(title)
    return fig, np.atleast_1d(ax)


def figure_7_2(result):
    """Generated follower reference relative to F^l: q_l,fd, omega_ld, omega_dot_ld."""
    tr = result["trajectory"]
    wl, wf = tr.boresight_rates()
    q = tr.relative_desired()
    # derivative of omega_ld in F^d: inertial form minus the orbit-rate part is not stored; differentiate
    wd = np.gradient(wf, tr.t, axis=0)
    fig, ax = _axes(3, "Figure 7.2: generated attitude, angular velocity and acceleration (w.r.t. F^l)")
    ax[0].plot(tr.t, q, label=[r"$\eta$", r"$\epsilon_1$", r"$\epsilon_2$", r"$\epsilon_3$"])
    ax[0].set_ylabel("q_l,fd")
    ax[1].plot(tr.t, wf, label=["x", "y", "z"])
    ax[1].set_ylabel(r"$\omega_{l,d}$ [rad/s]")
    ax[2].plot(tr.t, wd, label=["x", "y", "z"])
    ax[2].set_ylabel(r"$\dot\omega_{l,d}$ [rad/s$^2$]")
    ax[2].set_xlabel("Time (s)")
    for a in ax:
        a.legend(loc="right", fontsize=7)
    return fig


def translational_figure(tr, title):
    """Relative position error, velocity and actuator force of a pointing run (Figures 7.3 and 7.6)."""
    fig, ax = _axes(3, title)
    ax[0].plot(tr.t, tr.position_error, label=["x", "y", "z"])
    ax[0].set_ylabel("p - p_d [m]")
    ax[1].plot(tr.t, tr.p_dot, label=["x", "y", "z"])
    ax[1].set_ylabel("p_dot [m/s]")
    ax[2].plot(tr.t, tr.force, label=["x", "y", "z"])
    ax[2].set_ylabel("F [N]")
    ax[2].set_xlabel("Time (s)")
    for a in ax:
        a.legend(loc="right", fontsize=7)
    return fig


def figure_7_3(result):
    return translational_figure(result["trajectory"], "Figure 7.3: relative position and velocity error, actuator force")


def figure_7_4(result, t_max: float = 100.0):
    tr = result["trajectory"]
    k = tr.t <= t_max
    fig, ax = _axes(3, "Figure 7.4: relative attitude and angular velocity error, actuator torque")
    ax[0].plot(tr.t[k], tr.attitude_error("follower")[k], label=[r"$\tilde\eta$", "1", "2", "3"])
    ax[0].set_ylabel("q~")
    ax[1].plot(tr.t[k], tr.rate_error("follower")[k], label=["x", "y", "z"])
    ax[1].set_ylabel("e_w [rad/s]")
    ax[2].plot(tr.t[k], tr.torque_follower[k], label=["x", "y", "z"])
    ax[2].set_ylabel("tau [N m]")
    ax[2].set_xlabel("Time (s)")
    for a in ax:
        a.legend(loc="right", fontsize=7)
    return fig


def figure_7_5(result):
    tr = result["trajectory"]
    lat_l, lon_l, _, _ = tr.footprints("leader")
    lat_f, lon_f, _, _ = tr.footprints("follower")
    fig, ax = _axes(2, "Figure 7.5: latitude and longitude of the boresight footprints")
    ax[0].plot(tr.t, lat_l, label="leader")
    ax[0].plot(tr.t, lat_f, "--", label="follower")
    ax[0].set_ylabel("latitude [deg]")
    ax[1].plot(tr.t, lon_l, label="leader")
    ax[1].plot(tr.t, lon_f, "--", label="follower")
    ax[1].set_ylabel("longitude [deg]")
    ax[1].set_xlabel("Time (s)")
    for a in ax:
        a.legend(fontsize=7)
    return fig


FIGURES = {"7.2": figure_7_2, "7.3": figure_7_3, "7.4": figure_7_4, "7.5": figure_7_5}
