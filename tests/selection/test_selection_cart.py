"""Section 5.1 cart example: closed form vs simulation, and the thesis's sign slip."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from analysis.cart_5_1 import run
from toolbox.errors import ToolboxInputError
from toolbox.selection import CartProblem, SelectionResult, cart_rule, cart_solution, simulate_cart

THESIS_PR = CartProblem(q=1, r=1, m=1, p=100, t0=0, tf=10)


@pytest.mark.parametrize("x10, x20, sign, correct, printed", [
    # correct values: docs/findings.md (independently measured); printed: thesis text after (5.10)
    (0.0, 0.0, -1, 0.2991, 0.3009),
    (0.0, 0.0, +1, 0.2991, 0.3009),
    (10.0, 0.0, -1, 0.3290, 0.3310),
    (10.0, 0.0, +1, 0.2692, 0.2708),
    (10.0, -3.0, -1, 0.2393, 0.2407),
    (10.0, -3.0, +1, 0.3589, 0.3611),
])
def test_thesis_example_errors(x10, x20, sign, correct, printed):
    sol = cart_solution(x10, x20, sign, THESIS_PR)
    assert sol.error == pytest.approx(correct, abs=5e-5)  # 4 printed digits
    slipped = cart_solution(x10, x20, sign, THESIS_PR, thesis_slip=True)
    assert slipped.error == pytest.approx(printed, abs=5e-5)  # the slip reproduces the thesis
    T = THESIS_PR.T
    assert slipped.error / sol.error == pytest.approx((T + 1) / (T - 1), rel=1e-12)


def test_closed_form_algebra():
    # exact: error = |s p - x10 - x20 tf| / (1 + T), T = 1000/3
    sol = cart_solution(10.0, -3.0, +1, THESIS_PR)
    assert sol.error == pytest.approx(120.0 / (1.0 + 1000.0 / 3.0), rel=1e-14)
    # (5.10) expanded for t0 != 0 equals Delta^3/3 * q/(r m)
    pr = CartProblem(q=2.0, r=0.5, m=3.0, p=5.0, t0=1.5, tf=4.0)
    t0, tf = pr.t0, pr.tf
    T510 = pr.q / (pr.r * pr.m) * (tf**3 / 3 - tf**2 * t0 + tf * t0**2 - t0**3 / 3)
    assert pr.T == pytest.approx(T510, rel=1e-13)


@pytest.mark.parametrize("feedback", [False, True])
@pytest.mark.parametrize("sign", [1, -1])
def test_simulation_confirms_closed_form(sign, feedback):
    pr = CartProblem(q=1.3, r=0.7, m=2.0, p=3.0, t0=0.5, tf=4.0)
    sol = cart_solution(1.2, -0.8, sign, pr)
    t, x, energy = simulate_cart(1.2, -0.8, sign, pr, feedback=feedback)
    assert t[-1] == pytest.approx(pr.tf)
    assert x[0, -1] == pytest.approx(sol.x1f, abs=1e-9)
    assert x[1, -1] == pytest.approx(sol.x2f, abs=1e-9)
    assert energy == pytest.approx(sol.control_energy, abs=1e-9)


def test_closed_form_is_the_minimum():
    # perturbing the optimal control history u = c (tf - t) by any admissible du raises J
    pr = CartProblem(q=1.0, r=1.0, m=1.0, p=2.0, t0=0.0, tf=3.0)
    sol = cart_solution(0.3, 0.4, +1, pr)
    t = np.linspace(0, 3, 20001)

    def J(u):
        x2 = 0.4 - np.concatenate(([0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t))))
        x1f = 0.3 + np.sum(0.5 * (x2[1:] + x2[:-1]) * np.diff(t))
        return 0.5 * (x1f - 2.0) ** 2 + 0.5 * np.trapezoid(u * u, t)

    j0 = J(sol.u(t))
    assert j0 == pytest.approx(sol.cost, rel=1e-7)
    for du in (np.ones_like(t), t, np.sin(t)):
        for h in (1e-2, -1e-2):
            assert J(sol.u(t) + h * du) > j0


@settings(max_examples=60, deadline=None)
@given(x10=st.floats(-0.99, 0.99), x20=st.floats(-2, 2), q=st.floats(0.1, 10), r=st.floats(0.1, 10),
       tf=st.floats(0.2, 5))
def test_cart_properties(x10, x20, q, r, tf):
    pr = CartProblem(q=q, r=r, m=1.0, p=1.0, tf=tf)
    plus, minus = cart_solution(x10, x20, 1, pr), cart_solution(x10, x20, -1, pr)
    c = x10 + x20 * tf
    # end-point errors |1 - c|/(1+T) and |1 + c|/(1+T), c = x10 + x20 tf the coasting point
    assert plus.error == pytest.approx(abs(1 - c) / (1 + pr.T), rel=1e-9, abs=1e-12)
    assert minus.error == pytest.approx(abs(1 + c) / (1 + pr.T), rel=1e-9, abs=1e-12)
    res = cart_rule(x10, x20, pr)
    assert isinstance(res, SelectionResult)
    if abs(c) > 1e-9:
        assert res.choice == (1 if c > 0 else -1)
    # mirror symmetry: (x10, x20) -> (-x10, -x20) swaps the two ends
    mp = cart_solution(-x10, -x20, -1, pr)
    assert mp.error == pytest.approx(plus.error, rel=1e-9, abs=1e-12)


def test_analysis_rows():
    out = run(simulate=False)
    rows = out["rows"]
    assert len(rows) == 12
    exact = [r for r in rows if "slipped" not in r["label"]]
    slipped = [r for r in rows if "slipped" in r["label"]]
    for r in exact:  # the correct values are 0.6 % below the printed ones
        assert r["rel_diff"] == pytest.approx(-2 / (out["T"] + 1), abs=2e-4)
    for r in slipped:  # the slipped formula reproduces all printed digits
        assert abs(r["measured"] - r["thesis"]) < 5e-5
    assert out["choices"] == {"x10=0, x20=0": 1, "x10=10, x20=0": 1, "x10=10, x20=-3": -1}
    assert math.isclose(out["slip_factor"], (1000 / 3 + 1) / (1000 / 3 - 1))


@pytest.mark.parametrize("kw, field", [({"q": 0}, "q"), ({"r": -1}, "r"), ({"p": 0}, "p"), ({"tf": -1}, "tf")])
def test_cart_bad_problem(kw, field):
    with pytest.raises(ToolboxInputError) as ei:
        CartProblem(**kw)
    assert ei.value.field == field


def test_cart_bad_state():
    with pytest.raises(ToolboxInputError, match="x10"):
        cart_solution(150.0, 0.0, 1, THESIS_PR)
    with pytest.raises(ToolboxInputError, match="sign"):
        cart_solution(0.0, 0.0, 2, THESIS_PR)
