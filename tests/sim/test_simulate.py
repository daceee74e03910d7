"""Single-run simulator (toolbox.sim.simulate): Table 5.2, solver consistency, python-control export.

Reference values: Table 5.2 of the thesis and the independently measured values in
docs/findings.md ("Numbers reproduced independently").
"""

import math

import control
import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from toolbox.attitude.quaternion import from_euler
from toolbox.control.gains import PDPlusGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

Q_SIM3 = from_euler(30, -130, 150, degrees=True)
W_SIM3 = np.array([-0.01, 0.04, 0.02])  # docs/findings.md: the sign lost in Table 5.2, kept by Fig. 5.10


def _pd(sign):
    return ClosedLoop(controller=Controller(gains=PDPlusGains(kp=1.0, kd=2.0), equilibrium=sign))


# ---------------------------------------------------------------------------
# Table 5.2 (PD+, kp = 1, kd = 2, 30 s, regulation to the identity; P = J_p = int tau^T tau)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name, q0, w0, thesis_plus, thesis_minus",
    [
        ("sim 1: roll 180", [0.0, 1.0, 0.0, 0.0], [0.01, 0.0, 0.0], 0.3358, 0.2923),
        ("sim 3: (30, -130, 150)", Q_SIM3, W_SIM3, 0.3015, 0.3109),
    ],
)
def test_table_5_2_against_thesis(name, q0, w0, thesis_plus, thesis_minus):
    # thesis Table 5.2 printed values; tolerance 0.5 % (measured: 0.3357 / 0.2922, 0.3014 / 0.3109)
    p = simulate(_pd("+"), q0, w0, 30.0)
    m = simulate(_pd("-"), q0, w0, 30.0)
    assert (p.sign, m.sign) == (1, -1)
    assert p.J_p == pytest.approx(thesis_plus, rel=5e-3)
    assert m.J_p == pytest.approx(thesis_minus, rel=5e-3)


@pytest.mark.parametrize(
    "name, q0, w0, notes_plus, notes_minus",
    [
        ("sim 1", [0.0, 1.0, 0.0, 0.0], [0.01, 0.0, 0.0], 0.3357, 0.2922),
        ("sim 2: pitch 90", from_euler(0, 90, 0, degrees=True), [0.01, 0.0, 0.0], 0.1402, 0.2205),
        ("sim 3", Q_SIM3, W_SIM3, 0.3014, 0.3109),
    ],
)
def test_table_5_2_against_notes(name, q0, w0, notes_plus, notes_minus):
    # docs/findings.md values (4 digits, so 1e-3 relative).  Sim 2: the thesis prints P- = 0.2221;
    # 0.2205 is what (3.15) gives -- a documented difference of 0.7 %, not hidden here.
    p = simulate(_pd("+"), q0, w0, 30.0)
    m = simulate(_pd("-"), q0, w0, 30.0)
    assert p.J_p == pytest.approx(notes_plus, rel=1e-3)
    assert m.J_p == pytest.approx(notes_minus, rel=1e-3)


def test_table_5_2_sim2_differs_from_print():
    m = simulate(_pd("-"), from_euler(0, 90, 0, degrees=True), [0.01, 0.0, 0.0], 30.0)
    assert abs(m.J_p - 0.2221) / 0.2221 > 5e-3  # the printed P- is not reproduced (docs/findings.md)


def test_functionals_equal_integrals_of_output():
    # J_q, J_w, J_p are integrated as states (2.124); they must equal the quadrature of their
    # integrands over a dense output (cumulative Simpson at dt = 0.01 s: error ~1e-9)
    t = np.linspace(0, 30, 3001)
    tr = simulate(_pd("-"), Q_SIM3, W_SIM3, 30.0, t_eval=t)
    eps = tr.q_err[:, 1:]
    np.testing.assert_allclose(tr.x[:, 11], cumulative_simpson(np.sum(eps**2, 1), x=tr.t, initial=0), atol=1e-7)
    np.testing.assert_allclose(tr.x[:, 12], cumulative_simpson(np.sum(tr.w**2, 1), x=tr.t, initial=0), atol=1e-7)
    np.testing.assert_allclose(tr.x[:, 13], cumulative_simpson(np.sum(tr.tau**2, 1), x=tr.t, initial=0), atol=1e-7)
    assert tr.functionals == {"J_q": tr.J_q, "J_w": tr.J_w, "J_p": tr.J_p}
    assert tr.t[-1] == 30.0 and tr.t_final == 30.0


def test_t_eval_always_ends_at_t_final():
    tr = simulate(_pd("+"), Q_SIM3, W_SIM3, 5.0, t_eval=[0.0, 1.0, 2.0])
    np.testing.assert_array_equal(tr.t, [0.0, 1.0, 2.0, 5.0])


# ---------------------------------------------------------------------------
# solvers
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["pd+", "sliding"])
def test_rk4_and_rk45_agree(law):
    ctrl = Controller(gains=PDPlusGains(1.0, 2.0)) if law == "pd+" else Controller(law="sliding", gains=SlidingGains())
    loop = ClosedLoop(controller=ctrl, reference=Reference.sinusoid())
    a = simulate(loop, Q_SIM3, W_SIM3, 20.0, solver="RK45")
    b = simulate(loop, Q_SIM3, W_SIM3, 20.0, solver="RK4", dt=0.01)
    assert a.sign == b.sign
    # measured relative differences ~1e-8 (RK45 at 1e-9 vs RK4 at dt = 0.01 s); bound 1e-6
    for k in ("J_q", "J_w", "J_p"):
        assert b.functionals[k] == pytest.approx(a.functionals[k], rel=1e-6), k
    np.testing.assert_allclose(b.x[-1, :11], a.x[-1, :11], atol=1e-8)


def test_rk4_fourth_order_convergence():
    # error vs a DOP853 reference at 1e-13; halving dt divides it by 2^4 = 16
    # (measured ratios 16.5, 16.2, 16.1 for dt = 0.2 -> 0.025); band [14, 18]
    loop = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)), reference=Reference.sinusoid())
    ref = simulate(loop, Q_SIM3, W_SIM3, 20.0, solver="DOP853", rtol=1e-13, atol=1e-13)
    errs = []
    for dt in (0.2, 0.1, 0.05, 0.025):
        tr = simulate(loop, Q_SIM3, W_SIM3, 20.0, solver="RK4", dt=dt)
        assert tr.solver["steps"] == round(20.0 / dt)
        errs.append(np.abs(tr.x[-1, :14] - ref.x[-1, :14]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((14.0 <= ratios) & (ratios <= 18.0)), ratios


def test_rk4_record_every():
    loop = _pd("+")
    full = simulate(loop, Q_SIM3, W_SIM3, 2.0, solver="RK4", dt=0.01)
    thin = simulate(loop, Q_SIM3, W_SIM3, 2.0, solver="RK4", dt=0.01, record_every=10)
    assert len(full.t) == 201 and len(thin.t) == 21
    np.testing.assert_array_equal(thin.x, full.x[::10])
    np.testing.assert_array_equal(thin.tau, full.tau[::10])


def test_trajectory_tau_is_the_law_torque():
    # regulation PD+: tau = -kp s eps/2 - kd w at every recorded sample, for both solvers
    for solver in ("RK45", "RK4"):
        tr = simulate(_pd("-"), Q_SIM3, W_SIM3, 5.0, solver=solver)
        # without noise the law sees the integrated state itself, not a renormalised copy
        np.testing.assert_allclose(tr.tau, -1.0 * tr.sign * tr.q[:, 1:] / 2 - 2.0 * tr.w, rtol=0, atol=1e-15)
        assert np.abs(np.linalg.norm(tr.q, axis=1) - 1.0).max() > 0.0  # (so the two readings differ)


@pytest.mark.parametrize("solver", ["RK45", "RK4"])
def test_callable_disturbance_equals_parametric(solver):
    # Disturbance(torque=callable) is documented for "anything else"; a constant callable must
    # act exactly like Disturbance(constant=c), whatever the solver.  Under (3.15) the loop
    # settles at eps = 2 c / s (see test_laws), so the two final states must agree to ~1e-8.
    c = np.array([1e-3, -2e-3, 5e-4])
    par = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)), disturbance=Disturbance(constant=c))
    cal = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)),
                     disturbance=Disturbance(torque=lambda t, q, w: c))
    a = simulate(par, Q_SIM3, W_SIM3, 100.0, solver=solver)
    b = simulate(cal, Q_SIM3, W_SIM3, 100.0, solver=solver)
    np.testing.assert_allclose(a.q_err[-1, 1:], 2 * c / a.sign, rtol=1e-5)
    np.testing.assert_allclose(b.x[-1, :7], a.x[-1, :7], atol=1e-8)


def test_sign_override_and_shortest_default():
    # sim 3 has eta(0) = -0.1209 < 0, so "shortest" picks the negative equilibrium
    loop = ClosedLoop()
    assert simulate(loop, Q_SIM3, W_SIM3, 1.0).sign == -1
    assert simulate(loop, Q_SIM3, W_SIM3, 1.0, sign=1).sign == 1


# ---------------------------------------------------------------------------
# python-control export
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["pd+", "sliding"])
def test_to_nlsys_matches_simulate(law):
    ctrl = Controller(gains=PDPlusGains(1.0, 2.0)) if law == "pd+" else Controller(law="sliding", gains=SlidingGains())
    loop = ClosedLoop(controller=ctrl, reference=Reference.sinusoid(),
                      disturbance=Disturbance(constant=[1e-3, 0.0, -1e-3]))
    te = np.linspace(0.0, 20.0, 6)
    tr = simulate(loop, Q_SIM3, W_SIM3, 20.0, t_eval=te, rtol=1e-11, atol=1e-11)
    sys = loop.to_nlsys(sign=tr.sign)
    assert isinstance(sys, control.NonlinearIOSystem)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (11, 3, 10)
    resp = control.input_output_response(
        sys, te, U=0.0, X0=tr.x[0, :11], solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-11)
    )
    # measured agreement ~6e-12 (states) and ~9e-12 (torque); bound 1e-6
    np.testing.assert_allclose(resp.outputs[:7].T, tr.x[:, :7], atol=1e-6)
    np.testing.assert_allclose(resp.outputs[7:].T, tr.tau, atol=1e-6)
    np.testing.assert_allclose(resp.states.T, tr.x[:, :11], atol=1e-6)
    # the input is an extra disturbance torque: the RHS responds to it through J^-1
    x = tr.x[3, :11]
    u = np.array([0.1, -0.2, 0.05])
    dx = sys.dynamics(te[3], x, u) - sys.dynamics(te[3], x, np.zeros(3))
    np.testing.assert_allclose(dx[4:7], np.linalg.solve(loop.body.J_B, u), atol=1e-15)


def test_to_nlsys_with_callable_disturbance_is_not_silently_dropped():
    # CONVENTIONS 7: never a quiet wrong answer.  A Disturbance(torque=callable) must either be
    # part of the exported system (then it matches simulate) or the export must refuse it.
    c = np.array([2e-3, -1e-3, 1e-3])
    loop = ClosedLoop(controller=Controller(gains=PDPlusGains(1.0, 2.0)),
                      disturbance=Disturbance(torque=lambda t, q, w: c))
    te = np.linspace(0.0, 40.0, 5)
    tr = simulate(loop, Q_SIM3, W_SIM3, 40.0, t_eval=te, rtol=1e-11, atol=1e-11)
    try:
        sys = loop.to_nlsys(sign=tr.sign)
    except Exception as exc:  # refusing is acceptable if it names the field
        from toolbox.errors import ToolboxInputError

        assert isinstance(exc, ToolboxInputError) and exc.field.startswith("disturbance")
        return
    resp = control.input_output_response(sys, te, U=0.0, X0=tr.x[0, :11],
                                         solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-11))
    np.testing.assert_allclose(resp.outputs[:7].T, tr.x[:, :7], atol=1e-6)
