r"""Orbital perturbing forces (thesis Section 2.7.1), as accelerations per unit mass.

The thesis writes forces ``f`` [N]; here every kernel returns the acceleration
``f / m_s`` [m/s^2] in ECI, and :meth:`PerturbationModel.acceleration` sums the
selected terms (2.120).  Multiply by the mass for the force (e.g. for the
centre-of-mass offset torque (2.122)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..validate import finite_float, nonnegative, positive
from ..errors import ToolboxInputError
from .constants import (
    C_LIGHT,
    J2 as J2_EARTH,
    J3 as J3_EARTH,
    JD_J2000,
    MU_EARTH,
    MU_MOON,
    MU_SUN,
    OMEGA_EARTH,
    R_EARTH,
    SOLAR_FLUX_NOMINAL,
)
from .ephemeris import moon_position_eci, sun_position_eci
from .frames import cross3

__all__ = [
    "Perturbation",
    "parse_perturbations",
    "Spacecraft",
    "ExponentialAtmosphere",
    "PiecewiseExponentialAtmosphere",
    "VALLADO_ATMOSPHERE_TABLE",
    "PerturbationModel",
    "j2_potential",
    "j3_potential",
    "j2_acceleration",
    "j3_acceleration",
    "drag_acceleration",
    "drag_acceleration_aux",
    "semi_major_axis_decay_rate",
    "solar_flux",
    "solar_flux_phase",
    "srp_acceleration",
    "in_cylindrical_shadow",
    "third_body_acceleration",
]


class Perturbation(str, Enum):
    """Perturbation terms of (2.120)."""

    J2 = "j2"  # (2.107)
    J3 = "j3"  # from (2.99)
    DRAG = "drag"  # (2.108)-(2.112)
    SRP = "srp"  # (2.114)-(2.115)
    SUN = "sun"  # (2.119)
    MOON = "moon"  # (2.119)


def parse_perturbations(names, field_name: str = "perturbations") -> frozenset:
    """Set of :class:`Perturbation` from names or members; unknown names raise ToolboxInputError."""
    if isinstance(names, (str, Perturbation)):
        names = [names]
    out = set()
    try:
        items = list(names)
    except TypeError:
        raise ToolboxInputError(field_name, f"must be a list of perturbation names, got {names!r}") from None
    valid = sorted(p.value for p in Perturbation)
    for n in items:
        if isinstance(n, Perturbation):
            out.add(n)
            continue
        key = str(n).strip().lower() if isinstance(n, str) else None
        if key == "gravity" or key == "j2_gravity":
            key = "j2"
        try:
            out.add(Perturbation(key))
        except ValueError:
            raise ToolboxInputError(field_name, f"unknown perturbation {n!r}; expected one of {valid}") from None
    return frozenset(out)


@dataclass(frozen=True)
class Spacecraft:
    """Point-mass properties used by the force models.

    ``mass`` m_s [kg] > 0; ``drag_coefficient`` C_d >= 0 and ``drag_area`` S [m^2] >= 0
    of (2.109) (Section 2.8.2 uses C_d = S = 1, m = 100 kg); ``srp_area`` A [m^2] >= 0
    and ``reflectivity`` epsilon in [0, 1] of (2.115).
    """

    mass: float
    drag_coefficient: float = 1.0
    drag_area: float = 1.0
    srp_area: float = 1.0
    reflectivity: float = 0.5

    def __post_init__(self):
        object.__setattr__(self, "mass", positive(self.mass, "mass"))
        for f in ("drag_coefficient", "drag_area", "srp_area"):
            object.__setattr__(self, f, nonnegative(getattr(self, f), f))
        eps = finite_float(self.reflectivity, "reflectivity")
        if not 0.0 <= eps <= 1.0:
            raise ToolboxInputError("reflectivity", f"must satisfy 0 <= epsilon <= 1, got {eps}")
        object.__setattr__(self, "reflectivity", eps)

    @property
    def ballistic_coefficient(self) -> float:
        """C_d S / (2 m_s) [m^2/kg], the ballistic coefficient named after (2.111)."""
        return self.drag_coefficient * self.drag_area / (2.0 * self.mass)


# --------------------------------------------------------------------------
# atmosphere
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class ExponentialAtmosphere:
    r"""Exponential density (2.108): ``rho = rho0 exp(-(h - h0)/H)``.

    The OCR of (2.108) lost the exponent; we read ``rho0 exp(-(r - r0)/H)`` with
    r - r0 = h - h0 the height above the reference.  Defaults: the Vallado band
    starting at 250 km (rho0 = 7.248e-11 kg/m^3, H = 45.546 km).
    """

    rho0: float = 7.248e-11
    h0: float = 250e3
    scale_height: float = 45546.0

    def __post_init__(self):
        object.__setattr__(self, "rho0", nonnegative(self.rho0, "rho0"))
        object.__setattr__(self, "h0", finite_float(self.h0, "h0"))
        object.__setattr__(self, "scale_height", positive(self.scale_height, "scale_height"))

    def density(self, altitude: float) -> float:
        return self.rho0 * math.exp(-(altitude - self.h0) / self.scale_height)


# Vallado (2013) Table 8-4 (CIRA-72 fit): base altitude [km], nominal density [kg/m^3], scale height [km]
VALLADO_ATMOSPHERE_TABLE = (
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
)


@dataclass(frozen=True)
class PiecewiseExponentialAtmosphere:
    """Piecewise-exponential density by altitude band, (2.108) with the Vallado/Wertz table.

    ``table`` rows are (base altitude [km], nominal density [kg/m^3], scale height [km]),
    ascending; the band whose base is the largest one <= h is used, and the top band
    extends upward.  Negative altitude raises ToolboxInputError (field ``altitude``).
    """

    table: tuple = VALLADO_ATMOSPHERE_TABLE

    def __post_init__(self):
        rows = tuple(tuple(float(x) for x in row) for row in self.table)
        if len(rows) == 0 or any(len(r) != 3 for r in rows):
            raise ToolboxInputError("table", "must be rows of (base_km, density, scale_height_km)")
        bases = [r[0] for r in rows]
        if any(b2 <= b1 for b1, b2 in zip(bases, bases[1:])):
            raise ToolboxInputError("table", "base altitudes must be strictly increasing")
        if any(r[1] < 0 or r[2] <= 0 for r in rows):
            raise ToolboxInputError("table", "densities must be >= 0 and scale heights > 0")
        object.__setattr__(self, "table", rows)
        object.__setattr__(self, "_bases_m", np.array(bases) * 1e3)

    def density(self, altitude: float) -> float:
        if not altitude >= 0.0:
            raise ToolboxInputError("altitude", f"must be >= 0 m (above the surface), got {altitude}")
        k = int(np.searchsorted(self._bases_m, altitude, side="right")) - 1
        h0, rho0, H = self.table[k]
        return rho0 * math.exp(-(altitude / 1e3 - h0) / H)


# --------------------------------------------------------------------------
# gravity
# --------------------------------------------------------------------------
def j2_potential(r_I, mu: float = MU_EARTH, R_e: float = R_EARTH, J2: float = J2_EARTH) -> float:
    r"""U_J2 of (2.98): ``(mu/r) (R_e/r)^2 J2 (3 sin^2(phi) - 1)/2`` with sin(phi) = z/r (2.101)."""
    r = np.asarray(r_I, dtype=float)
    rn = math.sqrt(r @ r)
    s = r[2] / rn
    return mu / rn * (R_e / rn) ** 2 * J2 * 0.5 * (3.0 * s * s - 1.0)


def j3_potential(r_I, mu: float = MU_EARTH, R_e: float = R_EARTH, J3: float = J3_EARTH) -> float:
    r"""U_J3 of (2.99): ``(mu/r) (R_e/r)^3 J3 (5 sin^3(phi) - 3 sin(phi))/2``."""
    r = np.asarray(r_I, dtype=float)
    rn = math.sqrt(r @ r)
    s = r[2] / rn
    return mu / rn * (R_e / rn) ** 3 * J3 * 0.5 * (5.0 * s**3 - 3.0 * s)


def j2_acceleration(r_I, mu: float = MU_EARTH, R_e: float = R_EARTH, J2: float = J2_EARTH) -> np.ndarray:
    r"""J2 perturbation (2.107), ``f = -grad U_J2`` (2.102):

    .. math:: f_{J2} = \tfrac{3}{2}\mu J_2 R_e^2
       \begin{bmatrix} 5xz^2/r^7 - x/r^5\\ 5yz^2/r^7 - y/r^5\\ 5z^3/r^7 - 3z/r^5\end{bmatrix}

    (the OCR's ``1/2 (15 x z^2/r^7 - 3 x/r^5)`` etc. is the same expression).
    """
    x, y, z = np.asarray(r_I, dtype=float)
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = 1.5 * mu * J2 * R_e**2 / r**5
    q = 5.0 * z * z / r2
    return k * np.array([x * (q - 1.0), y * (q - 1.0), z * (q - 3.0)])


def j3_acceleration(r_I, mu: float = MU_EARTH, R_e: float = R_EARTH, J3: float = J3_EARTH) -> np.ndarray:
    r"""J3 perturbation ``f = -grad U_J3`` with U_J3 of (2.99) (the thesis stops at the potential):

    .. math:: f_{J3} = -\tfrac{5}{2}\frac{\mu J_3 R_e^3}{r^7}
        \begin{bmatrix} x(3z - 7z^3/r^2)\\ y(3z - 7z^3/r^2)\\ 6z^2 - 7z^4/r^2 - \tfrac{3}{5}r^2\end{bmatrix}
    """
    x, y, z = np.asarray(r_I, dtype=float)
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = -2.5 * mu * J3 * R_e**3 / r**7
    g = 3.0 * z - 7.0 * z**3 / r2
    return k * np.array([x * g, y * g, 6.0 * z * z - 7.0 * z**4 / r2 - 0.6 * r2])


# --------------------------------------------------------------------------
# drag
# --------------------------------------------------------------------------
def drag_acceleration(v_rel_I, density: float, sc: Spacecraft) -> np.ndarray:
    r"""Drag acceleration (2.109)-(2.111): ``-(C_d S / 2 m) rho |v| v``, opposite to the velocity.

    ``v_rel_I`` is the velocity relative to the atmosphere (the thesis uses the
    inertial velocity; :class:`PerturbationModel` can subtract Earth rotation).
    """
    v = np.asarray(v_rel_I, dtype=float)
    return -sc.ballistic_coefficient * density * math.sqrt(v @ v) * v


def drag_acceleration_aux(r_I, v_I, density: float, sc: Spacecraft) -> np.ndarray:
    r"""Drag in the orbit frame via the auxiliary frame, (2.112):
    ``f^o = C^o_a [0, -rho v^2 C_d S/(2 m), 0]^T``.  Returns the orbit-frame vector."""
    from .frames import R_orbit_aux_from_state

    v = np.asarray(v_I, dtype=float)
    F = sc.ballistic_coefficient * density * (v @ v)
    return R_orbit_aux_from_state(r_I, v_I) @ np.array([0.0, -F, 0.0])


def semi_major_axis_decay_rate(a: float, density: float, sc: Spacecraft, mu: float = MU_EARTH) -> float:
    r"""Semi-major-axis decay under drag on a circular orbit (2.113):
    ``da/dt = -rho (C_d S / m) n a^2 = -rho (C_d S/m) sqrt(mu a)``.

    The OCR prints ``-rho a n C_d S/m``, which is not a velocity; the square on a
    follows from dE/dt = -F_atm v with E = -mu/(2a) (2.12).
    """
    n = math.sqrt(mu / a**3)
    return -density * (sc.drag_coefficient * sc.drag_area / sc.mass) * n * a * a


# --------------------------------------------------------------------------
# solar radiation pressure
# --------------------------------------------------------------------------
def solar_flux(D: float) -> float:
    """Mean solar energy flux [W/m^2] at the Earth (2.114): ``1358 / (1.0004 + 0.0334 cos D)``.

    D is the phase of the year [rad] counted from July 4 (aphelion).
    """
    return 1358.0 / (1.0004 + 0.0334 * math.cos(D))


def solar_flux_phase(jd: float) -> float:
    """Phase D of (2.114) [rad]: 2 pi (days since 2000 July 4, 0h) / 365.25."""
    return 2.0 * math.pi * (((jd - 2451729.5) / 365.25) % 1.0)


def in_cylindrical_shadow(r_I, r_sun_I, R_e: float = R_EARTH) -> bool:
    """Cylindrical Earth shadow: behind the Earth and within R_e of the Earth-Sun line."""
    r = np.asarray(r_I, dtype=float)
    s = np.asarray(r_sun_I, dtype=float)
    s = s / np.linalg.norm(s)
    along = r @ s
    return bool(along < 0.0 and np.linalg.norm(r - along * s) < R_e)


def srp_acceleration(r_I, r_sun_I, sc: Spacecraft, flux: float = SOLAR_FLUX_NOMINAL, normal_I=None) -> np.ndarray:
    r"""Solar radiation pressure on a flat plate (2.115), divided by the mass:

    .. math:: f_{rad} = -\frac{F_s}{c}\cos\theta\, A\,[(1-\varepsilon) e_{sun} + 2\varepsilon\cos\theta\, n] / m

    ``e_sun`` points from the spacecraft to the Sun, ``cos(theta) = n . e_sun``.  Without
    ``normal_I`` the plate faces the Sun (n = e_sun, cos theta = 1), giving
    ``-(F_s/c) A (1 + epsilon) e_sun / m``.  A plate facing away (cos theta <= 0) gets no force.
    """
    e_sun = np.asarray(r_sun_I, dtype=float) - np.asarray(r_I, dtype=float)
    e_sun = e_sun / np.linalg.norm(e_sun)
    n = e_sun if normal_I is None else np.asarray(normal_I, dtype=float) / np.linalg.norm(normal_I)
    c = float(n @ e_sun)
    if c <= 0.0:
        return np.zeros(3)
    eps = sc.reflectivity
    return -(flux / C_LIGHT) * c * sc.srp_area * ((1.0 - eps) * e_sun + 2.0 * eps * c * n) / sc.mass


# --------------------------------------------------------------------------
# third bodies
# --------------------------------------------------------------------------
def third_body_acceleration(r_I, r_body_I, mu_body: float) -> np.ndarray:
    r"""Third-body perturbation (2.119) for one body j:

    .. math:: f = \mu_j\left(\frac{r_{2j}}{r_{2j}^3} - \frac{r_{1j}}{r_{1j}^3}\right),
        \quad r_{2j} = r_j - r,\ r_{1j} = r_j

    (spacecraft-to-body minus Earth-to-body; the OCR's minus sign between the two
    terms is the one that makes the force vanish at the Earth's centre).
    """
    rj = np.asarray(r_body_I, dtype=float)
    d = rj - np.asarray(r_I, dtype=float)
    return mu_body * (d / (d @ d) ** 1.5 - rj / (rj @ rj) ** 1.5)


# --------------------------------------------------------------------------
# the total (2.120)
# --------------------------------------------------------------------------
def _default_atmosphere():
    return PiecewiseExponentialAtmosphere()


@dataclass(frozen=True)
class PerturbationModel:
    """Selected perturbations and their environment; ``acceleration`` is (2.120) / m_s.

    ``include``: names or :class:`Perturbation` members (unknown names raise
    ToolboxInputError, field ``perturbations``).  ``atmosphere``: any object with
    ``density(altitude_m)``.  ``epoch_jd``: Julian date (TT) at t = 0, used by the
    Sun/Moon series and the phase D of (2.114).  ``rotating_atmosphere``: drag
    uses ``v - S(omega_e z) r`` (the thesis uses the inertial velocity, False).
    ``eclipse``: cylindrical Earth shadow for SRP (default False, as the thesis).
    """

    include: frozenset = frozenset()
    atmosphere: object = field(default_factory=_default_atmosphere)
    epoch_jd: float = JD_J2000
    rotating_atmosphere: bool = False
    eclipse: bool = False
    mu: float = MU_EARTH
    R_e: float = R_EARTH
    J2: float = J2_EARTH
    J3: float = J3_EARTH

    def __post_init__(self):
        object.__setattr__(self, "include", parse_perturbations(self.include))
        if not callable(getattr(self.atmosphere, "density", None)):
            raise ToolboxInputError("atmosphere", "must have a density(altitude) method")
        object.__setattr__(self, "epoch_jd", finite_float(self.epoch_jd, "epoch_jd"))
        object.__setattr__(self, "mu", positive(self.mu, "mu"))
        object.__setattr__(self, "R_e", positive(self.R_e, "R_e"))
        object.__setattr__(self, "J2", finite_float(self.J2, "J2"))
        object.__setattr__(self, "J3", finite_float(self.J3, "J3"))

    @property
    def is_empty(self) -> bool:
        return not self.include

    def components(self, t: float, r_I, v_I, sc: Spacecraft) -> dict:
        """Each selected term of (2.120) as an ECI acceleration [m/s^2], keyed by Perturbation."""
        r = np.asarray(r_I, dtype=float)
        v = np.asarray(v_I, dtype=float)
        out = {}
        inc = self.include
        if Perturbation.J2 in inc:
            out[Perturbation.J2] = j2_acceleration(r, self.mu, self.R_e, self.J2)
        if Perturbation.J3 in inc:
            out[Perturbation.J3] = j3_acceleration(r, self.mu, self.R_e, self.J3)
        if Perturbation.DRAG in inc:
            alt = math.sqrt(r @ r) - self.R_e
            v_rel = v - cross3((0.0, 0.0, OMEGA_EARTH), r) if self.rotating_atmosphere else v
            out[Perturbation.DRAG] = drag_acceleration(v_rel, self.atmosphere.density(alt), sc)
        jd = self.epoch_jd + t / 86400.0
        r_sun = None
        if Perturbation.SRP in inc or Perturbation.SUN in inc:
            r_sun = sun_position_eci(jd)
        if Perturbation.SRP in inc:
            if self.eclipse and in_cylindrical_shadow(r, r_sun, self.R_e):
                out[Perturbation.SRP] = np.zeros(3)
            else:
                out[Perturbation.SRP] = srp_acceleration(r, r_sun, sc, solar_flux(solar_flux_phase(jd)))
        if Perturbation.SUN in inc:
            out[Perturbation.SUN] = third_body_acceleration(r, r_sun, MU_SUN)
        if Perturbation.MOON in inc:
            out[Perturbation.MOON] = third_body_acceleration(r, moon_position_eci(jd), MU_MOON)
        return out

    def acceleration(self, t: float, r_I, v_I, sc: Spacecraft) -> np.ndarray:
        """Total perturbing acceleration f_d / m_s of (2.120) in ECI [m/s^2]."""
        if not self.include:
            return np.zeros(3)
        return sum(self.components(t, r_I, v_I, sc).values(), np.zeros(3))
