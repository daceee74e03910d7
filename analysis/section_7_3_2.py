"""Section 7.3.2 study: target-pointing leader and follower, target at 0 deg latitude/longitude (Figures 7.6-7.8).

Setup (thesis): i = 79 deg (perigee 600 km, apogee 750 km, RAAN = argument of perigee = 0 from
Section 2.8.1, so the leader starts above the target); p(t0) = [0, -100, 0] m at rest,
p_d = [0, -1000, 500] m; q_l(t0) = q_f(t0) = [0.9437, 0.1277, 0.1449, -0.2685] (normalised),
omega_l(t0) = [1.745, -3.491, 0.873] 1e-2 rad/s, follower at rest relative to the leader body;
K_p = K_d = 0.5 I (translation) and k_q = 5, k_w = 10, gamma = 1 (attitude); one orbital period (5896 s).

Reading of the gains (re-read of the text): "We utilized the control laws presented in Section
6.3 ... K_p = K_d = 0.5I for control of relative translation, and k_lq = k_fq = 5, k_lw = k_fw = 10
and gamma_l = gamma_f = 1 for control of relative rotation"; the mass is the Section 2.8.1 100 kg
("simulation data as presented in Section 2.8.1 if otherwise is not stated").  So the translation
is the 6.3.2 sliding law (6.19)-(6.21), whose gamma the text does not print.  Its error dynamics
m p~'' + (K_d + m gamma) p~' + (K_p + K_d gamma) p~ = 0 give, noise-free (measured, 1500 s):
gamma = 0 (PD+): zeta = 0.035, |p~| = 217 m at 500 s, peak |p_dot| 60 m/s; gamma = 0.1: settles
below 1 m at 140 s, peak 30 m/s; gamma = 1: poles -0.01 and -0.995 1/s, |p~| = 6.8 m at 500 s,
below 1 m at 692 s, peak |p_dot| 8.6 m/s.  Figure 7.6's velocity axis spans +-10 m/s, which
only gamma = 1 fits; we therefore use gamma_translation = 1 (= the rotational gamma).  The peak
force is ~900 N (K_p e + K_d s on a 1030 m error); the figure's force axis (+-5) cannot be read
from the OCR, so a saturation is not assumed.  The attitude runs with the Chapter 3 sliding law
(the default here); ``run(hybrid=True)`` uses the Section 6.3.1 hybrid formation law instead.  Noise (ball radii): r_l 0.01 m,
p 0.01 m, v_l 5e-5 m/s, p_dot 5e-2 m/s (OCR "5x1072" read as 5 x 10^-2), eps 0.001, omega 2e-3 rad/s.

Two runs: noise-free (DOP853) and noisy (RK4; dt = 0.01 s as the thesis, 0.05 s in ``quick``
mode over 1000 s).  Both spacecraft keep tracking the target when it is below the horizon, as
the thesis does; footprints are then where the line of sight first meets the Earth.
"""

from __future__ import annotations

import copy

import numpy as np

from analysis._common import provenance, row
from analysis.section_7_3_1 import _axes, translational_figure
from toolbox.core.quaternion import qconj as _qconj, qmul as _qmul
from toolbox.guidance.pointing import case_from_dict, simulate_pointing

_q = np.array([0.9437, 0.1277, 0.1449, -0.2685])
Q0 = (_q / np.linalg.norm(_q)).tolist()
W0 = [1.745e-2, -3.491e-2, 0.873e-2]

SCENARIO = {
    "kind": "pointing",
    "name": "Section 7.3.2 target-pointing leader and follower",
    "reference": {"type": "target", "lon": 0.0, "lat": 0.0},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 79.0},
    "leader": {"q": Q0, "w": W0},
    "follower": {"p": [0.0, -100.0, 0.0], "p_d": [0.0, -1000.0, 500.0], "q": Q0, "w": W0},
    "controller": {"law": "sliding", "kq": 5.0, "kw": 10.0, "gamma": 1.0,
                   "kp_translation": 0.5, "kd_translation": 0.5, "gamma_translation": 1.0},
    "simulation": {"t_final": 5896.0, "sample": 2.0},
}
NOISE = {"sigma_r": 0.01, "sigma_v": 5e-5, "sigma_p": 0.01, "sigma_p_dot": 5e-2,
         "sigma_q": 0.001, "sigma_w": 2e-3, "seed": 0}


def _simulate(raw, **over):
    case, opts = case_from_dict(raw)
    t_final = opts.pop("t_final")
    opts.update(over)
    return simulate_pointing(case, over.pop("t_final", t_final) if "t_final" in over else t_final,
                             **{k: v for k, v in opts.items() if k != "t_final"})


def _pass_peaks(tr, who):
    w, wd = tr.desired_rate(who)
    T = tr.t[-1]
    first = tr.t <= T / 6.0
    second = tr.t >= 5.0 * T / 6.0
    n, nd = np.linalg.norm(w, axis=1), np.linalg.norm(wd, axis=1)
    return n[first].max(), n[second].max(), nd[first].max(), nd[second].max()


def _settle(tr, tol):
    e = np.linalg.norm(tr.position_error, axis=1)
    out = np.nonzero(e > tol)[0]
    return float(tr.t[out[-1] + 1]) if len(out) and out[-1] + 1 < len(tr.t) else float("nan")


HYBRID_CONTROLLER = {"attitude_law": "hybrid-formation", "kq": 5.0, "kw": 10.0, "gamma": 1.0, "sigma": 0.1,
                     "kp_translation": 0.5, "kd_translation": 0.5, "gamma_translation": 1.0}


def run(quick: bool = False, hybrid: bool = False) -> dict:
    base = copy.deepcopy(SCENARIO)
    if hybrid:
        base["controller"] = dict(HYBRID_CONTROLLER)
    tr = _simulate(base)
    raw = copy.deepcopy(base)
    raw["noise"] = dict(NOISE)
    if quick:
        raw["simulation"] = {"t_final": 1000.0, "sample": 2.0, "dt": 0.05}
    else:
        raw["simulation"] = {"t_final": 5896.0, "sample": 2.0, "dt": 0.01}
    trn = _simulate(raw)
    case = tr.case
    wl1, wl2, wdl1, wdl2 = _pass_peaks(tr, "leader")
    wf1, wf2, wdf1, wdf2 = _pass_peaks(tr, "follower")
    wl, wf = tr.boresight_rates()
    el = tr.target_elevation("leader")
    vis = (el > 30.0) & (tr.t >= 50.0)
    d = tr.footprint_distance()
    eln = trn.target_elevation("leader")
    visn = (eln > 30.0) & (trn.t >= 50.0)
    dn = trn.footprint_distance()
    keep = trn.t >= 1000.0
    en = np.linalg.norm(trn.position_error, axis=1)
    qd_l, qd_f = tr.attitude("leader", True), tr.attitude("follower", True)
    q_rel = np.array([_qmul(_qconj(a), b) for a, b in zip(qd_l, qd_f)])  # q_ld^-1 (x) q_fd (Fig. 7.8 bottom)
    rows = [
        row("orbital period [s]", 5896.0, case.orbit.period, "600 x 750 km orbit of Section 2.8.1"),
        row("max |omega_ld| first pass / second pass", None, wl1 / wl2,
            f"first {wl1:.3e}, second {wl2:.3e} rad/s; thesis: smaller on the second pass (Earth rotation)"),
        row("max |omega_fd| first pass / second pass", None, wf1 / wf2, f"first {wf1:.3e}, second {wf2:.3e} rad/s"),
        row("max |omega_dot_fd| first pass / second pass", None, wdf1 / wdf2,
            f"first {wdf1:.3e}, second {wdf2:.3e} rad/s^2"),
        row("max boresight (z) component of omega_d [rad/s]", 0.0, float(max(np.abs(wl[:, 2]).max(), np.abs(wf[:, 2]).max())),
            "thesis: 'no rotation about the z-axis'"),
        row("eta_fd after one revolution", None, float(qd_f[-1, 0]),
            "thesis: negative (close to a 2 pi rotation w.r.t. the inertial frame)"),
        row("max |eps| of q_ld^-1 q_fd in the first 500 s", None, float(np.linalg.norm(q_rel[tr.t <= 500.0, 1:], axis=1).max()),
            "Figure 7.8 bottom: grows while the follower moves away"),
        row("footprint distance, noise-free, elevation > 30 deg [m]", None, float(np.nanmax(d[vis])), ""),
        row("footprint distance, noisy, elevation > 30 deg, median [m]", None, float(np.nanmedian(dn[visn])),
            f"max {np.nanmax(dn[visn]):.1f} m; RK4 dt = {trn.solver['dt']} s"),
        row("noisy |p - p_d| after 1000 s, max [m]", None, float(en[keep].max()) if keep.any() else float("nan"),
            "thesis: 'kept within a few centimeters'"),
        row("noise-free |p - p_d| < 1 m after [s]", 500.0, _settle(tr, 1.0),
            "thesis value read off the 0-500 s panels of Figure 7.6; sliding (6.19)-(6.21) with gamma = 1: "
            "slow pole -0.01 1/s gives 692 s (PD+ gamma = 0 never settles, zeta = 0.035)"),
        row("noise-free peak |p_dot| per axis [m/s]", 10.0, float(np.abs(tr.p_dot).max()),
            "Figure 7.6 velocity axis +-10 m/s; gamma = 0 gives 60, gamma = 1 gives 8.6"),
        row("max |force| per axis, noise-free [N]", None, float(np.abs(tr.force).max()),
            "K_p = 0.5 N/m on a 1030 m initial error, no saturation stated"),
        row("max |torque| per axis, leader [N m]", None, float(np.abs(tr.torque_leader).max()), ""),
    ]
    if hybrid:
        sm, smn = tr.summary(), trn.summary()
        rows.append(row("hybrid: jumps leader / follower, noise-free", None, float(sm["jumps_leader"] + sm["jumps_follower"]),
                        f"{sm['jumps_leader']} / {sm['jumps_follower']}, final h = {sm['h_leader']}, {sm['h_follower']}; "
                        f"check_solution ok = {tr.check().ok}"))
        rows.append(row("hybrid: jumps leader / follower, noisy", None, float(smn["jumps_leader"] + smn["jumps_follower"]),
                        f"{smn['jumps_leader']} / {smn['jumps_follower']}, sigma = 0.1; check_solution ok = {trn.check().ok}"))
    return {"rows": rows, "trajectory": tr, "noisy": trn, "provenance": provenance(quick=quick)}


def figure_7_6(result):
    return translational_figure(result["noisy"], "Figure 7.6: relative position error, velocity error and force (noisy)")


def figure_7_7(result):
    tr = result["noisy"]
    fig, ax = _axes(3, "Figure 7.7: follower attitude error, rate error and torque (noisy)")
    ax[0].plot(tr.t, tr.attitude_error("follower")[:, 1:], label=["1", "2", "3"])
    ax[0].set_ylabel("eps~")
    ax[1].plot(tr.t, tr.rate_error("follower"), label=["x", "y", "z"])
    ax[1].set_ylabel("e_w [rad/s]")
    ax[2].plot(tr.t, tr.torque_follower, label=["x", "y", "z"])
    ax[2].set_ylabel("tau [N m]")
    ax[2].set_xlabel("Time (s)")
    for a in ax:
        a.legend(loc="right", fontsize=7)
    return fig


def figure_7_8(result):
    tr = result["trajectory"]
    w, wd = tr.desired_rate("follower")
    qd_l, qd_f = tr.attitude("leader", True), tr.attitude("follower", True)
    q_rel = np.array([_qmul(_qconj(a), b) for a, b in zip(qd_l, qd_f)])
    fig, ax = _axes(4, "Figure 7.8: follower desired attitude, rate, acceleration; leader-follower difference")
    ax[0].plot(tr.t, qd_f, label=[r"$\eta$", "1", "2", "3"])
    ax[0].set_ylabel("q_i,fd")
    ax[1].plot(tr.t, w, label=["x", "y", "z"])
    ax[1].set_ylabel(r"$\omega_{fd}$ [rad/s]")
    ax[2].plot(tr.t, wd, label=["x", "y", "z"])
    ax[2].set_ylabel(r"$\dot\omega_{fd}$ [rad/s$^2$]")
    ax[3].plot(tr.t, q_rel[:, 1:], label=["1", "2", "3"])
    ax[3].set_ylabel("eps of q_ld^-1 q_fd")
    ax[3].set_xlabel("Time (s)")
    for a in ax:
        a.legend(loc="right", fontsize=7)
    return fig


FIGURES = {"7.6": figure_7_6, "7.7": figure_7_7, "7.8": figure_7_8}
