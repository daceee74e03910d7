r"""Certified gain tuning (:func:`tune`): from "are these gains feasible?" to "which gains should I fly?".

:mod:`.section` parses the ``[tune]`` section, :mod:`.run` evaluates the gain grid against the
theorem's conditions, the scenario coverage and the budgets, and returns the certified Pareto
front (:class:`TuneResult`); :mod:`toolbox.plots.tune` draws it.
"""

from .run import TuneResult, grid_points, tune
from .section import CONSTRAINTS, OBJECTIVES, TuneSpec, pareto_mask, tune_section

__all__ = ["tune", "TuneResult", "TuneSpec", "tune_section", "grid_points", "pareto_mask", "OBJECTIVES",
           "CONSTRAINTS"]
