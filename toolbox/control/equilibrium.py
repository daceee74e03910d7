r"""Choosing the equilibrium q~ = [+1, 0] or [-1, 0] of the continuous laws.

Continuous quaternion feedback has two equilibria; the designer fixes the
error function e_q+ or e_q- (3.5) before the manoeuvre (Assumption 3.1).
A selector maps the initial error state to the sign s = +1 or -1:

* ``"+"`` / ``"-"``: fixed.
* ``"shortest"``: s = sgn(eta~(t0)), with +1 at eta~(t0) = 0 (Kristiansen 2008,
  Section 3.1: the equilibrium needing the shortest rotation).

Further selectors (Chapter 5) register themselves in :data:`SELECTORS` under
their scenario-file names, with the same signature.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import ToolboxInputError

EquilibriumSpec = str

#: name -> selector(q_err0, e_w0, context: dict) -> +1 or -1
SELECTORS: dict[str, Callable[..., int]] = {
    "+": lambda q_err0, e_w0, context: 1,
    "-": lambda q_err0, e_w0, context: -1,
    "shortest": lambda q_err0, e_w0, context: 1 if q_err0[0] >= 0.0 else -1,
}

#: selectors provided by other modules, imported on first use
_LAZY_SELECTORS = {
    "statistical": "toolbox.selection",
    "optimal": "toolbox.selection",
    "energy": "toolbox.selection",
    "rollout": "toolbox.selection",
}


def known_equilibria() -> list[str]:
    return sorted(set(SELECTORS) | set(_LAZY_SELECTORS))


def parse_equilibrium(spec) -> str:
    if isinstance(spec, (int, float)) and spec in (1, -1):
        return "+" if spec > 0 else "-"
    if not isinstance(spec, str):
        raise ToolboxInputError("equilibrium", f"must be a string, one of {known_equilibria()}; got {spec!r}")
    if spec not in SELECTORS and spec not in _LAZY_SELECTORS:
        raise ToolboxInputError("equilibrium", f"unknown equilibrium {spec!r}; expected one of {known_equilibria()}")
    return spec


def select_sign(spec: str, q_err0: np.ndarray, e_w0: np.ndarray, context: dict | None = None) -> int:
    """The sign s of the equilibrium chosen by ``spec`` for this initial error state."""
    if spec not in SELECTORS:
        import importlib

        importlib.import_module(_LAZY_SELECTORS[spec])
        if spec not in SELECTORS:
            raise ToolboxInputError("equilibrium", f"selector {spec!r} is not available in this installation")
    s = int(SELECTORS[spec](q_err0, e_w0, context or {}))
    if s not in (1, -1):
        raise RuntimeError(f"selector {spec!r} returned {s}, not +1 or -1")
    return s


def fixed_sign(spec: str):
    """+1 or -1 when ``spec`` fixes the equilibrium (``"+"``, ``"-"``), None when a selector
    chooses it from the initial state (``"shortest"`` and the Chapter 5 rules)."""
    spec = parse_equilibrium(spec)
    return {"+": 1, "-": -1}.get(spec)


def resolve_sign(equilibrium: str, sign=None) -> int:
    """The sign s of e_q (3.5) a deterministic export uses.

    A fixed equilibrium (``"+"`` or ``"-"``) gives its sign, and an explicit ``sign`` that
    contradicts it is an error.  A selector that chooses from the initial state
    (``"shortest"``, the Chapter 5 rules) needs ``sign``.

    Parameters
    ----------
    equilibrium : str
        The controller's equilibrium specification.
    sign : int, optional
        +1 or -1.

    Returns
    -------
    int
    """
    if sign is not None and (isinstance(sign, bool) or sign not in (1, -1)):
        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    fixed = fixed_sign(equilibrium)
    if fixed is not None:
        if sign is not None and sign != fixed:
            raise ToolboxInputError("sign", f"is {sign:+d} but the controller's equilibrium is {equilibrium!r}")
        return fixed
    if sign is None:
        raise ToolboxInputError(
            "sign", f"equilibrium {equilibrium!r} is chosen from the initial state; pass sign=+1 or -1")
    return int(sign)
