"""Figures of a gain tuning (:func:`toolbox.tune.tune`): the feasibility map and the Pareto front.

* :func:`plot_feasibility_map` - the gain plane of the first two varied gains (log axes): where the
  closed-form conditions hold, where they also cover the scenario, the constraint contours at
  their limits, the certified Pareto points (tight-certified ones ringed) and the best point.
* :func:`plot_pareto_front` - the first two objectives of every candidate point, the front on top.
"""

from __future__ import annotations

import numpy as np

from .style import finish

__all__ = ["plot_feasibility_map", "plot_pareto_front"]

_UNITS = {"J_p": "J_p [N^2 m^2 s]", "J_q": "J_q [s]", "J_w": "J_w [rad^2/s]", "peak_torque": "peak |tau| [N m]",
          "peak_torque_axis": "peak |tau_i| [N m]", "settling_time": "settling time [s]", "J_pos": "J_pos [m^2 s]",
          "J_vel": "J_vel [m^2/s]", "J_pow": "J_pow [N^2 s]", "peak_force": "peak |f| [N]",
          "peak_force_axis": "peak |f_i| [N]", "min_distance": "min distance [m]"}


def _plane(result):
    """Grid indices of the first two varied gains (others at the best point, or their first value)."""
    names = result.names
    if len(names) == 1:
        return None
    a, b = names[0], names[1]
    pts = result.points
    sel = np.ones(len(pts), bool)
    ref = result.best["gains"] if result.best else {k: result.axes[k][0] for k in names}
    for k in names[2:]:
        j = names.index(k)
        v = result.axes[k][np.argmin(np.abs(np.log(result.axes[k] / ref[k])))]
        sel &= pts[:, j] == v
    return a, b, sel


def plot_feasibility_map(result, path=None):
    """The feasibility map in the plane of the first two varied gains (see the module docstring)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    plane = _plane(result)
    if plane is None:  # one varied gain: a strip
        k = result.names[0]
        x = result.points[:, 0]
        for mask, color, label in ((result.feasible, "#c6dbef", "conditions hold"),
                                   (result.feasible & result.covered, "#6baed6", "... and cover the scenario"),
                                   (result.candidates, "#2171b5", "... and meet the constraints")):
            ax.scatter(x[mask], np.zeros(mask.sum()), s=60, color=color, label=label, marker="s")
        ax.set_yticks([])
        ax.set_xscale("log")
        ax.set_xlabel(k)
    else:
        a, b, sel = plane
        ia, ib = result.names.index(a), result.names.index(b)
        xa, xb = result.axes[a], result.axes[b]
        shape = (len(xa), len(xb))
        P = result.points[sel]
        order = np.lexsort((P[:, ib], P[:, ia]))

        def grid_of(v):
            return np.asarray(v)[sel][order].reshape(shape).T

        level = (grid_of(result.feasible).astype(int) + grid_of(result.feasible & result.covered).astype(int)
                 + grid_of(result.candidates).astype(int))
        from matplotlib.colors import ListedColormap

        cmap = ListedColormap(["#f0f0f0", "#c6dbef", "#6baed6", "#2171b5"])
        ax.pcolormesh(xa, xb, level, cmap=cmap, vmin=-0.5, vmax=3.5, shading="nearest")
        for col, lab in zip(cmap.colors, ("conditions fail", "conditions hold", "... and cover the scenario",
                                          "... and meet the constraints")):
            ax.fill_between([], [], color=col, label=lab)
        for k, lim in result.spec.constraints.items():
            Z = grid_of(result.metrics[k])
            if np.all(np.isnan(Z)):
                continue
            fin = Z[np.isfinite(Z)]
            if not len(fin):
                continue
            # never settling (inf) or not evaluated (nan): beyond every limit (below a lower limit)
            beyond = min(float(fin.min()), lim) * 0.1 if k in result.spec.lower else max(float(fin.max()), lim) * 10.0
            Z = np.where(np.isfinite(Z), Z, beyond)
            cs = ax.contour(xa, xb, Z, levels=[lim], colors="#d94801", linewidths=1.5)
            ax.clabel(cs, fmt={lim: f"{k} = {lim:g}"}, fontsize=8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        for row in result.pareto:
            g = row["gains"]
            tight = row.get("tight", False)
            ax.plot(g[a], g[b], "o", color="k", ms=5, label=None)
            if tight:
                ax.plot(g[a], g[b], "o", mfc="none", mec="#d94801", ms=10)
        if result.pareto:
            ax.plot([], [], "o", color="k", ms=5, label="Pareto points")
            if any(r.get("tight") for r in result.pareto):
                ax.plot([], [], "o", mfc="none", mec="#d94801", ms=10, label="tight-certified")
            bg = result.best["gains"]
            ax.plot(bg[a], bg[b], "*", color="#ffd400", mec="k", ms=16, label="best")
    who = f"law {result.law}" if getattr(result, "kind", "attitude") == "attitude" else result.law
    ax.set_title(f"Theorem {result.theorem}, {who}: certified region"
                 + ("" if result.pareto else " (no certified point)"))
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return finish(fig, path)


def plot_pareto_front(result, path=None):
    """First two objectives of the candidates (grey) and the Pareto front (black), best starred."""
    import matplotlib.pyplot as plt

    objs = list(result.spec.objectives)
    o1 = objs[0]
    o2 = objs[1] if len(objs) > 1 else next(m for m in result.metrics if m != o1)
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    c = result.candidates
    ax.plot(result.metrics[o1][c], result.metrics[o2][c], ".", color="0.7", label="candidates")
    if result.pareto:
        f1 = [r[o1] for r in result.pareto]
        f2 = [r[o2] for r in result.pareto]
        ax.plot(f1, f2, "o-", color="k", ms=5, label="Pareto front")
        ax.plot(f1[0], f2[0], "*", color="#ffd400", mec="k", ms=16, label="best")
    ax.set_xlabel(_UNITS.get(o1, o1))
    ax.set_ylabel(_UNITS.get(o2, o2))
    ax.set_title(f"Theorem {result.theorem}: Pareto front of the certified gains")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return finish(fig, path)
