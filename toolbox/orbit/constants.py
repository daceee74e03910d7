"""Physical constants for the Chapter 2 orbital models.

Choices (the thesis quotes some values only loosely):

* ``MU_EARTH = 3.986004418e14 m^3/s^2`` - the geocentric gravitational constant
  ``mu = G m_e`` of (2.6)/(2.37) (WGS-84/EGM-96 value; the thesis only gives
  ``G = 6.667e-11`` in (2.5)).
* ``R_EARTH = 6378137.0 m`` - the *mean equatorial radius* ``R_e`` that (2.94)
  asks for; we use the WGS-84 equatorial semi-axis.  Altitudes in this package
  are measured from a sphere of this radius (no ellipsoid flattening).
* ``J2 = 1.08263e-3`` (Table 2.2 prints 1082.6e-6) and ``J3 = -2.53e-6``
  (Table 2.2; the EGM-96 value is -2.5327e-6).
* ``OMEGA_EARTH = 7.292115e-5 rad/s`` - Earth rotation rate of (2.21).
* Third bodies for (2.119): ``MU_SUN = 1.32712440018e20``, ``MU_MOON = 4.9028e12``.
* Solar radiation for (2.114)-(2.115): ``SOLAR_FLUX_NOMINAL = 1367 W/m^2`` and the
  speed of light ``C_LIGHT = 299792458 m/s``.
"""

from __future__ import annotations

MU_EARTH = 3.986004418e14
R_EARTH = 6378137.0
J2 = 1.08263e-3
J3 = -2.53e-6
OMEGA_EARTH = 7.292115e-5
MU_SUN = 1.32712440018e20
MU_MOON = 4.9028e12
AU = 1.495978707e11
SOLAR_FLUX_NOMINAL = 1367.0
C_LIGHT = 299792458.0
JD_J2000 = 2451545.0

__all__ = [
    "MU_EARTH",
    "R_EARTH",
    "J2",
    "J3",
    "OMEGA_EARTH",
    "MU_SUN",
    "MU_MOON",
    "AU",
    "SOLAR_FLUX_NOMINAL",
    "C_LIGHT",
    "JD_J2000",
]
