"""python-control blocks (toolbox.interop.blocks): the interconnected loop equals the simulators.

Reference values: the toolbox's own simulators (toolbox.simulate at rtol = atol = 1e-11 and the
hybrid engine), which the thesis tables test elsewhere; agreement bound 1e-6 (measured ~1e-11).
"""

import math

import control
import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.attitude.quaternion import from_euler
from toolbox.control.gains import GainFunction, NonlinearGains, PDPlusGains
from toolbox.control.hybrid import law_spec
from toolbox.control.law import Controller
from toolbox.errors import ToolboxInputError
from toolbox.interop import (
    closed_loop_system,
    initial_state,
    law_system,
    plant_system,
    signals,
)
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

BODY = RigidBody([4.35, 4.33, 3.664])  # Section 2.8.1
Q_SIM3 = from_euler(30, -130, 150, degrees=True)
W_SIM3 = np.array([-0.01, 0.04, 0.02])
TOL = dict(rtol=1e-11, atol=1e-11)


def _response(sys, te, x0):
    return control.input_output_response(sys, te, U=0.0, X0=x0, solve_ivp_kwargs=TOL)


def test_signal_names():
    p = plant_system(BODY)
    assert p.input_labels == signals("tau", 3) + signals("tau_d", 3)
    assert p.state_labels == ["q[0]", "q[1]", "q[2]", "q[3]", "w[0]", "w[1]", "w[2]"]
    c = law_system(Controller(equilibrium="+"), BODY)
    assert c.output_labels == ["tau[0]", "tau[1]", "tau[2]"] and c.nstates == 0


def test_plant_is_euler_equation():
    # J w_dot = tau + tau_d - w x J w (2.83), q_dot = T(q) w (2.82), at a random point
    rng = np.random.default_rng(4)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, tau, tau_d = rng.normal(size=(3, 3))
    dx = plant_system(BODY).dynamics(0.0, np.concatenate((q, w)), np.concatenate((tau, tau_d)))
    J = BODY.J_B
    np.testing.assert_allclose(J @ dx[4:7], tau + tau_d - np.cross(w, J @ w), atol=1e-14)
    assert abs(q @ dx[0:4]) < 1e-15  # the kinematics keep |q| constant


@pytest.mark.parametrize("case", ["pd+", "pd+nonlinear-cosh", "pd+-minus-sinusoid"])
def test_interconnect_reproduces_simulate(case):
    if case == "pd+":
        ctrl, ref, dist = Controller("pd+", PDPlusGains(1.0, 2.0), equilibrium="+"), None, None
    elif case == "pd+nonlinear-cosh":  # Table 3.1: alpha = cosh, nu = 1 - tanh
        gains = NonlinearGains(kp=1.8, kd=3.0, alpha=GainFunction("cosh", k=1.0))
        ctrl, ref, dist = Controller("pd+nonlinear", gains, equilibrium="+"), None, Disturbance(constant=[1e-3, 0, 0])
    else:
        ctrl = Controller("pd+", PDPlusGains(1.0, 2.0), equilibrium="-", disturbance_known=True)
        ref, dist = Reference.sinusoid(), Disturbance(constant=[1e-3, -2e-3, 0], amplitude=[1e-3, 0, 0],
                                                      frequency=[0.1, 0, 0])
    loop = ClosedLoop(BODY, ctrl, ref if ref is not None else Reference(), dist)
    te = np.linspace(0.0, 20.0, 6)
    tr = simulate(loop, Q_SIM3, W_SIM3, 20.0, t_eval=te, **TOL)
    sys = closed_loop_system(BODY, ctrl, ref, dist)
    r = _response(sys, te, initial_state(sys, Q_SIM3, W_SIM3, ref))
    # measured ~2e-11 (states) and ~1e-11 (torque)
    np.testing.assert_allclose(r.outputs[:7].T, tr.x[:, :7], atol=1e-6)
    np.testing.assert_allclose(r.outputs[7:].T, tr.tau, atol=1e-6)
    assert np.max(np.abs(tr.x[-1, 4:7] - tr.x[0, 4:7])) > 1e-3  # the run moved


@pytest.mark.parametrize("law, q0, h", [
    ("hybrid-pd+", [0.0, 1.0, 0.0, 0.0], 1),          # eta = 0 at the boundary: h = +1 flows to +1
    ("hybrid-sliding", Q_SIM3, -1),                   # eta(0) = -0.12: the h = -1 mode
])
def test_hybrid_mode_block_reproduces_jump_free_run(law, q0, h):
    spec = law_spec(law)
    te = np.linspace(0.0, 15.0, 4)
    tr = simulate_hybrid_attitude(BODY, spec, q0, W_SIM3, 15.0, h0=h, t_eval=te, rtol=1e-11, atol=1e-11)
    assert tr.jumps == 0  # a flow block is one mode: compare a run that never jumps
    sys = closed_loop_system(BODY, spec, mode=h)
    r = _response(sys, tr.t, initial_state(sys, q0, W_SIM3))
    np.testing.assert_allclose(r.outputs[:7].T, tr.x[:, :7], atol=1e-6)
    np.testing.assert_allclose(r.outputs[7:].T, tr.tau, atol=1e-6)


@pytest.mark.parametrize("law", ["output-feedback", "output-feedback-exp"])
def test_output_feedback_block_has_observer_states_and_reproduces_engine(law):
    spec = law_spec(law)
    q0 = from_euler(40, 20, -30, degrees=True)
    w0 = [0.02, -0.01, 0.01]
    te = np.linspace(0.0, 5.0, 6)
    tr = simulate_hybrid_attitude(BODY, spec, q0, w0, 5.0, h0=1, t_eval=te, rtol=1e-11, atol=1e-11)
    ctrl = law_system(spec, BODY, sign=1)
    assert ctrl.state_labels == signals("qe", 4) + signals("z", 3)
    assert ctrl.input_labels == signals("q", 4) + signals("qd", 4)  # no rate input: output feedback
    sys = closed_loop_system(BODY, spec, sign=1)
    assert sys.nstates == 18
    r = _response(sys, tr.t, initial_state(sys, q0, w0))
    np.testing.assert_allclose(r.outputs[:7].T, tr.x[:, :7], atol=1e-6)
    np.testing.assert_allclose(r.outputs[7:10].T, tr.tau, atol=1e-6)
    assert sys.output_labels[10:] == signals("w_hat", 3)
    np.testing.assert_allclose(r.states[11:15].T, tr.q_e, atol=1e-6)  # the observer estimate q_IE
    np.testing.assert_allclose(r.states[15:18].T, tr.z, atol=1e-6)


def test_supervisor_region_block_is_the_region_law():
    # region p = 1 of Figure 4.1 is PD+ (kp = 4, kd = 5) with h = -1: the Chapter 3 PD+ block at s = -1
    spec = law_spec("supervisor")
    sup = law_system(spec, BODY, mode=1)
    pd = law_system(Controller("pd+", PDPlusGains(4.0, 5.0), equilibrium="-"), BODY)
    u = np.concatenate((Q_SIM3, W_SIM3, [1, 0, 0, 0], np.zeros(3)))
    tau = sup.output(0.0, [], u)
    np.testing.assert_allclose(tau, pd.output(0.0, [], u), atol=0)
    assert np.linalg.norm(tau) > 0.1


def test_sign_and_mode_errors_name_the_field():
    with pytest.raises(ToolboxInputError) as e:
        law_system(Controller(), BODY)  # "shortest" depends on the initial state
    assert e.value.field == "sign"
    with pytest.raises(ToolboxInputError) as e:
        law_system(Controller(equilibrium="-"), BODY, sign=1)
    assert e.value.field == "sign"
    with pytest.raises(ToolboxInputError) as e:
        law_system(law_spec("hybrid-pd+"), BODY, mode=0)
    assert e.value.field == "mode"
    with pytest.raises(ToolboxInputError) as e:
        law_system(law_spec("supervisor"), BODY, mode=4)
    assert e.value.field == "mode"


def test_to_nlsys_respects_fixed_equilibrium():
    # at q = -1 the "-" loop is the designed equilibrium: no eigenvalue in the right half plane.
    # Forcing s = +1 there shows the unstable root (-kd + sqrt(kd^2 + J_i kp)) / (2 J_i) per axis.
    kp, kd = 1.0, 2.0
    x_minus = np.array([-1.0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0])
    minus = ClosedLoop(BODY, Controller("pd+", PDPlusGains(kp, kd), equilibrium="-")).to_nlsys()
    ev = np.linalg.eigvals(control.linearize(minus, x_minus, np.zeros(3)).A)
    assert np.max(ev.real) < 1e-9
    assert np.sum(ev.real < -0.1) == 6  # the 6 attitude-rate modes; the rest are the eta and q_d rows (0)
    wrong = ClosedLoop(BODY, Controller("pd+", PDPlusGains(kp, kd))).to_nlsys(sign=1)
    ev = np.linalg.eigvals(control.linearize(wrong, x_minus, np.zeros(3)).A).real
    Ji = np.diag(BODY.J_B)
    np.testing.assert_allclose(np.sort(ev)[-3:], np.sort((-kd + np.sqrt(kd**2 + Ji * kp)) / (2 * Ji)), rtol=1e-9)
    with pytest.raises(ToolboxInputError) as e:
        ClosedLoop(BODY, Controller(equilibrium="-")).to_nlsys(sign=1)
    assert e.value.field == "sign"
    # a state-dependent selector chooses from q0: sim 3 has eta(0) < 0, so "shortest" gives s = -1
    a = ClosedLoop(BODY, Controller()).to_nlsys(q0=Q_SIM3, w0=W_SIM3)
    b = ClosedLoop(BODY, Controller()).to_nlsys(sign=-1)
    x = np.concatenate((Q_SIM3, W_SIM3, [1, 0, 0, 0]))
    np.testing.assert_array_equal(a.dynamics(0.0, x, np.zeros(3)), b.dynamics(0.0, x, np.zeros(3)))
    assert math.isfinite(float(a.dynamics(0.0, x, np.zeros(3))[4]))
