"""One guard for every adaptive run: a non-finite derivative stops the integration.

``solve_ivp`` accepts a step whose error estimate is NaN (a comparison with NaN is
false), so an overflowing law (an exponential gain, a huge rate or disturbance)
would otherwise integrate NaNs to the end of the horizon, or grind on with
shrinking steps.  :func:`solve_finite` raises :class:`toolbox.errors.SimulationError`
at the first non-finite derivative instead, saying what to change.  A stiff loop
(an observer gain lp = 1e9) would take steps of nanoseconds: past
:data:`EVALS_PER_SECOND` derivative evaluations per simulated second (and at
least :data:`MIN_EVALS`) the run stops with a SimulationError too.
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

HINT = "reduce the gains, the initial state or rates, or the disturbance (or [simulation] dt)"
#: derivative evaluations an adaptive run may use per simulated second (a PD+ run of 30 s uses a few thousand)
EVALS_PER_SECOND = 2e4
#: and at least this many, whatever the horizon
MIN_EVALS = 50_000


def solve_finite(who: str, fun, t_span, y0, **kw):
    """``scipy.integrate.solve_ivp(fun, t_span, y0, **kw)``, raising SimulationError on a non-finite
    derivative or a failed integration."""
    from scipy.integrate import solve_ivp

    limit = max(MIN_EVALS, EVALS_PER_SECOND * abs(float(t_span[1]) - float(t_span[0])))
    calls = [0]

    def guarded(t, x, *args):
        calls[0] += 1
        if calls[0] > limit:
            raise SimulationError(f"{who}: the adaptive solver used {calls[0] - 1} derivative evaluations by t = {t:.6g} s "
                                  f"(the limit is {EVALS_PER_SECOND:g} per simulated second): the loop is stiff; reduce "
                                  f"the gains, or use solver = \"RK4\" with a small [simulation] dt")
        dx = fun(t, x, *args)
        if not np.isfinite(dx).all():  # the method: np.all's Python wrapper cost more than the test
            raise NonFiniteDerivative(f"{who}: the state or its derivative left the finite range at t = {t:.6g} s; {HINT}", t)
        return dx

    return solve_ivp(guarded, t_span, y0, **kw)
