r"""Symbolic (CasADi) models of the thesis, written once.

Every symbolic model the toolbox differentiates lives here; the Chapter 5 optimal
equilibrium selection (:mod:`toolbox.selection.optimal`, :mod:`toolbox.selection.batched`)
and the gain-condition checks (:mod:`toolbox.conditions`) take their models and
linearizations from this package.

* :mod:`.quaternion` -- ``skew``, the product (2.28), ``R(q)`` (2.27), the kinematics (2.82),
  the error functions and ``T_e`` (3.5)-(3.6);
* :mod:`.rigid_body` -- the rigid body (2.82)-(2.85) and its model functions;
* :mod:`.gain_functions` -- the Table 3.1 functions alpha, xi, nu;
* :mod:`.laws` -- the Chapter 3 torques: PD+ (3.14)/(3.15), sliding surface (3.16)/(3.17),
  exponential PD+ (3.18)/(3.20), nonlinear-gain PD+ (3.19)/(3.21);
* :mod:`.closed_loop` -- their regulation closed loops, full state and sphere chart;
* :mod:`.lyapunov` -- the Appendix B functions V, W, Y and their derivatives;
* :mod:`.linearization` -- ``linearize`` and the linearizations (5.22)-(5.24).

Every ``ca.Function`` is built once per process (cached) and has named inputs and outputs.
The numerical simulation does not use this package: the compiled kernels of
:mod:`toolbox.core.laws` are the equations the simulator integrates, and the tests
check that both agree.
"""

from .closed_loop import chart_state, closed_loop_model, pd_plus_model
from .gain_functions import alpha, nu, xi
from .laws import (
    LAW_PD,
    LAW_SLIDING,
    error_torque,
    law_torque,
    pd_torque,
    sliding_torque,
    te_eq,
    torque_model,
    tracking_errors,
)
from .linearization import (
    Linearization,
    closed_loop_linearization,
    jacobian_model,
    linearize,
    rigid_body_linearization,
)
from .lyapunov import (
    auxiliary_function,
    error_dynamics,
    lyapunov_model,
    pd_lyapunov,
    proof_derivative,
    proof_function,
    sliding_lyapunov,
)
from .quaternion import (
    error_function,
    error_kinematics_matrix,
    error_quaternion,
    kinematics_matrix,
    quat_conjugate,
    quat_kinematics,
    quat_product,
    rotation_matrix,
    skew,
)
from .rigid_body import (
    body_rate_dot,
    orbit_relative_model,
    orbit_relative_rate,
    orbit_relative_rate_dot,
    rigid_body_model,
    rigid_body_rhs,
)

__all__ = [
    # quaternion algebra and error kinematics
    "skew", "quat_product", "quat_conjugate", "rotation_matrix", "kinematics_matrix", "quat_kinematics",
    "error_quaternion", "error_function", "error_kinematics_matrix",
    # rigid body
    "body_rate_dot", "rigid_body_rhs", "orbit_relative_rate", "orbit_relative_rate_dot", "rigid_body_model",
    "orbit_relative_model",
    # Table 3.1 and the Chapter 3 laws
    "alpha", "xi", "nu", "LAW_PD", "LAW_SLIDING", "tracking_errors", "te_eq", "pd_torque", "sliding_torque",
    "error_torque", "law_torque", "torque_model",
    # closed loops and Lyapunov functions
    "chart_state", "closed_loop_model", "pd_plus_model", "pd_lyapunov", "auxiliary_function", "sliding_lyapunov",
    "proof_function", "proof_derivative", "error_dynamics", "lyapunov_model",
    # linearization
    "Linearization", "jacobian_model", "linearize", "rigid_body_linearization", "closed_loop_linearization",
]
