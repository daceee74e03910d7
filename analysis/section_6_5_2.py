"""Section 6.5.2: Figures 6.4-6.5 (hybrid relative attitude and translational station keeping).

Rotation: q_l(t0) = 0.5[1, 1, 1, 1], relative q(t0) = [-0.866, 0.5, 0, 0] (normalised),
w_l(t0) = [0.8, -0.2, 0.05], relative w(t0) = [0.8, -0.2, 1], the Chapter 6 reference for both,
k_q = 1, k_w = 2, gamma = 1, sigma = 0.1 (sigma not stated).  Figure 6.4's caption says "including
measurement noise": the rotation is run twice, noise-free on the event-located RK45 engine and with
the Section 2.8.1 noise on both bodies (q: 0.05 B^4, omega: 0.01 B^3; leader seed s, follower s + 1)
on the fixed-step (t, j) path (RK4 at 0.01 s, jumps decided at the sampling instants on the
measured state).  The follower's switches are reported for the noisy run and over ``n_seeds``
noise seeds.  Translation: p(t0) = [0, -100, 0], p_d = [0, -1000, 500], K_p = 0.1 I, K_d = 2 I,
gamma = 0.01 (not stated), Section 6.5.2 noise, RK4 0.1 s.

Finding: the leader switches once (h_l: +1 -> -1); the follower does not switch (h_f stays at
-1, set by eta~_f(t0) = -0.866), with or without noise, while the thesis shows h_f switching
-1 -> +1 at eta~_f ~ -0.6.  The hysteresis sigma and the exact reference are not stated, so this
difference is reported, not tuned away.
"""

from __future__ import annotations

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.formation.rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude
from toolbox.formation.sync import chapter6_reference
from toolbox.formation.translational import TranslationalCase, TranslationalGains, simulate_translational
from toolbox.sim.noise import MeasurementNoise

from ._common import provenance, row, thesis_q

FINDINGS = """Why the follower of Figure 6.4 does not switch (no hysteresis sigma > 0 can make it).

The follower jumps when its criterion c_f = h_f (k_q eta~_f - gamma/2 eps~_f^T J_f e_fhw) of (6.14)
reaches -sigma_f.  Along the noise-free run (h_f = -1 from eta~_f(t0) = -0.866) c_f never falls
below +0.776 (at t = 2.13 s, eta~_f = -0.906): a switch would need sigma_f < -0.78, and (6.14)
requires sigma > 0.  Before its first jump the follower's path does not depend on sigma_f, so
this holds for every sigma_f > 0 (checked: sigma_f = 0.1, 0.05, 0.02, 0.01, 0.005, 0.001, with
the leader's sigma 0.1 or the same sigma for both: never a follower jump, always one leader jump).
The Section 2.8.1 noise moves c_f by about k_q 0.05 + gamma/2 |J| 0.01 ~ 0.07, far from the 0.88
needed; the noisy census agrees.  Readings of the Section 6.5.2 initial state tried: relative q
and w (as implemented; min c_f 0.776), q_i,fb and w_i,fb absolute (0.945), q_i,fb absolute with
relative w (0.949), relative q with w_i,fb absolute (0.740): no switch in any.  In our runs
eta~_f stays within [-1, -0.866]; the thesis's figure has h_f switch at eta~_f ~ -0.6, a
follower path we do not obtain from the stated data.  Cause not found; sigma is not tuned."""


def rotation(T: float = 60.0, noise: bool = False, seed: int = 0, record_every: int = 5):
    """Figure 6.4: noise-free (RK45, event-located) or with the Section 2.8.1 noise (RK4 at 0.01 s)."""
    b = RigidBody()
    s = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(), chapter6_reference())
    args = (s, 0.5 * np.ones(4), [0.8, -0.2, 0.05], thesis_q([-0.866, 0.5, 0.0, 0.0]), [0.8, -0.2, 1.0], T)
    if noise:
        return simulate_formation_attitude(*args, noise=MeasurementNoise(seed=seed), record_every=record_every)
    return simulate_formation_attitude(*args, n_samples=3001)


def follower_switch_census(T: float = 60.0, n_seeds: int = 10) -> dict:
    """Leader/follower switch counts of the noisy Figure 6.4 run over noise seeds 0, 2, 4, ... (follower seed + 1)."""
    out = {"seeds": [], "jumps_leader": [], "jumps_follower": [], "final_relative_attitude_error": []}
    for k in range(n_seeds):
        sm = rotation(T, noise=True, seed=2 * k, record_every=50).summary()
        out["seeds"].append(2 * k)
        out["jumps_leader"].append(sm["jumps_leader"])
        out["jumps_follower"].append(sm["jumps_follower"])
        out["final_relative_attitude_error"].append(sm["final_relative_attitude_error"])
    return out


def translation(T: float = 6000.0):
    case = TranslationalCase(noise=True)
    return simulate_translational(case, TranslationalGains(K_p=0.1, K_d=2.0, gamma=0.01), T, solver="RK4", dt=0.1,
                                  record_every=20)


def run(quick: bool = False) -> dict:
    T = 30.0 if quick else 60.0
    rot = rotation(T)
    rot_noise = rotation(T, noise=True)
    census = follower_switch_census(T, 3 if quick else 10)
    tr = translation(2000.0 if quick else 6000.0)
    s = rot.summary()
    sn = rot_noise.summary()
    nf = census["jumps_follower"]
    rows = [row("Fig 6.4 leader jumps (noise-free)", None, s["jumps_leader"], "high initial rates provoke switching"),
            row("Fig 6.4 follower jumps (noise-free)", 1, s["jumps_follower"],
                "thesis shows h_f switching -1 -> +1; the follower criterion (6.14) stays >= +0.78, so no "
                "sigma > 0 gives a switch (FINDINGS); cause not found"),
            row("Fig 6.4 final relative attitude error (noise-free)", None, s["final_relative_attitude_error"], ""),
            row("Fig 6.4 leader jumps (noise, seed 0)", None, sn["jumps_leader"], "RK4 0.01 s, Section 2.8.1 noise"),
            row("Fig 6.4 follower jumps (noise, seed 0)", 1, sn["jumps_follower"],
                "follower jump times: " + (", ".join(f"{v:.2f} s" for v in sn["jump_times_follower"]) or "none")
                + "; the noise moves the criterion (6.14) by ~0.07, a switch needs ~0.88 (FINDINGS); cause not found"),
            row("Fig 6.4 final relative attitude error (noise)", None, sn["final_relative_attitude_error"],
                "bounded by the noise, not zero"),
            row(f"Fig 6.4 follower switches, {len(nf)} noise seeds (mean)", 1, float(np.mean(nf)),
                f"per seed: {nf}; no sigma > 0 makes the follower switch (FINDINGS); cause not found"),
            row("Fig 6.5 final |p~| [m] (noise)", None, tr.summary()["final_position_error"], "settles close to the origin")]
    return {"rows": rows, "findings": FINDINGS, "rotation": rot, "rotation_noise": rot_noise, "census": census, "translation": tr,
            "provenance": provenance(quick=quick)}


def plot_figure_6_4(rot):
    import matplotlib.pyplot as plt

    qtl, el, qtf, ef = rot.errors()
    fig, ax = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    ax[0, 0].plot(rot.t, qtl); ax[0, 0].set_ylabel("leader q~")
    ax[1, 0].plot(rot.t, el); ax[1, 0].set_ylabel("leader e_w [rad/s]")
    ax[2, 0].step(rot.t, rot.x[:, 22]); ax[2, 0].set_ylabel("h_l")
    ax[0, 1].plot(rot.t, qtf); ax[0, 1].set_ylabel("relative q~")
    ax[1, 1].plot(rot.t, ef); ax[1, 1].set_ylabel("relative e_w [rad/s]")
    ax[2, 1].step(rot.t, rot.x[:, 23]); ax[2, 1].set_ylabel("h_f")
    for a in ax[2]:
        a.set_xlabel("t [s]")
    fig.suptitle("Figure 6.4: hybrid leader (left) and follower (right)")
    fig.tight_layout()
    return fig


def plot_figure_6_5(tr):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(tr.t, tr.p_err); ax[0].set_ylabel("p~ [m]")
    ax[1].plot(tr.t, tr.rho_dot); ax[1].set_ylabel("p~_dot [m/s]")
    ax[2].plot(tr.t, tr.force); ax[2].set_ylabel("F_a [N]"); ax[2].set_xlabel("t [s]")
    for a in ax:
        a.legend(["x", "y", "z"], fontsize=7)
    fig.suptitle("Figure 6.5: relative position, velocity and control force")
    return fig
