r"""Earth model, target position (7.9) and boresight footprints (Figure 7.5).

Earth model
-----------
:class:`Earth` is an ellipsoid of revolution with equatorial radius ``a`` and polar
radius ``b``; ``Earth.sphere()`` (the default, ``a = b = r_e = 6378.137 km`` as
printed after (7.9)) is the perfect spherical Earth the thesis assumes, and
``Earth.wgs84()`` the optional ellipsoidal radius ``r_e(lambda, phi)`` the text
allows.

Latitude convention: the latitude ``phi`` of (7.9) is **geocentric** - (7.9)
writes the target as ``r_e [cos phi cos lambda, cos phi sin lambda, sin phi]``, so
phi is the angle of the radius vector above the equator.  On the ellipsoid the
matching radius is the geocentric radius

.. math:: r_e(\lambda,\phi) = \frac{a b}{\sqrt{b^2\cos^2\phi + a^2\sin^2\phi}},

which puts the point exactly on the surface (it does not depend on lambda for an
ellipsoid of revolution).  Footprints are reported in the same geocentric
latitude and in longitude in (-180, 180] degrees, east positive.

Footprints
----------
:func:`boresight_intersection` intersects the ray ``r + s u`` (s >= 0) with the
surface; it returns ``None`` when the ray misses the Earth (the "no intersection"
case: the follower points past the limb during the first seconds of Section
7.3.1) or when the spacecraft is not above the surface.  :func:`footprints` is the
array form: NaN latitude/longitude where there is no intersection plus a boolean
``hit`` mask.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..validate import finite_float, positive, vector
from ..errors import ToolboxInputError
from ..orbit.constants import OMEGA_EARTH, R_EARTH

__all__ = [
    "Earth",
    "Footprint",
    "validate_lat_lon",
    "target_ecef",
    "boresight_intersection",
    "footprint",
    "footprints",
    "ecef_to_lat_lon",
]

#: WGS-84 polar semi-axis [m] (flattening 1/298.257223563).
WGS84_B = R_EARTH * (1.0 - 1.0 / 298.257223563)


@dataclass(frozen=True)
class Earth:
    """Ellipsoid of revolution: equatorial radius ``a`` and polar radius ``b`` [m]."""

    a: float = R_EARTH
    b: float = R_EARTH

    def __post_init__(self):
        object.__setattr__(self, "a", positive(self.a, "earth.a"))
        object.__setattr__(self, "b", positive(self.b, "earth.b"))

    @classmethod
    def sphere(cls, radius: float = R_EARTH) -> "Earth":
        return cls(radius, radius)

    @classmethod
    def wgs84(cls) -> "Earth":
        return cls(R_EARTH, WGS84_B)

    @property
    def is_sphere(self) -> bool:
        return self.a == self.b

    def radius(self, lat: float) -> float:
        r"""Geocentric radius r_e(phi) at geocentric latitude phi [rad] (the r_e(lambda, phi) of Section 7.2)."""
        if self.is_sphere:
            return self.a
        c, s = math.cos(lat), math.sin(lat)
        return self.a * self.b / math.sqrt((self.b * c) ** 2 + (self.a * s) ** 2)


@dataclass(frozen=True)
class Footprint:
    """Where a boresight meets the surface: geocentric latitude/longitude [deg] and the ECEF point [m]."""

    lat_deg: float
    lon_deg: float
    point_E: np.ndarray
    slant_range: float


def validate_lat_lon(lon_deg, lat_deg, field: str = "reference") -> tuple[float, float]:
    """Longitude in [-180, 360) and latitude in [-90, 90] degrees; errors name ``<field>.lon`` / ``.lat``."""
    lat = finite_float(lat_deg, f"{field}.lat")
    lon = finite_float(lon_deg, f"{field}.lon")
    if not -90.0 <= lat <= 90.0:
        raise ToolboxInputError(f"{field}.lat", f"latitude must lie in [-90, 90] deg, got {lat}")
    if not -180.0 <= lon < 360.0:
        raise ToolboxInputError(f"{field}.lon", f"longitude must lie in [-180, 360) deg, got {lon}")
    return lon, lat


def target_ecef(lon_deg: float, lat_deg: float, earth: Earth = Earth()) -> np.ndarray:
    r"""Target position in ECEF (7.9): ``r_t^ef = r_e(lambda, phi) [c_phi c_lambda, c_phi s_lambda, s_phi]``."""
    lon, lat = validate_lat_lon(lon_deg, lat_deg)
    lam, phi = math.radians(lon), math.radians(lat)
    return earth.radius(phi) * np.array([math.cos(phi) * math.cos(lam), math.cos(phi) * math.sin(lam), math.sin(phi)])


def boresight_intersection(r, u, earth: Earth = Earth()) -> Optional[np.ndarray]:
    """First point where the ray ``r + s u`` (s >= 0, any frame with z along the polar axis) meets the surface.

    Solves ``|D (r + s u)|^2 = 1`` with ``D = diag(1/a, 1/a, 1/b)``; returns ``None`` when the
    discriminant is negative (the ray misses), the nearest root is behind the spacecraft,
    or the spacecraft is inside the Earth.
    """
    r = np.asarray(r, dtype=float)
    u = np.asarray(u, dtype=float)
    d = np.array([1.0 / earth.a, 1.0 / earth.a, 1.0 / earth.b])
    rs, us = r * d, u * d
    A = us @ us
    B = rs @ us
    C = rs @ rs - 1.0
    if C <= 0.0 or A == 0.0:
        return None
    disc = B * B - A * C
    if disc < 0.0:
        return None
    s = (-B - math.sqrt(disc)) / A  # nearer root; C > 0 means both roots share a sign
    if s < 0.0:
        return None
    return r + s * u


def ecef_to_lat_lon(x_E) -> tuple[float, float]:
    """Geocentric latitude and longitude (-180, 180] of an ECEF point, degrees."""
    x = np.asarray(x_E, dtype=float)
    return math.degrees(math.atan2(x[2], math.hypot(x[0], x[1]))), math.degrees(math.atan2(x[1], x[0]))


def _R_ecef_eci(t: float, alpha: float, omega_e: float) -> np.ndarray:
    th = omega_e * t + alpha
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # transpose of (2.21)


def footprint(
    r_I, u_I, t: float, earth: Earth = Earth(), *, alpha: float = 0.0, omega_e: float = OMEGA_EARTH
) -> Optional[Footprint]:
    """Footprint of boresight ``u_I`` from ECI position ``r_I`` at time t, or ``None`` (no intersection).

    ECI -> ECEF is the transpose of (2.21), ``R^i_ef = R_z(omega_e t + alpha)``.
    """
    r = vector(r_I, "r_I", 3)
    u = vector(u_I, "u_I", 3)
    n = float(np.linalg.norm(u))
    if n == 0.0:
        raise ToolboxInputError("u_I", "boresight must be a non-zero vector")
    u = u / n
    x = boresight_intersection(r, u, earth)
    if x is None:
        return None
    x_E = _R_ecef_eci(float(t), alpha, omega_e) @ x
    lat, lon = ecef_to_lat_lon(x_E)
    return Footprint(lat, lon, x_E, float(np.linalg.norm(x - r)))


def footprints(t, r_I, u_I, earth: Earth = Earth(), *, alpha: float = 0.0, omega_e: float = OMEGA_EARTH):
    """Array form of :func:`footprint` for samples (N,), (N, 3), (N, 3).

    Returns ``(lat_deg, lon_deg, points_E, hit)``: NaN latitude, longitude and point where the
    boresight misses the Earth, ``hit[k] = False`` there.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    r_I = np.asarray(r_I, dtype=float).reshape(-1, 3)
    u_I = np.asarray(u_I, dtype=float).reshape(-1, 3)
    n = len(t)
    lat = np.full(n, np.nan)
    lon = np.full(n, np.nan)
    pts = np.full((n, 3), np.nan)
    hit = np.zeros(n, dtype=bool)
    for k in range(n):
        f = footprint(r_I[k], u_I[k], t[k], earth, alpha=alpha, omega_e=omega_e)
        if f is not None:
            lat[k], lon[k], pts[k], hit[k] = f.lat_deg, f.lon_deg, f.point_E, True
    return lat, lon, pts, hit
