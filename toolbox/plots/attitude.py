"""Attitude figures in the style of the thesis (Figures 3.1-3.5, 4.2-4.9): one concern per panel.

Every function takes a :class:`toolbox.sim.trajectory.Trajectory` or a
:class:`toolbox.sim.hybrid_attitude.HybridTrajectory`; for the latter the lines break at the jumps
and the jumps are marked (:func:`toolbox.plots.style.hybrid_plot`).  All functions return
a :class:`matplotlib.figure.Figure`; pass ``path`` to also write it (PNG).
"""

from __future__ import annotations

import numpy as np

from ..core.quaternion import qconj as _qconj, qmul as _qmul
from .style import figure, finish_panels, hybrid_plot, mark_jumps

__all__ = ["plot_response", "plot_comparison", "plot_lyapunov", "plot_hybrid_states"]

_Q_LABELS = (r"$\tilde\eta$", r"$\tilde\epsilon_1$", r"$\tilde\epsilon_2$", r"$\tilde\epsilon_3$")


def _j(traj):
    """The jump counter of a hybrid trajectory, None for a continuous one."""
    return getattr(traj, "j", None)


def _jump_times(traj):
    return np.asarray(getattr(traj, "jump_times", ()), dtype=float)


def plot_response(traj, title: str = "", path=None):
    """Attitude error, angular-velocity error, torque and power of one run (cf. Figures 3.1-3.2).

    Parameters
    ----------
    traj : Trajectory or HybridTrajectory
        The run; ``x[:, 13]`` is the running J_p in both layouts.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(4)
    t, j = traj.t, _j(traj)
    qe = traj.q_err
    for i, lab in enumerate(_Q_LABELS):
        hybrid_plot(ax[0], t, qe[:, i], j, label=lab)
    ax[0].set_ylabel("attitude error [-]")
    ew = traj.e_w
    for i in range(3):
        hybrid_plot(ax[1], t, ew[:, i], j, label=rf"$e_{{\omega,{i + 1}}}$")
    ax[1].set_ylabel(r"$e_\omega$ [rad/s]")
    for i in range(3):
        hybrid_plot(ax[2], t, traj.tau[:, i], j, label=rf"$\tau_{i + 1}$")
    ax[2].set_ylabel(r"torque $\tau$ [N m]")
    hybrid_plot(ax[3], t, np.einsum("ij,ij->i", traj.tau, traj.tau), j, label=r"$\tau^\top\tau$ [N$^2$m$^2$]")
    hybrid_plot(ax[3], t, traj.x[:, 13], j, ls="--", label=r"$J_p(t)=\int\tau^\top\tau\,dt$ [N$^2$m$^2$s]")
    ax[3].set_ylabel(r"$\tau^\top\tau$ [N$^2$m$^2$], $J_p$ [N$^2$m$^2$s]")
    ax[3].set_xlabel("time [s]")
    if len(_jump_times(traj)):
        mark_jumps(ax, _jump_times(traj))
    return finish_panels(fig, ax, title, path)


def plot_comparison(trajs: dict, title: str = "", path=None):
    """Several runs overlaid: |eps~|, |e_w|, |tau| and the running J_p (cf. Figure 3.1).

    Parameters
    ----------
    trajs : dict
        Legend label -> Trajectory or HybridTrajectory.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(4)
    for label, tr in trajs.items():
        j = _j(tr)
        lines = hybrid_plot(ax[0], tr.t, np.linalg.norm(tr.q_err[:, 1:], axis=1), j, label=label)
        c = lines[0].get_color()
        hybrid_plot(ax[1], tr.t, np.linalg.norm(tr.e_w, axis=1), j, label=label, color=c)
        hybrid_plot(ax[2], tr.t, np.linalg.norm(tr.tau, axis=1), j, label=label, color=c)
        hybrid_plot(ax[3], tr.t, tr.x[:, 13], j, label=label, color=c)
    ax[0].set_ylabel(r"$\|\tilde\epsilon\|$ [-]")
    ax[1].set_ylabel(r"$\|e_\omega\|$ [rad/s]")
    ax[2].set_ylabel(r"$\|\tau\|$ [N m]")
    ax[3].set_ylabel(r"$J_p(t)$ [N$^2$m$^2$s]")
    ax[3].set_xlabel("time [s]")
    return finish_panels(fig, ax, title, path)


def plot_lyapunov(t, V, Vdot=None, title: str = "", path=None):
    """The proof's Lyapunov function along a run, with its closed-form derivative.

    Parameters
    ----------
    t : array_like
        Sample times [s].
    V : array_like
        Lyapunov function per sample.
    Vdot : array_like, optional
        Its closed-form derivative per sample.
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure(2 if Vdot is not None else 1)
    ax[0].semilogy(t, np.maximum(V, 1e-300), label="V(t)")
    ax[0].set_ylabel("V [-]")
    if Vdot is not None:
        ax[1].plot(t, Vdot, label=r"$\dot V$ (closed form)")
        ax[1].set_ylabel(r"$\dot V$ [1/s]")
    ax[-1].set_xlabel("time [s]")
    return finish_panels(fig, ax, title, path)


def plot_hybrid_states(traj, title: str = "", path=None):
    """The discrete states of a hybrid run: h (and the supervisor's mode), and the observer.

    Panels: h(t, j); the mode p for the supervisor; for the output-feedback laws the
    observer's attitude-estimate error |eps(q_e^* (x) q)|, which the reset (4.38) sets to 0.

    Parameters
    ----------
    traj : HybridTrajectory
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
    """
    observer = traj.system.spec.is_output_feedback
    supervisor = traj.law == "supervisor"
    n = 1 + int(observer) + int(supervisor)
    fig, ax = figure(n, height=1.9)
    t, j = traj.t, traj.j
    hybrid_plot(ax[0], t, traj.h, j, label="h")
    ax[0].set_ylabel("h [-]")
    ax[0].set_ylim(-1.3, 1.3)
    k = 1
    if supervisor:
        hybrid_plot(ax[k], t, traj.mode, j, label="mode p")
        ax[k].set_ylabel("mode p [-]")
        k += 1
    if observer:
        err = np.array([np.linalg.norm(_qmul(_qconj(qe), q)[1:4]) for qe, q in zip(traj.q_e, traj.q)])
        hybrid_plot(ax[k], t, err, j, label=r"$\|\epsilon(q_e^*\otimes q)\|$")
        ax[k].set_ylabel("estimate error [-]")
    ax[-1].set_xlabel("time [s]")
    if len(_jump_times(traj)):
        mark_jumps(ax, _jump_times(traj))
    return finish_panels(fig, ax, title, path)
