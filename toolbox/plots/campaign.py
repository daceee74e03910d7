r"""Figures of a Monte Carlo campaign (:class:`toolbox.batch.CampaignResult`).

* :func:`plot_campaign_histograms` -- one panel per per-run metric: the functionals J_p and J_q
  of (2.124), and, when the campaign's summary carries them, ``peak_torque`` (max_t max_i
  |tau_i|), ``peak_torque_axis`` (the axis of that peak) and ``settling_time``; one histogram per
  variant.
* :func:`plot_campaign_bands` -- the 5-50-95 percentile band of the attitude error angle
  :math:`\theta = 2\arccos|\tilde\eta|` (the rotation from q_d to q, (3.2)) over time, across the
  recorded runs (``[campaign] record``).
* :func:`write_campaign_figures` -- both, written atomically (temporary file, then rename).

A metric is drawn when its key is in ``result.summary()["variants"][name]``; its per-run values
are ``result.variants[name][key]``.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .style import DPI, figure, finish, legend

__all__ = ["HISTOGRAM_METRICS", "plot_campaign_histograms", "plot_campaign_bands", "write_campaign_figures",
           "error_angle_deg", "write_png"]

#: metric key -> axis label with its unit; J_p and J_q always, the others when the campaign has them
HISTOGRAM_METRICS = {
    "J_p": r"$J_p = \int \tau^T\tau\,dt$ [N$^2$ m$^2$ s]",
    "J_q": r"$J_q = \int \tilde\epsilon^T\tilde\epsilon\,dt$ [s]",
    "peak_torque": r"peak torque $\max_t \max_i |\tau_i|$ [N m]",
    "peak_torque_axis": "axis of the peak torque [-]",
    "settling_time": "settling time [s]",
}
_ALWAYS = ("J_p", "J_q")


def _metrics(result) -> list:
    summary = result.summary()["variants"]
    first = next(iter(summary.values()))
    return [k for k in HISTOGRAM_METRICS if k in _ALWAYS or k in first]


def plot_campaign_histograms(result, title: str = "", path=None):
    """Histograms of the per-run metrics of every variant, one panel per metric.

    Parameters
    ----------
    result : toolbox.batch.CampaignResult
    title : str
        Figure title.
    path : str or Path, optional
        PNG to write (atomically, :func:`write_png`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    keys = _metrics(result)
    fig, axes = figure(len(keys), height=2.0, sharex=False)
    for ax, key in zip(axes, keys):
        for name, arrays in result.variants.items():
            x = np.asarray(arrays[key], dtype=float)
            x = x[np.isfinite(x)]
            if key == "peak_torque_axis":
                counts = np.bincount(x.astype(int), minlength=3)
                ax.bar(np.arange(len(counts)), counts, alpha=0.5, label=f"{name} ({len(x)} runs)")
                ax.set_xticks(range(len(counts)), [f"{i}" for i in range(len(counts))])
            else:
                ax.hist(x, bins=min(40, max(5, int(np.sqrt(len(x))))), alpha=0.5, label=f"{name} ({len(x)} runs)")
        ax.set_xlabel(HISTOGRAM_METRICS[key], fontsize=8)
        ax.set_ylabel("runs [-]")
        legend(ax)
    if title:
        axes[0].set_title(title, fontsize=9)
    return _finish(fig, path, hspace=0.75)  # room for each panel's own x label


def error_angle_deg(x: np.ndarray) -> np.ndarray:
    r"""Attitude error angle :math:`2\arccos|\tilde\eta|` [deg] of samples ``x`` (columns 0:4 q, 7:11 q_d).

    Parameters
    ----------
    x : ndarray (n, >= 11)
        State samples in the layout of :mod:`toolbox.sim.engine`.

    Returns
    -------
    ndarray (n,)
        In [0, 180] deg; :math:`\tilde\eta = q_d^T q`, the scalar part of (3.2).
    """
    eta = np.einsum("ij,ij->i", x[:, 7:11], x[:, 0:4])
    return np.degrees(2.0 * np.arccos(np.clip(np.abs(eta), 0.0, 1.0)))


def plot_campaign_bands(result, title: str = "", path=None):
    """The 5-50-95 percentile band of the attitude error angle over the recorded runs.

    Parameters
    ----------
    result : toolbox.batch.CampaignResult
        With ``trajectories`` (``[campaign] record``); with none the panel says so.
    title : str
    path : str or Path, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = figure(1, height=3.0)
    ax = axes[0]
    trajs = list(result.trajectories.values())
    if trajs:
        n = min(len(tr["t"]) for tr in trajs)
        t = np.asarray(trajs[0]["t"][:n], dtype=float)
        theta = np.stack([error_angle_deg(np.asarray(tr["x"][:n])) for tr in trajs])
        p5, p50, p95 = np.percentile(theta, [5, 50, 95], axis=0)
        ax.fill_between(t, p5, p95, alpha=0.3, label=f"5-95 % of {len(trajs)} recorded runs")
        ax.plot(t, p50, lw=1.2, label="median")
    else:
        ax.text(0.5, 0.5, "no recorded runs ([campaign] record)", transform=ax.transAxes, ha="center")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"error angle $2\arccos|\tilde\eta|$ [deg]")
    legend(ax)
    if title:
        ax.set_title(title, fontsize=9)
    return _finish(fig, path)


def write_png(fig, path) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically: a temporary file in the same directory, then rename.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fig.savefig(fh, format="png", dpi=DPI, bbox_inches="tight")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path



def _finish(fig, path, hspace=None):
    finish(fig)
    if hspace is not None:
        fig.subplots_adjust(hspace=hspace)
    if path is not None:
        write_png(fig, path)
    return fig


def write_campaign_figures(result, out_dir) -> list:
    """Write ``campaign_histograms.png`` and ``campaign_error_bands.png`` into ``out_dir``.

    Parameters
    ----------
    result : toolbox.batch.CampaignResult
    out_dir : str or Path

    Returns
    -------
    list of pathlib.Path
    """
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    for name, fn in (("campaign_histograms.png", plot_campaign_histograms),
                     ("campaign_error_bands.png", plot_campaign_bands)):
        fig = fn(result, title=f"{result.runs} runs, seed {result.spec.seed}", path=out / name)
        plt.close(fig)
        paths.append(out / name)
    return paths
