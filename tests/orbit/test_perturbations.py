"""Section 2.7.1 perturbing forces: J2/J3, drag, SRP, third bodies, the total (2.120)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolbox.errors import ToolboxInputError
from toolbox.orbit import (
    J2,
    MU_EARTH,
    R_EARTH,
    ExponentialAtmosphere,
    Perturbation,
    PerturbationModel,
    PiecewiseExponentialAtmosphere,
    Spacecraft,
    drag_acceleration,
    elements_from_altitudes,
    elements_to_state,
    j2_acceleration,
    j3_acceleration,
    moon_position_eci,
    parse_perturbations,
    semi_major_axis_decay_rate,
    srp_acceleration,
    state_to_elements,
    sun_position_eci,
    third_body_acceleration,
)
from toolbox.orbit.constants import C_LIGHT, MU_MOON
from toolbox.orbit.perturbations import (
    drag_acceleration_aux,
    in_cylindrical_shadow,
    j2_potential,
    j3_potential,
    solar_flux,
)


def _grad(f, r, h=1.0):
    g = np.zeros(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        g[k] = (f(r + e) - f(r - e)) / (2 * h)
    return g


@pytest.mark.parametrize("acc, pot", [(j2_acceleration, j2_potential), (j3_acceleration, j3_potential)])
def test_zonal_force_is_minus_gradient_of_potential_2_102(acc, pot):
    rng = np.random.default_rng(4)
    for _ in range(10):
        r = rng.normal(size=3)
        r *= rng.uniform(6.6e6, 9e6) / np.linalg.norm(r)
        np.testing.assert_allclose(acc(r), -_grad(pot, r), rtol=1e-6, atol=1e-12)


def test_j2_equatorial_value():
    # closed form on the equator: |f| = 3/2 mu J2 Re^2 / r^4, pointing inward
    r = np.array([7e6, 0.0, 0.0])
    f = j2_acceleration(r)
    assert f[0] == pytest.approx(-1.5 * MU_EARTH * J2 * R_EARTH**2 / 7e6**4, rel=1e-14)
    assert f[1] == 0 and f[2] == 0


@pytest.mark.slow
def test_j2_raan_drift_one_week():
    el = elements_from_altitudes(600e3, 750e3, 71.0)
    r0, v0 = elements_to_state(el)
    week = 7 * 86400.0
    f = lambda t, x: np.r_[x[3:], -MU_EARTH * x[:3] / np.linalg.norm(x[:3]) ** 3 + j2_acceleration(x[:3])]
    t = np.linspace(0, week, 1500)
    sol = solve_ivp(f, (0, week), np.r_[r0, v0], method="DOP853", t_eval=t, rtol=1e-10, atol=1e-4)
    raan = np.unwrap([state_to_elements(x[:3], x[3:]).raan for x in sol.y.T])
    slope = np.polyfit(t, raan, 1)[0]
    # secular rate: dOmega/dt = -3/2 n J2 (Re/p)^2 cos i   (Vallado (9-41))
    expected = -1.5 * el.n * J2 * (R_EARTH / el.p) ** 2 * math.cos(el.i)
    assert slope == pytest.approx(expected, rel=0.01)


def test_drag_decay_matches_2_113():
    atm = ExponentialAtmosphere(rho0=2.418e-11, h0=300e3, scale_height=53628.0)
    sc = Spacecraft(mass=100.0, drag_coefficient=2.2, drag_area=1.0)
    pm = PerturbationModel(["drag"], atmosphere=atm)
    el = elements_from_altitudes(300e3, 300e3, 51.6)
    r0, v0 = elements_to_state(el)
    T = 86400.0
    f = lambda t, x: np.r_[x[3:], -MU_EARTH * x[:3] / np.linalg.norm(x[:3]) ** 3 + pm.acceleration(t, x[:3], x[3:], sc)]
    sol = solve_ivp(f, (0, T), np.r_[r0, v0], method="DOP853", rtol=1e-11, atol=1e-5)
    a_end = state_to_elements(sol.y[:3, -1], sol.y[3:, -1]).a
    pred = solve_ivp(lambda t, a: [semi_major_axis_decay_rate(a[0], atm.density(a[0] - R_EARTH), sc)],
                     (0, T), [el.a], rtol=1e-10).y[0, -1]
    assert el.a - pred > 1000.0  # a real decay (about 2.4 km per day here)
    assert (el.a - a_end) == pytest.approx(el.a - pred, rel=0.02)


def test_drag_vector_equals_auxiliary_frame_form_2_112():
    sc = Spacecraft(mass=100.0)
    el = elements_from_altitudes(250e3, 900e3, 40.0, 10, 20, 70)
    r, v = elements_to_state(el)
    rho = 1e-11
    from toolbox.orbit import R_eci_orbit_from_state

    f_I = drag_acceleration(v, rho, sc)
    f_L = drag_acceleration_aux(r, v, rho, sc)
    np.testing.assert_allclose(R_eci_orbit_from_state(r, v) @ f_L, f_I, rtol=1e-12)
    assert np.linalg.norm(f_I) == pytest.approx(0.5 * rho * (v @ v) * 1.0 * 1.0 / 100.0, rel=1e-14)  # (2.109)


def test_piecewise_atmosphere_table():
    atm = PiecewiseExponentialAtmosphere()
    assert atm.density(250e3) == pytest.approx(7.248e-11, rel=1e-12)  # Vallado Table 8-4
    assert atm.density(0.0) == pytest.approx(1.225)
    assert atm.density(275e3) == pytest.approx(7.248e-11 * math.exp(-25 / 45.546), rel=1e-12)
    assert atm.density(1500e3) == pytest.approx(3.019e-15 * math.exp(-500 / 268.0), rel=1e-12)
    # the fitted bands nearly join at their boundaries (<= 10 %)
    for base in (100e3, 200e3, 300e3, 500e3, 800e3):
        assert atm.density(base - 1e-3) == pytest.approx(atm.density(base), rel=0.1)
    with pytest.raises(ToolboxInputError) as ei:
        atm.density(-1.0)
    assert ei.value.field == "altitude"


def test_srp_2_115():
    sc = Spacecraft(mass=50.0, srp_area=2.0, reflectivity=0.3)
    r = np.array([7e6, 0.0, 0.0])
    r_sun = np.array([1.5e11, 0.0, 0.0])
    f = srp_acceleration(r, r_sun, sc, flux=1367.0)
    np.testing.assert_allclose(f, [-(1367.0 / C_LIGHT) * 2.0 * 1.3 / 50.0, 0, 0], rtol=1e-12)
    # black body plate tilted by 60 deg: force along -e_sun scaled by cos(theta)
    bb = Spacecraft(mass=50.0, srp_area=2.0, reflectivity=0.0)
    n = np.array([0.5, math.sqrt(3) / 2, 0.0])
    f = srp_acceleration(r, r_sun, bb, flux=1367.0, normal_I=n)
    np.testing.assert_allclose(f, [-(1367.0 / C_LIGHT) * 2.0 * 0.5 / 50.0, 0, 0], rtol=1e-12)
    assert np.all(srp_acceleration(r, r_sun, bb, normal_I=-n) == 0)
    assert in_cylindrical_shadow(-r, r_sun) and not in_cylindrical_shadow(r, r_sun)
    # (2.114): 1358 / (1.0004 + 0.0334 cos D)
    assert solar_flux(0.0) == pytest.approx(1358 / 1.0338)
    assert solar_flux(math.pi) == pytest.approx(1358 / 0.967)


def test_third_body_2_119():
    r_moon = moon_position_eci(2460000.5)
    assert np.all(third_body_acceleration(np.zeros(3), r_moon, MU_MOON) == 0)
    # tidal closed form along the Earth-Moon line: 2 mu r / d^3 to first order
    u = r_moon / np.linalg.norm(r_moon)
    d = np.linalg.norm(r_moon)
    f = third_body_acceleration(7e6 * u, r_moon, MU_MOON)
    assert f @ u == pytest.approx(2 * MU_MOON * 7e6 / d**3, rel=0.06)


def test_sun_moon_series_against_astropy_builtin():
    pytest.importorskip("astropy")
    from astropy.coordinates import get_body_barycentric, solar_system_ephemeris
    from astropy.time import Time

    rng = np.random.default_rng(5)
    jds = 2451545.0 + rng.uniform(-3650, 9000, 60)
    with solar_system_ephemeris.set("builtin"):
        t = Time(jds, format="jd", scale="tdb")
        e = get_body_barycentric("earth", t).xyz.to_value("m").T
        s = get_body_barycentric("sun", t).xyz.to_value("m").T - e
        m = get_body_barycentric("moon", t).xyz.to_value("m").T - e
    for jd, s_ref, m_ref in zip(jds, s, m):
        for fun, ref, ang_tol, dist_tol in ((sun_position_eci, s_ref, 0.02, 2e-4), (moon_position_eci, m_ref, 0.5, 5e-3)):
            x = fun(jd)
            ang = math.degrees(math.acos(min(1.0, x @ ref / np.linalg.norm(x) / np.linalg.norm(ref))))
            assert ang < ang_tol  # deg (series accuracy: Sun 0.01 deg, Moon 0.3 deg)
            assert abs(np.linalg.norm(x) / np.linalg.norm(ref) - 1) < dist_tol


def test_total_is_sum_of_components_2_120():
    sc = Spacecraft(mass=100.0)
    pm = PerturbationModel(["j2", "j3", "drag", "srp", "sun", "moon"], epoch_jd=2460000.5)
    el = elements_from_altitudes(400e3, 500e3, 51.6)
    r, v = elements_to_state(el)
    comps = pm.components(100.0, r, v, sc)
    assert set(comps) == set(Perturbation)
    np.testing.assert_allclose(pm.acceleration(100.0, r, v, sc), sum(comps.values()), rtol=1e-15)
    # orders of magnitude as Figure 2.5 (log10 of acceleration in m/s^2 at LEO)
    mag = {k: np.linalg.norm(a) for k, a in comps.items()}
    assert 1e-3 < mag[Perturbation.J2] < 3e-2
    assert mag[Perturbation.J3] < mag[Perturbation.J2] / 100
    assert 1e-7 < mag[Perturbation.MOON] < 3e-6 and 1e-7 < mag[Perturbation.SUN] < 2e-6
    assert 1e-8 < mag[Perturbation.SRP] < 1e-7


def test_bad_inputs_name_the_field():
    with pytest.raises(ToolboxInputError) as ei:
        PerturbationModel(["j2", "solar_wind"])
    assert ei.value.field == "perturbations"
    with pytest.raises(ToolboxInputError) as ei:
        parse_perturbations(["drag", 7])
    assert ei.value.field == "perturbations"
    for m in (0.0, -5.0):
        with pytest.raises(ToolboxInputError) as ei:
            Spacecraft(mass=m)
        assert ei.value.field == "mass"
    with pytest.raises(ToolboxInputError) as ei:
        Spacecraft(mass=1.0, reflectivity=1.5)
    assert ei.value.field == "reflectivity"
    assert parse_perturbations("J2") == frozenset({Perturbation.J2})
