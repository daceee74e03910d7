"""Section 4.4.3 and Figure 4.9: jump times of the hybrid output-feedback controller-observer.

q0 = q_e0 = [1, 0, 0, 0], w0 = [4, 0.2, -0.3] rad/s (the OCR prints "[4, 0.2, -0.3]"; "large initial
velocity error"), h(t0) = 1, z(t0) = 0, kp = 1, kd = 3, lp = 40, ld = 25, hysteresis 0.1 and observer
reset threshold 0.9, sinusoid reference (4.41).  The thesis: h switches after about 1 s, the observer
resets (eta_eb := 1) after about 0.4 s; its runs include noise and disturbances (footnote 3).

Measured: noise-free, h switches at 1.05 s but eta_eb dips only to 0.9003 (just above 0.9), so there is no reset;
with the Section 2.8.1 noise the measured eta_eb crosses 0.9 and the observer resets in the window
where the thesis shows it.  The reset is marginal for these gains, so its time depends on the noise
realisation; we report the mean and spread over seeds.
"""

from __future__ import annotations

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.core.quaternion import qconj as _qconj, qmul as _qmul
from toolbox.control.hybrid import law_spec
from toolbox.sim.hybrid import check_solution
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference

from ._common import mean_sd, provenance, row

W0 = np.array([4.0, 0.2, -0.3])
GAINS = dict(kp=1, kd=3, lp=40, ld=25, sigma=0.1, delta=0.9)


def simulate(t_final=10.0, noise=None, gains=None, record_every=1):
    spec = law_spec("hybrid-output-feedback", {**GAINS, **(gains or {})})
    return simulate_hybrid_attitude(RigidBody(), spec, [1, 0, 0, 0], W0, t_final, reference=Reference.sinusoid(),
                                    noise=noise, h0=1, record_every=record_every)


def eta_eb(traj):
    return np.array([_qmul(_qconj(qe), q)[0] for qe, q in zip(traj.q_e, traj.q)])


def run(t_final: float = 10.0, seeds=(0, 1, 2, 3, 4)) -> dict:
    rows, runs = [], {}
    tr = simulate(t_final)
    assert check_solution(tr.system, tr.solution).ok
    runs["noise-free"] = tr
    th = tr.jump_times_of("h")
    rows.append(row("Fig. 4.9 h switch time, noise-free (s)", 1.0, th[0] if len(th) else np.nan, "thesis 'about 1 s', read off Figure 4.9: 1.05 s is within that precision"))
    rows.append(row("Fig. 4.9 observer resets, noise-free", None, len(tr.jump_times_of("reset")),
                    f"min eta_eb = {eta_eb(tr).min():.4f} vs threshold 0.9"))
    h_t, r_t = [], []
    for seed in seeds:
        trn = simulate(t_final, noise=MeasurementNoise(seed=seed))
        assert check_solution(trn.system, trn.solution).ok
        runs[seed] = trn
        a, b = trn.jump_times_of("h"), trn.jump_times_of("reset")
        h_t.append(a[0] if len(a) else np.nan)
        r_t.append(b[0] if len(b) else np.nan)
    m, sd = mean_sd(h_t)
    rows.append(row("Fig. 4.9 first h switch with noise (s)", 1.0, m, f"sd {sd:.3g} over {len(seeds)} seeds"))
    ok = [v for v in r_t if np.isfinite(v)]
    m, sd = mean_sd(ok) if ok else (np.nan, 0.0)
    r = row("Fig. 4.9 first observer reset with noise (s)", 0.4, m,
            f"sd {sd:.3g}; reset in {len(ok)}/{len(seeds)} seeds")
    if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
        r["note"] += (f"; the reset is marginal (noise-free eta_eb dips to {eta_eb(tr).min():.4f} against 0.9), so "
                      f"its time depends on the noise realisation: the mean is {abs(m - 0.4) / sd:.1f} sd from the "
                      "thesis's 'about 0.4 s' read off Figure 4.9" if sd > 0 else "")
    rows.append(r)
    half = simulate(t_final, gains=dict(lp=20))
    assert check_solution(half.system, half.solution).ok
    runs["lp=20"] = half
    rr = half.jump_times_of("reset")
    rows.append(row("sensitivity: noise-free first reset with lp = 20 (s)", 0.4, rr[0] if len(rr) else np.nan,
                    f"h switch at {half.jump_times_of('h')[0]:.3f} s; shows how marginal the reset is"))
    return {"name": "section-4.4.3", "rows": rows, "runs": runs,
            "note": "h switch reproduces (1.05 s vs ~1 s); the reset needs the noise (or a slightly weaker observer).",
            "provenance": provenance(t_final=t_final, seeds=list(seeds))}


def fig_4_9(result, key=0, axes=None):
    """Top: h and eta_eb; middle: |e_w| and |omega - omega_hat|; bottom: torques."""
    import matplotlib.pyplot as plt

    tr = result["runs"][key]
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    axes[0].step(tr.t, tr.h, where="post", label="h")
    axes[0].plot(tr.t, eta_eb(tr), label=r"$\eta_{e,b}$")
    axes[0].set_ylabel("switching")
    J_inv = np.linalg.inv(tr.system.J)
    ld = tr.system.spec.gains.ld
    qeb = np.array([_qmul(_qconj(qe), q) for qe, q in zip(tr.q_e, tr.q)])
    w_hat = tr.z + ld * qeb[:, 1:4] @ J_inv.T
    axes[1].plot(tr.t, np.linalg.norm(tr.e_w, axis=1), label=r"$|\omega^b_{d,b}|$")
    axes[1].plot(tr.t, np.linalg.norm(tr.w - w_hat, axis=1), "--", label=r"$|\omega^b_{e,b}|$")
    axes[1].set_ylabel("rate error (rad/s)")
    for i, lab in enumerate((r"$\tau_x$", r"$\tau_y$", r"$\tau_z$")):
        axes[2].plot(tr.t, tr.tau[:, i], label=lab)
    axes[2].set_ylabel("torque (N m)")
    axes[2].set_xlabel("Time (s)")
    for ax in axes:
        ax.legend(loc="upper right")
    return axes
