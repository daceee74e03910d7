"""Seeded Monte Carlo check of the predictions (200 runs per simulable theorem)."""

import pytest

from toolbox.conditions import (Bounds, CascadeGains, HybridOutputFeedbackGains, HybridPDGains, HybridSlidingGains,
                                OutputFeedbackGains, verify)
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, SlidingGains

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)
NL = NonlinearGains(40.0, 3.0, GainFunction("cosh", 0.1), GainFunction("cosh", 0.1), DecayFunction("1-tanh", 0.1))


@pytest.mark.slow
@pytest.mark.parametrize("theorem,gains", [("3.5", SlidingGains(1.0, 2.0, 1.0)), ("3.9", ExpGains(1.0, 3.0, 0.1, 0.1)),
                                           ("3.10", NL)])
def test_verify_feasible_200_runs(theorem, gains):
    r = verify(theorem, gains, B, runs=200, seed=2024)
    assert r.feasible
    assert r.v_increase_violations == 0, r
    assert r.entered == r.runs and r.stayed == r.runs and r.ended_inside == r.runs, r
    assert r.prediction_holds


def test_verify_infeasible_reports_failed_condition():
    # residual outside the region (closed form) -- simulation shows the prediction is conservative
    r = verify("3.9", ExpGains(1.0, 3.0, 0.1, 0.1), Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.0017), runs=10, seed=1)
    assert not r.feasible and "ultimate bound inside operating region" in r.failed_conditions
    assert r.v_increase_violations == 0  # behaviour does not break
    d = r.to_dict()
    assert d["prediction_holds"] is True


def test_verify_rejects_unsimulable():
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError):
        verify("6.1", CascadeGains(), B, runs=1)


# ---------------------------------------------------------------------------
# Chapter 4 hybrid laws, Section 3.4 output feedback, Theorem 6.4 (compiled fixed-step RK4)
# ---------------------------------------------------------------------------
# feasible gains: 4.1/4.2 as in the Chapter 3 tests (kp = kq = 1, sigma = 0.1); 4.3, C3.2 from
# toolbox.conditions.design (margin 5 %); 3.11/3.12 with k1 = k2 = k3 = 0.05 (check: feasible).
BT = Bounds(force=0.01, pos_err=1.0, vel_err=0.1)  # Theorem 6.4: sigma = 0.01 N
HOF = HybridOutputFeedbackGains(kp=38.77, kd=2.3751, lp=61.2155, ld=19.4758, sigma=0.1, delta_q=0.5)
OF_EXP = OutputFeedbackGains(kp=45.0, kd=3.0, lp=80.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05)
OF = OutputFeedbackGains(kp=39.15, kd=2.42, lp=62.0, ld=9.834)
FAST = dict(dt=0.05, record_every=2)  # RK4 at 0.05 s: the fastest closed-loop mode is ~5 1/s

FEASIBLE = [
    ("4.1", HybridPDGains(1.0, 3.0, 0.1), B, dict(t_final=40.0, **FAST)),
    ("4.2", HybridSlidingGains(1.0, 2.0, 1.0, 0.1), B, dict(t_final=40.0, **FAST)),
    ("4.3", HOF, B, dict(t_final=30.0, **FAST)),
    ("3.11", OF_EXP, B, dict(t_final=30.0, **FAST)),
    ("C3.2", OF, B, dict(t_final=30.0, **FAST)),
    ("3.12", OF_EXP, B, dict(t_final=30.0, **FAST)),
    ("6.4", CascadeGains(kpt=10.0, kdt=50.0, gamma_t=0.5, m_f=100.0), BT, dict(t_final=100.0, dt=0.1, record_every=5)),
]


@pytest.mark.slow
@pytest.mark.parametrize("theorem,gains,bounds,kw", FEASIBLE, ids=[c[0] for c in FEASIBLE])
def test_verify_new_theorems_feasible_200_runs(theorem, gains, bounds, kw):
    r = verify(theorem, gains, bounds, runs=200, seed=2024, **kw)
    assert r.feasible, r.failed_conditions
    assert r.delta > 0 and r.R >= r.delta
    assert r.v_increase_violations == 0 and r.runs_with_violation == 0, r
    assert r.details["max_Vdot_outside"] < 0.0  # the flow check saw samples outside B_delta
    assert r.entered == r.runs and r.stayed == r.runs and r.ended_inside == r.runs, r
    assert r.max_final_norm <= r.delta
    assert r.solution_check_failures == 0, r.details["solution_failures"]
    assert r.jump_violations == 0 and r.runs_with_jump_violation == 0, r
    if theorem.startswith("4."):
        assert r.jumps > 0  # the jump check is exercised (h0 = +-1 at random, q0 uniform on S^3)
        assert r.details["jump_decrease_margin"] < 0.0
    else:
        assert r.jumps == 0
    if theorem == "4.3":
        assert r.details["jump_kinds"].get("h", 0) > 0 and r.details["jump_kinds"].get("reset", 0) > 0
    if theorem in ("3.11", "C3.2", "3.12"):
        # runs start in {Y <= c_m rho^2}: |e_w| <= Delta and eta, eta_eb >= delta_q are then invariant
        assert r.region_exits == 0 and r.assumption_3_1_violations == 0, r.details["region"]
    assert r.prediction_holds


INFEASIBLE = [
    # (theorem, gains, bounds, failed condition, prediction breaks?)
    ("4.1", HybridPDGains(1.0, 3.0, 0.1), Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.003),
     "ultimate bound inside operating region", False),
    ("4.2", HybridSlidingGains(1.0, 2.0, 1.0, 0.1), Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, residual=0.004),
     "residual below target", False),
    ("4.3", HybridOutputFeedbackGains(kp=20.0, kd=2.3751, lp=61.2155, ld=19.4758, sigma=0.1, delta_q=0.5), B,
     "kp above kp*", False),
    ("3.11", OutputFeedbackGains(kp=45.0, kd=3.0, lp=40.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05), B, "lp above lp*", False),
    # psi < 0 (l_d below l_d*): the observer term of (B.139) is positive -- the behaviour does break
    ("C3.2", OutputFeedbackGains(kp=39.15, kd=2.42, lp=62.0, ld=3.0), B, "psi positive (ld above ld*)", True),
    ("3.12", OutputFeedbackGains(kp=45.0, kd=1.0, lp=80.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05), B,
     "phi positive (kd above kd*)", False),
    ("6.4", CascadeGains(kpt=10.0, kdt=50.0, gamma_t=0.5, m_f=100.0), Bounds(force=2.0, pos_err=1.0, vel_err=0.1),
     "translational ultimate bound in position region", False),
]


@pytest.mark.parametrize("theorem,gains,bounds,failed,breaks", INFEASIBLE, ids=[c[0] for c in INFEASIBLE])
def test_verify_new_theorems_infeasible(theorem, gains, bounds, failed, breaks):
    kw = dict(t_final=100.0, dt=0.1, record_every=5) if theorem == "6.4" else dict(t_final=30.0, **FAST)
    r = verify(theorem, gains, bounds, runs=10, seed=3, **kw)
    assert not r.feasible and failed in r.failed_conditions, r.failed_conditions
    assert r.solution_check_failures == 0 and r.jump_violations == 0
    if breaks:
        assert r.v_increase_violations > 0 and r.details["max_Vdot_outside"] > 0.0
        assert r.entered < r.runs and not r.prediction_holds
    else:  # the closed-form condition is conservative: the simulated behaviour keeps the prediction
        assert r.v_increase_violations == 0 and r.entered == r.runs == r.stayed
        assert r.prediction_holds and r.to_dict()["prediction_holds"] is True


def test_verify_hybrid_without_disturbance_checks_flows_everywhere():
    # Theorem 4.1 (known/no disturbance): V_dot = -kd |e_w|^2 <= 0 on all of C (B.178), no residual
    r = verify("4.1", HybridPDGains(1.0, 3.0, 0.1), Bounds(w_d=0.01, w_d_dot=0.001), runs=10, seed=5, t_final=80.0,
               **FAST)
    assert r.details["delta_flow"] == 0.0 and r.delta == r.details["ball"] == 0.05
    assert r.v_increase_violations == 0 and r.jump_violations == 0 and r.jumps > 0
    assert r.entered == r.runs and r.prediction_holds


def test_verify_rejects_bad_runs_and_keywords():
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError):
        verify("4.2", HybridSlidingGains(), B, runs=0)
    with pytest.raises(TypeError):
        verify("4.2", HybridSlidingGains(), B, runs=1, solver="RK45")
