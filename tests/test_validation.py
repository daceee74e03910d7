"""Bad input raises ToolboxInputError (a ValueError) whose field names the offending input.

Each case asserts the exception type, its ``field`` attribute and that the message starts with
that field, so a wrong field name or a plain ValueError/TypeError from deep inside NumPy fails.
"""

import math

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody, Te, error_function
from toolbox.attitude.quaternion import from_angle_axis, from_euler, from_rotation_matrix, rotation_matrix
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, Law, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.errors import ToolboxInputError
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, Solver, simulate

Q0 = [1.0, 0.0, 0.0, 0.0]
W0 = [0.01, 0.0, 0.0]


def _raises(field, fn, *args, **kw):
    with pytest.raises(ToolboxInputError) as ei:
        fn(*args, **kw)
    err = ei.value
    assert isinstance(err, ValueError)
    assert err.field == field, f"field {err.field!r}, expected {field!r}"
    assert str(err).startswith(f"{field}: ")
    return str(err)


def test_error_class():
    e = ToolboxInputError("kp", "must be > 0, got 0")
    assert isinstance(e, ValueError) and str(e) == "kp: must be > 0, got 0"


# ---------------------------------------------------------------------------
# states
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("q0", [[1.0, 0.1, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [2.0, 0, 0, 0], [0.999, 0, 0, 0]])
def test_non_unit_quaternion(q0):
    msg = _raises("q0", simulate, ClosedLoop(), q0, W0, 1.0)
    assert "unit quaternion" in msg


def test_unit_tolerance_is_1e_6_and_never_rescaled():
    q = np.array([1.0 + 5e-7, 0, 0, 0])
    tr = simulate(ClosedLoop(), q, W0, 0.1)
    assert tr.x[0, 0] == 1.0 + 5e-7  # accepted as given, not silently normalised
    _raises("q0", simulate, ClosedLoop(), [1.0 + 2e-6, 0, 0, 0], W0, 0.1)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_inf_in_states(bad):
    _raises("q0", simulate, ClosedLoop(), [bad, 0, 0, 0], W0, 1.0)
    _raises("w0", simulate, ClosedLoop(), Q0, [0.0, bad, 0.0], 1.0)


@pytest.mark.parametrize("w0", [[0.01, 0.0], [0.0] * 4, 0.01, [[0.0, 0.0, 0.0]]])
def test_wrong_shape_w0(w0):
    msg = _raises("w0", simulate, ClosedLoop(), Q0, w0, 1.0)
    assert "shape (3,)" in msg


def test_wrong_shape_q0():
    _raises("q0", simulate, ClosedLoop(), [1.0, 0.0, 0.0], W0, 1.0)


@pytest.mark.parametrize("t_final", [0.0, -1.0, math.nan, math.inf])
def test_bad_t_final(t_final):
    _raises("t_final", simulate, ClosedLoop(), Q0, W0, t_final)


# ---------------------------------------------------------------------------
# inertia
# ---------------------------------------------------------------------------
def test_non_symmetric_inertia():
    msg = _raises("inertia", RigidBody, J_B=[[4.0, 0.1, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 3.0]])
    assert "symmetric" in msg


@pytest.mark.parametrize("J", [[4.0, -1.0, 3.0], [4.0, 0.0, 3.0], [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]])
def test_non_positive_definite_inertia(J):
    msg = _raises("inertia", RigidBody, J_B=J)
    assert "positive definite" in msg


@pytest.mark.parametrize("J", [[4.0, math.nan, 3.0], [4.0, 3.0], np.eye(4)])
def test_bad_inertia_values_or_shape(J):
    _raises("inertia", RigidBody, J_B=J)


@pytest.mark.parametrize("m", [0.0, -100.0, math.nan])
def test_bad_mass(m):
    _raises("mass", RigidBody, mass=m)


# ---------------------------------------------------------------------------
# gains
# ---------------------------------------------------------------------------
from toolbox.control.hybrid import HybridPDGains, HybridSlidingGains  # noqa: E402
from toolbox.control.observer import (ExpOutputFeedbackGains, HybridOutputFeedbackGains,  # noqa: E402
                                      OutputFeedbackGains)

GAIN_CASES = [
    (PDPlusGains, "kp"), (PDPlusGains, "kd"),
    (SlidingGains, "kq"), (SlidingGains, "kw"), (SlidingGains, "gamma"),
    (ExpGains, "kp"), (ExpGains, "kd"), (ExpGains, "k1"), (ExpGains, "k2"),
    (NonlinearGains, "kp"), (NonlinearGains, "kd"),
    (HybridPDGains, "kp"), (HybridPDGains, "kd"),
    (HybridSlidingGains, "kq"), (HybridSlidingGains, "kw"), (HybridSlidingGains, "gamma"),
    (OutputFeedbackGains, "kp"), (OutputFeedbackGains, "ld"),
    (ExpOutputFeedbackGains, "kp"), (ExpOutputFeedbackGains, "lp"),
    (HybridOutputFeedbackGains, "kp"), (HybridOutputFeedbackGains, "ld"),
]


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, -math.inf, "2", None, True])
@pytest.mark.parametrize("cls, name", GAIN_CASES)
def test_bad_gain(cls, name, value):
    """Every gain is positive and finite; a string or a bool is never a number."""
    msg = _raises(name, cls, **{name: value})
    if value in (0.0, -1.0):
        assert "> 0" in msg
    if value in ("2", True):
        assert "must be a number" in msg


@pytest.mark.parametrize("cls, name, value, problem", [
    (HybridPDGains, "sigma", 1.0, "(0, 1.0)"),
    (HybridPDGains, "sigma", "0.1", "must be a number"),
    (HybridPDGains, "sign_feedback", "yes", "true or false"),
    (HybridSlidingGains, "sigma", 1.5, "(0, 1.0)"),
    (HybridOutputFeedbackGains, "delta", 1.0, "(0, 1)"),
    (HybridOutputFeedbackGains, "lam", -0.1, ">= 0"),
    (ExpOutputFeedbackGains, "k3", -1.0, ">= 0"),
])
def test_bad_hybrid_and_observer_gains(cls, name, value, problem):
    assert problem in _raises(name, cls, **{name: value})


def test_bad_torque_limit():
    for v in (0.0, -1.0, math.nan, -math.inf):
        _raises("torque_limit", Controller, torque_limit=v)
    assert Controller(torque_limit=math.inf).torque_limit == math.inf


def test_gains_of_the_wrong_law():
    msg = _raises("gains", Controller, law="sliding", gains=PDPlusGains())
    assert "SlidingGains" in msg


# ---------------------------------------------------------------------------
# names: law, equilibrium, solver, gain function
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["pd", "PD+ ", "slide", "", None, 3])
def test_unknown_law(name):
    msg = _raises("law", Controller, law=name)
    assert "expected one of" in msg
    _raises("law", Law.parse, name)


@pytest.mark.parametrize("name", ["plus", "++", 0, 2, "", None, math.nan])
def test_unknown_equilibrium(name):
    _raises("equilibrium", Controller, equilibrium=name)


def test_equilibrium_numeric_aliases():
    assert Controller(equilibrium=1).equilibrium == "+"
    assert Controller(equilibrium=-1).equilibrium == "-"


@pytest.mark.parametrize("name", ["ode45", "rk23", "euler", "", None])
def test_unknown_solver(name):
    _raises("solver", simulate, ClosedLoop(), Q0, W0, 1.0, solver=name)
    _raises("solver", Solver.parse, name)


def test_solver_names_case_insensitive():
    assert Solver.parse("rk45") is Solver.RK45 and Solver.parse("dop853") is Solver.DOP853


@pytest.mark.parametrize("solver", ["RK45", "DOP853"])
def test_noise_with_adaptive_solver(solver):
    loop = ClosedLoop(noise=MeasurementNoise())
    msg = _raises("solver", simulate, loop, Q0, W0, 1.0, solver=solver)
    assert "RK4" in msg


@pytest.mark.parametrize("cls, field", [(GainFunction, "alpha.kind"), (DecayFunction, "nu.kind")])
@pytest.mark.parametrize("kind", ["sinh", "tanh", "", None])
def test_unknown_gain_function_kind(cls, field, kind):
    _raises(field, cls, kind)


@pytest.mark.parametrize("cls, field", [(GainFunction, "alpha.a"), (DecayFunction, "nu.a")])
@pytest.mark.parametrize("a", [1.0, 0.5, 0.0, -2.0, math.nan])
def test_power_base_must_exceed_one(cls, field, a):
    _raises(field, cls, "power", 1.0, a)


@pytest.mark.parametrize("cls, field", [(GainFunction, "alpha.k"), (DecayFunction, "nu.k")])
def test_gain_function_rate(cls, field):
    for k in (0.0, -1.0, math.inf):
        _raises(field, cls, "exp", k)


def test_nonlinear_gains_need_function_objects():
    _raises("alpha", NonlinearGains, alpha="cosh")
    _raises("nu", NonlinearGains, nu=GainFunction("cosh"))


# ---------------------------------------------------------------------------
# simulator options and other inputs
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("sign", [0, 2, -2, 0.5])
def test_bad_sign_override(sign):
    # simulate(sign=...) forces the equilibrium; only +1 and -1 are equilibria of (3.5)
    _raises("sign", simulate, ClosedLoop(), Q0, W0, 1.0, sign=sign)


def test_rk4_step_must_divide_t_final():
    _raises("dt", simulate, ClosedLoop(), Q0, W0, 1.0, solver="RK4", dt=0.3)
    _raises("dt", simulate, ClosedLoop(), Q0, W0, 1.0, solver="RK4", dt=0.0)


def test_bad_t_eval_and_record_every():
    _raises("t_eval", simulate, ClosedLoop(), Q0, W0, 1.0, t_eval=[0.5, 0.2])
    _raises("t_eval", simulate, ClosedLoop(), Q0, W0, 1.0, t_eval=[0.0, 2.0])
    _raises("record_every", simulate, ClosedLoop(), Q0, W0, 1.0, solver="RK4", record_every=0)


@pytest.mark.parametrize("tol", [0.0, -1e-9, math.nan])
def test_bad_tolerances(tol):
    _raises("rtol", simulate, ClosedLoop(), Q0, W0, 1.0, rtol=tol)
    _raises("atol", simulate, ClosedLoop(), Q0, W0, 1.0, atol=tol)


def test_noise_parameters():
    _raises("noise.sigma_q", MeasurementNoise, sigma_q=-0.1)
    _raises("noise.sigma_w", MeasurementNoise, sigma_w=math.nan)
    for seed in (-1, 1.5, True, "0"):
        _raises("noise.seed", MeasurementNoise, seed=seed)


def test_nlsys_export_refuses_noise():
    _raises("noise", ClosedLoop(noise=MeasurementNoise()).to_nlsys)


def test_reference_and_disturbance_fields():
    _raises("reference.q_d0", Reference, q_d0=[1.0, 1.0, 0.0, 0.0])
    _raises("reference.amplitude", Reference, amplitude=[0.0, 0.0])
    _raises("disturbance.constant", Disturbance, constant=[0.0, math.nan, 0.0])
    _raises("disturbance.torque", Disturbance, torque=3.0)


def test_closed_loop_component_types():
    _raises("body", ClosedLoop, body="rigid")
    _raises("controller", ClosedLoop, controller=PDPlusGains())
    _raises("loop", simulate, "loop", Q0, W0, 1.0)


def test_quaternion_api_inputs():
    _raises("axis", from_angle_axis, 1.0, [1.0, 1.0, 0.0])
    _raises("euler angles", from_euler, math.nan, 0.0, 0.0)
    _raises("R", from_rotation_matrix, np.diag([1.0, 1.0, -1.0]))  # det = -1
    _raises("R", from_rotation_matrix, np.eye(2))
    _raises("q", rotation_matrix, [1.0, 0.0, 0.0, 0.5])
    _raises("sign", error_function, Q0, 0)
    _raises("sign", Te, Q0, 2)
