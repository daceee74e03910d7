"""The common result of every equilibrium-selection rule (thesis Chapter 5).

A rule maps an initial error state (q~(t0), w~(t0)) to the sign of the
equilibrium the continuous law should regulate to: ``+1`` for
q~ = [+1, 0] (error function e_q+ = [1 - eta~, eps~]) and ``-1`` for
q~ = [-1, 0] (e_q- = [1 + eta~, eps~]), see (3.5).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping


@dataclass(frozen=True)
class SelectionResult:
    """Outcome of an equilibrium-selection rule.

    Attributes
    ----------
    choice : int
        ``+1`` (positive equilibrium, e_q+) or ``-1`` (negative, e_q-).
    method : str
        Name of the rule and variant, e.g. ``"statistical/case1"`` or
        ``"optimal/angle"``.
    evidence : mapping
        The numbers the decision was based on (read-only mapping), e.g. the
        predicted terminal errors ``e_f_plus`` / ``e_f_minus`` of (5.33).
    """

    choice: int
    method: str
    evidence: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.choice, bool) or self.choice not in (1, -1):
            raise ValueError(f"choice must be +1 or -1, got {self.choice!r}")
        object.__setattr__(self, "choice", int(self.choice))
        object.__setattr__(self, "evidence", MappingProxyType(dict(self.evidence)))

    @property
    def sign(self) -> int:
        """Alias of :attr:`choice` (the equilibrium sign s of (4.1)-(4.3))."""
        return self.choice
