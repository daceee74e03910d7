r"""One schema per attitude law: the ``[controller]`` table of every command.

:data:`LAWS` maps a scenario-file law name to its :class:`LawSchema`: the one frozen gains
dataclass of the law (defined next to the law, validated in its ``__post_init__``), the law's
extra keys, the theorem that ``toolbox check`` applies and whether the batched campaign
kernels run it.  The allowed ``[controller]`` keys of a law are the gains class's fields plus
its extra keys plus :data:`COMMON_KEYS`; the scenario reader, the campaign spec and the checker
all derive them from here, so one file means the same to ``simulate``, ``check``, ``campaign``
and ``report``.

====================== ======================================= ============ ======= =======
law                    gains class (equations)                 extra keys   theorem batched
====================== ======================================= ============ ======= =======
pd+                    PDPlusGains (3.14)/(3.15)               equilibrium  C3.1    yes
sliding                SlidingGains (3.16)/(3.17)              equilibrium  3.5     yes
pd+exp                 ExpGains (3.18)/(3.20)                  equilibrium  3.9     yes
pd+nonlinear           NonlinearGains (3.19)/(3.21)            equilibrium  3.10    yes
hybrid-pd+             HybridPDGains (4.9)-(4.14)              h0           4.1     yes
hybrid-sliding         HybridSlidingGains (4.15)-(4.19)        h0           4.2     yes
supervisor             SupervisorGains (4.21)-(4.28)           (none)       --      no
output-feedback        OutputFeedbackGains (3.30)-(3.32)       h0, q_e0, z0 C3.2    no
output-feedback-exp    ExpOutputFeedbackGains (3.27)-(3.29)    h0, q_e0, z0 3.11    no
hybrid-output-feedback HybridOutputFeedbackGains (4.29)-(4.38) h0, q_e0, z0 4.3     no
====================== ======================================= ============ ======= =======

Every law also takes :data:`COMMON_KEYS`: ``law``, ``disturbance_known`` (cancel tau_d),
``torque_limit`` (per-axis saturation) and ``theorem`` (an override of the checked theorem).
Nested values: ``pd+nonlinear``'s ``alpha``, ``beta``, ``nu`` are tables ``{kind, k, a}``
(Table 3.1); the supervisor's ``pd`` and ``sliding`` are tables of PD+ / sliding gains.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

from ..validate import positive, unit_quaternion, vector
from ..errors import ToolboxInputError
from .gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from .hybrid import HybridLaw, HybridLawSpec, HybridPDGains, HybridSlidingGains, SupervisorGains
from .observer import ExpOutputFeedbackGains, HybridOutputFeedbackGains, OutputFeedbackGains

__all__ = ["LawSchema", "LAWS", "COMMON_KEYS", "law_schema", "controller_keys", "gains_from_table",
           "controller_from_dict", "hybrid_state_from_dict", "batched_laws"]

#: keys every attitude law's [controller] table takes
COMMON_KEYS = frozenset({"law", "disturbance_known", "torque_limit", "theorem"})


@dataclass(frozen=True)
class LawSchema:
    """One law: its gains class, extra keys, equations, checked theorem and batched kernel."""

    name: str
    gains: type
    extra: frozenset
    equation: str
    theorem: Optional[str]
    batched: bool
    hybrid: bool  # simulated on the HyEQ engine (toolbox.sim.hybrid) rather than toolbox.sim.simulate

    @property
    def gain_keys(self) -> tuple:
        return tuple(f.name for f in dataclasses.fields(self.gains))

    @property
    def keys(self) -> frozenset:
        return frozenset(self.gain_keys) | self.extra | COMMON_KEYS


_EQ = frozenset({"equilibrium"})
_H0 = frozenset({"h0"})
_OBS = frozenset({"h0", "q_e0", "z0"})

LAWS: dict[str, LawSchema] = {s.name: s for s in (
    LawSchema("pd+", PDPlusGains, _EQ, "(3.14)/(3.15)", "C3.1", True, False),
    LawSchema("sliding", SlidingGains, _EQ, "(3.16)/(3.17)", "3.5", True, False),
    LawSchema("pd+exp", ExpGains, _EQ, "(3.18)/(3.20)", "3.9", True, False),
    LawSchema("pd+nonlinear", NonlinearGains, _EQ, "(3.19)/(3.21)", "3.10", True, False),
    LawSchema("hybrid-pd+", HybridPDGains, _H0, "(4.9)-(4.14)", "4.1", True, True),
    LawSchema("hybrid-sliding", HybridSlidingGains, _H0, "(4.15)-(4.19)", "4.2", True, True),
    LawSchema("supervisor", SupervisorGains, frozenset(), "(4.21)-(4.28)", None, False, True),
    LawSchema("output-feedback", OutputFeedbackGains, _OBS, "(3.30)-(3.32)", "C3.2", False, True),
    LawSchema("output-feedback-exp", ExpOutputFeedbackGains, _OBS, "(3.27)-(3.29)", "3.11", False, True),
    LawSchema("hybrid-output-feedback", HybridOutputFeedbackGains, _OBS, "(4.29)-(4.38)", "4.3", False, True),
)}


def batched_laws() -> list:
    """The laws the batched campaign kernels run."""
    return [n for n, s in LAWS.items() if s.batched]


def law_schema(name, where: str = "controller") -> LawSchema:
    """The schema of a law name; an unknown name raises ToolboxInputError naming ``<where>.law``."""
    if not isinstance(name, str) or name not in LAWS:
        raise ToolboxInputError(f"{where}.law", f"unknown law {name!r}; expected one of {list(LAWS)}")
    return LAWS[name]


def controller_keys(name) -> frozenset:
    """The allowed [controller] keys of a law."""
    return law_schema(name).keys


def _check_keys(table: dict, allowed, where: str) -> None:
    for key in table:
        if key not in allowed:
            raise ToolboxInputError(f"{where}.{key}", f"unknown key; expected one of {sorted(allowed)}")


def _relabel(where: str, fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except ToolboxInputError as exc:
        field = exc.field
        if not field.startswith(where + "."):
            field = f"{where}.{field}"
        raise ToolboxInputError(field, exc.problem) from None


def _function(value, cls, where: str):
    if isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise ToolboxInputError(where, 'must be a table like {kind = "cosh", k = 1.0}')
    _check_keys(value, ("kind", "k", "a"), where)
    if "kind" not in value:
        raise ToolboxInputError(f"{where}.kind", "is required")

    def build():
        try:
            return cls(**value)
        except ToolboxInputError as exc:
            raise ToolboxInputError(exc.field.split(".")[-1], exc.problem) from None

    return _relabel(where, build)


def _nested(value, cls, where: str):
    if isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise ToolboxInputError(where, f"must be a table of {[f.name for f in dataclasses.fields(cls)]}")
    _check_keys(value, {f.name for f in dataclasses.fields(cls)}, where)
    return _relabel(where, cls, **value)


def gains_from_table(name, table: dict, where: str = "controller"):
    """The law's gains dataclass from the gain keys of a [controller]-style table.

    Keys that are not gains of the law are ignored here (the caller checks them against
    :attr:`LawSchema.keys`); nested tables are built into their classes.
    """
    s = law_schema(name, where)
    args = {}
    for key in s.gain_keys:
        if key not in table:
            continue
        v = table[key]
        if key in ("alpha", "beta"):
            v = _function(v, GainFunction, f"{where}.{key}")
        elif key == "nu":
            v = _function(v, DecayFunction, f"{where}.{key}")
        elif s.gains is SupervisorGains and key == "pd":
            v = _nested(v, PDPlusGains, f"{where}.pd")
        elif s.gains is SupervisorGains and key == "sliding":
            v = _nested(v, SlidingGains, f"{where}.sliding")
        elif isinstance(v, list):
            v = tuple(v)
        args[key] = v
    return _relabel(where, s.gains, **args)


def _options(table: dict, where: str) -> dict:
    known = table.get("disturbance_known", False)
    if not isinstance(known, bool):
        raise ToolboxInputError(f"{where}.disturbance_known", f"must be true or false, got {known!r}")
    limit = table.get("torque_limit", math.inf)
    if limit != math.inf or isinstance(limit, (bool, str)):
        limit = _relabel(where, positive, limit, "torque_limit")
    return {"disturbance_known": known, "torque_limit": limit}


def controller_from_dict(table: dict, where: str = "controller"):
    """The law object of a [controller] table: a :class:`~toolbox.control.law.Controller`
    (Chapter 3 laws) or a :class:`~toolbox.control.hybrid.HybridLawSpec` (hybrid and
    output-feedback laws).  Unknown keys, wrong types and bad values raise
    :class:`ToolboxInputError` naming ``<where>.<key>``.  A missing ``law`` is ``"pd+"``.
    """
    from .law import Controller

    if not isinstance(table, dict):
        raise ToolboxInputError(where, "must be a table")
    name = table.get("law", "pd+")
    s = law_schema(name, where)
    _check_keys(table, s.keys, where)
    if "theorem" in table and not isinstance(table["theorem"], str):
        raise ToolboxInputError(f"{where}.theorem", f"must be a theorem name such as \"3.12\", got {table['theorem']!r}")
    gains = gains_from_table(name, table, where)
    opts = _options(table, where)
    if s.hybrid:
        hybrid_state_from_dict(table, where)  # validated here too, used by the simulator
        return _relabel(where, HybridLawSpec, law=HybridLaw(name), gains=gains, **opts)
    return _relabel(where, Controller, name, gains, table.get("equilibrium", "shortest"), opts["disturbance_known"],
                    opts["torque_limit"])


def hybrid_state_from_dict(table: dict, where: str = "controller") -> dict:
    """The initial hybrid / observer state keys (``h0``, ``q_e0``, ``z0``) of a [controller] table."""
    state = {}
    if "h0" in table:
        h0 = table["h0"]
        if isinstance(h0, bool) or h0 not in (1, -1):
            raise ToolboxInputError(f"{where}.h0", f"must be +1 or -1, got {h0!r}")
        state["h0"] = int(h0)
    if "q_e0" in table:
        state["q_e0"] = unit_quaternion(table["q_e0"], f"{where}.q_e0")
    if "z0" in table:
        state["z0"] = vector(table["z0"], f"{where}.z0", 3)
    return state
