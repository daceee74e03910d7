r"""Results of a gain-condition check: :class:`Condition`, :class:`Certificate`, :class:`Verdict`.

A :class:`Condition` is one inequality of a proof, ``value <= bound`` (kind
``"upper"``) or ``value >= bound`` (kind ``"lower"``), with the thesis equation
it comes from.  ``margin`` is signed and relative: positive when the inequality
holds, ``(bound - value)/|bound|`` for an upper bound and ``(value - bound)/|bound|``
for a lower bound.  Conditions that bound the proof parameter lambda carry
``lambda_max`` (closed form) and, after :func:`toolbox.conditions.certify`,
``lambda_max_tight``.

A :class:`Certificate` is the result of one numerical certificate (CONVENTIONS
item 9): ``feasible, matrix, margin, solver, status, tolerances``.  It counts
(``certified``) only when the solver status is ``"optimal"`` *and* an independent
NumPy eigenvalue recheck agrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

__all__ = ["Condition", "Certificate", "Verdict", "STATUSES"]

#: Certificate statuses, all distinct: only "optimal" (plus the recheck) certifies.
STATUSES = ("optimal", "optimal_inaccurate", "infeasible", "solver_error", "recheck_failed")


def _f(x):
    if x is None:
        return None
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


@dataclass(frozen=True)
class Condition:
    """One inequality of a proof: ``value <= bound`` (``kind="upper"``) or ``value >= bound``."""

    name: str
    equation: str
    value: float
    bound: float
    kind: str = "upper"
    strict: bool = True
    required: bool = True
    lambda_max: Optional[float] = None
    lambda_max_tight: Optional[float] = None
    note: str = ""

    @property
    def holds(self) -> bool:
        v, b = float(self.value), float(self.bound)
        if math.isnan(v) or math.isnan(b):
            return False
        if self.kind == "upper":
            return v < b if self.strict else v <= b
        return v > b if self.strict else v >= b

    @property
    def margin(self) -> float:
        v, b = float(self.value), float(self.bound)
        scale = abs(b) if b != 0 and math.isfinite(b) else 1.0
        d = (b - v) if self.kind == "upper" else (v - b)
        return d / scale

    def to_dict(self) -> dict:
        d = {
            "name": self.name,
            "equation": self.equation,
            "value": _f(self.value),
            "bound": _f(self.bound),
            "relation": "<" if self.kind == "upper" else ">",
            # an informational row is never a failure: its truth value is reported as "satisfied"
            "holds": self.holds if self.required else None,
            "satisfied": self.holds,
            "margin": _f(self.margin),
            "required": self.required,
        }
        if self.lambda_max is not None:
            d["lambda_max"] = _f(self.lambda_max)
            if self.lambda_max_tight is not None:
                d["lambda_max_tight"] = _f(self.lambda_max_tight)
        if self.note:
            d["note"] = self.note
        return d


@dataclass(frozen=True)
class Certificate:
    """A numerical certificate (CONVENTIONS item 9).

    ``feasible``: the certified inequality holds (meaningful only when ``certified``).
    ``matrix``: the worst-case matrix found (at the arg-min / arg-max state).
    ``margin``: the certified quantity (a smallest eigenvalue, a largest lambda, ...).
    ``status``: one of :data:`STATUSES`; ``certified`` needs "optimal" and ``recheck_ok``.
    """

    name: str
    feasible: bool
    matrix: Optional[np.ndarray]
    margin: float
    solver: str
    solver_version: str
    status: str
    tolerances: dict
    recheck_ok: bool = False
    recheck_value: float = math.nan
    sampled_value: float = math.nan
    argopt: Optional[dict] = None
    info: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        return self.status == "optimal" and bool(self.recheck_ok)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "feasible": bool(self.feasible),
            "certified": self.certified,
            "margin": _f(self.margin),
            "solver": self.solver,
            "solver_version": self.solver_version,
            "status": self.status,
            "tolerances": {k: _f(v) if isinstance(v, (int, float)) else v for k, v in self.tolerances.items()},
            "recheck_ok": bool(self.recheck_ok),
            "recheck_value": _f(self.recheck_value),
            "sampled_value": _f(self.sampled_value),
            "matrix": None if self.matrix is None else np.asarray(self.matrix).round(12).tolist(),
            "info": {k: (_f(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in self.info.items()},
        }


@dataclass(frozen=True)
class Verdict:
    """All conditions of one theorem for one gain set and one set of bounds."""

    theorem: str
    title: str
    conditions: tuple
    delta: Optional[float] = None
    delta_equation: str = ""
    delta_tight: Optional[float] = None
    lam: Optional[float] = None
    certificates: tuple = ()
    conservatism: Optional[dict] = None
    notes: tuple = ()
    gains: Optional[dict] = None
    bounds: Optional[dict] = None
    #: :class:`toolbox.conditions.linearized.LinearCertificate` (certify, Chapter 3 state feedback)
    linearized: Optional[object] = None
    #: (c_m, c_M) of the proof's sandwich c_m |x|^2 <= V <= c_M |x|^2 (Theorem A.10), where formed
    sandwich: Optional[tuple] = None
    #: :class:`toolbox.conditions.coverage.Coverage` of the checked scenario (check_from_scenario)
    coverage: Optional[object] = None
    #: :class:`toolbox.conditions.advice.Advice` items for the failing conditions
    advice: tuple = ()

    @property
    def feasible(self) -> bool:
        """All required conditions hold (informational ones, ``required=False``, do not count)."""
        return all(c.holds for c in self.conditions if c.required)

    @property
    def failed(self) -> list:
        """Names of the required conditions that fail (informational rows never count)."""
        return [c.name for c in self.conditions if c.required and not c.holds]

    @property
    def covers_scenario(self) -> Optional[bool]:
        """Whether the checked scenario is covered (None: no scenario, or coverage not evaluated)."""
        return None if self.coverage is None else self.coverage.covers

    @property
    def passed(self) -> bool:
        """The conditions hold and cover the scenario (where coverage was evaluated): exit code 0."""
        return self.feasible and self.covers_scenario is not False

    def condition(self, name: str) -> Condition:
        for c in self.conditions:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        d = {
            "theorem": self.theorem,
            "title": self.title,
            "feasible": self.feasible,
            "failed": self.failed,
            "conditions": [c.to_dict() for c in self.conditions],
            "delta": _f(self.delta),
            "delta_equation": self.delta_equation,
            "lambda": _f(self.lam),
        }
        if self.delta_tight is not None:
            d["delta_tight"] = _f(self.delta_tight)
        if self.certificates:
            d["certificates"] = [c.to_dict() for c in self.certificates]
        if self.linearized is not None:
            d["linearized"] = self.linearized.to_dict()
        if self.conservatism is not None:
            d["conservatism"] = {k: _f(v) if isinstance(v, (int, float, np.floating)) else v
                                 for k, v in self.conservatism.items()}
        if self.notes:
            d["notes"] = list(self.notes)
        if self.coverage is not None:
            d["covers_scenario"] = self.coverage.to_dict()
        d["advice"] = [a.to_dict() for a in self.advice]
        d["passed"] = self.passed
        if self.gains is not None:
            d["gains"] = {k: _f(v) if isinstance(v, (int, float)) else v for k, v in self.gains.items()}
        if self.bounds is not None:
            d["bounds"] = {k: _f(v) if isinstance(v, (int, float)) else v for k, v in self.bounds.items()}
        return d

    def __str__(self) -> str:
        def g(x):
            if x is None:
                return "-"
            if isinstance(x, (bool, np.bool_)):
                return str(bool(x))
            return f"{x:.4g}" if isinstance(x, (float, int, np.floating)) else str(x)

        head = f"Theorem {self.theorem}: {self.title}  ->  {'FEASIBLE' if self.feasible else 'NOT FEASIBLE'}"
        rows = [("condition", "eq.", "value", "rel", "bound", "margin", "holds", "lambda_max", "tight")]
        for c in self.conditions:
            rows.append((
                c.name + ("" if c.required else " (info)"), f"({c.equation})", g(c.value),
                "<" if c.kind == "upper" else ">", g(c.bound), f"{c.margin:+.3g}",
                ("yes" if c.holds else "NO") if c.required else ("info: yes" if c.holds else "info: no"),
                g(c.lambda_max), g(c.lambda_max_tight),
            ))
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        lines = [head, ""]
        for k, r in enumerate(rows):
            lines.append("  ".join(s.ljust(w) for s, w in zip(r, widths)))
            if k == 0:
                lines.append("  ".join("-" * w for w in widths))
        if self.delta is not None:
            extra = f"   tight: {g(self.delta_tight)}" if self.delta_tight is not None else ""
            lines.append("")
            lines.append(f"residual radius delta ({self.delta_equation}) = {g(self.delta)}{extra}"
                         + (f"   at lambda = {g(self.lam)}" if self.lam is not None else ""))
        for c in self.certificates:
            lines.append(f"certificate {c.name}: {c.status}, certified={c.certified}, margin={g(c.margin)} "
                         f"[{c.solver} {c.solver_version}]")
        if self.linearized is not None:
            L = self.linearized
            lines.append(f"linearized: decay rate {g(L.decay_rate)} (proof's V certifies {g(L.proof_decay_rate)}, "
                         f"lyap P {g(L.P_decay_rate)}, LQR {g(L.lqr_decay_rate)}) [{L.status}, certified={L.certified}]")
        if self.conservatism:
            lines.append("conservatism: " + ", ".join(f"{k}={g(v)}" for k, v in self.conservatism.items()))
        for n in self.notes:
            lines.append(f"note: {n}")
        if self.coverage is not None:
            cov = self.coverage.covers
            lines.append("")
            lines.append("covers the scenario: " + {True: "yes", False: "NO", None: "not evaluated"}[cov])
            for r in self.coverage.reasons:
                lines.append(f"  {r}")
        if self.advice:
            lines.append("")
            lines.append("advice:")
            for a in self.advice:
                lines.append(f"  {a.text}")
        return "\n".join(lines)
