"""Figures in the style of the thesis (Figures 3.1-3.5): one concern per panel.

All functions return a :class:`matplotlib.figure.Figure`; pass ``path`` to also
write it (PNG).  Nothing here is imported by the numerical kernels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_response", "plot_comparison", "plot_lyapunov"]


def _figure(nrows: int, ncols: int = 1, height: float = 2.2):
    import matplotlib.pyplot as plt  # headless: matplotlib falls back to Agg by itself

    fig, axes = plt.subplots(nrows, ncols, figsize=(7.5, height * nrows), sharex=True, squeeze=False)
    return fig, axes[:, 0] if ncols == 1 else axes


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    return fig


def plot_response(traj, title: str = "", path=None):
    """Attitude error, angular-velocity error, torque and power of one run (cf. Figures 3.1-3.2)."""
    fig, ax = _figure(4)
    t = traj.t
    qe = traj.q_err
    for i, lab in enumerate((r"$\tilde\eta$", r"$\tilde\epsilon_1$", r"$\tilde\epsilon_2$", r"$\tilde\epsilon_3$")):
        ax[0].plot(t, qe[:, i], label=lab)
    ax[0].set_ylabel("attitude error [-]")
    ew = traj.e_w
    for i in range(3):
        ax[1].plot(t, ew[:, i], label=rf"$e_{{\omega,{i + 1}}}$")
    ax[1].set_ylabel(r"$e_\omega$ [rad/s]")
    for i in range(3):
        ax[2].plot(t, traj.tau[:, i], label=rf"$\tau_{i + 1}$")
    ax[2].set_ylabel(r"torque $\tau$ [N m]")
    ax[3].plot(t, np.einsum("ij,ij->i", traj.tau, traj.tau), label=r"$\tau^\top\tau$")
    ax[3].plot(t, traj.x[:, 13], "--", label=r"$J_p(t)=\int\tau^\top\tau\,dt$")
    ax[3].set_ylabel(r"power [N$^2$m$^2$]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=7, ncol=4)
    if title:
        ax[0].set_title(title)
    return _finish(fig, path)


def plot_comparison(trajs: dict, title: str = "", path=None):
    """Several runs overlaid: |eps~|, |e_w|, |tau| and the running J_p (cf. Figure 3.1)."""
    fig, ax = _figure(4)
    for label, tr in trajs.items():
        ax[0].plot(tr.t, np.linalg.norm(tr.q_err[:, 1:], axis=1), label=label)
        ax[1].plot(tr.t, np.linalg.norm(tr.e_w, axis=1), label=label)
        ax[2].plot(tr.t, np.linalg.norm(tr.tau, axis=1), label=label)
        ax[3].plot(tr.t, tr.x[:, 13], label=label)
    ax[0].set_ylabel(r"$\|\tilde\epsilon\|$ [-]")
    ax[1].set_ylabel(r"$\|e_\omega\|$ [rad/s]")
    ax[2].set_ylabel(r"$\|\tau\|$ [N m]")
    ax[3].set_ylabel(r"$J_p(t)$ [N$^2$m$^2$s]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    if title:
        ax[0].set_title(title)
    return _finish(fig, path)


def plot_lyapunov(t, V, Vdot=None, title: str = "", path=None):
    """The proof's Lyapunov function along a run, with its closed-form derivative."""
    fig, ax = _figure(2 if Vdot is not None else 1)
    ax[0].semilogy(t, np.maximum(V, 1e-300), label="V(t)")
    ax[0].set_ylabel("V")
    if Vdot is not None:
        ax[1].plot(t, Vdot, label=r"$\dot V$ (closed form)")
        ax[1].set_ylabel(r"$\dot V$")
    ax[-1].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    if title:
        ax[0].set_title(title)
    return _finish(fig, path)
