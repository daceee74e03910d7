"""Run budgets: every run estimates its steps and memory before it allocates or integrates.

A run of ``t_final / dt`` steps (times the number of runs of a batch) past
``[simulation] max_steps`` (default :data:`DEFAULT_MAX_STEPS`, ten million) or an
allocation past :data:`MEMORY_CAP_BYTES` (4 GiB) is refused with the estimate and
the key to raise, before anything is computed.  Adaptive solvers are estimated
at ``[simulation] dt`` as well: their step count is not known in advance, and
the estimate refuses horizons the fixed-step solver could not run either.
"""

from __future__ import annotations

import math

from .errors import ToolboxInputError

__all__ = ["DEFAULT_MAX_STEPS", "MEMORY_CAP_BYTES", "max_steps", "check_steps", "check_memory"]

#: default ``[simulation] max_steps``: steps of one run (or all runs of a batch, summed)
DEFAULT_MAX_STEPS = 10_000_000
#: memory a run may allocate for its recorded states [bytes]
MEMORY_CAP_BYTES = 4 * 2**30


def max_steps(sim: dict | None, section: str = "simulation") -> int:
    """The ``max_steps`` key of a ``[simulation]`` table: an integer >= 1 (default 10 million)."""
    v = (sim or {}).get("max_steps", DEFAULT_MAX_STEPS) if isinstance(sim, dict) else DEFAULT_MAX_STEPS
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ToolboxInputError(f"{section}.max_steps", f"must be an integer >= 1, got {v!r}")
    return int(v)


def check_steps(t_final: float, dt: float, limit: int, *, runs: int = 1, section: str = "simulation",
                what: str = "the run") -> int:
    """Refuse ``runs * t_final / dt`` steps past ``limit``; return the steps of one run."""
    steps = t_final / dt
    total = steps * max(1, runs)
    if not math.isfinite(total) or total > limit:
        per = f" x {runs} runs" if runs > 1 else ""
        raise ToolboxInputError(
            f"{section}.max_steps",
            f"{what} needs t_final / dt = {t_final:.6g} / {dt:.6g} = {steps:.3g} steps{per}, past "
            f"{section}.max_steps = {limit}; reduce {section}.t_final, raise {section}.dt or raise "
            f"[{section}] max_steps")
    return int(round(steps))


def check_memory(n_bytes: float, field: str, hint: str) -> None:
    """Refuse an allocation of ``n_bytes`` past :data:`MEMORY_CAP_BYTES`, naming ``field``."""
    if not math.isfinite(n_bytes) or n_bytes > MEMORY_CAP_BYTES:
        raise ToolboxInputError(field, f"would allocate about {n_bytes / 2**30:.3g} GiB, past the "
                                       f"{MEMORY_CAP_BYTES / 2**30:.0f} GiB cap; {hint}")
