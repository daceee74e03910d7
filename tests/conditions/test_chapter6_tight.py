"""Tight certificates of Theorems 6.1-6.5 and the Theorem 6.3 check, certificate and simulation check."""

import math

import numpy as np
import pytest

from toolbox.conditions import Bounds, CascadeGains, certify, check, check_from_scenario, verify
from toolbox.conditions.certify_chapter6 import tight_translational_residual
from toolbox.conditions.chapter6_hybrid import interconnection_6_3
from toolbox.conditions.params import HybridFormationGains
from toolbox.control.gains import SlidingGains
from toolbox.errors import ToolboxInputError

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0, force=0.05)
# translation: 0.05 N with the Section 6.5.2 gains gives delta = 50 m, R = sqrt(1000) 50 = 1581 m < 2000 m
BT = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0, force=0.05, pos_err=2000.0)
KW = dict(seed=1, n_samples=800, n_starts=3)
J = np.diag([4.35, 4.33, 3.664])

# Section 6.5: leader and follower kp = 1, kd = 2 (6.1); kq = 1, kw = 2, gamma = 1 (6.2, 6.3);
# translation K_p = 0.1, K_d = 2, gamma = 0.01 (examples/formation_translation.toml)
THESIS = {"6.1": CascadeGains(), "6.2": CascadeGains(), "6.4": CascadeGains(kpt=0.1, kdt=2.0, gamma_t=0.01),
          "6.5": CascadeGains(kpt=0.1, kdt=2.0, gamma_t=0.01), "6.3": HybridFormationGains()}


@pytest.mark.parametrize("theorem", list(THESIS))
def test_thesis_gains_certify_and_tight_is_never_more_conservative(theorem):
    v = certify(theorem, THESIS[theorem], BT, **KW)
    assert v.feasible and v.conservatism["tight_feasible"], str(v)
    assert v.certificates and all(c.certified for c in v.certificates), [c.to_dict() for c in v.certificates]
    if v.delta is not None:
        assert v.delta_tight <= v.delta * (1 + 1e-9)


def test_6_1_tight_zeta_is_the_spectral_norm():
    g = CascadeGains(kfp=3.0, kfd=0.5)
    v = certify("6.1", g, B, **KW)
    exact = math.sqrt(9.0 + 4 * 0.25) / (2 * 3.664)  # (kfp^2 + 4 kfd^2)^1/2 / (2 j_m)
    assert v.conservatism["zeta_tight"] == pytest.approx(exact, rel=1e-6)
    # the closed form (B.248) uses ||J^-1||_F >= ||J^-1||_2: never below the tight value
    closed = 0.5 * math.sqrt(np.sum(np.linalg.inv(J) ** 2) * 10.0)
    assert v.conservatism["zeta_closed"] == pytest.approx(closed, rel=1e-12)
    assert v.conservatism["zeta_ratio"] == pytest.approx(closed / exact, rel=1e-6) and closed > exact


@pytest.mark.parametrize("ks,kp,sigma,expected", [
    (2.0, 0.001, 0.05, 0.05 / (2 * math.sqrt(0.001 * 1.999))),  # k_d > 2 gamma k_p: vertex
    (1.0, 1.0, 0.05, 0.05),  # k_d <= 2 gamma k_p: sigma / k_d
    (0.01, 0.01, 0.05, 5.0),
])
def test_translational_tight_residual_closed_form(ks, kp, sigma, expected):
    assert tight_translational_residual(ks, kp, sigma) == pytest.approx(expected, rel=1e-12)
    assert tight_translational_residual(ks, kp, sigma) <= sigma / min(ks, kp) * (1 + 1e-12)
    # seeded brute force over the residual set k_s a^2 + k_p b^2 <= sigma a
    a = np.linspace(0, sigma / ks, 200001)
    b2 = np.maximum(0.0, sigma * a - ks * a * a) / kp
    assert math.sqrt(np.max(a * a + b2)) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("theorem", ["6.4", "6.5"])
def test_translational_certify_matches_exact_value(theorem):
    g = THESIS[theorem]  # k_d = 2 > 2 gamma k_p = 0.002
    v = certify(theorem, g, B, **KW)
    assert v.delta == pytest.approx(0.05 / 0.001, rel=1e-12)  # sigma / min{k_d, gamma k_p}
    assert v.delta_tight == pytest.approx(0.05 / (2 * math.sqrt(0.001 * 1.999)), rel=1e-6)


def test_6_4_tight_admits_what_the_closed_form_rejects_and_rejects_the_infeasible():
    b = Bounds(force=0.05, pos_err=10.0)
    g = CascadeGains(kpt=0.1, kdt=2.0, gamma_t=0.01)  # closed R = sqrt(1000) 50 > 10; tight 0.559 sqrt(1000)=17.7
    v = certify("6.4", g, Bounds(force=0.005, pos_err=10.0), **KW)
    assert not v.feasible and v.conservatism["tight_feasible"]
    bad = certify("6.4", CascadeGains(kdt=0.01, gamma_t=0.01), b, **KW)  # delta = 5 = tight, R = 50 > 10
    assert not bad.feasible and not bad.conservatism["tight_feasible"]
    assert bad.delta_tight == pytest.approx(5.0, rel=1e-6)


def test_6_2_infeasible_does_not_certify_and_tight_residual_below_closed():
    g = CascadeGains(kfp=1.0, kfd=0.05)
    v = certify("6.2", g, Bounds(disturbance=0.3), **KW)
    assert not v.feasible and not v.conservatism["tight_feasible"]
    assert v.conservatism["R_follower_tight"] > math.sqrt(2.0)
    ok = certify("6.2", CascadeGains(), B, **KW)
    assert ok.conservatism["zeta_V_tight"] == pytest.approx(0.5 * math.sqrt(1 + 16), rel=1e-6)
    assert ok.conservatism["delta_leader_tight"] <= check("3.5", SlidingGains(), B).delta
    # the follower flow matrix: the tight minimum eigenvalue is never below the closed form's (Lemma 3.1)
    cq = next(c for c in ok.certificates if "flow matrix" in c.name)
    assert cq.margin >= ok.condition("follower Q positive definite (Assumption A.6)").value * (1 - 1e-8)


def test_6_3_closed_form_constants():
    g = HybridFormationGains()
    k = interconnection_6_3(g, B)
    # V_0 = 1/2 4.35 (1 + 1/2)^2 + 2 = 6.894375; delta_l = 0.001/0.125 = 0.008 (V_delta tiny)
    assert k["V_max"] == pytest.approx(0.5 * 4.35 * 1.5 ** 2 + 2.0, rel=1e-12)
    assert k["A"] == pytest.approx(math.sqrt(2 * k["V_max"] / 3.664), rel=1e-12)
    Ew = k["A"] + 0.5
    B_lt = 4.35 * (0.001 + 0.26 * Ew) + 4.35 * (0.01 + Ew) * 0.51 + 0.5 + 2 * k["A"]
    assert k["B_ltau"] == pytest.approx(B_lt, rel=1e-12)
    assert k["interconnection"] == pytest.approx(4.35 / 3.664 * (0.001 + B_lt), rel=1e-12)
    assert k["delta_s"] == pytest.approx(0.008 + (0.001 + k["interconnection"]) / 0.125, rel=1e-12)
    v = check("6.3", g, B)
    assert v.feasible and v.delta == pytest.approx(k["delta_s"], rel=1e-15)
    t = certify("6.3", g, B, **KW)
    # flow matrices: tight minimum eigenvalue >= the closed form's 1/8 (Lemma 4.1 on h eta >= 0)
    for cname, vname in (("leader flow matrix Q(x) (B.194)", "leader flow decrease matrix positive"),
                         ("follower flow matrix Q_f(x) (B.272)", "follower Q positive definite")):
        c = next(c for c in t.certificates if c.name == cname)
        assert c.certified and c.margin >= v.condition(vname).value * (1 - 1e-8)
    # interconnection and residual: tight <= closed (the closed form bounds every term)
    assert t.conservatism["interconnection_tight"] <= k["interconnection"] and t.delta_tight <= v.delta


@pytest.mark.parametrize("gains,name", [
    (HybridFormationGains(sigma=1.5, sigma_f=0.1), "leader hysteresis below switching limit"),
    (HybridFormationGains(kfq=0.5, sigma_f=0.6), "follower hysteresis below switching limit"),
])
def test_6_3_violation_fails_that_condition_and_does_not_certify(gains, name):
    v = certify("6.3", gains, B, **KW)
    assert not v.feasible and [c.name for c in v.conditions if c.required and not c.holds] == [name]
    assert not v.conservatism["tight_feasible"]


def test_6_3_residual_target_tight_vs_closed():
    b = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0, residual=10.0)
    v = certify("6.3", HybridFormationGains(), b, **KW)
    assert not v.feasible  # closed delta_s = 119.5 > 10
    assert v.conservatism["tight_feasible"] and v.delta_tight < 10.0
    # the tight interconnection is the law's own torque, below the term-by-term bound (B.268)-(B.269)
    assert v.conservatism["interconnection_tight"] < v.conservatism["interconnection_closed"]


def test_6_3_feedforward_leaves_only_the_disturbance():
    k = interconnection_6_3(HybridFormationGains(leader_torque_feedforward=True), B)
    assert k["interconnection"] == pytest.approx(4.35 / 3.664 * 0.001, rel=1e-12)
    v = certify("6.3", HybridFormationGains(leader_torque_feedforward=True), B, **KW)
    # max |J_f R J_l^-1 d| over |d| <= beta_d is j_fM beta_d / j_lm
    assert v.conservatism["interconnection_tight"] == pytest.approx(4.35 / 3.664 * 0.001, rel=1e-6)


def _rotation_scenario(**follower):
    F = {"q": [-0.866, 0.5, 0.0, 0.0], "normalize": True, "w": [0.8, -0.2, 1.0], "kq": 1.0, "kw": 2.0, "gamma": 1.0,
         "sigma": 0.1}
    F.update(follower)
    return {"kind": "formation", "mode": "rotation",
            "leader": {"q": [0.5, 0.5, 0.5, 0.5], "w": [0.8, -0.2, 0.05], "kq": 1.0, "kw": 2.0, "gamma": 1.0,
                       "sigma": 0.1},
            "follower": F, "reference": {"type": "chapter6"}, "relative_reference": {"type": "chapter6"},
            "simulation": {"t_final": 20.0}, "bounds": {"disturbance": 0.001, "w_d": 0.01, "w_d_dot": 0.001}}


def test_check_from_formation_rotation_scenario_is_theorem_6_3():
    v = check_from_scenario(_rotation_scenario())
    assert v.theorem == "6.3" and v.feasible
    assert v.gains["kfq"] == 1.0 and v.gains["sigma_f"] == 0.1
    v2 = check_from_scenario(_rotation_scenario(kq=3.0, sigma=3.5))
    assert v2.failed == ["follower hysteresis below switching limit"]
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(_rotation_scenario(kw=-1.0))
    assert e.value.field == "follower.kw"


def test_check_6dof_scenario_selects_6_3_by_theorem():
    sc = _rotation_scenario()
    sc.update({"mode": "6dof", "controller": {"law": "sliding", "K_p": 0.1, "K_d": 2.0, "gamma": 0.01}})
    sc["follower"].update({"mass": 100.0, "rho": [0.0, -100.0, 0.0], "rho_d": [0.0, -1000.0, 500.0]})
    assert check_from_scenario(sc).theorem == "6.4"
    sc["controller"]["theorem"] = "6.3"
    assert check_from_scenario(sc).theorem == "6.3"


def test_verify_6_3_flows_and_jumps():
    r = verify("6.3", HybridFormationGains(), B, runs=3, seed=2, t_final=20.0)
    assert r.solution_check_failures == 0 and r.jumps > 0 and r.jump_violations == 0
    assert r.v_increase_violations == 0, r.details["violations"]
    assert r.details["jump_decrease_margin"] <= 0.0  # every jump decreased V by >= 2 sigma
    assert 0 < r.details["max_interconnection"] <= r.details["interconnection_bound"]
    assert r.prediction_holds


def test_verify_6_3_without_disturbance_feedforward_converges_into_ball():
    b = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.0, delta_w=1.0)
    r = verify("6.3", HybridFormationGains(leader_torque_feedforward=True), b, runs=2, seed=3, t_final=30.0, ball=0.05)
    assert r.details["max_interconnection"] == 0.0 and r.v_increase_violations == 0
    assert r.prediction_holds and r.max_final_norm < 0.05


@pytest.mark.parametrize("theorem", ["6.1", "6.2", "6.4", "6.5", "6.3"])
def test_wrong_gains_class_raises_naming_gains(theorem):
    wrong = HybridFormationGains() if theorem != "6.3" else CascadeGains()
    for fn in (check, certify):
        with pytest.raises(ToolboxInputError) as e:
            fn(theorem, wrong, B)
        assert e.value.field == "gains"


def test_scenario_leader_inertia_and_feedforward_reach_the_check():
    sc = _rotation_scenario(torque_feedforward=True, inertia=[4.35, 4.33, 3.664])
    sc["leader"]["inertia"] = [6.0, 5.0, 5.5]
    v = check_from_scenario(sc)
    # interconnection (j_fM/j_lm) beta_d with the leader's j_lm = 5 and the follower's j_fM = 4.35
    assert v.condition("interconnection uniformly bounded").value == pytest.approx(4.35 / 5.0 * 0.001, rel=1e-12)
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(_rotation_scenario(torque_feedforward="yes"))
    assert e.value.field == "follower.torque_feedforward"
