"""Shared figure helpers: panels, legends outside the data, hybrid arcs drawn HyEQ style.

A hybrid solution is sampled on hybrid time (t, j): a jump appears as two samples at the
same t, the pre-jump value at j and the post-jump value at j + 1.  :func:`hybrid_plot`
draws every flow interval as its own line (so no line crosses a jump), joins the pre- and
post-jump values with a dotted segment, marks the pre-jump value with an open circle and the
post-jump value with a filled one, as the HyEQ toolbox's ``plotHybridArc`` does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import atomic_write

#: Resolution of the written PNGs [dots per inch].
DPI = 100

__all__ = ["DPI", "figure", "finish", "finish_panels", "legend", "flow_intervals", "jump_indices", "hybrid_plot", "mark_jumps"]


def figure(nrows: int, ncols: int = 1, height: float = 2.2, width: float = 9.0, sharex: bool = True):
    """A figure with ``nrows`` x ``ncols`` panels.

    Parameters
    ----------
    nrows, ncols : int
        Panel grid.
    height : float
        Height of one panel row [in].
    width : float
        Figure width [in]; the right quarter holds the legends.
    sharex : bool
        Share the time axis between panels.

    Returns
    -------
    tuple
        ``(Figure, axes)``: a 1-D array of axes for one column, else the 2-D array.
    """
    import matplotlib.pyplot as plt  # headless: matplotlib falls back to Agg by itself

    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height * nrows), sharex=sharex, squeeze=False)
    return fig, axes[:, 0] if ncols == 1 else axes


def legend(ax, **kw) -> None:
    """Place the legend of ``ax`` outside the plotting area, to the right, so it covers no data."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    opts = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 7, "borderaxespad": 0.0,
            "framealpha": 0.9}
    opts.update(kw)
    ax.legend(**opts)


def finish(fig, path=None):
    """Lay out ``fig`` (keeping the outside legends) and write it as PNG when ``path`` is given.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path, optional
        Output file; its parent directory is created.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    # fixed margins in inches (a layout engine would draw the figure once more): the left one
    # holds the tick and axis labels, the right quarter the legends
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=0.9 / w, right=1.0 - 2.3 / w, bottom=0.55 / h, top=1.0 - 0.35 / h, hspace=0.18)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=DPI, bbox_inches="tight", format=Path(path).suffix[1:] or "png"))
    return fig


def finish_panels(fig, axes, title: str = "", path=None):
    """Legends outside every panel, the title on the first, then :func:`finish`.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    axes : sequence of matplotlib.axes.Axes
        The panels, top first.
    title : str
        Figure title (none when empty).
    path : str or Path, optional
        PNG to write.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    for a in axes:
        legend(a)
    if title:
        axes[0].set_title(title, fontsize=9)
    return finish(fig, path)


def flow_intervals(t, j=None) -> list:
    """Index slices of the flow intervals of a hybrid sample.

    Parameters
    ----------
    t : array_like
        Sample times.
    j : array_like, optional
        Jump counter per sample; without it a jump is a repeated time.

    Returns
    -------
    list of slice
        One slice per flow interval, in order; a purely continuous run gives one slice.
    """
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return []
    if j is not None:
        j = np.asarray(j)
        cuts = np.nonzero(j[1:] != j[:-1])[0] + 1
    else:
        cuts = np.nonzero(t[1:] <= t[:-1])[0] + 1
    edges = [0, *cuts.tolist(), len(t)]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def jump_indices(t, j=None) -> np.ndarray:
    """Indices k of the post-jump samples (sample k - 1 is the pre-jump value)."""
    return np.array([s.start for s in flow_intervals(t, j)[1:]], dtype=int)


def hybrid_plot(ax, t, y, j=None, label=None, color=None, **kw):
    """Plot ``y(t)`` on hybrid time: flows as lines, jumps dotted with open/filled end markers.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    t : array_like
        Sample times.
    y : array_like
        Values per sample.
    j : array_like, optional
        Jump counter per sample (see :func:`flow_intervals`).
    label : str, optional
        Legend label (given once, to the first flow interval).
    color : optional
        Line colour; by default the axes' next colour.
    **kw
        Passed to ``ax.plot`` for the flows.

    Returns
    -------
    list
        The Line2D objects of the flow intervals.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    lines = []
    for n, sl in enumerate(flow_intervals(t, j)):
        (ln,) = ax.plot(t[sl], y[sl], color=color, label=label if n == 0 else None, **kw)
        color = ln.get_color()
        lines.append(ln)
    for k in jump_indices(t, j):
        ax.plot([t[k - 1], t[k]], [y[k - 1], y[k]], ls=":", lw=0.9, color=color)
        ax.plot([t[k - 1]], [y[k - 1]], marker="o", ms=4, mfc="none", mec=color, ls="none")
        ax.plot([t[k]], [y[k]], marker="o", ms=4, color=color, ls="none")
    return lines


def mark_jumps(axes, times, label="jump") -> None:
    """Thin vertical lines at the jump ``times`` on every panel of ``axes`` (labelled once)."""
    times = np.unique(np.asarray(times, dtype=float))
    for n, ax in enumerate(axes):
        for m, tj in enumerate(times):
            ax.axvline(tj, color="0.5", lw=0.6, ls="--", label=label if (n == 0 and m == 0) else None)
