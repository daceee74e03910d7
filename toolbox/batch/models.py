r"""Extension point: batched model families beyond the Chapter 3 attitude laws.

The attitude kernels (:mod:`toolbox.batch._kernels`) cover the continuous
Chapter 3 laws through ``_law_torque_s``.  Other families plug in here with a
builder that follows the same contract, so the campaign runner, seeding and
results need no change:

``register_model(name, builder)`` where ``builder(spec) -> model`` and
``model.run(initial_states: dict, signs) -> dict of per-run arrays`` (at least
``J_p``, ``J_q``, ``J_w`` or that family's functionals, e.g. ``J_pos``,
``J_vel``, ``J_pow`` of (2.125)), deterministic per run.

How the two pending families fit the kernel design:

* **Hybrid laws (Chapter 4)**: add the hysteresis variable h (+-1) as an 11th
  state row per run; flow with ``_law_torque_s`` and ``s = h``; after each
  RK4 step evaluate the jump set (h eta~ <= -delta) with a branch-free select
  (``h = -h`` where in D), which keeps the run loop vectorisable.  Jump times
  are then located at step resolution; runs that need exact jump location go
  through the single-run hybrid solver.  The scalar jump map should live next
  to the hybrid law (single source of truth) and be ``inline="always"``.
* **Translational laws (Chapter 6)**: state rows rho (3), rho_dot (3) and the
  (2.125) functionals; the initial states come from
  :func:`toolbox.batch.distributions.initial_states` with ``rho_sd`` /
  ``rho_dot_sd`` (Table 6.4: sd 50 m and 5 m/s), already part of the seeded
  stream.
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
