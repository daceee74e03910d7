"""Run budgets: every run estimates its steps and memory before it allocates or integrates.

A run of ``t_final / dt`` steps past ``[simulation] max_steps`` (default
:data:`DEFAULT_MAX_STEPS`, ten million) or an allocation past :data:`MEMORY_CAP_BYTES`
(4 GiB) is refused with the estimate and the key to raise, before anything is computed.
Adaptive solvers are estimated at ``[simulation] dt`` as well: their step count is not
known in advance, and the estimate refuses horizons the fixed-step solver could not run
either.

The Python entry points that integrate a given horizon (:func:`toolbox.sim.simulate.simulate`,
:func:`toolbox.batch.simulate_batch`, the hybrid, formation, pointing, reconfiguration and
relative-orbit simulators, the Chapter 5 rollouts) take a ``max_steps`` argument with the same
default and refuse through :func:`check_run`, naming ``max_steps`` (or ``t_final`` for memory).
The limit is per run, in a batch as in a campaign (the runs are not summed: Table 5.1 rolls
100,000 states out over 3,000 steps each); a batch's size is bounded by its memory.
"""

from __future__ import annotations

import math
import numbers

from .errors import ToolboxInputError

__all__ = ["DEFAULT_MAX_STEPS", "MEMORY_CAP_BYTES", "ADAPTIVE_S_PER_STEP", "max_steps", "step_limit", "check_steps",
           "check_memory", "check_run", "check_scenario_budget"]

#: default ``[simulation] max_steps`` and ``max_steps`` argument: steps of one run
DEFAULT_MAX_STEPS = 10_000_000
#: memory a run may allocate for its recorded states [bytes]
MEMORY_CAP_BYTES = 4 * 2**30


def max_steps(sim: dict | None, section: str = "simulation") -> int:
    """The ``max_steps`` key of a ``[simulation]`` table: an integer >= 1 (default 10 million)."""
    v = (sim or {}).get("max_steps", DEFAULT_MAX_STEPS) if isinstance(sim, dict) else DEFAULT_MAX_STEPS
    return step_limit(v, f"{section}.max_steps")


def step_limit(v, field: str = "max_steps") -> int:
    """A step limit (``max_steps`` key or argument): an integer >= 1, else an error naming ``field``."""
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
        raise ToolboxInputError(field, f"must be an integer >= 1, got {v!r}")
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


def check_run(t_final: float, dt: float, max_steps=DEFAULT_MAX_STEPS, *, what: str = "the run",
              step_bytes: float = 0.0, fixed_bytes: float = 0.0, t_name: str = "t_final", dt_name: str = "dt",
              adaptive: bool = False, hint: str | None = None, memory_hint: str | None = None) -> int:
    """The budget of a run started from Python, checked before it allocates or integrates.

    ``t_final`` and ``dt`` are positive numbers (validated by the caller).  ``max_steps`` is an
    integer >= 1 (:func:`step_limit`); ``t_final / dt`` steps past it raise :class:`ToolboxInputError`
    on the field ``max_steps`` with the estimate (:func:`check_steps`); an adaptive run
    (``adaptive``) is estimated at ``dt`` as in a scenario file.  The run's memory,
    ``fixed_bytes + step_bytes * (steps + 1)`` (its recorded samples, noise and work arrays),
    past :data:`MEMORY_CAP_BYTES` raises on the field ``t_name`` (:func:`check_memory`).
    ``t_name``/``dt_name``: the caller's names of the horizon and the step, used in the hints
    (``hint``, ``memory_hint``: the caller's own advice instead).
    Returns the steps of the run, ``round(t_final / dt)``.
    """
    n_max = step_limit(max_steps, "max_steps")
    if hint is None and adaptive:
        hint = (f"reduce {t_name} or raise max_steps (an adaptive run's steps are not known in advance; it is "
                f"estimated at {dt_name} = {dt:.6g})")
    elif hint is None:
        hint = f"reduce {t_name}, raise {dt_name} or raise max_steps"
    steps = check_steps(t_final, dt, n_max, what=what, field="max_steps", hint=hint)
    if step_bytes or fixed_bytes:
        check_memory(fixed_bytes + step_bytes * (t_final / dt + 1.0), t_name,
                     memory_hint or f"{what} records {t_final / dt:.3g} steps; reduce {t_name} or raise {dt_name}")
    return steps


#: ``[simulation] dt`` where a kind has one and leaves it out
_DEFAULT_DT = 0.01
#: adaptive-only kinds (no dt): one step per this many simulated seconds, an estimate of DOP853 on a
#: low Earth orbit (period about 6000 s) at rtol = 1e-9
ADAPTIVE_S_PER_STEP = 10.0


#: what an adaptive relative-orbit run's estimate says it is (scenario files and simulate_relative)
RELATIVE_ORBIT_RUN = f"an adaptive relative-orbit run (estimated at one step per {ADAPTIVE_S_PER_STEP:g} s)"


def check_scenario_budget(d: dict, kind: str) -> None:
    """The step estimate of a scenario of any kind from its ``[simulation]`` table, before parsing the rest.

    Values that are not positive numbers are left to the kind's own parser, which names them.
    """
    sim = d.get("simulation")
    if not isinstance(sim, dict):
        return
    n_max = max_steps(sim)
    T, dt = sim.get("t_final"), sim.get("dt", _DEFAULT_DT)
    if not _positive_number(T) or not _positive_number(dt):
        return
    if kind == "relative-orbit":
        check_steps(float(T), ADAPTIVE_S_PER_STEP, n_max, what=RELATIVE_ORBIT_RUN,
                    hint="reduce simulation.t_final or raise [simulation] max_steps")
        return
    check_steps(float(T), float(dt), n_max)


def _positive_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def check_memory(n_bytes: float, field: str, hint: str) -> None:
    """Refuse an allocation of ``n_bytes`` past :data:`MEMORY_CAP_BYTES`, naming ``field``."""
    if not math.isfinite(n_bytes) or n_bytes > MEMORY_CAP_BYTES:
        raise ToolboxInputError(field, f"would allocate about {n_bytes / 2**30:.3g} GiB, past the "
                                       f"{MEMORY_CAP_BYTES / 2**30:.0f} GiB cap; {hint}")
