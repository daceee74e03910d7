"""The HyEQ-semantics engine on systems with closed-form solutions.

Reference values are analytic (bouncing ball, timer); tolerances are stated per test.
"""

import math
import time

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.sim.hybrid import (
    HybridSystem, Priority, Termination, ZenoGuard, check_solution, simulate_hybrid,
)

from hyb_helpers import checked

G = 9.81


class Ball(HybridSystem):
    """x = [height, velocity]; C = {x1 >= 0}, D = {x1 <= 0, x2 <= 0}, G: x2 -> -e x2."""

    def __init__(self, e=0.8, jumps_enabled=True):
        self.e = e
        self.jumps_enabled = jumps_enabled

    def flow_map(self, t, x):
        return np.array([x[1], -G])

    def jump_map(self, t, x):
        return np.array([x[0], -self.e * x[1]])

    def flow_distance(self, t, x):
        return np.array([x[0]])

    def jump_distance(self, t, x):
        return np.array([max(x[0], x[1]) if self.jumps_enabled else 1.0])


class Timer(HybridSystem):
    """x' = 1 on C = {x <= c_top}; D = {x >= 1}; G: x -> 0.  C n D = [1, c_top]."""

    def __init__(self, c_top=2.0):
        self.c_top = c_top

    def flow_map(self, t, x):
        return np.array([1.0])

    def jump_map(self, t, x):
        return np.array([0.0])

    def flow_distance(self, t, x):
        return np.array([self.c_top - x[0]])

    def jump_distance(self, t, x):
        return np.array([1.0 - x[0]])


def ball_jump_times(h0, e, n):
    t1 = math.sqrt(2 * h0 / G)
    v = G * t1
    out = [t1]
    for _ in range(n - 1):
        v *= e
        out.append(out[-1] + 2 * v / G)
    return np.array(out)


def test_bouncing_ball_jump_times_analytic():
    # closed form: t1 = sqrt(2 h0/g), then intervals 2 e^k v1/g; the flow is a parabola, which
    # RK integrates exactly, so the only error is the root location: 1e-9 s.
    sys = Ball(e=0.8)
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 3.0), solver="DOP853", rtol=1e-12, atol=1e-12))
    ref = ball_jump_times(1.0, 0.8, len(sol.jump_times))
    assert sol.jumps >= 5
    np.testing.assert_allclose(sol.jump_times, ref, atol=1e-9, rtol=0)
    assert sol.termination is Termination.TSPAN
    # velocity after each bounce = e times the impact velocity
    for i in sol.jump_index:
        assert sol.x[i, 1] == pytest.approx(-0.8 * sol.x[i - 1, 1], abs=1e-15)


def test_t_eval_keeps_event_points():
    sys = Ball(e=0.8)
    te = np.linspace(0, 2.0, 7)  # coarse outputs that never hit an impact time
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 2.0), t_eval=te, solver="DOP853", rtol=1e-12,
                                       atol=1e-12))
    ref = ball_jump_times(1.0, 0.8, sol.jumps)
    np.testing.assert_allclose(sol.jump_times, ref, atol=1e-9, rtol=0)
    for tt in te[1:]:
        assert np.any(np.abs(sol.t - tt) < 1e-15)
    assert sol.t[-1] == 2.0


def test_restart_from_the_surface_does_not_refire():
    # start on the ground moving up: on the boundary of C, outside D -> flows, first jump at 2 v/g
    sys = Ball(e=0.5)
    sol = checked(sys, simulate_hybrid(sys, [0.0, 4.0], (0.0, 1.0), solver="DOP853", rtol=1e-12, atol=1e-12))
    assert sol.jump_times[0] == pytest.approx(2 * 4.0 / G, abs=1e-9)
    assert np.all(np.diff(sol.jump_times) > 0.1)  # no jump re-fired at dt = 0 after a reset


def test_priority_jumps_vs_flows_on_the_overlap():
    # jump priority: jump as soon as x reaches 1 (t = 1, 2, 3); flow priority: flow to 2 (t = 2, 4)
    sys = Timer(c_top=2.0)
    sj = checked(sys, simulate_hybrid(sys, [0.0], (0.0, 3.5), priority="jumps", solver="DOP853", rtol=1e-12,
                                      atol=1e-12))
    sf = simulate_hybrid(sys, [0.0], (0.0, 4.5), priority=Priority.FLOWS, solver="DOP853", rtol=1e-12, atol=1e-12)
    checked(sys, sf)
    np.testing.assert_allclose(sj.jump_times, [1.0, 2.0, 3.0], atol=1e-9)
    np.testing.assert_allclose(sf.jump_times, [2.0, 4.0], atol=1e-9)


def test_start_in_jump_set_jumps_at_t0():
    sys = Timer()
    sol = checked(sys, simulate_hybrid(sys, [1.0], (0.0, 0.5)))
    assert sol.j[1] == 1 and sol.t[1] == 0.0 and sol.x[1, 0] == 0.0


def test_jspan_and_outside_terminations():
    sys = Ball(e=0.8)
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 10.0), (0, 3)))
    assert sol.termination is Termination.JSPAN and sol.jumps == 3
    nojump = Ball(jumps_enabled=False)
    sol = checked(nojump, simulate_hybrid(nojump, [1.0, 0.0], (0.0, 10.0), solver="DOP853", rtol=1e-12,
                                          atol=1e-12))
    assert sol.termination is Termination.OUTSIDE
    assert sol.t[-1] == pytest.approx(math.sqrt(2 / G), abs=1e-9)


def test_zeno_guard_stops_a_zeno_ball_in_bounded_time():
    # e = 0.5: impacts accumulate at t* = t1 (1 + 2 e/(1 - e)) = 3 t1; the guard must stop it
    sys = Ball(e=0.5)
    t_wall = time.perf_counter()
    sol = simulate_hybrid(sys, [1.0, 0.0], (0.0, 5.0), zeno=ZenoGuard(jumps=20, window=1e-4))
    assert time.perf_counter() - t_wall < 30.0
    checked(sys, sol)
    assert sol.termination is Termination.ZENO
    assert "Zeno" in sol.message
    t_star = 3 * math.sqrt(2 / G)
    assert sol.t[-1] < t_star + 1e-6


class Stuck(HybridSystem):
    """C = D = R, G(x) = x: jumps forever at t0 under jump priority."""

    def flow_map(self, t, x):
        return np.zeros(1)

    def jump_map(self, t, x):
        return x.copy()

    def flow_distance(self, t, x):
        return np.ones(1)

    def jump_distance(self, t, x):
        return -np.ones(1)


def test_zeno_guard_same_time_jumps_adaptive_and_fixed_step():
    for solver in ("RK45", "RK4"):
        sol = simulate_hybrid(Stuck(), [0.0], (0.0, 1.0), solver=solver, zeno=ZenoGuard(jumps=50, window=1e-6))
        checked(Stuck(), sol)
        assert sol.termination is Termination.ZENO and sol.jumps == 50


def test_fixed_step_keeps_semantics_and_nonfinite_cause():
    sys = Ball(e=0.8)
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 2.0), solver="RK4", dt=0.01))
    ref = ball_jump_times(1.0, 0.8, sol.jumps)
    assert np.all(np.abs(sol.jump_times - ref) <= 0.01 + 1e-9 + 0.02 * np.arange(sol.jumps))

    class Blow(HybridSystem):
        def flow_map(self, t, x):
            return x * x

        def jump_map(self, t, x):
            return x

        def flow_distance(self, t, x):
            return np.ones(1)

        def jump_distance(self, t, x):
            return np.ones(1)

    with np.errstate(over="ignore", invalid="ignore"):
        sol = simulate_hybrid(Blow(), [10.0], (0.0, 5.0), solver="RK4", dt=0.5)
        checked(Blow(), sol)
    assert sol.termination is Termination.NONFINITE


def test_check_solution_catches_violations():
    sys = Ball(e=0.8)
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 1.0)))
    i = int(sol.jump_index[0])
    x_bad = sol.x.copy()
    x_bad[i, 1] += 1e-9  # x+ != G(x)
    bad = type(sol)(t=sol.t, j=sol.j, x=x_bad, termination=sol.termination)
    res = check_solution(sys, bad)
    assert not res.ok and any("G(x)" in v for v in res.violations)
    j_bad = sol.j.copy()
    j_bad[i:] += 1  # j jumps by 2
    res = check_solution(sys, type(sol)(t=sol.t, j=j_bad, x=sol.x, termination=sol.termination))
    assert not res.ok


def test_check_solution_sees_a_flow_outside_C_in_the_batched_distances():
    # the ball's flow samples are in C; one sample moved below the ground must be reported, by index
    sys = Ball(e=0.8)
    sol = checked(sys, simulate_hybrid(sys, [1.0, 0.0], (0.0, 0.3)))
    assert len(sol.t) >= 3 and sol.jumps == 0
    x_bad = sol.x.copy()
    x_bad[1, 0] = -1e-3  # an interior sample: the end of one flow step and the start of the next
    res = check_solution(sys, type(sol)(t=sol.t, j=sol.j, x=x_bad, termination=sol.termination))
    assert not res.ok
    assert {v.split(" (")[0] for v in res.violations} == {"flow to sample 1", "flow from sample 1"}
    c, d = sys.distances(sol.t, x_bad)
    assert c.shape == d.shape == (len(sol.t), 1) and c[1, 0] == -1e-3


def test_check_solution_asks_an_overridden_membership_test():
    # a system whose in_flow_set does not follow its distances: the check must use the override
    class Narrow(Ball):
        def in_flow_set(self, t, x):
            return bool(x[0] >= 0.5)

    sys = Narrow(e=0.8)
    sol = simulate_hybrid(Ball(e=0.8), [1.0, 0.0], (0.0, 0.4))
    res = check_solution(sys, sol)
    assert not res.ok and any("outside C" in v for v in res.violations)
    assert check_solution(Ball(e=0.8), sol).ok


def test_bad_spans():
    with pytest.raises(ToolboxInputError) as e:
        simulate_hybrid(Ball(), [1.0, 0.0], (1.0, 0.0))
    assert e.value.field == "tspan"
    with pytest.raises(ToolboxInputError) as e:
        simulate_hybrid(Ball(), [1.0, 0.0], (0.0, 1.0), priority="sometimes")
    assert e.value.field == "priority"


def test_t_eval_with_an_event_before_the_first_output_time():
    # Regression: a flow segment ended by an event before any t_eval point made solve_ivp return
    # y = [] and the engine crash.  A ball dropped from 1 m bounces at t = sqrt(2/g) = 0.4515 s.
    from toolbox.sim.hybrid import HybridSystem, check_solution, simulate_hybrid

    g = 9.81

    class Ball(HybridSystem):
        def flow_map(self, t, x):
            return np.array([x[1], -g])

        def jump_map(self, t, x):
            return np.array([0.0, -0.8 * x[1]])

        def flow_distance(self, t, x):
            return np.array([x[0]])

        def jump_distance(self, t, x):
            return np.array([x[0] if x[1] < 0 else 1.0])

    sol = simulate_hybrid(Ball(), np.array([1.0, 0.0]), (0.0, 1.0), jspan=(0, 1), t_eval=np.array([0.9, 1.0]))
    assert sol.jumps == 1
    assert sol.jump_times[0] == pytest.approx(np.sqrt(2.0 / g), abs=1e-9)
    assert check_solution(Ball(), sol).ok
