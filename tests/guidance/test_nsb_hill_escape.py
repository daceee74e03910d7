"""The escape with the exact frame terms (nsb_escape.hill_escape) and the braking k_o (safe_k_o)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolbox.errors import ToolboxInputError
from toolbox.guidance.nsb_escape import _rk4_forced, escape_bound, hill_escape, hill_matrix, safe_k_o
from toolbox.orbit.constants import MU_EARTH, R_EARTH

A_27N = 27.0 / 100.0
R_L = R_EARTH + 600e3  # Section 8.5: circular 600 km
N_ORB = math.sqrt(MU_EARTH / R_L**3)


def _grid(T, h=0.01):
    M = int(round(T / h))
    L = 2 * M + 1
    return np.full(L, N_ORB), np.zeros(L), np.full(L, R_L), h


def test_hill_matrix_is_clohessy_wiltshire_on_a_circular_orbit():
    A = hill_matrix(N_ORB, 0.0, R_L, MU_EARTH)
    n2 = N_ORB**2
    # x'' = 3 n^2 x + 2 n y', y'' = -2 n x', z'' = -n^2 z (Hill / CW)
    assert A[3, 0] == pytest.approx(3 * n2, rel=1e-12) and A[4, 1] == pytest.approx(0.0, abs=1e-18)
    assert A[3, 4] == pytest.approx(2 * N_ORB) and A[4, 3] == pytest.approx(-2 * N_ORB)
    assert A[5, 2] == pytest.approx(-n2, rel=1e-12)


def test_cw_propagation_matches_the_closed_form():
    # CW closed form, x0 = [1, 0, 2, 0, 0.1, 0] after 300 s (rel 1e-9: RK4 at 0.01 s)
    nud, nudd, rl, h = _grid(300.0)
    A_half = np.array([hill_matrix(a, b, c, MU_EARTH) for a, b, c in zip(nud, nudd, rl)])
    X = _rk4_forced(A_half, np.zeros((len(nud), 3)), [1.0, 0.0, 2.0, 0.0, 0.1, 0.0], h)
    n, t = N_ORB, 300.0
    x0, y0, z0, vx0, vy0 = 1.0, 0.0, 2.0, 0.0, 0.1
    x = (4 - 3 * math.cos(n * t)) * x0 + math.sin(n * t) / n * vx0 + 2 / n * (1 - math.cos(n * t)) * vy0
    y = 6 * (math.sin(n * t) - n * t) * x0 + y0 - 2 / n * (1 - math.cos(n * t)) * vx0 \
        + (4 * math.sin(n * t) - 3 * n * t) / n * vy0
    z = z0 * math.cos(n * t)
    assert X[-1, 0:3] == pytest.approx([x, y, z], rel=1e-9)


def test_head_on_escape_is_tight_and_below_the_adversarial_bound():
    # head-on at 2.81 m/s from 10/(1 - 0.2 * 2.81) m: braking alone bottoms out at 8.21 m, the box keeps ~12.8 m
    v = 2.81
    D = 10.0 / (1.0 - 0.2 * v)
    nud, nudd, rl, h = _grid(12.0)
    e = hill_escape([D, 0.0, 0.0], [-v, 0.0, 0.0], A_27N, nud, nudd, rl, MU_EARTH, h)
    assert D - v * v / (2 * A_27N) == pytest.approx(8.21, abs=0.01)
    # the double integrator's bound (attained by constant bang-bang) is 12.80 m; the frame terms add 5 cm
    assert escape_bound([D, 0, 0], [-v, 0, 0], A_27N)[0] == pytest.approx(12.80, abs=0.005)
    assert e.bound == pytest.approx(12.847, abs=0.005)
    assert e.attained <= e.bound + 1e-6 and e.bound - e.attained < 0.02  # tight: the control attains it
    # the double integrator with the frame terms as an adversary is looser, never tighter
    a_extra = 3 * N_ORB**2 * 40.0 + 2 * N_ORB * 5.0
    assert escape_bound([D, 0, 0], [-v, 0, 0], A_27N, a_extra=a_extra)[0] >= e.bound - 1e-3
    # the returned control is bang-bang in the box
    assert np.allclose(np.abs(e.u), A_27N)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_no_control_beats_the_hill_bound(seed):
    # random bang-bang and random smooth controls: the distance they keep is never above the bound
    rng = np.random.default_rng(seed)
    r0 = rng.uniform(-15, 15, 3)
    v0 = -r0 / np.linalg.norm(r0) * rng.uniform(0.5, 4.0) + rng.uniform(-0.5, 0.5, 3)
    nud, nudd, rl, h = _grid(8.0, h=0.02)
    e = hill_escape(r0, v0, A_27N, nud, nudd, rl, MU_EARTH, h)
    assert e.attained <= e.bound + 1e-6  # the bound's trapezoid against the control's RK4: 1e-8 m
    A_half = np.array([hill_matrix(a, b, c, MU_EARTH) for a, b, c in zip(nud, nudd, rl)])
    M = len(e.u)
    for _ in range(5):
        u = A_27N * np.clip(rng.normal(size=(1, 3)) + 0.3 * rng.normal(size=(M, 3)), -1, 1)
        X = _rk4_forced(A_half, np.zeros((len(nud), 3)), np.r_[r0, v0], h, u)
        assert np.linalg.norm(X[:, 0:3], axis=1).min() <= e.bound + 1e-6


def test_hill_escape_errors():
    nud, nudd, rl, h = _grid(1.0)
    with pytest.raises(ToolboxInputError, match="nu_dot"):
        hill_escape([10, 0, 0], [-1, 0, 0], 0.27, nud[:-1], nudd[:-1], rl[:-1], MU_EARTH, h)
    with pytest.raises(ToolboxInputError, match="a_max"):
        hill_escape([10, 0, 0], [-1, 0, 0], 0.0, nud, nudd, rl, MU_EARTH, h)
    with pytest.raises(ToolboxInputError, match="rho_o"):
        hill_escape([np.nan, 0, 0], [-1, 0, 0], 0.27, nud, nudd, rl, MU_EARTH, h)


def test_safe_k_o_closed_form_and_braking_check():
    # dt = 0 and v_max above sqrt(2 a d): k_o = 1/sqrt(8 a d), 0.2152 (d = 10) and 0.3043 (d = 5) s/m
    for d in (10.0, 5.0):
        s = safe_k_o(d, A_27N, 10.0, resolution=1e-6)
        assert s.k_o == pytest.approx(1 / math.sqrt(8 * A_27N * d), abs=2e-6)
        assert s.v_worst == pytest.approx(math.sqrt(2 * A_27N * d), rel=1e-3)
        assert 0.0 <= s.margin < 1e-3 and s.any_law_margin > 1.0  # stepping aside keeps metres more
    # below sqrt(2 a d) the worst speed is v_max and k_o = v/(v^2 + 2 a d)
    s = safe_k_o(10.0, A_27N, 1.5, resolution=1e-7)
    assert s.k_o == pytest.approx(1.5 / (1.5**2 + 2 * A_27N * 10.0), abs=1e-6)
    # one step of late detection costs room: a larger k_o, and the head-on braking then keeps d
    s = safe_k_o(10.0, A_27N, 8.0, dt=0.01)
    assert s.k_o > 1 / math.sqrt(8 * A_27N * 10.0)
    for v in np.linspace(0.1, 8.0, 40):
        D = 10.0 / (1 - s.k_o * v) if s.k_o * v < 1 else math.inf
        assert D - v * 0.01 - v * v / (2 * A_27N) >= 10.0 - 1e-9
    with pytest.raises(ToolboxInputError, match="v_max"):
        safe_k_o(10.0, A_27N, 0.0)
