"""One guard for every adaptive run: a non-finite derivative stops the integration.

``solve_ivp`` accepts a step whose error estimate is NaN (a comparison with NaN is
false), so an overflowing law (an exponential gain, a huge rate or disturbance)
would otherwise integrate NaNs to the end of the horizon, or grind on with
shrinking steps.  :func:`solve_finite` raises :class:`toolbox.errors.SimulationError`
at the first non-finite derivative instead, saying what to change.
"""

from __future__ import annotations

import numpy as np

from ..errors import SimulationError

__all__ = ["solve_finite", "NonFiniteDerivative"]


class NonFiniteDerivative(SimulationError):
    """The derivative left the finite range (``t`` is where)."""

    def __init__(self, message: str, t: float):
        super().__init__(message)
        self.t = t

HINT = "reduce the gains, the initial rates or the disturbance (or [simulation] dt)"


def solve_finite(who: str, fun, t_span, y0, **kw):
    """``scipy.integrate.solve_ivp(fun, t_span, y0, **kw)``, raising SimulationError on a non-finite
    derivative or a failed integration."""
    from scipy.integrate import solve_ivp

    def guarded(t, x, *args):
        dx = fun(t, x, *args)
        if not np.all(np.isfinite(dx)):
            raise NonFiniteDerivative(f"{who}: the state or its derivative left the finite range at t = {t:.6g} s; {HINT}", t)
        return dx

    return solve_ivp(guarded, t_span, y0, **kw)
