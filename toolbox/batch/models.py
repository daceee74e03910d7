r"""Extension point: batched model families beyond the Chapter 3 attitude laws.

The attitude kernels (:mod:`toolbox.batch._kernels`) cover the continuous
Chapter 3 laws through ``_law_torque_s``.  Other families plug in here with a
builder that follows the same contract, so the campaign runner, seeding and
results need no change:

``register_model(name, builder)`` where ``builder(spec) -> model`` and
``model.run(initial_states: dict, signs) -> dict of per-run arrays`` (at least
``J_p``, ``J_q``, ``J_w`` or that family's functionals, e.g. ``J_pos``,
``J_vel``, ``J_pow`` of (2.125)), deterministic per run.

Implemented families (no registration needed):

* **Hybrid laws (Chapter 4)** ``hybrid-pd+`` and ``hybrid-sliding``: in the attitude
  kernels themselves (:class:`toolbox.batch.HybridLoop`, ``[controller] law =
  "hybrid-sliding"``): per-run h, jump set evaluated at every step start with a
  branch-free select, jump counts returned.
* **Translational laws (Chapter 6)** (6.19), (6.23), (6.31):
  :func:`toolbox.batch.run_translational_campaign` with a ``[translational]`` section and
  ``[campaign] rho_sd`` / ``rho_dot_sd``.
"""

from __future__ import annotations

from typing import Callable

from ..errors import ToolboxInputError

#: name -> builder(spec) -> model with .run(initial_states, signs) -> dict
BATCH_MODELS: dict[str, Callable] = {}


def register_model(name: str, builder: Callable) -> None:
    """Register a batched model family under its scenario-file name."""
    if not isinstance(name, str) or not name:
        raise ToolboxInputError("name", "must be a non-empty string")
    if not callable(builder):
        raise ToolboxInputError("builder", "must be callable(spec) -> model")
    BATCH_MODELS[name] = builder
