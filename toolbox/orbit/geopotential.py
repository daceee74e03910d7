r"""Earth's geopotential (2.93)-(2.94) with zonal, tesseral and sectoral terms (Tables 2.1-2.2).

Reading of the thesis (the OCR loses signs, hats and sub/superscripts):

* (2.93): ``U(r, phi, lambda) = -mu/r + B(r, phi, lambda)``, and the force per unit mass is
  ``f = -grad U`` (2.102).  phi is the geocentric latitude, ``sin(phi) = z/r`` (2.101), and lambda
  the longitude, both of the Earth-fixed position: U is a function of the ECEF position.
* (2.94), our reading:

  .. math:: B = \frac{\mu}{r}\sum_{n=2}^{N}\Big(\frac{R_e}{r}\Big)^n\Big[J_n P_n(\sin\phi)
            - \sum_{m=1}^{n}\big(C_{nm}\cos m\lambda + S_{nm}\sin m\lambda\big)P_{nm}(\sin\phi)\Big]

  The zonal part is fixed by (2.95): ``U ~ -mu/r [1 - sum (R_e/r)^n J_n P_n]``, that is
  ``B_zonal = +(mu/r) sum (R_e/r)^n J_n P_n``.  The OCR prints a plus before the tesseral sum; we
  read a minus, so that B is the geodetic expansion ``-(mu/r) sum sum (R_e/r)^n P_nm (C cos + S sin)``
  with ``C_n0 = -J_n``, the convention in which Table 2.1's coefficients are published (WGS 84,
  C_22 > 0: the equatorial bulge lies along the Greenwich meridian).  With a plus, C_22 would
  push the other way.
* The legend under (2.94) calls C_nm "tesseral (n != m)" and S_nm "sectoral (n = m)", but
  Table 2.1 gives both for every (n, m); we read them the usual way, as the cosine and sine
  coefficients of order m, tesseral for 0 < m < n and sectoral for m = n.
* ``P_nm`` are the associated Legendre functions of (2.96) and Table 2.3,
  ``P_nm(u) = (1 - u^2)^{m/2} d^m P_n/du^m``, without the Condon-Shortley phase (Table 2.3 has
  ``P_11 = cos(phi)``, ``P_22 = 3 cos^2(phi)``) and without normalisation.

Table 2.1 is *unnormalised*.  Converting the EGM 96 fully normalised coefficients
(Lemoine et al. 1998) with ``C_nm = N_nm Cbar_nm``,
``N_nm = sqrt((2 - delta_0m)(2n + 1)(n - m)!/(n + m)!)``, gives C_22 = 1.5745e-6,
S_22 = -0.9038e-6, C_31 = 2.1926e-6, S_31 = 0.2684e-6, C_32 = 0.3090e-6, S_32 = -0.2114e-6:
Table 2.1's 1.57, -0.90, 2.19, 0.27, 0.31, -0.21 (x 1e-6) to the printed digits, whereas the
normalised values (2.44, -1.40, 2.03, 0.25, 0.90, -0.62) do not fit (checked in the tests from
:data:`EGM96_NORMALIZED`).  Table 2.1 prints C_21 = S_21 = 0 and, in the text we have, no row for
n = m = 3 although its caption says "up to degree and order three"; :func:`table_2_1` completes it
with the unnormalised EGM 96 values C_33 = 0.1005e-6, S_33 = 0.1972e-6 (``include_33=False``
leaves them out).  The zonal J_2, J_3 are Table 2.2's, as in :mod:`toolbox.orbit.constants`.

Rotation of the Earth: the expansion is evaluated in ECEF.  :func:`acceleration_eci` rotates an
inertial position into ECEF with (2.21), ``r^ef = (R^i_ef)^T r^i`` with the angle
``omega_e t + alpha``, evaluates ``-grad B`` there and rotates the vector back,
``f^i = R^i_ef f^ef``.  The force field itself has no apparent (Coriolis, centrifugal) terms; those
belong to equations of motion written in ECEF, which this module does not write.  The zonal terms
do not depend on lambda, so without tesseral and sectoral terms the ECI acceleration is that of
:func:`toolbox.orbit.perturbations.j2_acceleration` + ``j3_acceleration`` at every t.

The acceleration uses Cunningham's recursion for ``V_nm = (R_e/r)^{n+1} P_nm cos(m lambda)`` and
``W_nm = (R_e/r)^{n+1} P_nm sin(m lambda)`` in Cartesian coordinates (Montenbruck and Gill 2000,
Section 3.2), which has no singularity at the poles.
"""

from __future__ import annotations

import math

import numpy as np

from ..validate import finite_float, vector
from ..errors import ToolboxInputError
from .constants import J2, J3, MU_EARTH, OMEGA_EARTH, R_EARTH
from .frames import R_eci_ecef

__all__ = [
    "TABLE_2_1",
    "EGM96_NORMALIZED",
    "normalization_factor",
    "table_2_1",
    "potential",
    "perturbing_potential",
    "acceleration",
    "acceleration_eci",
]

#: Table 2.1 as printed: (n, m) -> (S_nm, C_nm), unnormalised.
TABLE_2_1 = {
    (2, 1): (0.0, 0.0),
    (2, 2): (-0.90e-6, 1.57e-6),
    (3, 1): (0.27e-6, 2.19e-6),
    (3, 2): (-0.21e-6, 0.31e-6),
}

#: EGM 96 fully normalised coefficients (Lemoine et al. 1998), (n, m) -> (Cbar_nm, Sbar_nm), for
#: the check that Table 2.1 is unnormalised and for the n = m = 3 row it lacks.
EGM96_NORMALIZED = {
    (2, 0): (-0.484165371736e-3, 0.0),
    (2, 1): (-0.186987635955e-9, 0.119528012031e-8),
    (2, 2): (0.243914352398e-5, -0.140016683654e-5),
    (3, 0): (0.957254173792e-6, 0.0),
    (3, 1): (0.202998882184e-5, 0.248513158716e-6),
    (3, 2): (0.904627768605e-6, -0.619025944205e-6),
    (3, 3): (0.721072657057e-6, 0.141435626958e-5),
}


def normalization_factor(n: int, m: int) -> float:
    """``N_nm = sqrt((2 - delta_0m)(2n + 1)(n - m)!/(n + m)!)``, so that ``C_nm = N_nm Cbar_nm``."""
    if not (isinstance(n, int) and isinstance(m, int) and 0 <= m <= n):
        raise ToolboxInputError("n, m", f"need integers 0 <= m <= n, got {n!r}, {m!r}")
    return math.sqrt((1.0 if m == 0 else 2.0) * (2 * n + 1) * math.factorial(n - m) / math.factorial(n + m))


def table_2_1(include_33: bool = True, J2: float = J2, J3: float = J3) -> tuple[np.ndarray, np.ndarray]:
    """Unnormalised ``C, S`` (4 x 4, indices [n, m]) up to degree and order 3.

    ``C_20 = -J_2`` and ``C_30 = -J_3`` (Table 2.2), the tesseral and sectoral terms of Table 2.1,
    and with ``include_33`` the n = m = 3 row from EGM 96 (Table 2.1 as we have it has none).
    ``C_00 = 1`` (the central term; :func:`perturbing_potential` and :func:`acceleration` leave it
    out unless asked).
    """
    C = np.zeros((4, 4))
    S = np.zeros((4, 4))
    C[0, 0] = 1.0
    C[2, 0] = -finite_float(J2, "J2")
    C[3, 0] = -finite_float(J3, "J3")
    for (n, m), (s, c) in TABLE_2_1.items():
        C[n, m], S[n, m] = c, s
    if include_33:
        cb, sb = EGM96_NORMALIZED[(3, 3)]
        f = normalization_factor(3, 3)
        C[3, 3], S[3, 3] = f * cb, f * sb
    return C, S


def _coefficients(C, S):
    C = np.asarray(C, dtype=float)
    S = np.zeros_like(C) if S is None else np.asarray(S, dtype=float)
    if C.ndim != 2 or C.shape[0] != C.shape[1] or S.shape != C.shape or C.shape[0] < 1:
        raise ToolboxInputError("C, S", f"must be square (N+1) x (N+1) arrays of the same shape, got {C.shape}, {S.shape}")
    if not (np.all(np.isfinite(C)) and np.all(np.isfinite(S))):
        raise ToolboxInputError("C, S", "must be finite")
    return C, S


def _VW(r, R_e, N):
    """Cunningham's V_nm, W_nm for 0 <= m <= n <= N (arrays (N+1, N+1))."""
    x, y, z = r
    r2 = x * x + y * y + z * z
    if not r2 > 0.0:
        raise ToolboxInputError("r", "must be nonzero (the expansion is singular at the Earth's centre)")
    k = R_e / r2
    V = np.zeros((N + 1, N + 1))
    W = np.zeros((N + 1, N + 1))
    V[0, 0] = R_e / math.sqrt(r2)
    for m in range(N + 1):
        if m > 0:  # sectoral
            V[m, m] = (2 * m - 1) * (x * k * V[m - 1, m - 1] - y * k * W[m - 1, m - 1])
            W[m, m] = (2 * m - 1) * (x * k * W[m - 1, m - 1] + y * k * V[m - 1, m - 1])
        if m + 1 <= N:
            V[m + 1, m] = (2 * m + 1) * z * k * V[m, m]
            W[m + 1, m] = (2 * m + 1) * z * k * W[m, m]
        for n in range(m + 2, N + 1):
            a, b = (2 * n - 1) / (n - m), (n + m - 1) / (n - m)
            V[n, m] = a * z * k * V[n - 1, m] - b * R_e * k * V[n - 2, m]
            W[n, m] = a * z * k * W[n - 1, m] - b * R_e * k * W[n - 2, m]
    return V, W


def _mask(C, S, central):
    C = C.copy()
    S = S.copy()
    if not central:
        C[0, :] = 0.0
        S[0, :] = 0.0
        if C.shape[0] > 1:
            C[1, :] = 0.0
            S[1, :] = 0.0
    return C, S


def perturbing_potential(r_ef, C=None, S=None, mu: float = MU_EARTH, R_e: float = R_EARTH) -> float:
    """``B`` of (2.94) at the ECEF position ``r_ef`` [m], in J/kg (thesis sign: ``U = -mu/r + B``).

    Parameters
    ----------
    r_ef : array_like, shape (3,)
        Position in the Earth-fixed frame [m].
    C, S : array_like, shape (N+1, N+1), optional
        Unnormalised coefficients indexed [n, m], ``C_n0 = -J_n``; default :func:`table_2_1`.
        Degrees 0 and 1 are ignored (the central term is in (2.93), the origin is the centre of mass).
    mu, R_e : float
        Gravitational parameter [m^3/s^2] and equatorial radius [m] of (2.94).
    """
    if C is None:
        C, S = table_2_1()
    C, S = _mask(*_coefficients(C, S), central=False)
    V, W = _VW(vector(r_ef, "r_ef", 3), R_e, C.shape[0] - 1)
    return float(-(mu / R_e) * np.sum(C * V + S * W))


def potential(r_ef, C=None, S=None, mu: float = MU_EARTH, R_e: float = R_EARTH) -> float:
    """``U = -mu/r + B`` of (2.93) at the ECEF position ``r_ef`` [m], in J/kg."""
    r = vector(r_ef, "r_ef", 3)
    return -mu / float(np.linalg.norm(r)) + perturbing_potential(r, C, S, mu, R_e)


def acceleration(r_ef, C=None, S=None, mu: float = MU_EARTH, R_e: float = R_EARTH,
                 central: bool = False) -> np.ndarray:
    """``f = -grad B`` (2.102) with B of (2.94), in ECEF components [m/s^2].

    Parameters
    ----------
    r_ef : array_like, shape (3,)
        Position in the Earth-fixed frame [m].
    C, S : array_like, optional
        Unnormalised coefficients [n, m] (default :func:`table_2_1`).
    mu, R_e : float
    central : bool
        Add the central ``-mu r/r^3`` term (then ``f = -grad U`` of (2.93)).

    Returns
    -------
    numpy.ndarray, shape (3,)
    """
    if C is None:
        C, S = table_2_1()
    C, S = _mask(*_coefficients(C, S), central=False)
    N = C.shape[0] - 1
    r = vector(r_ef, "r_ef", 3)
    V, W = _VW(r, R_e, N + 1)
    ax = ay = az = 0.0
    for n in range(2, N + 1):
        for m in range(n + 1):
            c, s = C[n, m], S[n, m]
            if c == 0.0 and s == 0.0:
                continue
            if m == 0:
                ax -= c * V[n + 1, 1]
                ay -= c * W[n + 1, 1]
                az -= (n + 1) * c * V[n + 1, 0]
            else:
                f = (n - m + 2) * (n - m + 1)
                ax += 0.5 * (-c * V[n + 1, m + 1] - s * W[n + 1, m + 1]
                             + f * (c * V[n + 1, m - 1] + s * W[n + 1, m - 1]))
                ay += 0.5 * (-c * W[n + 1, m + 1] + s * V[n + 1, m + 1]
                             + f * (-c * W[n + 1, m - 1] + s * V[n + 1, m - 1]))
                az += (n - m + 1) * (-c * V[n + 1, m] - s * W[n + 1, m])
    out = (mu / R_e**2) * np.array([ax, ay, az])
    if central:
        out = out - mu * r / float(np.linalg.norm(r)) ** 3
    return out


def acceleration_eci(r_I, t: float, C=None, S=None, alpha: float = 0.0, omega_e: float = OMEGA_EARTH,
                     mu: float = MU_EARTH, R_e: float = R_EARTH, central: bool = False) -> np.ndarray:
    """The geopotential acceleration of :func:`acceleration` in ECI components at time t [s].

    ``r^ef = (R^i_ef)^T r^i`` and ``f^i = R^i_ef f^ef``, with ``R^i_ef`` of (2.21) at the angle
    ``omega_e t + alpha`` (alpha: the Greenwich angle at t = 0).
    """
    R = R_eci_ecef(t, alpha, omega_e)
    return R @ acceleration(R.T @ vector(r_I, "r_I", 3), C, S, mu, R_e, central)
