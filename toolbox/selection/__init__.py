"""Model-based equilibrium selection (thesis Chapter 5 and Section 9.2.1).

Every rule returns a :class:`SelectionResult` with ``choice`` = +1 (e_q+,
q~ -> [+1, 0]) or -1 (e_q-, q~ -> [-1, 0]), the rule name and the evidence.

* :func:`cart_rule`, :func:`cart_solution` -- Section 5.1, (5.1)-(5.10).
* :func:`statistical_rule` -- Section 5.2, (5.13)-(5.17); Remark 5.1 via
  :func:`weighted_choice`.
* :func:`optimal_rule` -- Section 5.3, (5.20)-(5.34), on the symbolic model
  of :mod:`toolbox.symbolic` (:func:`rigid_body_model`) and its linearization (:func:`linearize`).
* :func:`energy_rule` -- Section 9.2.1 (Lyapunov energy, turning-point variant).

* :func:`rollout_rule` -- exact rollouts toward both equilibria (the ground truth).
* :func:`select_equilibrium` -- all of them behind one interface; importing
  this package registers them as scenario-file selectors.
"""

from .cart import CartProblem, CartSolution, cart_rule, cart_solution, simulate_cart
from .energy import EnergyVariant, energy_rule, lyapunov_energies
from .optimal import (
    ErrorReading,
    Linearization,
    OptimalModel,
    h_matrix,
    linearize,
    optimal_rule,
    pd_plus_model,
    rigid_body_model,
    terminal_lq,
)
from .result import SelectionResult
from .rollout import METHODS, rollout_rule, select_equilibrium
from .statistical import (
    StatisticalCase,
    attitude_error_functional,
    control_functional,
    statistical_rule,
    weighted_choice,
)

__all__ = [
    "SelectionResult", "METHODS", "rollout_rule", "select_equilibrium",
    "CartProblem", "CartSolution", "cart_rule", "cart_solution", "simulate_cart",
    "StatisticalCase", "statistical_rule", "weighted_choice", "control_functional",
    "attitude_error_functional",
    "ErrorReading", "OptimalModel", "Linearization", "linearize", "optimal_rule", "h_matrix",
    "terminal_lq", "rigid_body_model", "pd_plus_model",
    "EnergyVariant", "energy_rule", "lyapunov_energies",
]
