"""Section 2.2: elements, Kepler's equation (2.13)-(2.16), state conversions."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from toolbox.errors import ToolboxInputError
from toolbox.orbit import (
    MU_EARTH,
    R_EARTH,
    OrbitalElements,
    elements_from_altitudes,
    elements_to_state,
    eccentric_from_true_anomaly,
    kepler_residual,
    orbit_rate,
    orbit_rate_dot,
    propagate_kepler,
    solve_kepler,
    state_to_elements,
    true_anomaly_from_eccentric,
    true_anomaly_rates_from_state,
)


@settings(max_examples=300, deadline=None)
@given(e=st.floats(0.0, 0.99), M=st.floats(-60.0, 60.0))
def test_kepler_residual_below_1e12(e, M):
    psi = solve_kepler(M, e)
    # residual of (2.6) after reducing M by its multiple of 2 pi
    k = round(M / (2 * math.pi))
    assert abs(kepler_residual(psi - 2 * math.pi * k, M - 2 * math.pi * k, e)) < 1e-12


def test_kepler_vectorized_and_fixed_point_2_13():
    M = np.linspace(-3, 3, 7)
    psi = solve_kepler(M, 0.3)
    # psi is the fixed point of (2.13): psi = M + e sin(psi)
    np.testing.assert_allclose(psi, M + 0.3 * np.sin(psi), atol=1e-13)


@settings(max_examples=100, deadline=None)
@given(e=st.floats(0.0, 0.95), psi=st.floats(-3.1, 3.1))
def test_true_anomaly_2_14_cos_form(e, psi):
    nu = true_anomaly_from_eccentric(psi, e)
    assert math.cos(nu) == pytest.approx((math.cos(psi) - e) / (1 - e * math.cos(psi)), abs=1e-12)
    assert eccentric_from_true_anomaly(nu, e) == pytest.approx(psi, abs=1e-10)


@pytest.mark.parametrize("e", [0.0, 0.1, 0.6])
def test_orbit_rate_2_15_2_16_against_state(e):
    el = OrbitalElements(a=2.0e7, e=e, i=0.7, raan=0.3, argp=1.1, nu=0.0)
    for nu in np.linspace(-3, 3, 9):
        r, v = elements_to_state(el.with_true_anomaly(nu))
        a = -MU_EARTH * r / np.linalg.norm(r) ** 3
        _, nu_dot, nu_ddot = true_anomaly_rates_from_state(r, v, a)
        assert orbit_rate(nu, el.a, e) == pytest.approx(nu_dot, rel=1e-12)
        assert orbit_rate_dot(nu, el.a, e) == pytest.approx(nu_ddot, rel=1e-9, abs=1e-20)


def test_state_roundtrip_and_energy_2_12():
    rng = np.random.default_rng(1)
    for _ in range(50):
        el = OrbitalElements(a=rng.uniform(7e6, 4e7), e=rng.uniform(0.001, 0.15),
                             i=rng.uniform(0.05, 3.0), raan=rng.uniform(0, 6.2), argp=rng.uniform(0, 6.2),
                             nu=rng.uniform(-3.1, 3.1))
        r, v = elements_to_state(el)
        assert 0.5 * v @ v - MU_EARTH / np.linalg.norm(r) == pytest.approx(-MU_EARTH / (2 * el.a), rel=1e-12)
        back = state_to_elements(r, v)
        assert back.a == pytest.approx(el.a, rel=1e-10)
        assert back.e == pytest.approx(el.e, rel=1e-8)
        assert back.i == pytest.approx(el.i, abs=1e-10)
        r2, v2 = elements_to_state(back)
        np.testing.assert_allclose(r2, r, rtol=0, atol=1e-6)
        np.testing.assert_allclose(v2, v, rtol=0, atol=1e-9)


def test_circular_equatorial_roundtrip():
    el = OrbitalElements(a=7e6, e=0.0, i=0.0, nu=1.0)
    r, v = elements_to_state(el)
    np.testing.assert_allclose(elements_to_state(state_to_elements(r, v))[0], r, atol=1e-6)


def test_propagate_kepler_matches_integration():
    el = elements_from_altitudes(600e3, 750e3, 71.0)  # Section 2.8.1 orbit
    t = 1.3 * el.period
    r0, v0 = elements_to_state(el)
    sol = solve_ivp(lambda t, x: np.r_[x[3:], -MU_EARTH * x[:3] / np.linalg.norm(x[:3]) ** 3],
                    (0, t), np.r_[r0, v0], method="DOP853", rtol=1e-12, atol=1e-6)
    r1, _ = elements_to_state(propagate_kepler(el, t))
    np.testing.assert_allclose(sol.y[:3, -1], r1, atol=1e-3)


def test_elements_from_altitudes_section_2_8_1():
    el = elements_from_altitudes(600e3, 750e3, 71.0, 0.0, 0.0, 0.0)
    assert el.perigee_altitude == pytest.approx(600e3)
    assert el.apogee_altitude == pytest.approx(750e3)
    assert el.a == pytest.approx(R_EARTH + 675e3)
    assert el.e == pytest.approx(75e3 / (R_EARTH + 675e3))  # (2.11)
    assert el.i == pytest.approx(math.radians(71.0))
    assert el.p == pytest.approx(el.a * (1 - el.e**2))  # (2.8)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(a=8e6, e=1.0, i=0.1), "e"),
        (dict(a=8e6, e=1.5, i=0.1), "e"),
        (dict(a=8e6, e=-0.1, i=0.1), "e"),
        (dict(a=6.0e6, e=0.0, i=0.1), "perigee_altitude"),
        (dict(a=8e6, e=0.3, i=0.1), "perigee_altitude"),
        (dict(a=-1.0, e=0.0, i=0.1), "a"),
        (dict(a=8e6, e=0.0, i=4.0), "i"),
        (dict(a=8e6, e=0.0, i=0.1, raan=float("nan")), "raan"),
    ],
)
def test_bad_elements_name_the_field(kwargs, field):
    with pytest.raises(ToolboxInputError) as ei:
        OrbitalElements(**kwargs)
    assert ei.value.field == field


def test_bad_altitudes():
    with pytest.raises(ToolboxInputError) as ei:
        elements_from_altitudes(-10e3, 500e3, 10)
    assert ei.value.field == "perigee_altitude"
    with pytest.raises(ToolboxInputError) as ei:
        elements_from_altitudes(500e3, 400e3, 10)
    assert ei.value.field == "apogee_altitude"
    with pytest.raises(ToolboxInputError) as ei:
        solve_kepler(1.0, 1.0)
    assert ei.value.field == "e"
    with pytest.raises(ToolboxInputError) as ei:
        r, v = elements_to_state(OrbitalElements(a=7e6, e=0.0, i=0.1))
        state_to_elements(r, 1.5 * v)
    assert ei.value.field == "e"
