"""`check` that gives advice and says whether it covers the scenario.

* Advice thresholds are exact: one gain moved just past its threshold makes the condition (or
  the whole verdict) hold, just short of it keeps it failing.
* The saturation coverage bound (largest per-axis torque over the sublevel set of V that holds
  the initial state) is never beaten by independently sampled states of that set, evaluated with
  the compiled law of the simulator.
* Exit codes 0/1/2 and informational rows that never read as failures.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from toolbox.cli import main
from toolbox.conditions import check
from toolbox.conditions.advice import advise
from toolbox.conditions.api import check_from_scenario
from toolbox.conditions.params import Bounds, HybridOutputFeedbackGains, OutputFeedbackGains
from toolbox.control.gains import PDPlusGains, SlidingGains
from toolbox.core.laws import law_torque, lyapunov

EPS = 1e-8

CASES = [
    ("4.3", HybridOutputFeedbackGains(lam=None), Bounds(disturbance=0.01)),
    ("4.3", HybridOutputFeedbackGains(kp=30.0, lp=60.0, lam=None), Bounds(disturbance=0.001)),
    ("C3.2", OutputFeedbackGains(kp=20.0, kd=5.0, lp=50.0, ld=40.0), Bounds(disturbance=0.01)),
    ("C3.1", PDPlusGains(1.0, 4.0), Bounds(disturbance=0.05, delta_w=0.3)),
    ("C3.1", PDPlusGains(0.2, 0.5), Bounds(disturbance=0.02, delta_w=1.0, residual=0.05)),
    ("3.5", SlidingGains(0.5, 0.2, 1.0), Bounds(disturbance=0.2)),
]


def _move(gains, name, value):
    return dataclasses.replace(gains, **{name: value})


@pytest.mark.parametrize("theorem, gains, bounds", CASES)
def test_advice_thresholds_are_exact(theorem, gains, bounds):
    v = check(theorem, gains, bounds)
    assert not v.feasible
    adv = advise(lambda g: check(theorem, g, bounds), gains, v)
    assert adv, "a failing verdict gets advice"
    moved = 0
    for a in adv:
        if not a.reachable or a.gain is None:
            continue
        sign = 1.0 if a.direction == "raise" else -1.0
        past = _move(gains, a.gain, a.threshold * (1 + sign * EPS))
        short = _move(gains, a.gain, a.threshold * (1 - sign * EPS))
        if a.condition == "verdict":
            assert check(theorem, past, bounds).feasible, a.text
            assert not check(theorem, short, bounds).feasible, a.text
        else:
            assert check(theorem, past, bounds).condition(a.condition).holds, a.text
            assert not check(theorem, short, bounds).condition(a.condition).holds, a.text
        moved += 1
    assert moved > 0


def test_advice_names_the_closed_form_threshold():
    """4.3: kp* = 4 (2 kd + j_M A + 2 j_M beta_w) (B.223) is the advice for kp, to 1e-9."""
    b = Bounds(disturbance=0.01)
    g = HybridOutputFeedbackGains(lam=None)
    v = check("4.3", g, b)
    kp_star = 4 * (2 * g.kd + b.j_M * b.A_bar + 2 * b.j_M * b.w_d)
    a = next(a for a in advise(lambda x: check("4.3", x, b), g, v) if a.condition == "kp above kp*" and a.gain == "kp")
    assert a.direction == "raise" and a.threshold == pytest.approx(kp_star, rel=1e-9)
    assert "raise kp above 41.4" in a.text and "(B.223)" in a.text


def test_raising_kd_can_break_pd_plus_and_the_advice_says_how_far():
    """C3.1, beta_d = 0.001: kd has a window (feasible at kd = 2..8, not at 16); the advice is its upper edge."""
    b = Bounds(disturbance=0.001, delta_w=1.0)
    ok = check("C3.1", PDPlusGains(1.0, 2.0), b)
    assert ok.feasible
    bad = check("C3.1", PDPlusGains(1.0, 40.0), b)
    assert not bad.feasible
    adv = [a for a in advise(lambda x: check("C3.1", x, b), PDPlusGains(1.0, 40.0), bad)
           if a.condition == "verdict" and a.gain == "kd"]
    assert adv and adv[0].direction == "lower" and 8.0 < adv[0].threshold < 16.0


def _scenario(**over):
    d = {
        "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
        "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0},
        "initial": {"q": [0.0, 1.0, 0.0, 0.0], "w": [0.0, 0.0, 0.0]},
        "simulation": {"t_final": 10.0},
    }
    for k, v in over.items():
        d.setdefault(k, {}).update(v)
    return d


def test_initial_rate_outside_the_region_is_not_covered():
    """|w0| = 0.5 > Delta = 0.2: the conditions hold, the scenario is not covered."""
    v = check_from_scenario(_scenario(bounds={"delta_w": 0.2}, initial={"w": [0.5, 0.0, 0.0]}))
    assert v.feasible and v.covers_scenario is False and not v.passed
    c = next(c for c in v.coverage.conditions if c.name.startswith("initial state keeps the run"))
    assert c.value > 0.5 and not c.holds


def test_a_small_manoeuvre_inside_the_region_is_covered():
    q = [math.cos(0.05), math.sin(0.05), 0.0, 0.0]
    v = check_from_scenario(_scenario(bounds={"delta_w": 1.0}, initial={"q": q}))
    assert v.feasible and v.covers_scenario is True and v.passed
    # R0 = sqrt(c_M/c_m) |x0|, |x0|^2 = 2 (1 - eta0)
    c = next(c for c in v.coverage.conditions if c.name.startswith("initial state keeps the run"))
    x0 = math.sqrt(2 * (1 - math.cos(0.05)))
    cm, cM = v.sandwich
    assert c.value == pytest.approx(math.sqrt(cM / cm) * x0, rel=1e-12)


def _independent_sample(state, level, n, seed):
    """States in {V <= level} by rejection, V and tau from the compiled kernels (core.laws)."""
    rng = np.random.default_rng(seed)
    J = state.J
    p = state.p.copy()
    p[9] = math.inf
    c = np.asarray(state.codes, dtype=np.int64)
    qd, z3 = np.array([1.0, 0, 0, 0]), np.zeros(3)
    worst = 0.0
    kept = 0
    wmax = math.sqrt(2 * level / np.linalg.eigvalsh(J)[0]) + 1.0
    for _ in range(n):
        ang = rng.uniform(0, math.pi) * rng.uniform() ** 0.5
        ax = rng.normal(size=3)
        ax /= np.linalg.norm(ax)
        q = np.concatenate(([math.cos(ang / 2)], math.sin(ang / 2) * ax)) * state.sign
        w = rng.normal(size=3)
        w *= wmax * rng.uniform() / np.linalg.norm(w)
        V, _ = lyapunov(state.law, p, c, float(state.sign), J, q, w, qd, z3, z3)
        if V <= level:
            kept += 1
            worst = max(worst, float(np.max(np.abs(law_torque(state.law, p, c, float(state.sign), J, q, w, qd, z3,
                                                                  z3, z3)))))
    return worst, kept


@pytest.mark.parametrize("law, gains", [("pd+", {"kp": 1.0, "kd": 4.0}), ("sliding", {"kq": 1.0, "kw": 2.0})])
def test_saturation_bound_is_never_beaten_by_sampled_states(law, gains):
    from toolbox.conditions.coverage import initial_state_from_scenario
    from toolbox.scenario import scenario_from_dict

    d = _scenario(controller={"law": law, "torque_limit": 0.05, **gains}, initial={"w": [0.2, -0.1, 0.05],
                                                                                 "q": [0.6, 0.8, 0.0, 0.0]})
    if law == "sliding":
        d["controller"].pop("kp"), d["controller"].pop("kd")
    v = check_from_scenario(d)
    tb = v.coverage.torque
    assert tb["set"].startswith("sublevel set")
    assert tb["bound"] >= tb["sampled"] > 0.05  # saturation can act: not covered
    assert v.covers_scenario is False
    state = initial_state_from_scenario(scenario_from_dict(d))
    worst, kept = _independent_sample(state, tb["level"], 6000, seed=123)
    assert kept > 200
    assert worst <= tb["bound"] * (1 + 1e-9)


CHECK_FILE = """
[spacecraft]
inertia = [4.35, 4.33, 3.664]
[controller]
law = "pd+"
kp = {kp}
kd = 2.0
{limit}
[bounds]
delta_w = 1.0
[initial]
q = [0.9987502603949663, 0.04997916927067833, 0.0, 0.0]
w = [0.0, 0.0, 0.0]
[simulation]
t_final = 10.0
"""


@pytest.mark.parametrize("kp, limit, code", [
    (1.0, "", 0),                      # conditions hold, covered
    (1.0, "torque_limit = 1e-4", 1),   # the law saturates: not covered
    ("-1.0", "", 2),                   # input error
])
def test_check_exit_codes(tmp_path, kp, limit, code):
    p = tmp_path / "s.toml"
    p.write_text(CHECK_FILE.format(kp=kp, limit=limit))
    res = CliRunner().invoke(main, ["check", str(p), "--json"])
    assert res.exit_code == code, res.output
    if code != 2:
        out = json.loads(res.stdout)
        assert out["passed"] is (code == 0)
        assert "covers_scenario" in out and isinstance(out["advice"], list)


def test_info_rows_never_read_as_failures():
    v = check("C3.1", PDPlusGains(1.0, 2.0), Bounds(disturbance=0.001))
    info = [c for c in v.conditions if not c.required]
    assert any(not c.holds for c in info)  # the triangulation threshold (info) fails here
    assert v.feasible and v.failed == []
    d = v.to_dict()
    assert d["failed"] == []
    for c in d["conditions"]:
        if not c["required"]:
            assert c["holds"] is None and isinstance(c["satisfied"], bool)
    assert " NO " not in str(v).split("covers")[0].replace("NOT", "")
