"""Figures in the style of the thesis: one concern per panel, units on every axis.

* :mod:`toolbox.plots.attitude`: one attitude loop, Chapter 3 laws and the Chapter 4 hybrid and
  output-feedback laws (lines break at jumps, jumps marked).
* :mod:`toolbox.plots.kinds`: the other scenario kinds (relative orbit, synchronization,
  formation, pointing, reconfiguration).
* :mod:`toolbox.plots.campaign`: a Monte Carlo campaign: histograms of the per-run metrics,
  percentile bands of the attitude error angle.
* :mod:`toolbox.plots.style`: panels, legends outside the data, hybrid arcs.

Every function returns a :class:`matplotlib.figure.Figure`; pass ``path`` to also write a PNG.
Nothing here is imported by the numerical kernels.
"""

from .campaign import plot_campaign_bands, plot_campaign_histograms, write_campaign_figures
from .attitude import plot_comparison, plot_hybrid_states, plot_lyapunov, plot_response
from .kinds import (plot_formation_rotation, plot_formation_translation, plot_pointing, plot_reconfiguration,
                    plot_relative_orbit, plot_synchronization)

__all__ = ["plot_response", "plot_comparison", "plot_lyapunov", "plot_hybrid_states", "plot_relative_orbit",
           "plot_synchronization", "plot_formation_rotation", "plot_formation_translation", "plot_pointing",
           "plot_reconfiguration", "plot_campaign_histograms", "plot_campaign_bands", "write_campaign_figures"]
