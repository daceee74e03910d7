"""Linear models at the equilibrium (toolbox.interop.linear): CasADi Jacobians, margins, root locus.

Reference values: closed forms of PD+ (3.15) linearized at q~ = [s, 0] ((5.22)-(5.24)):
A = [[0, s/2 I], [-s kp/2 J^-1, -kd J^-1]], and the per-axis loop (kd s + kp/4)/(J_i s^2) of a
diagonal inertia, whose phase margin is atan(4 kd w_c / kp) at |L(j w_c)| = 1.
"""

import math

import control
import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.gains import PDPlusGains, SlidingGains
from toolbox.control.hybrid import law_spec
from toolbox.control.law import Controller
from toolbox.errors import ToolboxInputError
from toolbox.interop import linearize, loop_transfer, open_loop, root_locus, stability_margins
from toolbox.sim.reference import Reference
from toolbox.symbolic.closed_loop import closed_loop_model

BODY = RigidBody([4.35, 4.33, 3.664])  # Section 2.8.1
KP, KD = 1.0, 2.0  # Table 5.2's PD+ gains


@pytest.mark.parametrize("eq, s", [("+", 1), ("-", -1)])
def test_linearize_is_the_symbolic_jacobian_and_hurwitz(eq, s):
    ctrl = Controller("pd+", PDPlusGains(KP, KD), equilibrium=eq)
    lin = linearize(BODY, ctrl)
    assert isinstance(lin, control.StateSpace)
    assert lin.state_labels == ["eps[0]", "eps[1]", "eps[2]", "w[0]", "w[1]", "w[2]"]
    assert lin.input_labels == ["tau_d[0]", "tau_d[1]", "tau_d[2]"]
    # minimal: controllable and observable with all 6 states
    assert np.linalg.matrix_rank(control.ctrb(lin.A, lin.B)) == 6
    assert np.linalg.matrix_rank(control.obsv(lin.A, lin.C)) == 6
    # the chart Jacobian A_z of the symbolic closed loop, evaluated directly
    law, p, c = ctrl.packed()
    A_z = np.array(closed_loop_model(law, tuple(c))["A_z"](np.zeros(6), p, float(s), BODY.J_B))
    np.testing.assert_allclose(lin.A, A_z, atol=1e-15)
    # the closed form of PD+ (3.15)
    Ji = np.linalg.inv(BODY.J_B)
    A = np.block([[np.zeros((3, 3)), s / 2 * np.eye(3)], [-s * KP / 2 * Ji, -KD * Ji]])
    np.testing.assert_allclose(lin.A, A, atol=1e-15)
    np.testing.assert_allclose(lin.B[3:], Ji, atol=1e-15)
    ev = np.linalg.eigvals(lin.A)
    assert np.max(ev.real) < -0.19  # measured -0.194 (the slowest axis)


def test_linearize_sliding_and_known_disturbance():
    lin = linearize(BODY, Controller("sliding", SlidingGains(), equilibrium="+"))
    assert np.max(np.linalg.eigvals(lin.A).real) < 0
    known = linearize(BODY, Controller("pd+", PDPlusGains(KP, KD), equilibrium="+", disturbance_known=True))
    assert np.all(known.B == 0.0)  # (3.14) cancels tau_d


def test_closing_the_open_loop_gives_the_closed_loop():
    for ctrl in (Controller("pd+", PDPlusGains(KP, KD), equilibrium="-"),
                 Controller("sliding", SlidingGains(kq=2.0, kw=1.0, gamma=0.5), equilibrium="+")):
        L = open_loop(BODY, ctrl)
        lin = linearize(BODY, ctrl)
        np.testing.assert_allclose(L.A - L.B @ L.C, lin.A, atol=1e-14)
        for axis in range(3):  # each loop-at-a-time channel closes to the same 6 eigenvalues
            Li = loop_transfer(BODY, ctrl, axis)
            np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Li.A - Li.B @ Li.C)),
                                       np.sort_complex(np.linalg.eigvals(lin.A)), atol=1e-12)


def test_hybrid_mode_linearization_is_pd_plus_at_h():
    a = linearize(BODY, law_spec("hybrid-pd+", {"kp": KP, "kd": KD}), mode=-1)
    b = linearize(BODY, Controller("pd+", PDPlusGains(KP, KD), equilibrium="-"))
    np.testing.assert_allclose(a.A, b.A, atol=0)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_pd_plus_margins_finite_and_positive(axis):
    ctrl = Controller("pd+", PDPlusGains(KP, KD), equilibrium="+")
    m = stability_margins(BODY, ctrl, axis)
    J = BODY.J_B[axis, axis]
    # |L(jw)| = 1 for L = (kd s + kp/4) / (J s^2):  J^2 w^4 - kd^2 w^2 - kp^2/16 = 0
    wc = math.sqrt((KD**2 + math.sqrt(KD**4 + J**2 * KP**2 / 4)) / (2 * J**2))
    assert m["gain_crossover"] == pytest.approx(wc, rel=1e-6)  # 0.4754 rad/s for J = 4.35
    assert m["phase_margin"] == pytest.approx(math.degrees(math.atan(4 * KD * wc / KP)), rel=1e-6)  # 75.3 deg
    assert 0 < m["phase_margin"] < 180
    # the phase -180 + atan(4 kd w / kp) never reaches -180: the gain margin is infinite (positive)
    assert m["gain_margin"] == math.inf


def test_root_locus_at_unit_gain_is_the_closed_loop():
    ctrl = Controller("pd+", PDPlusGains(KP, KD), equilibrium="+")
    rl = root_locus(BODY, ctrl, 0, gains=np.array([0.0, 1.0, 4.0]))
    np.testing.assert_allclose(np.sort_complex(rl.loci[1]), np.sort_complex(np.linalg.eigvals(linearize(BODY, ctrl).A)),
                               atol=1e-9)
    # gain 0 opens axis 0: its double integrator (2 roots at 0) beside the 4 closed roots of axes 1, 2
    assert np.sum(np.abs(rl.loci[0]) < 1e-6) == 2
    assert np.all(rl.loci[2].real < 0)  # higher gain stays stable


def test_linear_models_refuse_what_they_cannot_represent():
    with pytest.raises(ToolboxInputError) as e:
        linearize(BODY, Controller("pd+", equilibrium="+"), Reference.sinusoid())
    assert e.value.field == "reference"
    with pytest.raises(ToolboxInputError) as e:
        linearize(BODY, law_spec("output-feedback"))
    assert e.value.field == "law"
    with pytest.raises(ToolboxInputError) as e:
        loop_transfer(BODY, Controller("pd+", equilibrium="+"), axis=3)
    assert e.value.field == "axis"
