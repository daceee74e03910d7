r"""Section 5.1: the cart that must choose between the end points -p and +p.

Model and reading of the thesis
-------------------------------
(5.1) ``x1_dot = x2``, ``x2_dot = -u``.  For the target ``s p`` (s = +1 or -1)
the cost (5.2) is

.. math::  J_s = \tfrac12 q (x_1(t_f) - s p)^2 + \int_{t_0}^{t_f} \tfrac12 r m\, u^2\,dt .

The thesis prints the running weight as ``r`` but its control history (5.7),
``u = q/(r m) (x1f - s p)(tf - t)``, and the state equation (5.8),
``x2_dot = -u``, only follow from the weight ``r m``; we use ``r m`` so that
(5.7), (5.8) and (5.10) hold as printed.  For the thesis example (m = 1) all
readings coincide.

Derivation (Appendix A.4, (A.62)-(A.64)).  Hamiltonian
``H = r m u^2/2 + l1 x2 - l2 u``; costate ``l1_dot = 0``, ``l2_dot = -l1`` with
``l(tf) = [q (x1f - s p), 0]`` (5.3), so ``l1 = q (x1f - s p)`` and
``l2 = q (x1f - s p)(tf - t)`` (5.5)-(5.6); ``dH/du = 0`` gives (5.7).
Integrating (5.8) twice,

.. math::  x_{1f} = x_{10} + x_{20}\Delta - T (x_{1f} - s p), \qquad
           T = \frac{q\,\Delta^3}{3 r m},\ \Delta = t_f - t_0,

hence ``x1f = (x10 + x20 Delta + s p T) / (1 + T)`` and the end-point error

.. math::  \tilde x_s = |s p - x_{1f}| = \frac{|s p - x_{10} - x_{20}\Delta|}{1 + T}.

(5.10) is the same T: ``1/3 tf^3 - tf^2 t0 + tf t0^2 - 1/3 t0^3 = Delta^3/3``.

The sign slip.  The thesis's printed errors (0.3009, 0.3310/0.2708,
0.2407/0.3611) equal ``|s p - x10 - x20 Delta| / (T - 1)``: the formula one gets
when the control enters with the wrong sign (``x1f = c + T (x1f - s p)``), i.e.
larger by the factor (T+1)/(T-1).  :func:`cart_solution` with
``thesis_slip=True`` reproduces them; the default is the correct solution, which
a simulation of (5.7) confirms (tests/selection/test_cart.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validate import finite_float, positive
from ..errors import ToolboxInputError
from .result import SelectionResult

__all__ = ["CartProblem", "CartSolution", "cart_solution", "cart_rule", "simulate_cart"]


@dataclass(frozen=True)
class CartProblem:
    """Data of (5.1)-(5.2).  Defaults are the thesis example of Section 5.1."""

    q: float = 1.0
    r: float = 1.0
    m: float = 1.0
    p: float = 100.0
    t0: float = 0.0
    tf: float = 10.0

    def __post_init__(self):
        for name in ("q", "r", "m"):
            object.__setattr__(self, name, positive(getattr(self, name), name))
        p = finite_float(self.p, "p")
        if p == 0.0:
            raise ToolboxInputError("p", "must be nonzero (p in R \\ {0})")
        object.__setattr__(self, "p", p)
        t0 = finite_float(self.t0, "t0")
        tf = finite_float(self.tf, "tf")
        if not tf > t0:
            raise ToolboxInputError("tf", f"must be > t0 = {t0}, got {tf}")
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "tf", tf)

    @property
    def T(self) -> float:
        """T of (5.10): q/(r m) (tf^3/3 - tf^2 t0 + tf t0^2 - t0^3/3) = q Delta^3 / (3 r m)."""
        d = self.tf - self.t0
        return self.q * d**3 / (3.0 * self.r * self.m)


@dataclass(frozen=True)
class CartSolution:
    """Closed-form optimum for the target ``sign * p``."""

    sign: int
    x1f: float
    x2f: float
    error: float  #: |sign p - x1f|
    gain: float  #: c in u(t) = c (tf - t), c = q/(r m) (x1f - sign p)  (5.7)
    control_energy: float  #: integral of u^2 dt
    cost: float  #: J of (5.2) with running weight r m
    problem: CartProblem

    def u(self, t):
        """The control history (5.7)."""
        return self.gain * (self.problem.tf - np.asarray(t, dtype=float))


def cart_solution(x10: float, x20: float, sign: int, problem: CartProblem = CartProblem(), *,
                  thesis_slip: bool = False) -> CartSolution:
    """Exact solution of (5.1)-(5.2) toward ``sign * p`` (see the module docstring).

    ``thesis_slip=True`` applies the sign-slipped end-point formula that the
    thesis's printed numbers follow (denominator T - 1 instead of 1 + T); it is
    provided only to show where those numbers come from.
    """
    x10 = finite_float(x10, "x10")
    x20 = finite_float(x20, "x20")
    if sign not in (1, -1):
        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    pr = problem
    if not -abs(pr.p) < x10 < abs(pr.p):
        raise ToolboxInputError("x10", f"must satisfy -|p| < x10 < |p| (Section 5.1), got {x10}")
    d = pr.tf - pr.t0
    T = pr.T
    target = sign * pr.p
    coast = x10 + x20 * d
    if thesis_slip:
        if abs(T - 1.0) < 1e-12:
            raise ToolboxInputError("T", "the slipped formula is singular at T = 1")
        x1f = (T * target - coast) / (T - 1.0)
    else:
        x1f = (coast + T * target) / (1.0 + T)
    c = pr.q / (pr.r * pr.m) * (x1f - target)
    # x2(t) = x20 - int u = x20 - c (Delta^2 - (tf - t)^2)/2 ; at tf:
    x2f = x20 - c * d**2 / 2.0
    energy = c**2 * d**3 / 3.0
    cost = 0.5 * pr.q * (x1f - target) ** 2 + 0.5 * pr.r * pr.m * energy
    return CartSolution(sign, float(x1f), float(x2f), float(abs(target - x1f)), float(c),
                        float(energy), float(cost), pr)


def cart_rule(x10: float, x20: float, problem: CartProblem = CartProblem()) -> SelectionResult:
    """Choose the end point (+1 for +p, -1 for -p) with the smaller optimal cost J (5.2).

    Ties (J+ = J-, e.g. at rest at 0) go to +1.
    """
    plus = cart_solution(x10, x20, +1, problem)
    minus = cart_solution(x10, x20, -1, problem)
    choice = 1 if plus.cost <= minus.cost else -1
    return SelectionResult(choice, "cart", {
        "error_plus": plus.error, "error_minus": minus.error,
        "cost_plus": plus.cost, "cost_minus": minus.cost,
        "energy_plus": plus.control_energy, "energy_minus": minus.control_energy,
        "T": problem.T,
    })


def simulate_cart(x10: float, x20: float, sign: int, problem: CartProblem = CartProblem(), *,
                  feedback: bool = False, rtol: float = 1e-12, atol: float = 1e-12):
    """Simulate (5.8): the cart driven by the control history (5.7).

    ``feedback=False`` applies the open-loop history u(t) = c (tf - t) of the
    closed form.  ``feedback=True`` applies the equivalent state feedback, in
    which x1f is re-predicted from the current state at every instant,
    ``u = q/(r m) (tf - t)(x1 + x2 (tf - t) - s p) / (1 + T(t))``,
    ``T(t) = q (tf - t)^3 / (3 r m)``; it does not use the closed form at all.
    Returns ``(t, x, energy)`` with energy = integral of u^2 (integrated as a state).
    """
    from scipy.integrate import solve_ivp

    from ..errors import SimulationError

    pr = problem
    sol = cart_solution(x10, x20, sign, pr)
    target = sign * pr.p
    k = pr.q / (pr.r * pr.m)

    def u_of(t, x):
        tau = pr.tf - t
        if feedback:
            return k * tau * (x[0] + x[1] * tau - target) / (1.0 + k * tau**3 / 3.0)
        return sol.gain * tau

    def rhs(t, x):
        u = u_of(t, x)
        return [x[1], -u, u * u]

    res = solve_ivp(rhs, (pr.t0, pr.tf), [float(x10), float(x20), 0.0], method="DOP853",
                    rtol=rtol, atol=atol, dense_output=False)
    if not res.success:
        raise SimulationError(f"cart simulation failed: {res.message}")
    return res.t, res.y[:2], float(res.y[2, -1])
