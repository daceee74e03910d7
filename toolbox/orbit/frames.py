r"""Reference frames and their rotations (thesis Sections 2.3-2.4, (2.67)-(2.68)).

Naming: ``R_a_b`` is the thesis's ``R^a_b``; it maps coordinates in frame *b*
to frame *a* (``r^a = R^a_b r^b``), matching ``rotation_matrix(q_ab)`` of
:mod:`toolbox.attitude.quaternion`.  Frames: ``I`` ECI (F^i), ``E`` ECEF
(F^ef), ``N`` NED (F^n), ``L`` orbit frame (F^l / F^f, axes e_r, e_theta, e_h),
``A`` auxiliary velocity frame (F^a).
"""

from __future__ import annotations

import math

import numpy as np

from ..validate import finite_float, nonnegative
from ..errors import ToolboxInputError
from .constants import OMEGA_EARTH

__all__ = [
    "R_eci_ecef",
    "R_ecef_ned",
    "R_orbit_eci",
    "R_eci_orbit",
    "R_eci_orbit_from_state",
    "R_orbit_aux",
    "R_orbit_aux_from_state",
    "orbit_frame_rates",
    "orbit_frame_rates_exact",
    "true_anomaly_rates_from_state",
    "cross3",
]


def cross3(a, b) -> np.ndarray:
    """a x b of two 3-vectors (1-D), with the products and differences of ``np.cross`` (the same
    values), without its axis handling: ``np.cross`` costs about 20 us a call, and the adaptive
    relative-orbit runs call it several times per derivative evaluation."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _Rx_frame(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _Rz_frame(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def R_eci_ecef(t: float, alpha: float = 0.0, omega_e: float = OMEGA_EARTH) -> np.ndarray:
    r"""ECEF -> ECI rotation ``R^i_ef`` (2.21): a rotation about z by ``omega_e t + alpha``.

    .. math:: R^i_{ef} = \begin{bmatrix} c & -s & 0\\ s & c & 0\\ 0&0&1\end{bmatrix},\ c = \cos(\omega_e t+\alpha)
    """
    th = finite_float(omega_e, "omega_e") * finite_float(t, "t") + finite_float(alpha, "alpha")
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def R_ecef_ned(latitude: float, longitude: float) -> np.ndarray:
    r"""NED -> ECEF rotation ``R^ef_n`` (2.20) for geodetic latitude phi and longitude lambda [rad].

    Columns are the north, east and down unit vectors in ECEF.
    """
    phi = finite_float(latitude, "latitude")
    lam = finite_float(longitude, "longitude")
    if not -math.pi / 2 <= phi <= math.pi / 2:
        raise ToolboxInputError("latitude", f"must lie in [-pi/2, pi/2], got {phi}")
    cl, sl, cp, sp = math.cos(lam), math.sin(lam), math.cos(phi), math.sin(phi)
    return np.array(
        [
            [-cl * sp, -sl, -cl * cp],
            [-sl * sp, cl, -sl * cp],
            [cp, 0.0, -sp],
        ]
    )


def R_orbit_eci(raan: float, inclination: float, argp: float, nu: float) -> np.ndarray:
    r"""ECI -> orbit frame ``R^o_i = R_z(omega + nu) R_x(i) R_z(Omega)`` (2.22)-(2.23).

    The elementary matrices are the frame (passive) rotations printed in (2.23);
    rows of the result are e_r, e_theta, e_h expressed in ECI.
    """
    return _Rz_frame(argp + nu) @ _Rx_frame(inclination) @ _Rz_frame(raan)


def R_eci_orbit(raan: float, inclination: float, argp: float, nu: float) -> np.ndarray:
    r"""Orbit -> ECI, ``R^i_o = R_z^T(Omega) R_x^T(i) R_z^T(omega + nu)`` (2.24)-(2.25)."""
    return _Rz_frame(raan).T @ _Rx_frame(inclination).T @ _Rz_frame(argp + nu).T


def R_eci_orbit_from_state(r_I, v_I) -> np.ndarray:
    r"""Orbit frame of (2.17) from a position/velocity: columns ``[e_r, e_theta, e_h]`` in ECI.

    ``e_r = r/|r|``, ``e_h = h/|h|`` with ``h = S(r) r_dot``, ``e_theta = S(e_h) e_r``.
    Returns ``R^i_l`` (maps orbit-frame coordinates to ECI).
    """
    r = np.asarray(r_I, dtype=float)
    v = np.asarray(v_I, dtype=float)
    e_r = r / np.linalg.norm(r)
    h = cross3(r, v)
    e_h = h / np.linalg.norm(h)
    e_t = cross3(e_h, e_r)
    return np.column_stack((e_r, e_t, e_h))


def R_orbit_aux(e: float, nu: float) -> np.ndarray:
    r"""Auxiliary (velocity) frame -> orbit frame, ``C^o_a`` of (2.30).

    Reading: with ``v = sqrt(mu/p) sqrt(1 + e^2 + 2 e cos nu)``,

    .. math:: C^o_a = \frac{1}{v}\sqrt{\frac{\mu}{p}}
        \begin{bmatrix} 1+e\cos\nu & e\sin\nu & 0\\ -e\sin\nu & 1+e\cos\nu & 0\\
        0 & 0 & v\sqrt{p/\mu}\end{bmatrix}.

    The second axis of F^a is the velocity direction e_v (the drag force of (2.112)
    is ``[0, -F, 0]^T`` in F^a), the first is ``S(e_v) e_h`` and the third is e_h.
    With the prefactor the matrix is a proper rotation; (2.31),
    ``det = 1 + e^2 + 2 e cos nu``, is the determinant of the 2x2 bracket alone.
    """
    e = nonnegative(e, "e")
    nu = finite_float(nu, "nu")
    c = 1.0 + e * math.cos(nu)
    s = e * math.sin(nu)
    k = 1.0 / math.sqrt(c * c + s * s)
    return np.array([[k * c, k * s, 0.0], [-k * s, k * c, 0.0], [0.0, 0.0, 1.0]])


def R_orbit_aux_from_state(r_I, v_I) -> np.ndarray:
    """``C^o_a`` of (2.30) computed from the state (valid for any, also perturbed, orbit)."""
    R_I_L = R_eci_orbit_from_state(r_I, v_I)
    v_L = R_I_L.T @ np.asarray(v_I, dtype=float)
    e_v = v_L / np.linalg.norm(v_L)
    e_h = np.array([0.0, 0.0, 1.0])
    e_1 = cross3(e_v, e_h)
    return np.column_stack((e_1, e_v, e_h))


def orbit_frame_rates(r_I, v_I, a_I) -> tuple[np.ndarray, np.ndarray]:
    r"""Orbit-frame angular velocity and acceleration in ECI, (2.67)-(2.68).

    .. math:: \omega^i_{i,l} = \frac{S(r)\dot r}{r^T r},\qquad
        \dot\omega^i_{i,l} = \frac{r^T r\,S(r)\ddot r - 2 r^T\dot r\,S(r)\dot r}{(r^T r)^2}

    (2.68) is the time derivative of (2.67).  These are exact when the
    acceleration has no component normal to the orbit plane (e.g. Keplerian or
    in-plane drag); otherwise the frame (2.17) also turns about e_r, see
    :func:`orbit_frame_rates_exact`.  In the orbit frame, ``omega^l = R^l_i omega^i``
    and ``omega_dot^l = R^l_i omega_dot^i`` (the S(omega) omega term the OCR of the
    sentence after (2.68) suggests vanishes identically).
    """
    r = np.asarray(r_I, dtype=float)
    v = np.asarray(v_I, dtype=float)
    a = np.asarray(a_I, dtype=float)
    rr = r @ r
    w = cross3(r, v) / rr
    w_dot = (rr * cross3(r, a) - 2.0 * (r @ v) * cross3(r, v)) / rr**2
    return w, w_dot


def orbit_frame_rates_exact(r_I, v_I, a_I, a_pert_I=None, a_pert_dot_I=None) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact angular velocity/acceleration (ECI) of the frame (2.17) along a perturbed orbit.

    Extends (2.67)-(2.68).  With ``h = S(r) v`` and the perturbing acceleration
    ``a_p`` (its out-of-plane part ``a_p . e_h`` turns h about e_r):

    .. math:: \omega = \frac{S(r) v}{r^T r} + \frac{(a_p^T h)}{h^T h} r

    The derivative of the second term uses ``d/dt(a_p)`` (``a_pert_dot_I``, the
    total time derivative along the trajectory).  With ``a_pert_I = None`` this
    is (2.67)-(2.68).
    """
    w, w_dot = orbit_frame_rates(r_I, v_I, a_I)
    if a_pert_I is None:
        return w, w_dot
    r = np.asarray(r_I, dtype=float)
    v = np.asarray(v_I, dtype=float)
    a = np.asarray(a_I, dtype=float)
    ap = np.asarray(a_pert_I, dtype=float)
    apd = np.zeros(3) if a_pert_dot_I is None else np.asarray(a_pert_dot_I, dtype=float)
    h = cross3(r, v)
    hh = h @ h
    h_dot = cross3(r, a)
    k = (ap @ h) / hh
    k_dot = (apd @ h + ap @ h_dot) / hh - 2.0 * (ap @ h) * (h @ h_dot) / hh**2
    return w + k * r, w_dot + k_dot * r + k * v


def true_anomaly_rates_from_state(r_I, v_I, a_I) -> tuple[float, float, float]:
    r"""Leader radius r_l, orbit rate nu_dot and nu_ddot from a state.

    ``nu_dot = |h| / r^2`` equals (2.15) and its derivative equals (2.16) on a
    Keplerian orbit; here ``nu_ddot = (e_h . S(r) a)/r^2 - 2 |h| (r . v)/r^4`` also
    holds for in-plane perturbations.  Used by the true-anomaly model (2.52).
    """
    r = np.asarray(r_I, dtype=float)
    v = np.asarray(v_I, dtype=float)
    a = np.asarray(a_I, dtype=float)
    rr = r @ r
    h = cross3(r, v)
    hn = math.sqrt(h @ h)
    nu_dot = hn / rr
    nu_ddot = (h @ cross3(r, a)) / (hn * rr) - 2.0 * hn * (r @ v) / rr**2
    return math.sqrt(rr), nu_dot, nu_ddot
