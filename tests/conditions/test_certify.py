"""Tight certificates: solver status + NumPy recheck, never more conservative than the closed form."""

import math

import numpy as np
import pytest

from toolbox.conditions import (Bounds, ExpOutputFeedbackGains, HybridOutputFeedbackGains, HybridPDGains, HybridSlidingGains, OutputFeedbackGains,
                                certify, check, design)
from toolbox.conditions.certificate import lmi_max_lambda
from toolbox.conditions.chapter4 import lmi_P_4_3, lp_triple_star, lp_triple_star_tight
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)
NL = NonlinearGains(40.0, 3.0, GainFunction("cosh", 0.1), GainFunction("cosh", 0.1), DecayFunction("1-tanh", 0.1))

CASES = [
    ("3.5", SlidingGains(1.0, 2.0, 1.0)),
    ("3.9", ExpGains(1.0, 3.0, 0.1, 0.1)),
    ("3.11", ExpOutputFeedbackGains(150.0, 12.0, 600.0, 100.0, 0.05, 0.05, 0.05)),
    ("4.3", HybridOutputFeedbackGains(120.0, 12.0, 400.0, 100.0, 0.1, 0.5, lam=None)),
    ("3.10", NL),
    ("4.1", HybridPDGains(1.0, 3.0, 0.1)),
    ("4.2", HybridSlidingGains(1.0, 2.0, 1.0, 0.1)),
]


@pytest.mark.parametrize("theorem,gains", CASES)
def test_tight_never_more_conservative(theorem, gains):
    v = certify(theorem, gains, B, seed=1, n_samples=1500, n_starts=4)
    assert v.certificates
    for c in v.certificates:
        assert c.status in ("optimal", "optimal_inaccurate", "infeasible", "solver_error", "recheck_failed")
        assert c.solver and c.solver_version and c.tolerances
    assert all(c.certified for c in v.certificates), [c.to_dict()["status"] for c in v.certificates]
    # residual: tight <= closed form; lambda: tight >= closed form
    assert v.delta_tight <= v.delta * (1 + 1e-9)
    for c in v.conditions:
        if c.lambda_max is not None and c.lambda_max_tight is not None:
            assert c.lambda_max_tight >= c.lambda_max * (1 - 1e-9)
    if theorem not in ("3.5", "4.2"):
        cl = v.certificates[0]
        # the closed-form lambda bound of the flow matrix must not exceed the certified one
        assert 1.0 / cl.margin >= v.conservatism["lambda_max_closed"] * (1 - 1e-6)
    d = v.to_dict()
    assert "certificates" in d and "conservatism" in d


def test_3_5_tight_residual_matches_exact_reduction():
    v = certify("3.5", SlidingGains(1.0, 2.0, 1.0), B)
    c = v.certificates[0]
    assert c.recheck_ok and abs(c.margin - c.recheck_value) <= 1e-4 * (1 + c.recheck_value)
    assert v.conservatism["residual_ratio"] >= 1.0


def test_lmi_P_matches_closed_form():
    # (B.207): on the inertia box the LMI lambda equals 2 sqrt(min{kp, lp}/j_M) (to solver tolerance)
    c = lmi_P_4_3(120.0, 400.0, B)
    assert c.certified
    assert c.margin == pytest.approx(2 * math.sqrt(120.0 / B.j_M), rel=1e-4)


def test_lmi_statuses_distinct():
    # infeasible: P0 = -I can never be made >= eps I by lambda * 0
    c = lmi_max_lambda("infeasible", [-np.eye(2)], [np.zeros((2, 2))])
    assert c.status == "infeasible" and not c.certified


def test_lp_triple_star_tight_below_closed():
    assert lp_triple_star_tight(100.0, 0.3, 0.5, B) <= lp_triple_star(120.0, 100.0, 0.3, 0.5, B) + 1e-9


def test_design_meets_conditions():
    for th in ("3.5", "3.9", "4.3", "3.11"):
        b = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0, residual=0.01 if th == "3.5" else None)
        g, v = design(th, b)
        assert v.feasible, str(v)
    g, v = design("3.5", Bounds(disturbance=0.001, residual=0.01), objective="lmi")
    assert v.feasible and v.delta <= 0.01


# ---- Theorems 3.10, 4.1, 4.2: same acceptance tests as the others -------------------------
@pytest.mark.parametrize("theorem,gains", CASES[-3:])
def test_certify_known_feasible_new(theorem, gains):
    v = certify(theorem, gains, B, seed=2, n_samples=1000, n_starts=3)
    assert v.feasible and v.conservatism["tight_feasible"] is True, str(v)
    assert all(c.certified for c in v.certificates)


# (theorem, gains, bounds, the one condition that fails, tight_feasible)
CERT_VIOLATIONS = [
    # 3.10: kp below the triangulation threshold of (B.109); the tight P(x) of (B.105) needs no such threshold
    ("3.10", NonlinearGains(10.0, 3.0, NL.alpha, NL.beta, NL.nu), B, "kp above triangulation threshold", True),
    ("4.1", HybridPDGains(1.0, 3.0, 0.0, sign_feedback=True), B, "jump decrease", False),
    ("4.2", HybridSlidingGains(1.0, 2.0, 1.0, 0.0, sign_feedback=True), B, "jump decrease", False),
]


@pytest.mark.parametrize("theorem,gains,bounds,name,tight_ok", CERT_VIOLATIONS)
def test_certify_violation_fails_exactly_that_condition(theorem, gains, bounds, name, tight_ok):
    v = certify(theorem, gains, bounds, seed=2, n_samples=1000, n_starts=3)
    failed_req = {c.name for c in v.conditions if c.required and not c.holds}
    assert failed_req == {name}, str(v)
    assert v.conservatism["tight_feasible"] is tight_ok, str(v)


def test_tight_superset_of_closed_form_3_10():
    # closed-form feasible => tight feasible, on a kp sweep; and the tight set is strictly larger
    closed, tight = [], []
    for kp in (8.0, 15.0, 25.0, 40.0, 80.0):
        g = NonlinearGains(kp, 3.0, NL.alpha, NL.beta, NL.nu)
        v = certify("3.10", g, B, seed=0, n_samples=600, n_starts=2)
        closed.append(v.feasible)
        tight.append(v.conservatism["tight_feasible"])
        assert v.delta_tight <= v.delta * (1 + 1e-9)
    assert all(t for c, t in zip(closed, tight) if c)
    assert sum(tight) > sum(closed)


def test_4_1_flow_is_corollary_3_1():
    # Corollary 4.2: the flow conditions of 4.1 are those of Theorem 3.9 with k1 = k2 = 0 (= C3.1)
    v41 = certify("4.1", HybridPDGains(1.0, 3.0, 0.1), B, seed=1, n_samples=800, n_starts=3)
    v31 = certify("C3.1", PDPlusGains(1.0, 3.0), B, seed=1, n_samples=800, n_starts=3)
    assert v41.delta_tight == pytest.approx(v31.delta_tight, rel=1e-9)
    assert v41.linearized.decay_rate == pytest.approx(v31.linearized.decay_rate, rel=1e-12)
