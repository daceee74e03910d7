"""Geopotential (2.93)-(2.94) to degree and order 3 (Tables 2.1-2.2) against an independent expansion.

The reference here is written separately from the module: associated Legendre functions from
(2.96) by differentiating the Legendre polynomial m times (numpy.polynomial), the sum (2.94) in
spherical coordinates, and the gradient by complex-step differentiation (exact to rounding, no
subtraction) and by central finite differences.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import legendre as L
from numpy.polynomial import polynomial as P

from toolbox.orbit import geopotential as gp
from toolbox.orbit.constants import J2, J3, MU_EARTH, R_EARTH
from toolbox.orbit.frames import R_eci_ecef
from toolbox.orbit.perturbations import j2_acceleration, j2_potential, j3_acceleration, j3_potential


def _pnm_poly(n, m):
    """Power-series coefficients of d^m P_n/du^m (2.96), P_n from its Legendre-series coefficient."""
    c = np.zeros(n + 1)
    c[n] = 1.0
    return P.polyder(L.leg2poly(c), m) if m else L.leg2poly(c)


def _B_reference(r, C, S, mu=MU_EARTH, R_e=R_EARTH):
    """(2.94) summed literally; works for complex r (complex-step)."""
    x, y, z = r
    rr = np.sqrt(x * x + y * y + z * z)
    rho = np.sqrt(x * x + y * y)
    u = z / rr
    cl, sl = x / rho, y / rho  # cos(lambda), sin(lambda)
    total = 0.0
    for n in range(2, C.shape[0]):
        f = (R_e / rr) ** n
        total = total - f * C[n, 0] * P.polyval(u, _pnm_poly(n, 0))  # J_n P_n with J_n = -C_n0
        cm, sm = 1.0, 0.0
        for m in range(1, n + 1):
            cm, sm = cm * cl - sm * sl, sm * cl + cm * sl  # cos(m lambda), sin(m lambda)
            pnm = (rho / rr) ** m * P.polyval(u, _pnm_poly(n, m))  # (1 - u^2)^{m/2} = cos(phi)^m
            total = total - f * (C[n, m] * cm + S[n, m] * sm) * pnm
    return mu / rr * total


def _grad_complex_step(fun, r, h=1e-30):
    g = np.empty(3)
    for i in range(3):
        rc = np.array(r, dtype=complex)
        rc[i] += 1j * h
        g[i] = fun(rc).imag / h
    return g


def _grad_central(fun, r, h=1.0):
    g = np.empty(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        g[i] = (fun(r + e) - fun(r - e)) / (2 * h)
    return g


POSITIONS = [np.array(p) for p in (
    [7.0e6, 0.0, 0.0], [4.1e6, -3.3e6, 4.9e6], [-2.0e6, 6.1e6, -2.9e6], [1.0e5, 2.0e5, 7.2e6],
    [-6.6e6, -1.2e6, 0.5e6], [3.0e6, 3.0e6, -6.0e6])]


def test_table_2_1_is_unnormalised():
    """Table 2.1 = N_nm x (EGM 96 normalised), to its printed two digits; the normalised values do not fit."""
    for (n, m), (s_tab, c_tab) in gp.TABLE_2_1.items():
        cb, sb = gp.EGM96_NORMALIZED[(n, m)]
        N = gp.normalization_factor(n, m)
        # printed to 0.01e-6: half a unit of the last digit
        assert N * cb == pytest.approx(c_tab, abs=0.006e-6), (n, m)
        assert N * sb == pytest.approx(s_tab, abs=0.006e-6), (n, m)
    # the normalised values are off by 0.1e-6 or more in every nonzero row (C_22: 2.44 vs 1.57)
    for nm in ((2, 2), (3, 1), (3, 2)):
        s_tab, c_tab = gp.TABLE_2_1[nm]
        cb, sb = gp.EGM96_NORMALIZED[nm]
        assert max(abs(cb - c_tab), abs(sb - s_tab)) > 0.1e-6
    # the zonal terms follow the same rule: J_2 = -sqrt(5) Cbar_20 = 1.08263e-3 (Table 2.2: 1082.6e-6),
    # J_3 = -sqrt(7) Cbar_30 = -2.5327e-6 (Table 2.2: -2.53e-6)
    assert -gp.normalization_factor(2, 0) * gp.EGM96_NORMALIZED[(2, 0)][0] == pytest.approx(1082.6e-6, abs=0.05e-6)
    assert -gp.normalization_factor(3, 0) * gp.EGM96_NORMALIZED[(3, 0)][0] == pytest.approx(-2.53e-6, abs=0.005e-6)
    # N_nm: N_22 = sqrt(10/24), N_33 = sqrt(14/720) by hand
    assert gp.normalization_factor(2, 2) == pytest.approx(math.sqrt(10 / 24), rel=1e-15)
    assert gp.normalization_factor(3, 3) == pytest.approx(math.sqrt(14 / 720), rel=1e-15)


def test_table_2_1_arrays():
    C, S = gp.table_2_1()
    assert C[2, 0] == -J2 and C[3, 0] == -J3
    assert (C[2, 2], S[2, 2], C[3, 1], S[3, 1], C[3, 2], S[3, 2]) == (1.57e-6, -0.90e-6, 2.19e-6, 0.27e-6, 0.31e-6, -0.21e-6)
    # EGM 96 (3, 3) unnormalised: N_33 Cbar_33 = 0.1005e-6, N_33 Sbar_33 = 0.1972e-6
    assert C[3, 3] == pytest.approx(0.1005e-6, abs=5e-11) and S[3, 3] == pytest.approx(0.1972e-6, abs=5e-11)
    C0, S0 = gp.table_2_1(include_33=False)
    assert C0[3, 3] == 0.0 and S0[3, 3] == 0.0


def test_potential_matches_the_literal_expansion():
    C, S = gp.table_2_1()
    for r in POSITIONS:
        ref = _B_reference(r, C, S)
        # two evaluations of the same sum: rounding only (B ~ 60 J/kg, 1e-12 relative)
        assert gp.perturbing_potential(r, C, S) == pytest.approx(ref, rel=1e-12)
        assert gp.potential(r, C, S) == pytest.approx(-MU_EARTH / np.linalg.norm(r) + ref, rel=1e-13)


def test_acceleration_is_minus_the_gradient_complex_step_and_finite_difference():
    C, S = gp.table_2_1()
    tess = C.copy()
    tess[:, 0] = 0.0  # tesseral and sectoral terms alone (1e-5 m/s^2), so that J2 does not hide them
    for CC in (C, tess):
        for r in POSITIONS:
            a = gp.acceleration(r, CC, S)
            cs = -_grad_complex_step(lambda x: _B_reference(x, CC, S), r)
            # complex step is exact to rounding: agreement to 1e-11 relative of |a| (~1e-5..1e-2 m/s^2)
            np.testing.assert_allclose(a, cs, rtol=0, atol=1e-11 * np.linalg.norm(a))
            fd = -_grad_central(lambda x: _B_reference(x, CC, S), r, h=10.0)
            # central difference, h = 10 m: truncation ~ (h/r)^2 ~ 2e-12, rounding ~ 1e-16 B/h ~ 1e-15
            np.testing.assert_allclose(a, fd, rtol=0, atol=1e-8 * np.linalg.norm(a))


def test_zonal_only_equals_the_existing_j2_j3_model():
    C = np.zeros((4, 4))
    S = np.zeros((4, 4))
    C[2, 0], C[3, 0] = -J2, -J3
    for r in POSITIONS:
        # the closed forms (2.107) and -grad (2.99) of toolbox.orbit.perturbations: rounding only
        np.testing.assert_allclose(gp.acceleration(r, C, S), j2_acceleration(r) + j3_acceleration(r),
                                   rtol=0, atol=1e-13 * np.linalg.norm(j2_acceleration(r)))
        assert gp.perturbing_potential(r, C, S) == pytest.approx(j2_potential(r) + j3_potential(r), rel=1e-12)
        # and, zonal, the ECI acceleration is the same at any Earth angle
        for t in (0.0, 1234.5, 43200.0):
            np.testing.assert_allclose(gp.acceleration_eci(r, t, C, S), j2_acceleration(r) + j3_acceleration(r),
                                       rtol=0, atol=1e-13 * np.linalg.norm(j2_acceleration(r)))


def test_central_term_and_known_sectoral_value():
    C, S = gp.table_2_1()
    r = POSITIONS[1]
    np.testing.assert_allclose(gp.acceleration(r, C, S, central=True) - gp.acceleration(r, C, S),
                               -MU_EARTH * r / np.linalg.norm(r) ** 3, rtol=1e-15)
    # on the equator at longitude 0, radius R_e: B_22 = -(mu/R_e) C_22 P_22(0) = -3 mu C_22 / R_e
    # (P_22(0) = 3, Table 2.3), B_20 = (mu/R_e) J_2 P_2(0) = -mu J_2 / (2 R_e); only (2, 2) and (2, 0) here
    C2 = np.zeros((3, 3))
    S2 = np.zeros((3, 3))
    C2[2, 2] = 1.57e-6
    assert gp.perturbing_potential([R_EARTH, 0, 0], C2, S2) == pytest.approx(-3 * MU_EARTH * 1.57e-6 / R_EARTH, rel=1e-14)
    C2[2, 2], C2[2, 0] = 0.0, -J2
    assert gp.perturbing_potential([R_EARTH, 0, 0], C2, S2) == pytest.approx(-MU_EARTH * J2 / (2 * R_EARTH), rel=1e-14)


def test_eci_rotation_of_the_earth():
    """f^i = R^i_ef f^ef(R^i_ef^T r^i) (2.21); at 90 deg of Earth rotation the tesseral field has turned with it."""
    C, S = gp.table_2_1()
    r_I = POSITIONS[1]
    t = 3600.0
    R = R_eci_ecef(t)
    np.testing.assert_allclose(gp.acceleration_eci(r_I, t, C, S), R @ gp.acceleration(R.T @ r_I, C, S), rtol=1e-15)
    # the field is fixed in the Earth: a position co-rotating with it sees the same ECEF vector, rotated
    w = 7.292115e-5
    tq = (math.pi / 2) / w
    Rq = R_eci_ecef(tq)
    np.testing.assert_allclose(Rq.T @ gp.acceleration_eci(Rq @ r_I, tq, C, S), gp.acceleration(r_I, C, S),
                               rtol=0, atol=1e-15)
    # with tesseral terms the ECI acceleration does change as the Earth turns under a fixed point
    assert np.linalg.norm(gp.acceleration_eci(r_I, tq, C, S) - gp.acceleration_eci(r_I, 0.0, C, S)) > 1e-7


def test_pole_is_regular():
    C, S = gp.table_2_1()
    a = gp.acceleration([0.0, 0.0, 7.0e6], C, S)
    assert np.all(np.isfinite(a))
    # at the pole only the zonal terms and the m = 1 terms' x/y components act; the J2 z part dominates
    np.testing.assert_allclose(a[2], (j2_acceleration([0, 0, 7e6]) + j3_acceleration([0, 0, 7e6]))[2], rtol=1e-12)


def test_bad_inputs():
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError):
        gp.acceleration([0.0, 0.0, 0.0])
    with pytest.raises(ToolboxInputError):
        gp.acceleration([7e6, 0, 0], np.zeros((3, 4)), np.zeros((3, 4)))
