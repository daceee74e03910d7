r"""The ``[tune]`` section of a scenario file: which gains to vary, what to minimise, what to respect.

.. code-block:: toml

    [tune]
    vary = { kp = [0.1, 10.0], kd = [0.1, 10.0] }   # ranges, log-spaced; other gains from [controller]
    grid = 40                                       # points per varied gain
    objectives = ["J_p", "settling_time"]           # minimised; the answer is their Pareto front
    peak_torque = 0.5                               # constraints, optional: peak_torque,
    settling_time = 60.0                            #   peak_torque_axis, settling_time, J_p, J_q
    certify = "closed-form"                         # or "tight": also the CasADi/cvxpy certificates
    runs = 256                                      # optional: runs of [campaign] per gain point

The varied keys are gains of the ``[controller]`` law (:data:`toolbox.control.schema.LAWS`); the
ranges are ``[low, high]`` with ``0 < low < high``.  Unknown keys, objectives and constraints are
errors that name the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from ..errors import ToolboxInputError
from ..validate import finite_float

__all__ = ["TuneSpec", "tune_section", "tune_spec_of", "OBJECTIVES", "CONSTRAINTS", "TUNE_KEYS"]

#: what a gain point is scored on: means of the functionals (2.124), maxima of the metrics
OBJECTIVES = ("J_p", "J_q", "J_w", "peak_torque", "peak_torque_axis", "settling_time")
#: upper limits a gain point must respect
CONSTRAINTS = ("peak_torque", "peak_torque_axis", "settling_time", "J_p", "J_q")
_OWN_KEYS = frozenset({"vary", "grid", "objectives", "certify", "runs"})
TUNE_KEYS = frozenset({*_OWN_KEYS, *CONSTRAINTS})
CERTIFY = ("closed-form", "tight")
#: largest number of gain points of one tune (grid ** len(vary))
MAX_POINTS = 250_000


@dataclass(frozen=True)
class TuneSpec:
    """A validated ``[tune]`` section."""

    vary: dict
    grid: int = 40
    objectives: tuple = ("J_p", "settling_time")
    constraints: dict = field(default_factory=dict)
    certify: str = "closed-form"
    runs: Optional[int] = None
    lower: frozenset = frozenset()  # constraints that are lower limits (the others are upper limits)

    def meets(self, name: str, value) -> "np.ndarray":
        """Where ``value`` (array; nan: not evaluated) satisfies the constraint ``name``."""
        import numpy as np

        v = np.asarray(value, dtype=float)
        lim = self.constraints[name]
        return np.nan_to_num(v, nan=-math.inf) >= lim if name in self.lower else np.nan_to_num(v, nan=math.inf) <= lim

    def constraint_text(self) -> str:
        return ", ".join(f"{k} {'>=' if k in self.lower else '<='} {v:g}" for k, v in self.constraints.items())

    @property
    def n_points(self) -> int:
        return self.grid ** len(self.vary)


def _int(v, where, lo):
    if isinstance(v, bool) or not isinstance(v, int):
        raise ToolboxInputError(where, f"must be an integer, got {v!r}")
    if v < lo:
        raise ToolboxInputError(where, f"must be >= {lo}, got {v}")
    return v


def tune_section(d: dict, gain_keys, *, objectives=OBJECTIVES, constraints=CONSTRAINTS,
                 default_objectives=("J_p", "settling_time"), lower=(), runs_allowed: bool = True) -> TuneSpec:
    """The ``[tune]`` table of a scenario dict, validated against the law's ``gain_keys``.

    ``objectives`` and ``constraints`` are the metric names the scenario's kind reports
    (default: the attitude metrics); the constraints are upper limits except those in ``lower``
    (lower limits, e.g. the reconfiguration's ``min_distance``).  ``runs_allowed = False``: the
    kind has no ``[campaign]`` draws, so ``runs`` is an error.
    """
    t = d.get("tune")
    example = next(iter(sorted(gain_keys)), "kp")
    if t is None:
        raise ToolboxInputError("tune", f"tune needs a [tune] section, e.g. vary = {{ {_toml_key(example)} = [0.1, 10.0] }}")
    if not isinstance(t, dict):
        raise ToolboxInputError("tune", f"must be a table, got {type(t).__name__}")
    keys = _OWN_KEYS | set(constraints) if runs_allowed else (_OWN_KEYS - {"runs"}) | set(constraints)
    for k in t:
        if k not in keys:
            hint = "; runs applies to [campaign] draws, which this kind has not" if k == "runs" else ""
            raise ToolboxInputError(f"tune.{k}", f"unknown key; expected one of {sorted(keys)}{hint}")
    vary_d = t.get("vary")
    if not isinstance(vary_d, dict) or not vary_d:
        raise ToolboxInputError("tune.vary", f"must be a table of gain ranges, e.g. {{ {_toml_key(example)} = [0.1, 10.0] }}")
    vary = {}
    for k, r in vary_d.items():
        where = f"tune.vary.{k}"
        if k not in gain_keys:
            raise ToolboxInputError(where, f"not a gain of this law; expected one of {sorted(gain_keys)}")
        if not isinstance(r, (list, tuple)) or len(r) != 2:
            raise ToolboxInputError(where, f"must be a range [low, high], got {r!r}")
        lo, hi = finite_float(r[0], f"{where}[0]"), finite_float(r[1], f"{where}[1]")
        if not 0.0 < lo < hi:
            raise ToolboxInputError(where, f"needs 0 < low < high, got [{lo}, {hi}]")
        vary[k] = (lo, hi)
    grid = _int(t.get("grid", 40), "tune.grid", 2)
    if grid ** len(vary) > MAX_POINTS:
        raise ToolboxInputError("tune.grid", f"{grid}^{len(vary)} = {grid ** len(vary)} gain points is more than "
                                             f"{MAX_POINTS}; lower grid or vary fewer gains")
    obj = t.get("objectives", list(default_objectives))
    if isinstance(obj, str) or not isinstance(obj, (list, tuple)) or not obj:
        raise ToolboxInputError("tune.objectives", f"must be a non-empty list of {list(objectives)}")
    for i, o in enumerate(obj):
        if not isinstance(o, str) or o not in objectives:
            raise ToolboxInputError(f"tune.objectives[{i}]", f"unknown objective {o!r}; expected one of {list(objectives)}")
    if len(set(obj)) != len(obj):
        raise ToolboxInputError("tune.objectives", "lists an objective twice")
    cons = {}
    for k in constraints:
        if k in t:
            v = finite_float(t[k], f"tune.{k}")
            if not v > 0:
                raise ToolboxInputError(f"tune.{k}", f"a limit must be > 0, got {v}")
            cons[k] = v
    cert = t.get("certify", "closed-form")
    if cert not in CERTIFY:
        raise ToolboxInputError("tune.certify", f"must be one of {list(CERTIFY)}, got {cert!r}")
    runs = t.get("runs")
    if runs is not None:
        runs = _int(runs, "tune.runs", 1)
    return TuneSpec(vary, grid, tuple(obj), cons, cert, runs, frozenset(k for k in lower if k in cons))


def tune_spec_of(scenario: dict) -> TuneSpec:
    """The validated ``[tune]`` section of a scenario of any kind: against the ``[controller]``
    law's gains (attitude, :data:`toolbox.control.schema.LAWS`) or the kind's ``"section.key"``
    gains and metrics (:func:`toolbox.tune.kinds.kind_tuning`).  Every command validates it
    (:func:`toolbox.scenario.validate_other_sections`)."""
    if scenario.get("kind", "attitude") == "attitude":
        from ..control.schema import law_schema

        ctrl = scenario.get("controller")
        if not isinstance(ctrl, dict):
            raise ToolboxInputError("controller", "missing [controller] table")
        return tune_section(scenario, law_schema(ctrl.get("law", "pd+")).gain_keys)
    from .kinds import kind_tuning

    kt = kind_tuning(scenario)
    return tune_section(scenario, kt.gain_keys, objectives=tuple(kt.metrics), constraints=tuple(kt.metrics),
                        default_objectives=kt.default_objectives, lower=kt.lower, runs_allowed=False)


def _toml_key(k: str) -> str:
    return f'"{k}"' if "." in k else k


def pareto_mask(F) -> list:
    """Indices of the non-dominated rows of F (n, k), all objectives minimised (inf is worst)."""
    import numpy as np

    F = np.asarray(F, dtype=float)
    n = len(F)
    keep = []
    for i in range(n):
        fi = F[i]
        if not np.all(np.isfinite(fi)) and np.any(np.isnan(fi)):
            continue
        dominated = np.any(np.all(F <= fi, axis=1) & np.any(F < fi, axis=1))
        if not dominated:
            keep.append(i)
    # identical rows: keep the first only
    out, seen = [], set()
    for i in keep:
        key = tuple(F[i])
        if key not in seen:
            seen.add(key)
            out.append(i)
    return out


def is_finite_limit(v) -> bool:
    return v is not None and math.isfinite(v)
