"""Figures of the scenario kinds beyond a single attitude loop (Chapters 2 and 6-8).

One function per kind; each takes the trajectory object the kind's module returns and
writes one figure.  Hybrid runs (the formation's rotational cascade, hybrid pointing) break
their lines at the jumps and mark them (:func:`toolbox.plots.style.hybrid_plot`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import atomic_write
from .style import DPI, figure, finish_panels, flow_intervals, hybrid_plot, jump_indices, legend, mark_jumps

__all__ = ["plot_relative_orbit", "plot_synchronization", "plot_formation_rotation", "plot_formation_translation",
           "plot_pointing", "plot_reconfiguration"]

_AXES = ("radial", "along-track", "normal")


def _components(ax, t, v, name, unit, j=None):
    for i, a in enumerate(_AXES):
        hybrid_plot(ax, t, v[:, i], j, label=f"{name} {a}")
    ax.set_ylabel(f"{name} [{unit}]")


def plot_relative_orbit(traj, controlled: bool, title: str = "", path=None):
    """Relative position and velocity in the leader orbit frame; with a controller, the running (2.125).

    Parameters
    ----------
    traj : toolbox.orbit.relative.RelativeTrajectory
    controlled : bool
        Add the running J_pos, J_vel and J_pow panel.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(3 + int(controlled))
    _components(ax[0], traj.t, traj.rho_L, r"$\rho$", "m")
    _components(ax[1], traj.t, traj.rho_dot_L, r"$\dot\rho$", "m/s")
    ax[2].plot(traj.t, np.linalg.norm(traj.rho_L, axis=1), label=r"$\|\rho\|$")
    ax[2].set_ylabel(r"$\|\rho\|$ [m]")
    if controlled:
        ax[3].semilogy(traj.t, np.maximum(traj.J_pos, 1e-300), label=r"$J_{pos}$ [m$^2$s]")
        ax[3].semilogy(traj.t, np.maximum(traj.J_vel, 1e-300), label=r"$J_{vel}$ [m$^2$/s]")
        ax[3].semilogy(traj.t, np.maximum(traj.J_pow, 1e-300), label=r"$J_{pow}$ [N$^2$s]")
        ax[3].set_ylabel("running (2.125) [see legend]")
    ax[-1].set_xlabel("time [s]")
    return finish_panels(fig, ax, title, path)


def plot_synchronization(traj, title: str = "", path=None):
    """Synchronization errors (6.1)-(6.4), both bodies' tracking errors and torques (cf. Figures 6.2-6.3).

    Parameters
    ----------
    traj : SyncTrajectory or OutputFeedbackSyncTrajectory
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    observer = hasattr(traj, "estimation_errors")
    fig, ax = figure(4 + int(observer))
    t = traj.t
    q_s, w_s = traj.sync_error()
    ax[0].semilogy(t, np.maximum(np.linalg.norm(q_s[:, 1:4], axis=1), 1e-300), label=r"$\|\epsilon_s\|$ sync")
    if hasattr(traj, "tracking_errors"):
        ql, _ = traj.tracking_errors("leader")
        ax[0].semilogy(t, np.maximum(np.linalg.norm(ql[:, 1:4], axis=1), 1e-300), label=r"$\|\tilde\epsilon_l\|$ leader")
    ax[0].set_ylabel("attitude error [-]")
    ax[1].semilogy(t, np.maximum(np.linalg.norm(w_s, axis=1), 1e-300), label=r"$\|\omega_s\|$ sync")
    ax[1].set_ylabel("rate error [rad/s]")
    tau_l, tau_f = traj.torques()
    for i in range(3):
        ax[2].plot(t, tau_l[:, i], label=rf"$\tau_{{l,{i + 1}}}$")
    ax[2].set_ylabel("leader torque [N m]")
    for i in range(3):
        ax[3].plot(t, tau_f[:, i], label=rf"$\tau_{{f,{i + 1}}}$")
    ax[3].set_ylabel("follower torque [N m]")
    if observer:
        for body in ("leader", "follower"):
            _, ew = traj.estimation_errors(body)
            ax[4].semilogy(t, np.maximum(np.linalg.norm(ew, axis=1), 1e-300), label=rf"$\|\omega-\hat\omega\|$ {body}")
        ax[4].set_ylabel("rate-estimate error [rad/s]")
    ax[-1].set_xlabel("time [s]")
    return finish_panels(fig, ax, title, path)


def plot_formation_rotation(run, title: str = "", path=None):
    """Leader and relative attitude errors, rates, h of both and running J_p (cf. Figures 6.4-6.6).

    Parameters
    ----------
    run : toolbox.formation.rotational.FormationAttitudeRun
        The hybrid (t, j, x) solution of the cascade.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(4)
    t, j, x = run.t, run.solution.j, run.x
    qtl, e_lw, qtf, e_fw = run.errors()
    hybrid_plot(ax[0], t, qtl[:, 0], j, label=r"$\tilde\eta_l$ leader")
    hybrid_plot(ax[0], t, qtf[:, 0], j, label=r"$\tilde\eta_f$ relative")
    hybrid_plot(ax[0], t, np.linalg.norm(qtl[:, 1:4], axis=1), j, ls="--", label=r"$\|\tilde\epsilon_l\|$ leader")
    hybrid_plot(ax[0], t, np.linalg.norm(qtf[:, 1:4], axis=1), j, ls="--", label=r"$\|\tilde\epsilon_f\|$ relative")
    ax[0].set_ylabel("attitude error [-]")
    hybrid_plot(ax[1], t, np.linalg.norm(e_lw, axis=1), j, label=r"$\|e_{l\omega}\|$ leader")
    hybrid_plot(ax[1], t, np.linalg.norm(e_fw, axis=1), j, label=r"$\|e_{f\omega}\|$ relative")
    ax[1].set_ylabel("rate error [rad/s]")
    hybrid_plot(ax[2], t, x[:, 22], j, label=r"$h_l$")
    hybrid_plot(ax[2], t, 0.9 * x[:, 23], j, label=r"$0.9\,h_f$ (offset to stay visible)")
    ax[2].set_ylabel("h [-]")
    ax[2].set_ylim(-1.3, 1.3)
    hybrid_plot(ax[3], t, x[:, 25], j, label=r"$J_{p,l}$ leader")
    hybrid_plot(ax[3], t, x[:, 27], j, label=r"$J_{p,f}$ follower")
    ax[3].set_ylabel(r"$J_p(t)$ [N$^2$m$^2$s]")
    ax[-1].set_xlabel("time [s]")
    jt = t[jump_indices(t, j)] if len(t) else []
    if len(jt):
        mark_jumps(ax, jt)
    return finish_panels(fig, ax, title, path)


def plot_formation_translation(traj, title: str = "", path=None):
    """Position error p~ = rho - rho_d, relative velocity, force and running J_pow (cf. Figures 6.7-6.9).

    Parameters
    ----------
    traj : toolbox.formation.translational.TranslationalTrajectory
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(4)
    _components(ax[0], traj.t, traj.p_err, r"$\tilde p$", "m")
    _components(ax[1], traj.t, traj.rho_dot, r"$\dot\rho$", "m/s")
    _components(ax[2], traj.t, traj.force, "F", "N")
    ax[3].plot(traj.t, traj.x[:, 14], label=r"$J_{pow}(t)$")
    ax[3].set_ylabel(r"$J_{pow}$ [N$^2$s]")
    ax[-1].set_xlabel("time [s]")
    return finish_panels(fig, ax, title, path)


def plot_pointing(traj, title: str = "", path=None):
    """Attitude and rate errors, footprint distance, position error, force and, for hybrid runs, h (Chapter 7).

    Parameters
    ----------
    traj : toolbox.guidance.pointing.PointingTrajectory
        A hybrid-formation run repeats the time of each jump (pre- and post-jump samples); the
        lines break there.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    hybrid = getattr(traj, "hybrid", None) is not None
    fig, ax = figure(6 if hybrid else 5)
    t = traj.t
    jumps = len(flow_intervals(t)) > 1
    for who in ("leader", "follower"):
        qe = traj.attitude_error(who)
        hybrid_plot(ax[0], t, np.maximum(np.linalg.norm(qe[:, 1:4], axis=1), 1e-300), label=rf"$\|\tilde\epsilon\|$ {who}")
        hybrid_plot(ax[1], t, np.maximum(np.linalg.norm(traj.rate_error(who), axis=1), 1e-300),
                    label=rf"$\|e_\omega\|$ {who}")
    ax[0].set_yscale("log")
    ax[0].set_ylabel("attitude error [-]")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("rate error [rad/s]")
    d = traj.footprint_distance()
    ok = np.isfinite(d)
    if ok.any():
        ax[2].semilogy(t[ok], np.maximum(d[ok], 1e-6), ".", ms=2, label="footprint distance")
    ax[2].set_ylabel("footprint distance [m]")
    _components(ax[3], t, traj.position_error, r"$\tilde p$", "m")
    _components(ax[4], t, traj.force, "F", "N")
    if hybrid:
        hybrid_plot(ax[5], t, traj.h[:, 0], label=r"$h_l$ leader")
        hybrid_plot(ax[5], t, 0.9 * traj.h[:, 1], label=r"$0.9\,h_f$ follower (offset to stay visible)")
        ax[5].set_ylabel("h [-]")
        ax[5].set_ylim(-1.3, 1.3)
    ax[-1].set_xlabel("time [s]")
    if jumps:
        mark_jumps(ax, t[jump_indices(t)])
    return finish_panels(fig, ax, title, path)


def plot_reconfiguration(result, title: str = "", path=None):
    """Paths in F^l, distances to the leader and the closest pair, force norms and J_pow (cf. Figures 8.3-8.9).

    Parameters
    ----------
    result : toolbox.guidance.reconfiguration.ReconfigurationResult
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from ..guidance.reconfiguration import plot_trajectories_3d

    n = result.case.n
    fig = plt.figure(figsize=(9.0, 9.0))
    ax3 = fig.add_axes((0.02, 0.47, 0.62, 0.5), projection="3d")
    plot_trajectories_3d(result, ax=ax3, title=title or f"{result.case.avoidance.value} avoidance")
    handles, labels = ax3.get_legend_handles_labels()
    ax3.get_legend().remove()
    fig.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(0.77, 0.95))
    t = result.t
    axd = fig.add_axes((0.1, 0.27, 0.65, 0.18))
    for i in range(n):
        axd.plot(t, result.distance(0, i + 1), label=f"leader - follower {i + 1}")
    pairs = result.pair_minima()
    closest = min(((k, v) for k, v in pairs.items() if k[0] != "leader"), key=lambda kv: kv[1], default=None)
    if closest is not None:
        a, b = (result.labels.index(s) for s in closest[0])
        axd.plot(t, result.distance(a, b), ls="--", label=f"{closest[0][0]} - {closest[0][1]} (closest pair)")
    axd.axhline(result.case.d, color="k", lw=0.8, ls=":", label=f"d = {result.case.d:g} m")
    axd.set_ylabel("distance [m]")
    legend(axd)
    axf = fig.add_axes((0.1, 0.06, 0.65, 0.18), sharex=axd)
    for i in range(n):
        axf.plot(t, np.linalg.norm(result.force[:, i], axis=1), label=f"follower {i + 1}")
    axf.set_ylabel(r"$\|f_{af}\|$ [N]")
    axf.set_xlabel("time [s]")
    legend(axf)
    for a in (axd, axf):
        a.grid(True, alpha=0.3)
    if path is not None:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=DPI, bbox_inches="tight", format=Path(path).suffix[1:] or "png"))
    return fig
