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

__all__ = ["DEFAULT_MAX_STEPS", "MEMORY_CAP_BYTES", "max_steps", "check_steps", "check_memory", "check_scenario_budget"]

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
                what: str = "the run", field: str | None = None, hint: str | None = None) -> int:
    """Refuse ``runs * t_final / dt`` steps past ``limit``; return the steps of one run.

    The error names ``field`` (default ``<section>.max_steps``) and says what to change
    (``hint``, default: reduce ``<section>.t_final``, raise its dt or raise ``[<section>] max_steps``).
    """
    steps = t_final / dt
    total = steps * max(1, runs)
    if not math.isfinite(total) or total > limit:
        per = f" x {runs} runs" if runs > 1 else ""
        raise ToolboxInputError(
            field or f"{section}.max_steps",
            f"{what} needs t_final / dt = {t_final:.6g} / {dt:.6g} = {steps:.3g} steps{per}, past the limit of "
            f"{limit}; " + (hint or f"reduce {section}.t_final, raise {section}.dt or raise [{section}] max_steps"))
    return int(round(steps))


#: ``[simulation] dt`` where a kind has one and leaves it out
_DEFAULT_DT = 0.01
#: adaptive-only kinds (no dt): one step per this many simulated seconds, an estimate of DOP853 on a
#: low Earth orbit (period about 6000 s) at rtol = 1e-9
_ADAPTIVE_S_PER_STEP = 10.0


def check_scenario_budget(d: dict, kind: str) -> None:
    """The step estimate of a scenario of any kind from its ``[simulation]`` table, before parsing the rest.

    Values that are not positive numbers are left to the kind's own parser, which names them.
    """
    sim = d.get("simulation")
    if not isinstance(sim, dict):
        return
    limit = max_steps(sim)
    T, dt = sim.get("t_final"), sim.get("dt", _DEFAULT_DT)
    if not _positive_number(T) or not _positive_number(dt):
        return
    if kind == "relative-orbit":
        steps = T / _ADAPTIVE_S_PER_STEP
        if not math.isfinite(steps) or steps > limit:
            raise ToolboxInputError("simulation.max_steps", f"an adaptive relative-orbit run of t_final = {T:.6g} s "
                                    f"needs about {steps:.3g} steps (one per {_ADAPTIVE_S_PER_STEP:g} s), past "
                                    f"simulation.max_steps = {limit}; reduce simulation.t_final or raise "
                                    f"[simulation] max_steps")
        return
    check_steps(float(T), float(dt), limit)


def _positive_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def check_memory(n_bytes: float, field: str, hint: str) -> None:
    """Refuse an allocation of ``n_bytes`` past :data:`MEMORY_CAP_BYTES`, naming ``field``."""
    if not math.isfinite(n_bytes) or n_bytes > MEMORY_CAP_BYTES:
        raise ToolboxInputError(field, f"would allocate about {n_bytes / 2**30:.3g} GiB, past the "
                                       f"{MEMORY_CAP_BYTES / 2**30:.0f} GiB cap; {hint}")
