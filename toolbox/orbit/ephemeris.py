r"""Low-precision analytic Sun and Moon positions for the third-body force (2.119).

Series of the Astronomical Almanac as given by Vallado (2013), Algorithms 29 and 31
(accuracy about 0.01 deg for the Sun, 0.3 deg for the Moon).  The ecliptic
longitudes are of date; we subtract the general precession in longitude
(1.396971 deg per Julian century) and use the J2000 obliquity, so the vectors are
referred to the mean J2000 equator and equinox (the ECI frame F^i here, which
agrees with ICRS/GCRS axes to well below the series accuracy).  Verified in
``tests/orbit`` against astropy's built-in (ERFA) ephemeris.

Time is the Julian date in TT/TDB; the UT1-TT difference (about a minute) is
below the series accuracy.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import AU, JD_J2000, R_EARTH

__all__ = ["sun_position_eci", "moon_position_eci", "julian_date"]

_DEG = math.pi / 180.0
_EPS_J2000 = 23.439291 * _DEG
_PRECESSION_DEG_PER_CENTURY = 1.396971


def julian_date(year: int, month: int, day: int, hour: float = 0.0) -> float:
    """Julian date of a Gregorian calendar date (Vallado Alg. 14, valid 1900-2100)."""
    return (
        367 * year
        - int(7 * (year + int((month + 9) / 12)) / 4)
        + int(275 * month / 9)
        + day
        + 1721013.5
        + hour / 24.0
    )


def _ecliptic_to_eci(lon: float, lat: float, dist: float) -> np.ndarray:
    ce, se = math.cos(_EPS_J2000), math.sin(_EPS_J2000)
    cl, sl, cb, sb = math.cos(lon), math.sin(lon), math.cos(lat), math.sin(lat)
    return dist * np.array([cb * cl, ce * cb * sl - se * sb, se * cb * sl + ce * sb])


def sun_position_eci(jd: float) -> np.ndarray:
    """Geocentric Sun position [m] in the mean J2000 equatorial frame (Vallado Alg. 29)."""
    T = (jd - JD_J2000) / 36525.0
    lam_M = 280.460 + 36000.771 * T
    M = (357.5291092 + 35999.05034 * T) * _DEG
    lam = lam_M + 1.914666471 * math.sin(M) + 0.019994643 * math.sin(2.0 * M)
    lam -= _PRECESSION_DEG_PER_CENTURY * T
    r_au = 1.000140612 - 0.016708617 * math.cos(M) - 0.000139589 * math.cos(2.0 * M)
    return _ecliptic_to_eci(lam * _DEG, 0.0, r_au * AU)


def moon_position_eci(jd: float) -> np.ndarray:
    """Geocentric Moon position [m] in the mean J2000 equatorial frame (Vallado Alg. 31)."""
    T = (jd - JD_J2000) / 36525.0
    d = lambda x: x * _DEG  # noqa: E731
    lam = (
        218.32
        + 481267.8813 * T
        + 6.29 * math.sin(d(134.9 + 477198.85 * T))
        - 1.27 * math.sin(d(259.2 - 413335.38 * T))
        + 0.66 * math.sin(d(235.7 + 890534.23 * T))
        + 0.21 * math.sin(d(269.9 + 954397.70 * T))
        - 0.19 * math.sin(d(357.5 + 35999.05 * T))
        - 0.11 * math.sin(d(186.6 + 966404.05 * T))
    )
    lam -= _PRECESSION_DEG_PER_CENTURY * T
    beta = (
        5.13 * math.sin(d(93.3 + 483202.03 * T))
        + 0.28 * math.sin(d(228.2 + 960400.87 * T))
        - 0.28 * math.sin(d(318.3 + 6003.18 * T))
        - 0.17 * math.sin(d(217.6 - 407332.20 * T))
    )
    par = (
        0.9508
        + 0.0518 * math.cos(d(134.9 + 477198.85 * T))
        + 0.0095 * math.cos(d(259.2 - 413335.38 * T))
        + 0.0078 * math.cos(d(235.7 + 890534.23 * T))
        + 0.0028 * math.cos(d(269.9 + 954397.70 * T))
    )
    dist = R_EARTH / math.sin(d(par))
    return _ecliptic_to_eci(d(lam), d(beta), dist)
