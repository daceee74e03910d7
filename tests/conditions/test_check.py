"""Closed-form checks: a feasible set holds; a set violating one named condition fails exactly it."""

import json
import math

import pytest

from toolbox.conditions import (Bounds, CascadeGains, HybridOutputFeedbackGains, HybridPDGains, HybridSlidingGains,
                                NSBGains, OutputFeedbackGains, check, check_from_scenario)
from toolbox.control.observer import ExpOutputFeedbackGains
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, SlidingGains
from toolbox.errors import ToolboxInputError

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)
NL = NonlinearGains(40.0, 3.0, GainFunction("cosh", 0.1), GainFunction("cosh", 0.1), DecayFunction("1-tanh", 0.1))

FEASIBLE = {
    "3.5": SlidingGains(1.0, 2.0, 1.0),
    "3.9": ExpGains(1.0, 3.0, 0.1, 0.1),
    "3.10": NL,
    "3.11": ExpOutputFeedbackGains(150.0, 12.0, 600.0, 100.0, 0.05, 0.05, 0.05),
    "C3.2": OutputFeedbackGains(150.0, 12.0, 600.0, 100.0),
    "3.12": OutputFeedbackGains(150.0, 12.0, 600.0, 100.0),
    "4.1": HybridPDGains(1.0, 3.0, 0.1),
    "4.2": HybridSlidingGains(1.0, 2.0, 1.0, 0.1),
    "4.3": HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=None),
    "6.1": CascadeGains(),
    "6.2": CascadeGains(),
    "6.4": CascadeGains(),
    "6.5": CascadeGains(),
    "8": NSBGains(lam_o=5.0),
}


def _failed_required(v):
    return {c.name for c in v.conditions if c.required and not c.holds}


@pytest.mark.parametrize("theorem", list(FEASIBLE))
def test_known_feasible(theorem):
    v = check(theorem, FEASIBLE[theorem], B)
    assert v.feasible, str(v)
    d = v.to_dict()
    json.dumps(d)
    assert d["theorem"] == theorem and d["feasible"] is True
    for c in d["conditions"]:
        assert {"name", "equation", "value", "bound", "holds", "margin"} <= set(c)


# (theorem, gains, bounds, the one condition that must fail)
VIOLATIONS = [
    ("3.5", SlidingGains(0.01, 0.01, 1.0), Bounds(disturbance=0.05), "ultimate bound keeps eta sign"),
    ("3.9", ExpGains(1.0, 3.0, 0.1, 0.1), Bounds(w_d=0.01, disturbance=0.0017), "ultimate bound inside operating region"),
    ("3.10", NonlinearGains(10.0, 3.0, NL.alpha, NL.beta, NL.nu), B, "kp above triangulation threshold"),
    ("3.11", OutputFeedbackGains(100.0, 12.0, 600.0, 100.0), B, "kp above kp*"),
    ("3.11", OutputFeedbackGains(150.0, 12.0, 400.0, 100.0), B, "lp above lp*"),
    ("4.1", HybridPDGains(1.0, 3.0, 0.0, sign_feedback=True), B, "jump decrease"),
    ("4.2", HybridSlidingGains(1.0, 2.0, 1.0, 0.0, sign_feedback=True), B, "jump decrease"),
    ("4.3", HybridOutputFeedbackGains(100.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=None), B, "kp above kp*"),
    ("4.3", HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=0.5), B, "lambda below Q bound"),
    ("4.3", HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=None), Bounds(w_d=0.01, disturbance=0.001, delta_w=1.0, z_max=300.0), "observer reset decrease (lp above lp***)"),
    ("6.4", CascadeGains(kdt=0.01, gamma_t=0.01), Bounds(force=0.05), "translational ultimate bound in position region"),
    ("8", NSBGains(lam1=1.0, lam2=0.6, lam_o=5.0), B, "lambda_1 above 2 lambda_2 (collision avoidance active)"),
    ("8", NSBGains(lam_o=0.5), B, "task gain above lambda_o*"),
    # k_dM > k_dm raises lambda_o* of (8.60) from 2.3 to 8.9 (B below)
    ("8", NSBGains(lam_o=5.0, kd_max=40.0), B, "task gain above lambda_o*"),
    ("6.2", CascadeGains(kfp=1.0, kfd=0.05), Bounds(disturbance=0.05), "follower ultimate bound keeps eta sign"),
    ("6.5", CascadeGains(kdt=0.01), Bounds(force=0.05, residual=1.0), "residual below target"),
]


@pytest.mark.parametrize("theorem,gains,bounds,name", VIOLATIONS)
def test_violation_fails_exactly_that_condition(theorem, gains, bounds, name):
    v = check(theorem, gains, bounds)
    failed = {c.name for c in v.conditions if not c.holds}
    assert name in failed, str(v)
    assert _failed_required(v) <= {name}, str(v)
    assert failed - {name} <= {c.name for c in v.conditions if not c.required}


def test_thesis_kp_threshold_3_9_informational():
    # (B.91) re-derived: kp >= 4 (kd e^{k2 Delta^2} + j_M (Delta + beta_w))
    v = check("3.9", ExpGains(1.0, 3.0, 0.1, 0.1), B)
    c = v.condition("kp above triangulation threshold")
    assert c.bound == pytest.approx(4 * (3 * math.exp(0.1) + 4.35 * 1.01), rel=1e-12)
    assert not c.holds and not c.required and v.feasible


def test_P_bound_4_3_sqrt_extent():
    # (B.207): lambda < 2 sqrt(min{lp, kp}/j_M) -- the sqrt covers the ratio
    v = check("4.3", FEASIBLE["4.3"], B)
    assert v.condition("P positive definite").lambda_max == pytest.approx(2 * math.sqrt(120 / 4.35), rel=1e-12)


def test_delta_3_5_closed_form():
    v = check("3.5", SlidingGains(1.0, 2.0, 1.0), B)
    assert v.delta == pytest.approx(0.001 / 0.125)  # beta_d / min{gamma kq/8, kw}


def test_hysteresis_outside_its_interval_is_an_input_error():
    """The law's sigma in (0, 1) (4.10) is validated once, by the one gains class."""
    with pytest.raises(ToolboxInputError) as e:
        HybridPDGains(1.0, 3.0, 1.5)
    assert e.value.field == "sigma" and "(0, 1.0)" in e.value.problem
    with pytest.raises(ToolboxInputError) as e:
        HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.0, 0.5)
    assert e.value.field == "sigma"


def test_scenario_entry_and_errors():
    sc = {"spacecraft": {"inertia": [4.35, 4.33, 3.664]},
          "controller": {"law": "hybrid-output-feedback", "kp": 120.0, "kd": 12.0, "lp": 400.0, "ld": 100.0,
                         "delta": 0.5},
          "bounds": {"w_d": 0.01, "w_d_dot": 0.001, "disturbance": 0.001, "delta_w": 1.0}}
    # lam left out is the simulator's lam = 0 (criterion h eta~): the proof needs lambda > 0
    v0 = check_from_scenario(sc, tight=False)
    assert v0.theorem == "4.3" and not v0.feasible and v0.lam == 0.0
    best = check("4.3", HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=None), B).lam
    assert any(f"lam = None lets the check choose (it picks {best:.6g})" in n for n in v0.notes)
    sc["controller"]["lam"] = 0.25  # inside the Q bound 0.2816 of (B.224)
    v = check_from_scenario(sc, tight=False)
    assert v.theorem == "4.3" and v.feasible and v.lam == 0.25
    d = v.to_dict()
    assert d["delta"] > 0 and any("lambda_max" in c for c in d["conditions"])
    assert "Theorem 4.3" in str(v)
    bad = json.loads(json.dumps(sc))
    bad["bounds"]["disturbance"] = -1.0
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(bad, tight=False)
    assert e.value.field == "bounds.disturbance"
    bad["bounds"]["disturbance"] = 0.001
    bad["bounds"]["delta_w"] = 0.0
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(bad, tight=False)
    assert e.value.field == "bounds.delta_w"
    bad["bounds"]["delta_w"] = 1.0
    bad["controller"]["kq"] = 1.0
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(bad, tight=False)
    assert e.value.field == "controller.kq"
    sc2 = json.loads(json.dumps(sc))
    sc2["controller"] = {"law": "sliding", "kq": 1.0, "kw": 2.0, "gamma": 1.0}
    assert check_from_scenario(sc2, tight=False).theorem == "3.5"
    sc2["controller"]["theorem"] = "4.2"  # a hybrid theorem does not take the continuous law's gains
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(sc2, tight=False)
    assert e.value.field == "controller.theorem" and "does not apply to law 'sliding'" in e.value.problem
    sc2["controller"]["sigma"] = 0.1  # not a key of the sliding law
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(sc2, tight=False)
    assert e.value.field == "controller.sigma"
    sc2["controller"] = {"law": "pd+", "kp": 1.0, "kd": 3.0, "theorem": "3.9"}  # PD+ is (3.20) with k1 = k2 = 0
    assert check_from_scenario(sc2, tight=False).theorem == "3.9"


def test_psi_violation_leaves_no_residual():
    # psi <= 0 (B.140): the e_ew block of Q cannot be positive, so no residual exists; the
    # consequences (delta = inf) fail with it -- the one case where a violation is not isolated.
    v = check("3.11", OutputFeedbackGains(150.0, 12.0, 600.0, 25.0), B)
    assert not v.condition("psi positive (ld above ld*)").holds
    assert math.isinf(v.delta) and not v.feasible


# ---- Chapters 6 and 8 ------------------------------------------------------------------
def test_lambda_o_star_is_root_of_8_59():
    from toolbox.conditions.chapter8 import lambda_o_star, quadratic_8_59

    for g in (NSBGains(), NSBGains(kd=4.0, kd_max=9.0, kp_max=3.0, gamma=0.5)):
        lo = lambda_o_star(g, B)
        a = g.kd * B.task_err ** 2
        assert abs(quadratic_8_59(lo, g, B)) <= 1e-12 * a * lo * lo  # the positive root of (8.59)
        assert quadratic_8_59(1.01 * lo, g, B) > 0 > quadratic_8_59(0.99 * lo, g, B)
    # closed form at the defaults: a = 10, b = 2*10*1.1 = 22, c = 10*0.01 + 2 + 0.1*(1 + 1)*1 = 2.3
    assert lambda_o_star(NSBGains(), B) == pytest.approx((22 + math.sqrt(22 ** 2 + 4 * 10 * 2.3)) / 20, rel=1e-14)


def test_theorem_6_1_is_attitude_cascade():
    from toolbox.conditions.chapter6 import growth_bound_B248

    v = check("6.1", CascadeGains(kfp=2.0, kfd=3.0), B)
    assert v.feasible and v.delta is None
    assert not any("translational" in c.name for c in v.conditions)
    z = v.condition("interconnection linear growth (Assumption A.2)").value
    # (B.248): 1/2 [(1/Jx^2 + 1/Jy^2 + 1/Jz^2)(kfp^2 + 4 kfd^2)]^1/2
    assert z == pytest.approx(0.5 * math.sqrt(sum(1 / j ** 2 for j in (4.35, 4.33, 3.664)) * (4 + 36)), rel=1e-12)
    assert growth_bound_B248(2.0, 3.0, B.inertia) == z
    with pytest.raises(ToolboxInputError):
        CascadeGains(kfp=-1.0)
    with pytest.raises(ToolboxInputError):
        NSBGains(kd=10.0, kd_max=5.0)


def test_theorem_6_2_follower_sees_leader_residual():
    g = CascadeGains()
    v0 = check("6.2", g, Bounds(disturbance=0.001))
    v1 = check("6.2", g, Bounds(disturbance=0.002))
    # delta_f = (beta_d + zeta_V R_l)/q_fm is linear in beta_d (R_l is)
    assert v1.delta == pytest.approx(2 * v0.delta, rel=1e-12)
    assert v0.delta > check("3.5", SlidingGains(g.kp, g.kd, g.gamma), Bounds(disturbance=0.001)).delta
    # a leader violation is not isolated: zeta_V/q_fm >= 8 sqrt(5)/2 > 1 carries R_l into the follower
    v = check("6.2", CascadeGains(kp=0.01, kd=0.01, kfp=100.0, kfd=100.0), Bounds(disturbance=0.05))
    assert set(v.failed) == {"leader ultimate bound keeps eta sign", "follower ultimate bound keeps eta sign"}
