"""Seeded Monte Carlo check of the predictions (200 runs per simulable theorem)."""

import pytest

from toolbox.conditions import (Bounds, ExpOutputFeedbackGains, CascadeGains, HybridOutputFeedbackGains, HybridPDGains, HybridSlidingGains,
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


def test_verify_rejects_unknown_theorem():
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError) as e:  # 3.2 is registered (known disturbance) but has no simulation check
        verify("3.2", CascadeGains(), B, runs=1)
    assert e.value.field == "theorem"


# ---------------------------------------------------------------------------
# Chapter 4 hybrid laws, Section 3.4 output feedback, Theorem 6.4 (compiled fixed-step RK4)
# ---------------------------------------------------------------------------
# feasible gains: 4.1/4.2 as in the Chapter 3 tests (kp = kq = 1, sigma = 0.1); 4.3, C3.2 from
# toolbox.conditions.design (margin 5 %); 3.11/3.12 with k1 = k2 = k3 = 0.05 (check: feasible).
BT = Bounds(force=0.01, pos_err=1.0, vel_err=0.1)  # Theorem 6.4: sigma = 0.01 N
HOF = HybridOutputFeedbackGains(kp=38.77, kd=2.3751, lp=61.2155, ld=19.4758, sigma=0.1, delta=0.5, lam=None)
OF_EXP = ExpOutputFeedbackGains(kp=45.0, kd=3.0, lp=80.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05)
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
    ("4.3", HybridOutputFeedbackGains(kp=20.0, kd=2.3751, lp=61.2155, ld=19.4758, sigma=0.1, delta=0.5, lam=None), B,
     "kp above kp*", False),
    ("3.11", ExpOutputFeedbackGains(kp=45.0, kd=3.0, lp=40.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05), B, "lp above lp*", False),
    # psi < 0 (l_d below l_d*): the observer term of (B.139) is positive -- the behaviour does break
    ("C3.2", OutputFeedbackGains(kp=39.15, kd=2.42, lp=62.0, ld=3.0), B, "psi positive (ld above ld*)", True),
    ("3.12", ExpOutputFeedbackGains(kp=45.0, kd=1.0, lp=80.0, ld=12.0, k1=0.05, k2=0.05, k3=0.05), B,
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


# ---------------------------------------------------------------------------
# Chapter 6 cascades (6.1, 6.2), the I^2 translational law (6.5), NSB (Theorem 8)
# ---------------------------------------------------------------------------
from toolbox.conditions import NSBGains  # noqa: E402

G6 = CascadeGains()  # thesis gains: kq = 1, kw = 2, gamma = 1 for leader and follower
G65 = CascadeGains(kpt=10.0, kdt=50.0, gamma_t=0.5, m_f=100.0)
B65 = Bounds(force=0.01, pos_err=1.0, vel_err=0.1)  # a_d = 0.01 N: delta = a_d / min{gamma kp, kd} = 0.002
G8 = NSBGains(lam_o=5.0)  # lambda_o* = 2.3 (8.60) at the default bounds: delta_L = 2.7


def test_verify_6_1_cascade_200_runs():
    r = verify("6.1", G6, B, runs=200, seed=2024)
    assert r.feasible and r.delta == 0.05
    # leader (B.10) V_dot = -kd |e_lw|^2 <= 0 everywhere; |g(x) x2| <= zeta |x2| (B.248) at every sample
    assert r.v_increase_violations == 0 and r.runs_with_violation == 0, r.details["violations"]
    assert r.details["max_growth_margin"] <= 0.0 and r.details["zeta"] == pytest.approx(0.87627, rel=1e-4)
    assert r.entered == r.stayed == r.ended_inside == r.runs and r.assumption_3_1_violations == 0
    assert r.details["max_final_sync_error"] < 1e-2  # (6.1)-(6.2) converge (UGAS)
    assert r.prediction_holds


def test_verify_6_2_cascade_200_runs():
    r = verify("6.2", G6, B, runs=200, seed=2024)
    assert r.feasible
    # chapter6: delta_f = (beta_d + zeta_V R_l)/q_fm, zeta_V = sqrt(17)/2, q_fm = 1/8, R_l = sqrt(2.175/0.5) 0.008
    assert r.delta == pytest.approx((0.001 + 0.5 * 17 ** 0.5 * (2.175 / 0.5) ** 0.5 * 0.008) / 0.125, rel=1e-9)
    assert r.details["b254"]["c"] == 1.0 and r.details["b254"]["delta"] < r.delta  # (B.254) as printed
    assert r.v_increase_violations == 0 and r.runs_with_violation == 0, r.details["violations"]
    assert r.details["max_Vdot_outside"] < 0.0
    assert r.entered == r.stayed == r.ended_inside == r.runs and r.assumption_3_1_violations == 0
    assert r.prediction_holds


def test_verify_6_5_i2_200_runs():
    r = verify("6.5", G65, B65, runs=200, seed=2024)
    assert r.feasible and r.delta == pytest.approx(0.002, rel=1e-12) and r.R == r.delta
    assert r.details["lyapunov_vs_trajectory"] < 1e-12  # (B.285) here == TranslationalTrajectory.lyapunov
    assert r.v_increase_violations == 0 and r.details["max_Vdot_outside"] < 0.0
    assert r.entered == r.stayed == r.ended_inside == r.runs and r.max_final_norm <= r.delta
    assert r.prediction_holds


def test_verify_8_nsb_200_runs():
    r = verify("8", G8, Bounds(), runs=200, seed=2024)
    assert r.feasible and r.details["lambda_o_margin_delta_L"] == pytest.approx(2.7, rel=1e-12)
    rv = r.details["rate_violations"]
    assert rv["formation (8.31)-(8.33)"] == 0 and rv["avoidance (8.46)"] == 0 and r.v_increase_violations == 0
    assert r.details["min_formation_rate"] >= 0.1  # Euler: -ln(1 - L dt)/dt >= L
    assert r.details["runs_with_activation"] == r.runs and r.jumps > 0  # avoidance exercised in every run
    assert r.jump_violations == 0 and r.details["min_8_59_margin"] > 0.0  # (8.59) at every active sample
    assert r.solution_check_failures == 0 and r.details["min_distance"] >= r.details["min_distance_allowance"]
    assert r.entered == r.stayed == r.ended_inside == r.runs
    assert r.prediction_holds


INFEASIBLE_CH6_8 = [
    # (theorem, gains, bounds, failed condition, prediction breaks?)
    ("6.2", G6, Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.005), "follower ultimate bound keeps eta sign", False),
    ("6.5", G65, Bounds(force=0.01, residual=0.001), "residual below target", False),
    # lambda_o < lambda_o*: (8.59) fails at every activation; the kinematic loop still avoids and converges
    ("8", NSBGains(lam_o=0.5), Bounds(), "task gain above lambda_o*", True),
]


@pytest.mark.parametrize("theorem,gains,bounds,failed,breaks", INFEASIBLE_CH6_8, ids=[c[0] for c in INFEASIBLE_CH6_8])
def test_verify_ch6_8_infeasible(theorem, gains, bounds, failed, breaks):
    r = verify(theorem, gains, bounds, runs=10, seed=3)
    assert not r.feasible and failed in r.failed_conditions, r.failed_conditions
    assert r.v_increase_violations == 0 and r.entered == r.stayed == r.runs
    if breaks:
        assert r.jump_violations == r.jumps > 0 and r.details["min_8_59_margin"] < 0 and not r.prediction_holds
        assert r.solution_check_failures == 0  # no distance below d (minus one CLIK step)
    else:  # closed form conservative: the simulated behaviour keeps the prediction
        assert r.prediction_holds


def test_verify_6_1_infeasible_gains_are_rejected_at_input():
    # Theorem 6.1's conditions are kp, kd, kfp, kfd > 0, which CascadeGains enforces
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError):
        CascadeGains(kfd=0.0)


def test_verify_8_overlapping_spheres_can_collide():
    # outside the theorem's setting (one sphere covers the follower at a time): nearest-obstacle
    # selection ignores a second overlapping sphere, and distances fall below d by more than a step
    r = verify("8", G8, Bounds(), runs=50, seed=3, nsb={"separated": False})
    assert r.details["overlapping_spheres_runs"] > 0 and r.solution_check_failures > 0
    assert r.jump_violations == 0 and r.v_increase_violations == 0


def test_verify_options_belong_to_their_theorem():
    with pytest.raises(TypeError):
        verify("6.4", G65, B65, runs=1, i2={"k1": 0.1})
    with pytest.raises(TypeError):
        verify("8", G8, Bounds(), runs=1, nsb={"radius": 3.0})
