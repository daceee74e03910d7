r"""The theorem registry and the closed-form check: theorem name -> condition function and gains class.

One function per theorem lives in :mod:`~toolbox.conditions.chapter3`, ``chapter4``,
``chapter6`` and ``chapter8``; :func:`check` dispatches to it.  The tight certificates,
``design`` and the scenario entry points in :mod:`toolbox.conditions.api` and the
simulation-based :mod:`toolbox.conditions.verify` all resolve theorems here.
"""

from __future__ import annotations

from ..control.gains import ExpGains, NonlinearGains, PDPlusGains, SlidingGains
from ..control.schema import LAWS
from ..errors import ToolboxInputError
from . import chapter3 as c3
from . import chapter4 as c4
from . import chapter6 as c6
from . import chapter6_hybrid as c6h
from . import chapter8 as c8
from . import known_disturbance as kd
from .params import (Bounds, CascadeGains, ExpOutputFeedbackGains, HybridFormationGains, HybridOutputFeedbackGains,
                     HybridPDGains, HybridSlidingGains, NSBGains, OutputFeedbackGains)
from .verdict import Verdict

__all__ = ["THEOREMS", "LAW_THEOREM", "KNOWN_DISTURBANCE_THEOREMS", "theorem_id", "check"]

THEOREMS = {
    "3.2": (kd.theorem_3_2, PDPlusGains),
    "3.3": (kd.theorem_3_3, PDPlusGains),
    "3.4": (kd.theorem_3_4, SlidingGains),
    "3.5": (c3.theorem_3_5, SlidingGains),
    "C3.1": (c3.corollary_3_1, PDPlusGains),
    "3.7": (kd.theorem_3_7, ExpGains),
    "3.8": (kd.theorem_3_8, NonlinearGains),
    "3.9": (c3.theorem_3_9, ExpGains),
    "3.10": (c3.theorem_3_10, NonlinearGains),
    "3.11": (c3.theorem_3_11, ExpOutputFeedbackGains),
    "C3.2": (c3.corollary_3_2, OutputFeedbackGains),
    "3.12": (c3.theorem_3_12, OutputFeedbackGains),
    "4.1": (c4.theorem_4_1, HybridPDGains),
    "4.2": (c4.theorem_4_2, HybridSlidingGains),
    "4.3": (c4.theorem_4_3, HybridOutputFeedbackGains),
    "6.1": (c6.theorem_6_1, CascadeGains),
    "6.2": (c6.theorem_6_2, CascadeGains),
    "6.3": (c6h.theorem_6_3, HybridFormationGains),
    "6.4": (c6.theorem_6_4, CascadeGains),
    "6.5": (c6.theorem_6_5, CascadeGains),
    "8": (c8.theorem_8, NSBGains),
}

#: The known-disturbance theorems 3.2/3.3 (law "pd+"), 3.4 ("sliding"), 3.7 ("pd+exp") and 3.8
#: ("pd+nonlinear") take the gains of those laws; a scenario selects them with ``theorem = "3.2"``
#: etc. (the laws' default theorems are the unknown-disturbance ones).
#: Scenario law -> its known-disturbance theorems (the laws whose gains class the theorem takes):
#: ``{"pd+": ("3.2", "3.3"), "sliding": ("3.4",), "pd+exp": ("3.7",), "pd+nonlinear": ("3.8",)}``.
KNOWN_DISTURBANCE_THEOREMS = {
    name: tuple(t for t in ("3.2", "3.3", "3.4", "3.7", "3.8") if THEOREMS[t][1] is s.gains)
    for name, s in LAWS.items() if any(THEOREMS[t][1] is s.gains for t in ("3.2", "3.3", "3.4", "3.7", "3.8"))
}

#: Scenario law -> theorem, read from the law table :data:`toolbox.control.schema.LAWS`.
#: "output-feedback" (constant gains (3.30)-(3.32)) is Corollary 3.2; Theorem 3.12 (restricted
#: domain) is selectable with ``theorem = "3.12"``.
LAW_THEOREM = {name: s.theorem for name, s in LAWS.items() if s.theorem is not None}


def theorem_id(theorem) -> str:
    """The registry key of a theorem name ("3.5", "C3.1", "Corollary 3.1", ...)."""
    t = str(theorem).strip()
    if t.lower().startswith("corollary"):
        t = "C" + t.split()[-1]
    if t not in THEOREMS:
        raise ToolboxInputError("theorem", f"unknown theorem {theorem!r}; expected one of {list(THEOREMS)}")
    return t


def check(theorem, gains, bounds: Bounds) -> Verdict:
    """Closed-form (thesis-level) check of every condition of ``theorem``."""
    t = theorem_id(theorem)
    if not isinstance(bounds, Bounds):
        raise ToolboxInputError("bounds", "must be a toolbox.conditions.Bounds")
    return THEOREMS[t][0](gains, bounds)
