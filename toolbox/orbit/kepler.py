r"""Two-body orbits: classical elements and Kepler's equation (thesis Section 2.2).

Kernels take plain floats / arrays; :class:`OrbitalElements` is the validated,
user-facing object.  Angles are radians except in :func:`elements_from_altitudes`
(degrees, the scenario format).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validate import finite_float, nonnegative, positive, vector
from ..errors import SimulationError, ToolboxInputError
from .constants import MU_EARTH, R_EARTH

__all__ = [
    "OrbitalElements",
    "elements_from_altitudes",
    "kepler_residual",
    "solve_kepler",
    "true_anomaly_from_eccentric",
    "eccentric_from_true_anomaly",
    "mean_from_true_anomaly",
    "true_from_mean_anomaly",
    "orbit_rate",
    "orbit_rate_dot",
    "elements_to_state",
    "state_to_elements",
    "propagate_kepler",
]


@dataclass(frozen=True)
class OrbitalElements:
    r"""Classical orbit parameters of Section 2.2 (ellipse only).

    Fields: ``a`` semimajor axis [m], ``e`` eccentricity, ``i`` inclination,
    ``raan`` right ascension of the ascending node Omega, ``argp`` argument of
    perigee omega, ``nu`` true anomaly (all angles in rad), plus the central
    body's ``mu`` [m^3/s^2] and ``body_radius`` [m].

    Validation (errors name the field): ``a > 0``; ``0 <= e < 1`` (an ellipse,
    required by (2.13)); perigee radius ``a (1 - e) > body_radius`` (perigee above
    the Earth's surface, (2.10)); ``0 <= i <= pi``; all finite.
    """

    a: float
    e: float
    i: float
    raan: float = 0.0
    argp: float = 0.0
    nu: float = 0.0
    mu: float = MU_EARTH
    body_radius: float = R_EARTH

    def __post_init__(self):
        a = positive(self.a, "a")
        e = nonnegative(self.e, "e")
        if not e < 1.0:
            raise ToolboxInputError("e", f"must satisfy 0 <= e < 1 for an elliptic orbit, got {e}")
        i = finite_float(self.i, "i")
        if not 0.0 <= i <= math.pi:
            raise ToolboxInputError("i", f"must satisfy 0 <= i <= pi rad, got {i}")
        mu = positive(self.mu, "mu")
        rb = nonnegative(self.body_radius, "body_radius")
        rp = a * (1.0 - e)
        if not rp > rb:
            raise ToolboxInputError(
                "perigee_altitude",
                f"perigee radius a(1-e) = {rp:.6g} m must exceed the body radius {rb:.6g} m "
                f"(altitude {rp - rb:.6g} m <= 0)",
            )
        for name, val in (("a", a), ("e", e), ("i", i), ("mu", mu), ("body_radius", rb)):
            object.__setattr__(self, name, val)
        for name in ("raan", "argp", "nu"):
            object.__setattr__(self, name, finite_float(getattr(self, name), name))

    # derived quantities -----------------------------------------------------
    @property
    def p(self) -> float:
        """Semi-latus rectum p = a (1 - e^2) (2.8)."""
        return self.a * (1.0 - self.e**2)

    @property
    def n(self) -> float:
        """Mean motion n = sqrt(mu / a^3) (after (2.6))."""
        return math.sqrt(self.mu / self.a**3)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.n

    @property
    def perigee_radius(self) -> float:
        """r_p = p / (1 + e) = a (1 - e) ((2.10); the OCR's '1 - e' belongs to r_a)."""
        return self.a * (1.0 - self.e)

    @property
    def apogee_radius(self) -> float:
        """r_a = p / (1 - e) = a (1 + e) (2.9)."""
        return self.a * (1.0 + self.e)

    @property
    def perigee_altitude(self) -> float:
        return self.perigee_radius - self.body_radius

    @property
    def apogee_altitude(self) -> float:
        return self.apogee_radius - self.body_radius

    @property
    def eccentric_anomaly(self) -> float:
        return float(eccentric_from_true_anomaly(self.nu, self.e))

    @property
    def mean_anomaly(self) -> float:
        return float(mean_from_true_anomaly(self.nu, self.e))

    def with_true_anomaly(self, nu: float) -> "OrbitalElements":
        return OrbitalElements(self.a, self.e, self.i, self.raan, self.argp, nu, self.mu, self.body_radius)


def elements_from_altitudes(
    perigee_altitude: float,
    apogee_altitude: float,
    inclination: float,
    raan: float = 0.0,
    arg_perigee: float = 0.0,
    true_anomaly: float = 0.0,
    *,
    mu: float = MU_EARTH,
    body_radius: float = R_EARTH,
) -> OrbitalElements:
    """Elements from perigee/apogee altitudes [m] and angles in **degrees** (scenario format).

    a = (r_a + r_p)/2 (2.7), e = (r_a - r_p)/(r_a + r_p) (2.11), with r = R_e + altitude.
    """
    hp = finite_float(perigee_altitude, "perigee_altitude")
    ha = finite_float(apogee_altitude, "apogee_altitude")
    if not hp > 0.0:
        raise ToolboxInputError("perigee_altitude", f"must be > 0 m (above the Earth's surface), got {hp}")
    if not ha >= hp:
        raise ToolboxInputError("apogee_altitude", f"must be >= perigee_altitude ({hp} m), got {ha}")
    inc = finite_float(inclination, "inclination")
    if not 0.0 <= inc <= 180.0:
        raise ToolboxInputError("inclination", f"must satisfy 0 <= i <= 180 deg, got {inc}")
    rp, ra = body_radius + hp, body_radius + ha
    a = 0.5 * (ra + rp)
    e = (ra - rp) / (ra + rp)
    return OrbitalElements(
        a=a,
        e=e,
        i=math.radians(inc),
        raan=math.radians(finite_float(raan, "raan")),
        argp=math.radians(finite_float(arg_perigee, "arg_perigee")),
        nu=math.radians(finite_float(true_anomaly, "true_anomaly")),
        mu=mu,
        body_radius=body_radius,
    )


# --------------------------------------------------------------------------
# Kepler's equation
# --------------------------------------------------------------------------
def kepler_residual(psi, M, e):
    """Residual of Kepler's equation (2.6): ``psi - e sin(psi) - M``."""
    return np.asarray(psi) - e * np.sin(psi) - np.asarray(M)


def solve_kepler(M, e: float, tol: float = 1e-12, max_iter: int = 50):
    r"""Eccentric anomaly psi from the mean anomaly M (2.6), ``M = psi - e sin psi``.

    The thesis iterates the fixed point (2.13) ``psi_{n+1} = M + e sin(psi_n)``,
    which converges only linearly (rate e).  We solve the same equation by Newton,
    ``psi <- psi - (psi - e sin psi - M)/(1 - e cos psi)``, from the starting value
    ``M + 0.85 e sign(sin M)`` (Danby) on M reduced to [-pi, pi].  Converged when
    ``|residual| < tol`` for every element; otherwise :class:`SimulationError`.
    Accepts scalars or arrays; returns the same shape.
    """
    e = finite_float(e, "e")
    if not 0.0 <= e < 1.0:
        raise ToolboxInputError("e", f"Kepler's equation (2.13) needs 0 <= e < 1, got {e}")
    M = np.asarray(M, dtype=float)
    if not np.all(np.isfinite(M)):
        raise ToolboxInputError("M", "must be finite")
    k = np.round(M / (2.0 * np.pi))
    Mr = M - 2.0 * np.pi * k
    psi = Mr + 0.85 * e * np.sign(np.sin(Mr))
    for _ in range(max_iter):
        f = psi - e * np.sin(psi) - Mr
        if np.all(np.abs(f) < tol):
            break
        psi = psi - f / (1.0 - e * np.cos(psi))
    res = np.abs(psi - e * np.sin(psi) - Mr)
    if not np.all(res < tol):
        raise SimulationError(f"solve_kepler: no convergence (max residual {res.max():.3g} >= {tol:g}, e = {e})")
    out = psi + 2.0 * np.pi * k
    return float(out) if out.ndim == 0 else out


def true_anomaly_from_eccentric(psi, e: float):
    r"""True anomaly from the eccentric anomaly (2.14).

    (2.14) reads ``cos(nu) = (cos(psi) - e)/(1 - e cos(psi))``; the OCR prints
    ``cos(nu)`` in the denominator, which is wrong.  To keep the quadrant we use the
    equivalent half-angle form ``tan(nu/2) = sqrt((1+e)/(1-e)) tan(psi/2)``.
    """
    psi = np.asarray(psi, dtype=float)
    nu = 2.0 * np.arctan2(math.sqrt(1.0 + e) * np.sin(psi / 2.0), math.sqrt(1.0 - e) * np.cos(psi / 2.0))
    return float(nu) if nu.ndim == 0 else nu


def eccentric_from_true_anomaly(nu, e: float):
    """Inverse of (2.14): psi = 2 atan2(sqrt(1-e) sin(nu/2), sqrt(1+e) cos(nu/2))."""
    nu = np.asarray(nu, dtype=float)
    psi = 2.0 * np.arctan2(math.sqrt(1.0 - e) * np.sin(nu / 2.0), math.sqrt(1.0 + e) * np.cos(nu / 2.0))
    return float(psi) if psi.ndim == 0 else psi


def mean_from_true_anomaly(nu, e: float):
    """M = psi - e sin(psi) (2.6) with psi from the true anomaly."""
    psi = eccentric_from_true_anomaly(nu, e)
    return psi - e * np.sin(psi)


def true_from_mean_anomaly(M, e: float):
    """nu(M) via (2.13) (Newton) and (2.14)."""
    return true_anomaly_from_eccentric(solve_kepler(M, e), e)


def orbit_rate(nu, a: float, e: float, mu: float = MU_EARTH):
    r"""True orbit rate (2.15): ``nu_dot = n (1 + e cos nu)^2 / (1 - e^2)^(3/2)``."""
    n = math.sqrt(mu / a**3)
    return n * (1.0 + e * np.cos(nu)) ** 2 / (1.0 - e**2) ** 1.5


def orbit_rate_dot(nu, a: float, e: float, mu: float = MU_EARTH):
    r"""Rate of the orbit rate (2.16): ``nu_ddot = -2 n^2 e (1 + e cos nu)^3 sin(nu) / (1 - e^2)^3``.

    Derivation: d/dt of (2.15) = 2 n (1+e cos nu)(-e sin nu) nu_dot / (1-e^2)^(3/2).
    """
    n2 = mu / a**3
    return -2.0 * n2 * e * (1.0 + e * np.cos(nu)) ** 3 * np.sin(nu) / (1.0 - e**2) ** 3


# --------------------------------------------------------------------------
# state <-> elements
# --------------------------------------------------------------------------
def _R_eci_perifocal(raan: float, i: float, argp: float) -> np.ndarray:
    """R^i_pf = Rz(Omega) Rx(i) Rz(omega) (active form; transpose of (2.23) with nu = 0)."""
    cO, sO = math.cos(raan), math.sin(raan)
    ci, si = math.cos(i), math.sin(i)
    cw, sw = math.cos(argp), math.sin(argp)
    return np.array(
        [
            [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
            [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
            [sw * si, cw * si, ci],
        ]
    )


def elements_to_state(el: OrbitalElements) -> tuple[np.ndarray, np.ndarray]:
    r"""ECI position and velocity ``(r_I, v_I)`` from classical elements.

    Perifocal: ``r = p/(1 + e cos nu) [cos nu, sin nu, 0]``,
    ``v = sqrt(mu/p) [-sin nu, e + cos nu, 0]``; rotated to ECI by the inverse of
    (2.22) with nu = 0.
    """
    p = el.p
    cn, sn = math.cos(el.nu), math.sin(el.nu)
    r = p / (1.0 + el.e * cn)
    r_pf = np.array([r * cn, r * sn, 0.0])
    v_pf = math.sqrt(el.mu / p) * np.array([-sn, el.e + cn, 0.0])
    R = _R_eci_perifocal(el.raan, el.i, el.argp)
    return R @ r_pf, R @ v_pf


def state_to_elements(r_I, v_I, mu: float = MU_EARTH, body_radius: float = R_EARTH, tol: float = 1e-11) -> OrbitalElements:
    r"""Osculating classical elements from an ECI state (inverse of :func:`elements_to_state`).

    Singular cases: for ``e < tol`` the perigee is undefined and ``argp = 0``
    (nu is then the argument of latitude); for ``sin i < tol`` the node is
    undefined and ``raan = 0`` (argp measured from x^i).  Raises
    :class:`ToolboxInputError` (field ``e``) for a non-elliptic state.
    """
    r = vector(r_I, "r_I", 3)
    v = vector(v_I, "v_I", 3)
    rn, vn = np.linalg.norm(r), np.linalg.norm(v)
    h = np.cross(r, v)
    hn = np.linalg.norm(h)
    if hn == 0.0:
        raise ToolboxInputError("v_I", "state is rectilinear (r x v = 0)")
    energy = 0.5 * vn**2 - mu / rn  # (2.12)
    if energy >= 0.0:
        raise ToolboxInputError("e", f"state is not elliptic (specific energy {energy:.6g} >= 0, e >= 1)")
    a = -mu / (2.0 * energy)
    e_vec = np.cross(v, h) / mu - r / rn
    e = float(np.linalg.norm(e_vec))
    i = math.acos(max(-1.0, min(1.0, h[2] / hn)))
    k = np.array([0.0, 0.0, 1.0])
    node = np.cross(k, h)
    nn = np.linalg.norm(node)
    equatorial = nn < tol * hn
    raan = 0.0 if equatorial else math.atan2(node[1], node[0])
    # in-plane basis: p1 along node (or x^i), p2 = h_hat x p1
    h_hat = h / hn
    p1 = np.array([1.0, 0.0, 0.0]) if equatorial else node / nn
    p2 = np.cross(h_hat, p1)
    u = math.atan2(r @ p2, r @ p1)  # argument of latitude
    if e < tol:
        argp = 0.0
        nu = u
    else:
        argp = math.atan2(e_vec @ p2, e_vec @ p1)
        nu = u - argp
    wrap = lambda x: (x + math.pi) % (2.0 * math.pi) - math.pi  # noqa: E731
    return OrbitalElements(a, e, i, raan % (2 * math.pi), argp % (2 * math.pi), wrap(nu), mu, body_radius)


def propagate_kepler(el: OrbitalElements, t: float) -> OrbitalElements:
    """Elements after ``t`` seconds of unperturbed motion: M(t) = M0 + n t (2.6), then (2.13)-(2.14)."""
    M = el.mean_anomaly + el.n * finite_float(t, "t")
    return el.with_true_anomaly(float(true_from_mean_anomaly(M, el.e)))
