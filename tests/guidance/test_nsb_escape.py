"""The saturation bounds behind the Section 8.5.1 finding: head-on band and reachable-set escape bound."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolbox.errors import ToolboxInputError
from toolbox.guidance.nsb import dynamic_sphere_radius, dynamic_sphere_unsafe_band, escape_bound

A_27N = 27.0 / 100.0  # Section 8.5: 27 N on a 100 kg follower


def _head_on_min_distance(v, d, k_o, a, dt=1e-3):
    """1-D: approach a fixed obstacle at speed v; full braking once the sphere (8.25) covers.

    Starts 0.5 m outside the analytic entry distance d / (1 - k_o v); exact constant-
    acceleration steps, so the only error is the <= dt switching delay (<= 7 mm here).
    """
    x, vel, braking = d / (1.0 - k_o * v) + 0.5, -v, False
    dmin = x
    while True:
        if not braking:
            rho = np.array([x, 0.0, 0.0])
            braking = x < dynamic_sphere_radius(rho, np.array([vel, 0.0, 0.0]), d, k_o)
        acc = a if braking else 0.0
        x += dt * vel + 0.5 * acc * dt * dt
        vel += dt * acc
        dmin = min(dmin, x)
        if vel >= 0.0:
            return dmin


@pytest.mark.parametrize("d", [5.0, 10.0])
def test_unsafe_band_matches_head_on_braking(d):
    # speeds inside the band end below d; speeds outside stay at d or more
    k_o = 0.15
    lo, hi = dynamic_sphere_unsafe_band(d, k_o, A_27N)
    assert k_o * lo**2 - lo + 2 * A_27N * d * k_o == pytest.approx(0.0, abs=1e-12)
    assert k_o * hi**2 - hi + 2 * A_27N * d * k_o == pytest.approx(0.0, abs=1e-12)
    for v in np.linspace(lo, hi, 7)[1:-1]:
        assert _head_on_min_distance(v, d, k_o, A_27N) < d - 0.05
    for v in (0.5 * lo, 0.9 * lo, 0.5 * (hi + 1.0 / k_o)):
        assert _head_on_min_distance(v, d, k_o, A_27N) > d - 0.01


def test_unsafe_band_vanishes_at_the_critical_growth():
    # none iff k_o >= 1/sqrt(8 a d): 0.215 s/m (d = 10) and 0.304 s/m (d = 5) for 27 N / 100 kg
    for d, k_crit in ((10.0, 0.2152), (5.0, 0.3043)):
        assert 1.0 / math.sqrt(8 * A_27N * d) == pytest.approx(k_crit, abs=1e-4)
        assert dynamic_sphere_unsafe_band(d, 1.001 * k_crit, A_27N) is None
        assert dynamic_sphere_unsafe_band(d, 0.99 * k_crit, A_27N) is not None
    # the thesis's k_o = 0.15 leaves follower 2's measured 3.4-4.0 m/s closing speeds inside the band
    lo, hi = dynamic_sphere_unsafe_band(5.0, 0.15, A_27N)
    assert lo < 3.4 and 4.0 < hi


def test_escape_bound_free_flight_and_tightness():
    # no control authority: the bound is the free-flight miss distance
    b, t = escape_bound([20.0, 3.0, 0.0], [-4.0, 0.0, 0.0], 1e-12)
    assert b == pytest.approx(3.0, abs=1e-6) and t == pytest.approx(5.0, abs=1e-3)
    # the box bound is attained: constant u = a sign(c(t*)) per axis reaches |rho(t*)| = R(t*)
    r0, v0, a = np.array([11.6, 0.4, -0.3]), np.array([-3.9, 0.2, 0.1]), A_27N
    b, t = escape_bound(r0, v0, a, samples=200001)
    c = r0 + v0 * t
    u = a * np.sign(c)
    assert np.linalg.norm(c + 0.5 * t * t * u) == pytest.approx(b, rel=1e-12)
    # the ball bound is below the box bound (the ball is inside the box)
    assert escape_bound(r0, v0, a, box=False)[0] < b
    # a disturbance allowance only raises it
    assert escape_bound(r0, v0, a, a_extra=0.01)[0] > b


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), box=st.booleans())
def test_no_control_beats_the_escape_bound(seed, box):
    # exact double integrator with random piecewise-constant controls in the set and a random
    # bounded disturbance: at the bound's time the distance never exceeds the bound
    rng = np.random.default_rng(seed)
    r0 = rng.uniform(-15.0, 15.0, 3)
    v0 = -r0 / np.linalg.norm(r0) * rng.uniform(1.0, 5.0) + rng.normal(0.0, 0.5, 3)
    a, w = rng.uniform(0.1, 0.6), rng.uniform(0.0, 0.05)
    b, tb = escape_bound(r0, v0, a, box=box, a_extra=w)
    for _ in range(20):
        K = int(rng.integers(1, 12))
        edges = np.sort(np.r_[0.0, rng.uniform(0.0, tb, K - 1), tb])
        r, v = r0.copy(), v0.copy()
        for t0, t1 in zip(edges[:-1], edges[1:]):
            u = rng.uniform(-a, a, 3)
            if not box:
                u *= min(1.0, a / np.linalg.norm(u))
            dw = rng.normal(size=3)
            u = u + w * rng.uniform() * dw / np.linalg.norm(dw)
            h = t1 - t0
            r, v = r + h * v + 0.5 * h * h * u, v + h * u
        assert np.linalg.norm(r) <= b * (1 + 1e-12)
    # the extreme constant control at t_b attains it: every axis pushed away (box, no
    # disturbance), or control and disturbance both radial (ball)
    if box:
        b, tb = escape_bound(r0, v0, a, box=True)
        c = r0 + v0 * tb
        u = a * np.sign(c)
    else:
        c = r0 + v0 * tb
        u = (a + w) * c / np.linalg.norm(c)
    assert np.linalg.norm(c + 0.5 * tb * tb * u) == pytest.approx(b, rel=1e-9)


def test_escape_bound_errors():
    with pytest.raises(ToolboxInputError, match="a_max"):
        escape_bound([1, 0, 0], [0, 0, 0], 0.0)
    with pytest.raises(ToolboxInputError, match="rho_o"):
        escape_bound([np.nan, 0, 0], [0, 0, 0], 1.0)
    with pytest.raises(ToolboxInputError, match="a_extra"):
        escape_bound([1, 0, 0], [0, 0, 0], 1.0, a_extra=-1.0)
    with pytest.raises(ToolboxInputError, match="samples"):
        escape_bound([1, 0, 0], [0, 0, 0], 1.0, samples=1)
    with pytest.raises(ToolboxInputError, match="k_o"):
        dynamic_sphere_unsafe_band(5.0, -0.1, 0.27)
    with pytest.raises(ToolboxInputError, match="d"):
        dynamic_sphere_unsafe_band(0.0, 0.15, 0.27)


def test_pair_escape_bounds_on_a_fixed_obstacle():
    # one follower flies through a fixed obstacle's dynamic sphere with only 10 N per axis:
    # it dips below d, and the simulated minimum never beats the bound from sphere entry
    from toolbox.guidance.reconfiguration import (
        Member,
        ReconfigurationCase,
        pair_escape_bounds,
        simulate_reconfiguration,
    )

    case = ReconfigurationCase(members=(Member((-60.0, 30.0, 0.0), (50.0, 31.0, 0.0)),), avoidance="dynamic",
                               d=10.0, k_o=0.15, saturation="axis", f_max=10.0, obstacles=((0.0, 30.0, 0.0),),
                               t_final=60.0)
    r = simulate_reconfiguration(case)
    bounds = pair_escape_bounds(r)
    assert r.min_distance < 10.0 and [b["pair"] for b in bounds] == [("follower 1", "obstacle 1")]
    b = bounds[0]
    assert b["a_max"] == pytest.approx(0.1) and b["box"]
    assert b["min_distance"] == pytest.approx(r.min_distance) and b["min_distance"] <= b["bound"]
    # the obstacle's offset enters as forcing: the bound is attained (measured 6.5466 m, gap < 1e-6 m) and
    # tighter than the adversarial-disturbance bound (6.825 m)
    assert b["bound"] == pytest.approx(6.5466, abs=1e-3) and 0.0 <= b["bound"] - b["attained"] < 1e-5
    assert b["bound_adversarial"] == pytest.approx(6.825, abs=1e-3)
    # an earlier start can only help the escape
    assert pair_escape_bounds(r, lead=0.5)[0]["bound"] > b["bound"]
    # unsaturated or static-sphere runs have no such bound
    import dataclasses

    assert pair_escape_bounds(simulate_reconfiguration(dataclasses.replace(case, saturation="none"))) == []
    with pytest.raises(ToolboxInputError, match="lead"):
        pair_escape_bounds(r, lead=-1.0)
