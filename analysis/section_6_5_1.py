"""Section 6.5.1: Tables 6.1, 6.2 and Figures 6.1-6.3 (two rigid bodies, Section 6.2 laws).

Protocol: leader q(t0) = [-0.3772, -0.4329, 0.6645, 0.4783] (normalised), w = [0.1, -0.3, 0.2];
follower q(t0) = 0.5[1, 1, 1, 1], w = [0.2, -0.3, 0.1]; kp = 1, kd = 2 (PD+), kq = 1, kw = 2,
gamma = 1 (sliding).  Tables 6.1/6.2: the leader regulates to the identity ("set point at the
origin"), 100 s (Table 6.1 is horizon-independent beyond ~50 s).  Table 6.2: leader disturbance
[0.02 sin(0.005 t), -0.04 cos(0.005 t), 0.025 sin(0.01 t)] unknown to the leader's PD+ (3.15),
measurement noise of Section 2.8.1 with RK4 at 0.01 s (quick: noise-free DOP853).

Finding: the tracking row of Table 6.1 is reproduced to 0.03%; the synchronizing row is
reproduced to 0.03% only when the rate coupling of (6.6) is added *unrotated* (k_fd e_lw instead of
k_fd R^fb_lb e_lw, as printed and as proved in (B.239)).  Both variants are reported.  The
Table 6.2 initial conditions are not stated (its J_q values are below Table 6.1's), so the
absolute Table 6.2 numbers are not reproduced; the conclusion (tracking J_q keeps growing over an
orbit, synchronizing J_q does not) is.

Future work 9.2.2 (:mod:`toolbox.formation.output_feedback`, no proof claimed): the Table 6.1 run
without rate gyros (both bodies Corollary 3.2 (3.30)-(3.32), kp = 1, kd = 2, l_p = 40, l_d = 25,
z(0) = 0) beside the state-feedback (6.6) pair, noise-free and with the Section 2.8.1 attitude
noise only (RK4 0.01 s).
"""

from __future__ import annotations

import numpy as np

from toolbox.control.gains import SlidingGains
from toolbox.formation.output_feedback import OutputFeedbackSyncLoop, simulate_output_feedback_sync, state_feedback_pair
from toolbox.formation.sync import SyncLoop, chapter6_reference, simulate_sync
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.noise import MeasurementNoise

from ._common import provenance, row, thesis_q

FINDINGS = """Table 6.2: the initial state is not stated, and no reading tried reproduces the table.

Searched: Section 6.5.1 prints one initial state (the Table 6.1 one used here), Table 6.2's caption
says only "including disturbances on leader spacecraft", and Figure 6.3's caption says "during
station keeping including measurement noise and periodic disturbances on leader spacecraft"; no
other state, gain set or horizon is given for it.  Readings tried, (J_q, J_p) of (6.29)-(6.30) at
100 s, sync then track, against 4.452/3.190 and 5.189/6.341 (leader disturbance as printed):

* Table 6.1 state, PD+ (1, 2), noise-free (the rows): 8.41/0.96 and 11.43/0.88;
* the same state with the sliding pair of the second simulation (Figure 6.2: k_q = 1, k_w = 2,
  gamma = 1): 3.84/3.95 and 4.77/3.25 noise-free; with the Section 2.8.1 noise 3.85/4.59 and
  4.78/3.59 (ball), 3.84/4.26 and 4.78/3.41 (box); unchanged with the Chapter 6 reference
  instead of the set point;
* station keeping, both bodies at the identity and at rest: PD+ 0.001/0.001 and 0.59/0.0003,
  sliding 0.000/0.000 and 0.07/0.000;
* Table 6.1 attitudes at rest: PD+ 9.14/0.45 and 10.49/0.20, sliding 3.90/3.66 and 4.72/1.41;
* follower at the leader's attitude with the Table 6.1 rates: PD+ 1.75/0.81 and 0.70/1.43;
  at rest: 0.16/0.13 and 0.60/0.24;
* each with the rate coupling of (6.6)/(6.7) rotated or unrotated (J_q within 1-2 %).

Over one orbit the sliding pair with noise gives 3.88/41.7 and 8.20/23.1 (ball), 3.86/22.5 and
8.19/12.9 (box), against 4.529/13.151 and 8.448/14.52.  The sliding pair comes closest in J_q
(-14 % and -8 % at 100 s), but no reading has the thesis's J_p ordering (synchronizing below
tracking at 100 s).  Cause not found; the qualitative result (the tracking follower's J_q keeps
growing over the orbit, the synchronizing one's does not) is reproduced."""

QL0 = thesis_q([-0.3772, -0.4329, 0.6645, 0.4783])
QF0 = 0.5 * np.ones(4)
WL0, WF0 = (0.1, -0.3, 0.2), (0.2, -0.3, 0.1)
LEADER_DIST = Disturbance(amplitude=[0.02, -0.04, 0.025], frequency=[0.005, 0.005, 0.01], phase=[0.0, np.pi / 2, 0.0])
ORBIT_PERIOD = 5928.0
TABLE_6_1 = {"sync": (8.302, 0.977), "track": (10.158, 0.884)}
TABLE_6_2 = {("sync", 100.0): (4.452, 3.190), ("track", 100.0): (5.189, 6.341),
             ("sync", ORBIT_PERIOD): (4.529, 13.151), ("track", ORBIT_PERIOD): (8.448, 14.52)}


def table_6_1() -> list[dict]:
    rows = []
    for mode, rot, note in (("sync", True, "(6.6) as printed, R^fb_lb e_lw; the thesis's values come from the "
                                           "unrotated coupling k_fd e_lw (next rows, within 0.1 %)"),
                            ("sync", False, "(6.6) with k_fd e_lw unrotated: matches the thesis"),
                            ("track", True, "follower runs (3.14) on its own error")):
        tr = simulate_sync(SyncLoop(follower_mode=mode, rotate_coupling=rot), QL0, WL0, QF0, WF0, 100.0, n_samples=201)
        f = tr.functionals()
        tag = f"{mode}{'' if rot or mode == 'track' else ' (unrotated)'}"
        rows.append(row(f"Table 6.1 {tag} J_q", TABLE_6_1[mode][0], f["J_q"], note))
        rows.append(row(f"Table 6.1 {tag} J_p", TABLE_6_1[mode][1], f["J_p"], note))
    return rows


def table_6_2(quick: bool = False) -> tuple[list[dict], dict]:
    rows, runs = [], {}
    noise = None if quick else MeasurementNoise()
    for mode in ("sync", "track"):
        loop = SyncLoop(follower_mode=mode, leader_disturbance=LEADER_DIST, noise=noise, rotate_coupling=False)
        tr = simulate_sync(loop, QL0, WL0, QF0, WF0, ORBIT_PERIOD, solver="RK4" if noise else "DOP853",
                           record_every=100, n_samples=2001)
        runs[mode] = tr
        J = tr.x[:, 22]
        Jp = tr.x[:, 23]
        for T in (100.0, ORBIT_PERIOD):
            k = int(np.argmin(np.abs(tr.t - T)))
            th = TABLE_6_2[(mode, T)]
            lab = "100 s" if T == 100.0 else "1 orbit"
            note = ("initial state of Table 6.2 not stated; Table 6.1 state used" + ("; noise-free (quick)" if quick else "")
                    + "; five initial states, PD+ and sliding pairs, both noise distributions tried, none fits "
                    "(FINDINGS); cause not found")
            rows.append(row(f"Table 6.2 {mode} ({lab}) J_q", th[0], J[k], note))
            rows.append(row(f"Table 6.2 {mode} ({lab}) J_p", th[1], Jp[k], note))
    margin = runs["track"].x[-1, 22] / runs["sync"].x[-1, 22]
    rows.append(row("Table 6.2 J_q(track)/J_q(sync), 1 orbit", 8.448 / 4.529, margin,
                    "tracking follower does not synchronize (Fig. 6.3); the magnitudes differ because the Table 6.2 "
                    "initial state is not stated (FINDINGS); cause not found"))
    return rows, runs


def output_feedback_rows(quick: bool = False) -> list[dict]:
    """Future work 9.2.2: J_q, J_p without gyros vs the state-feedback (6.6) pair (Table 6.1 states, 100 s)."""
    T = 100.0
    rows = []
    loop = OutputFeedbackSyncLoop()
    sf = simulate_sync(state_feedback_pair(loop), QL0, WL0, QF0, WF0, T, n_samples=201).functionals()
    of = simulate_output_feedback_sync(loop, QL0, WL0, QF0, WF0, T, n_samples=201)
    f = of.functionals()
    rows.append(row("9.2.2 output-feedback sync J_q (state-feedback pair = reference)", sf["J_q"], f["J_q"],
                    "no gyros; kp = 1, kd = 2, l_p = 40, l_d = 25"))
    rows.append(row("9.2.2 output-feedback sync J_p (state-feedback pair = reference)", sf["J_p"], f["J_p"], ""))
    rows.append(row("9.2.2 follower observer int |w - w^|^2", None, f["J_eq_follower"], "z(0) = 0"))
    if not quick:
        noise = MeasurementNoise(sigma_q=0.05, sigma_w=0.0)
        nsf = simulate_sync(state_feedback_pair(OutputFeedbackSyncLoop(noise=MeasurementNoise())), QL0, WL0, QF0, WF0, T,
                            solver="RK4", record_every=10).functionals()
        nof = simulate_output_feedback_sync(OutputFeedbackSyncLoop(noise=noise), QL0, WL0, QF0, WF0, T, record_every=10)
        g = nof.functionals()
        qe, we = nof.sync_error()
        late = nof.t > 50.0
        rows.append(row("9.2.2 noisy (q only) output-feedback J_q (noisy state-feedback pair = reference)", nsf["J_q"],
                        g["J_q"], "state-feedback pair sees q and omega noise"))
        rows.append(row("9.2.2 noisy output-feedback J_p (noisy state-feedback pair = reference)", nsf["J_p"], g["J_p"],
                        "observer gains l_p, l_d pass the attitude noise to the torque"))
        rows.append(row("9.2.2 noisy output-feedback max |eps| after 50 s", None, np.abs(qe[late, 1:4]).max(),
                        "bounded, not zero"))
    return rows


def figure_runs(quick: bool = False) -> dict:
    """Figures 6.1 (PD+, noise-free) and 6.2 (sliding, noise and the leader disturbance), Chapter 6 reference."""
    ref = chapter6_reference()
    T = 60.0 if quick else 100.0
    f1 = simulate_sync(SyncLoop(reference=ref), QL0, WL0, QF0, WF0, T, n_samples=1001)
    g = SlidingGains(1.0, 2.0, 1.0)
    f2 = simulate_sync(SyncLoop(law="sliding", leader_gains=g, follower_gains=g, reference=ref,
                                leader_disturbance=LEADER_DIST, noise=MeasurementNoise()),
                       QL0, WL0, QF0, WF0, T, solver="RK4", record_every=10)
    return {"6.1": f1, "6.2": f2}


def plot_sync(tr, title=""):
    import matplotlib.pyplot as plt

    ql, el = tr.tracking_errors("leader")
    qe, we = tr.sync_error()
    tl, tf = tr.torques()
    fig, ax = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    ax[0, 0].plot(tr.t, ql); ax[0, 0].set_ylabel("leader q~ [-]")
    ax[1, 0].plot(tr.t, el); ax[1, 0].set_ylabel("leader e_w [rad/s]")
    ax[2, 0].plot(tr.t, tl); ax[2, 0].set_ylabel("leader tau [N m]")
    ax[0, 1].plot(tr.t, qe); ax[0, 1].set_ylabel("relative q [-]")
    ax[1, 1].plot(tr.t, we); ax[1, 1].set_ylabel("relative w [rad/s]")
    ax[2, 1].plot(tr.t, tf); ax[2, 1].set_ylabel("follower tau [N m]")
    for a in ax[2]:
        a.set_xlabel("t [s]")
    ax[0, 0].legend(["eta", "eps1", "eps2", "eps3"], fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_figure_6_3(runs):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a, mode in zip(ax, ("sync", "track")):
        qe, _ = runs[mode].sync_error()
        a.plot(runs[mode].t, qe[:, 1:4])
        a.set_ylabel(f"{mode}: eps [-]")
        a.legend(["eps1", "eps2", "eps3"], fontsize=7)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle("Figure 6.3: relative attitude error, synchronizing (top) vs tracking (bottom)")
    return fig


def run(quick: bool = False) -> dict:
    rows = table_6_1()
    r2, runs = table_6_2(quick)
    rows += r2
    rows += output_feedback_rows(quick)
    return {"rows": rows, "findings": FINDINGS, "runs": runs, "provenance": provenance(quick=quick)}
