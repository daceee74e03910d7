"""The known-disturbance theorems 3.2, 3.3, 3.4, 3.7, 3.8: registry entries whose conditions are the
gains' positivity (proofs B.3-B.5, B.8, B.9)."""

import math

import pytest

from toolbox.conditions import Bounds, check, check_from_scenario, certify
from toolbox.conditions.known_disturbance import KNOWN_NOTE
from toolbox.conditions.theorems import KNOWN_DISTURBANCE_THEOREMS, LAW_THEOREM, THEOREMS, theorem_id
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.errors import ToolboxInputError

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.5, delta_w=1.0)

CASES = {
    "3.2": (PDPlusGains(2.0, 3.0), {"kp positive (V of B.10 positive definite, W of B.16 via Lemma 3.1)": 2.0,
                                    "kd positive (V_dot = -kd |e_w|^2)": 3.0}),
    "3.3": (PDPlusGains(0.5, 0.25), {"kp positive (V of B.10 positive definite)": 0.5,
                                     "kd positive (V_dot = -kd |e_w|^2)": 0.25}),
    # Q = diag{gamma kq/8, kw}: min{0.5 * 4/8, 2} = 0.25
    "3.4": (SlidingGains(4.0, 2.0, 0.5), {"Q positive definite": 0.25, "gamma positive (sliding surface 3.16d)": 0.5}),
    "3.7": (ExpGains(1.0, 1.6, 0.3, 0.7), {"k1 positive (potential (e^{k1 |e_q|^2} - 1)/k1 of B.57)": 0.3,
                                           "k2 positive (e^{k2 |e_w|^2} >= 1 in B.62)": 0.7}),
    # nu = 1 - tanh(0.1 r): nu(4) = 1 - tanh(0.4) = 0.6200510377447751
    "3.8": (NonlinearGains(0.7, 2.3, GainFunction("cosh", 0.1), GainFunction("exp", 0.2), DecayFunction("1-tanh", 0.1)),
            {"nu(4) positive (V_dot <= -kd nu(4) |e_w|^2)": 1.0 - math.tanh(0.4)}),
}


@pytest.mark.parametrize("theorem", list(CASES))
def test_registered_and_feasible_with_values(theorem):
    gains, values = CASES[theorem]
    assert theorem_id(theorem) == theorem and THEOREMS[theorem][1] is type(gains)
    v = check(theorem, gains, B)
    assert v.feasible, str(v)
    assert v.delta is None  # the law cancels tau_d: no residual although bounds.disturbance = 0.5
    assert KNOWN_NOTE in v.notes and any("(B." in n for n in v.notes[1:])
    for name, val in values.items():
        assert v.condition(name).value == pytest.approx(val, rel=1e-12)
    assert all(c.equation for c in v.conditions)


@pytest.mark.parametrize("theorem,wrong", [("3.2", SlidingGains()), ("3.4", PDPlusGains()), ("3.7", PDPlusGains()),
                                           ("3.8", ExpGains())])
def test_wrong_gains_type_raises_naming_gains(theorem, wrong):
    with pytest.raises(ToolboxInputError) as e:
        check(theorem, wrong, B)
    assert e.value.field == "gains"


def test_3_8_constant_functions_fail_only_the_informational_monotonicity():
    g = NonlinearGains(1.0, 2.0, GainFunction("constant"), GainFunction("constant"), DecayFunction("constant"))
    v = check("3.8", g, B)
    assert v.feasible  # the proof (B.69)-(B.80) holds for the static PD+ (nu(4) = 1)
    assert {c.name for c in v.conditions if not c.holds} == {"alpha strictly increasing (alpha(4) - alpha(0))",
                                                             "beta strictly increasing (beta(4) - beta(0))",
                                                             "nu strictly decreasing (nu(0) - nu(4))"}
    assert not any(c.required for c in v.conditions if not c.holds)
    assert v.condition("nu(4) positive (V_dot <= -kd nu(4) |e_w|^2)").value == pytest.approx(1.0, abs=1e-15)


def test_3_4_Q_is_the_3_5_matrix_without_disturbance():
    g = SlidingGains(1.0, 2.0, 1.0)
    q35 = check("3.5", g, B).condition("Q positive definite").value
    assert check("3.4", g, B).condition("Q positive definite").value == pytest.approx(q35, rel=1e-15) == 1.0 / 8.0


def test_certify_falls_back_to_an_error_naming_theorem():
    with pytest.raises(ToolboxInputError) as e:
        certify("3.2", PDPlusGains(), B)
    assert e.value.field == "theorem"


@pytest.mark.parametrize("law,gains,theorem", [
    ("pd+", {"kp": 2.0, "kd": 2.0}, "3.2"), ("pd+", {"kp": 2.0, "kd": 2.0}, "3.3"),
    ("sliding", {"kq": 1.0, "kw": 2.0, "gamma": 1.0}, "3.4"),
    ("pd+exp", {"kp": 1.0, "kd": 1.6, "k1": 1.0, "k2": 1.0}, "3.7")])
def test_scenario_selects_known_disturbance_theorem(law, gains, theorem):
    sc = {"spacecraft": {"inertia": [4.35, 4.33, 3.664]},
          "controller": dict({"law": law, "theorem": theorem, "disturbance_known": True}, **gains),
          "initial": {"q": [1.0, 0.0, 0.0, 0.0], "w": [0.1, -0.3, 0.2]}, "simulation": {"t_final": 10.0}}
    v = check_from_scenario(sc)
    assert v.theorem == theorem and v.feasible
    # and the law's default theorem is unchanged
    del sc["controller"]["theorem"]
    assert check_from_scenario(sc).theorem != theorem


def test_law_mapping_and_defaults_unchanged():
    assert KNOWN_DISTURBANCE_THEOREMS == {"pd+": ("3.2", "3.3"), "sliding": ("3.4",), "pd+exp": ("3.7",),
                                          "pd+nonlinear": ("3.8",)}
    # the laws' default (unknown-disturbance) theorems stay as they were
    assert {k: LAW_THEOREM[k] for k in KNOWN_DISTURBANCE_THEOREMS} == {"pd+": "C3.1", "sliding": "3.5",
                                                                       "pd+exp": "3.9", "pd+nonlinear": "3.10"}
