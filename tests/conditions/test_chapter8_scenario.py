"""Theorem 8 from a reconfiguration scenario (check) and its tight level (certify)."""

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolbox.conditions import certify, check, check_from_scenario
from toolbox.conditions.chapter8 import LFC_WEIGHTS, lambda_o_star, margin_8_58, quadratic_8_59, verify_reconfigurations
from toolbox.conditions.params import Bounds, NSBGains
from toolbox.errors import ToolboxInputError

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def dynamic():
    return tomllib.loads((EX / "reconfiguration_dynamic.toml").read_text())


def _cond(v, name):
    return next(c for c in v.conditions if c.name == name)


def test_dynamic_example_maps_to_theorem_8(dynamic):
    v = check_from_scenario(copy.deepcopy(dynamic))
    assert v.theorem == "8"
    # K_p = 0.8, K_d = 1, Gamma = 1, lambda_o = 0.5: (8.60) at the default bounds (|p~| = 1, |p~_dot| = 0.1,
    # sigma~ = 1): a = 1, b = 2.2, c = 0.01 + 0.2 + 1.8 = 2.01, lambda_o* = (2.2 + sqrt(4.84 + 8.04)) / 2 = 2.894
    c = _cond(v, "task gain above lambda_o*")
    assert c.bound == pytest.approx((2.2 + math.sqrt(4.84 + 8.04)) / 2) and not c.holds and not v.feasible
    # followers from standstill: |f(0)| per axis = (m Gamma + K_d) Lambda_r |rho_desired - rho(0)|_inf,
    # follower 2: 101 * 0.1 * 70 = 707 N; no force limit in this example, so informational
    f = _cond(v, "commanded force at t0 within the limit")
    assert f.value == pytest.approx(707.0) and not f.required
    # the closest pair at t0: followers 2-3, |(-15, -40, 5) - (0, -40, 0)| = sqrt(250) = 15.81 m > d = 10 m
    s = _cond(v, "initial separation above d")
    assert s.value == pytest.approx(math.sqrt(250.0)) and s.bound == 10.0 and s.holds
    assert v.gains["lam1"] == LFC_WEIGHTS[0] and v.gains["lam2"] == LFC_WEIGHTS[1]


def test_saturation_and_separation_are_conditions(dynamic):
    raw = copy.deepcopy(dynamic)
    raw["controller"]["saturation"] = "axis"
    raw["controller"]["f_max"] = 27.0
    v = check_from_scenario(raw)
    f = _cond(v, "commanded force at t0 within the limit")
    assert f.required and f.bound == 27.0 and not f.holds  # 707 N commanded against 27 N: saturation acts
    k = _cond(v, "k_o at or above the braking k_o")
    assert k.value == 0.15 and k.bound == pytest.approx(0.2155) and not k.required and not k.holds
    raw["followers"][1]["rho"] = [-5.0, -40.0, 0.0]  # 5 m from follower 3
    assert not _cond(check_from_scenario(raw), "initial separation above d").holds


def test_variable_gain_meets_its_condition_by_construction():
    raw = tomllib.loads((EX / "reconfiguration_static.toml").read_text())
    raw["avoidance"]["task"] = "static-variable"
    raw["bounds"] = {"pos_err": 2.0, "vel_err": 0.5, "task_err": 0.5}
    v = check_from_scenario(raw)
    c = _cond(v, "task gain above lambda_o*")
    assert c.value == pytest.approx(c.bound + 1.0)  # lambda_o = lambda_o* + delta, delta = 1 (Section 8.5)


def test_bad_bounds_name_the_field(dynamic):
    raw = copy.deepcopy(dynamic)
    raw["bounds"] = {"pos_er": 1.0}
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(raw)
    assert e.value.field == "bounds.pos_er"


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_norm_form_8_59_bounds_the_vector_form_8_58(seed):
    # wherever (8.59) holds at the norms of a state, the vector form (8.58) holds at that state (gamma = 1)
    rng = np.random.default_rng(seed)
    g = NSBGains(kp=rng.uniform(0.1, 2), kd=rng.uniform(0.1, 3), gamma=1.0)
    p, q = rng.normal(size=3) * rng.uniform(0, 2), rng.normal(size=3) * rng.uniform(0, 1)
    r = rng.normal(size=3)
    r /= np.linalg.norm(r)
    s = rng.uniform(0.1, 3.0)
    b = Bounds(pos_err=float(np.linalg.norm(p)), vel_err=float(np.linalg.norm(q)), task_err=s)
    lam = lambda_o_star(g, b) * rng.uniform(1.0, 3.0)
    assert quadratic_8_59(lam, g, b) >= -1e-9
    assert margin_8_58(lam, g, p, q, s, r) >= -1e-9


def test_certify_8_tight_threshold_below_the_closed_form():
    g, b = NSBGains(kp=0.8, kd=1.0, gamma=1.0, lam_o=2.85), Bounds(pos_err=1.0, vel_err=0.1, task_err=1.0)
    v = certify("8", g, b)
    cert = v.certificates[0]
    lo_c, lo_t = v.conservatism["lambda_o_star_closed"], v.conservatism["lambda_o_star_tight"]
    assert lo_c == pytest.approx(2.894, abs=1e-3) and lo_t < lo_c
    # the closed form fails at 2.85, the tight worst case admits it
    assert not check("8", g, b).feasible and v.conservatism["tight_feasible"] and cert.certified
    # the tight threshold is a zero of the worst case: just below it some state violates (8.58)
    from toolbox.conditions.chapter8 import _worst_8_58

    assert _worst_8_58(lo_t * 0.99, g, b, np.random.default_rng(1), 3000)[0] < 0.0
    assert _worst_8_58(lo_t * 1.01, g, b, np.random.default_rng(1), 3000)[0] > 0.0


G_85 = NSBGains(kp=0.8, kd=1.0, gamma=1.0, lam_o=0.5)  # Section 8.5's K_p, K_d, Gamma, lambda_o


def test_verify_reconfigurations_unsaturated_keeps_d():
    r = verify_reconfigurations(G_85, runs=3, seed=0)
    assert r["runs"] == 3 and len(r["min_distance"]) == 3 and r["below_d"] == []
    assert r["worst"] == pytest.approx(10.127, abs=1e-3)  # measured; >= d = 10 m, and the spheres were used
    with pytest.raises(ToolboxInputError, match="k_o"):
        verify_reconfigurations(G_85, runs=1, k_o="auto")


@pytest.mark.slow
def test_fifty_saturated_random_reconfigurations_auto_k_o_against_the_thesis_k_o():
    # 27 N per axis, 50 random 5-10 follower reconfigurations (measured): with the thesis's k_o = 0.15,
    # 5 runs end below d (worst 7.81 m); with k_o = "auto" (0.2155 s/m) 49 keep d and one does not:
    # seed 0, leader - follower 8 at 9.953 m, 8 s after its sphere covered it, from where a control
    # keeps 15.07 m (pair_escape_bounds): a shortfall of (8.7), not of the sphere size
    auto = verify_reconfigurations(G_85, runs=50, seed=0, saturation="axis", k_o="auto")
    thesis = verify_reconfigurations(G_85, runs=50, seed=0, saturation="axis", k_o=0.15)
    assert all(k == pytest.approx(0.2155) for k in auto["k_o"])
    assert [b["seed"] for b in auto["below_d"]] == [0] and auto["worst"] == pytest.approx(9.953, abs=1e-3)
    assert auto["below_d"][0]["pair"] == ["leader", "follower 8"]
    assert len(thesis["below_d"]) == 5 and thesis["worst"] == pytest.approx(7.813, abs=1e-3)


def test_verify_8_runs_closed_loop_random_reconfigurations():
    """verify("8", nsb={"reconfigurations": n}): (8.7) on the plant, unsaturated, keeps d in every run."""
    from toolbox.conditions import Bounds, NSBGains, verify

    r = verify("8", NSBGains(), Bounds(), runs=2, nsb={"reconfigurations": 3})
    rec = r.details["reconfigurations"]
    assert rec["runs"] == 3 and len(rec["min_distance"]) == 3
    assert rec["worst"] >= rec["d"] and rec["below_d"] == []
    with pytest.raises(ToolboxInputError, match="nsb.reconfigurations"):
        verify("8", NSBGains(), Bounds(), runs=1, nsb={"reconfigurations": -1})
