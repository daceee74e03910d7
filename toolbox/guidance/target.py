r"""Target-pointing leader and follower references (thesis Section 7.2, (7.9)-(7.37)).

Frames and names follow :mod:`toolbox.orbit.frames`: ``I`` ECI, ``E`` ECEF, ``L``
the leader orbit frame (e_r, e_theta, e_h), ``D`` a desired (pointing) frame.

Pointing geometry
-----------------
* Target (7.9)-(7.10): ``r_t^I = R^i_ef(t) r_t^ef``; with ``omega_e = [0, 0, w_e]``
  constant, ``r_t_dot = S(omega_e) r_t`` (7.15) and ``r_t_ddot = S^2(omega_e) r_t`` (7.16)
  (``S(omega_e)`` commutes with the z-rotation (2.21)).
* Leader (7.11), (7.13)-(7.14): ``l = r_t - r_l``, ``l_dot = r_t_dot - v_l``,
  ``l_ddot = r_t_ddot - a_l``.
* Follower (7.29), (7.32)-(7.33): ``l = r_t - r_l - R^i_l p`` with
  ``d/dt (R^i_l p) = R^i_l (p_dot + S(w) p)`` and
  ``d^2/dt^2 (R^i_l p) = R^i_l (p_ddot + 2 S(w) p_dot + (S(w_dot) + S^2(w)) p)``,
  ``w = omega^l_{i,l}`` (2.67)-(2.68), ``p`` the relative position in F^l.  (7.32)-(7.33)
  print the same terms with the rates in ECI.

Minimum-norm angular velocity (7.17)-(7.26)
-------------------------------------------
The boresight ``b = l/|l|`` (7.18) moves as ``b_dot = S(omega) b`` (7.17).  Minimising
``1/2 k omega^T omega`` (7.20) subject to (7.17) gives ``omega^T l = 0`` (7.23) and

.. math:: \omega^i_{i,d} = S(b)\dot b = \frac{S(l)\dot l}{\|l\|^2}\quad(7.24)\text{-}(7.25),\qquad
          \dot\omega^i_{i,d} = \frac{S(l)\ddot l\,\|l\|^2 - 2 l^T\dot l\,S(l)\dot l}{\|l\|^4}\quad(7.26)

(the derivative of (7.25): ``S(l_dot) l_dot = 0``).

Desired frame (7.12)/(7.30) - our reading
-----------------------------------------
The OCR of (7.12) prints ``x_ld = l/|l|, y_ld = S(x_ld)(-h_l)/|.|, z_ld = S(x_ld) y_ld``
(``-h_l`` read from "-hy": the orbit angular momentum ``h = S(r) v``; the position
``r_l`` would make the frame singular at every overflight).  Section 7.3.2 states that
the reference has "no rotation about the z-axis ... because of the assumption of no
rotation along the pointing axis", so the pointing axis is **z**, as in (7.1).  We
therefore build ``z = l/|l|``, ``y = S(z)(-h)/|S(z)(-h)|``, ``x = S(y) z``, with ``h``
the angular momentum of the spacecraft's own orbit.

This construction fixes only the attitude about the boresight at t0.  The frame it
defines at later times spins about the boresight, which contradicts (7.23)-(7.24);
the desired attitude is therefore *propagated* with the kinematics (3.1),
``q_dot = T(q) omega^d``, from the constructed q(t0), which (i) keeps z exactly on
``l/|l|`` (``z_dot = S(omega) z = b_dot``), (ii) has exactly the rate (7.25) with zero
boresight component, and (iii) is continuous by construction (no sign flips;
:func:`continuous_quaternions` does the same for sampled constructed frames, the
"continuity of solution" the text asks for after (7.12)).

Body-frame forms: (7.27)-(7.28) and (7.36)-(7.37), :func:`rate_in_body` and
:func:`relative_rate_in_body`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..validate import finite_float, vector
from ..attitude.quaternion import from_rotation_matrix
from ..core.quaternion import kinematics as _kinematics, rotation_matrix as _rotation_matrix
from ..errors import ToolboxInputError
from ..orbit.constants import MU_EARTH, OMEGA_EARTH
from .footprint import Earth, target_ecef, validate_lat_lon

__all__ = [
    "Target",
    "PointingVector",
    "min_norm_rate",
    "pointing_frame",
    "leader_pointing_vector",
    "follower_pointing_vector",
    "rate_in_body",
    "relative_rate_in_body",
    "continuous_quaternions",
    "QuinticTransfer",
    "KeplerLeader",
    "GeneratedReference",
    "generate_target_reference",
]


def _S(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class Target:
    """A point fixed on the Earth: longitude/latitude [deg] (7.9), Earth model and ECEF->ECI angle.

    ``alpha`` is the angle of (2.21) at t = 0 [rad]; ``omega_e`` the Earth rate [rad/s].
    """

    lon_deg: float
    lat_deg: float
    earth: Earth = field(default_factory=Earth)
    alpha: float = 0.0
    omega_e: float = OMEGA_EARTH

    def __post_init__(self):
        lon, lat = validate_lat_lon(self.lon_deg, self.lat_deg)
        object.__setattr__(self, "lon_deg", lon)
        object.__setattr__(self, "lat_deg", lat)
        object.__setattr__(self, "alpha", finite_float(self.alpha, "reference.alpha"))
        object.__setattr__(self, "omega_e", finite_float(self.omega_e, "reference.omega_e"))
        if not isinstance(self.earth, Earth):
            raise ToolboxInputError("reference.earth", "must be an Earth")

    @property
    def r_E(self) -> np.ndarray:
        """(7.9)."""
        return target_ecef(self.lon_deg, self.lat_deg, self.earth)

    def inertial(self, t: float):
        """(r_t, r_t_dot, r_t_ddot) in ECI: (7.10), (7.15), (7.16)."""
        th = self.omega_e * t + self.alpha
        c, s = math.cos(th), math.sin(th)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # R^i_ef (2.21)
        r = R @ self.r_E
        w = self.omega_e
        rd = np.array([-w * r[1], w * r[0], 0.0])  # S(omega_e) r
        rdd = np.array([-w * w * r[0], -w * w * r[1], 0.0])  # S^2(omega_e) r
        return r, rd, rdd


@dataclass(frozen=True)
class PointingVector:
    """A pointing vector l with its first two derivatives (same frame, derivative taken in that frame)."""

    l: np.ndarray
    l_dot: np.ndarray
    l_ddot: np.ndarray

    @property
    def boresight(self) -> np.ndarray:
        return self.l / np.linalg.norm(self.l)

    def rates(self) -> tuple[np.ndarray, np.ndarray]:
        """The minimum-norm (omega, omega_dot) of (7.25)-(7.26) in this frame."""
        return min_norm_rate(self.l, self.l_dot, self.l_ddot)


def min_norm_rate(l, l_dot, l_ddot) -> tuple[np.ndarray, np.ndarray]:
    r"""(7.25)-(7.26): :math:`\omega = S(l)\dot l/\|l\|^2`, :math:`\dot\omega = (S(l)\ddot l\|l\|^2 - 2 l^T\dot l S(l)\dot l)/\|l\|^4`.

    Also (7.34)-(7.35) for the follower and, expressed in F^l, the nadir-mode rate
    (7.4)/(7.7) of :mod:`toolbox.guidance.nadir`.  ``omega^T l = 0`` (7.23) holds exactly.
    """
    l = np.asarray(l, dtype=float)
    ld = np.asarray(l_dot, dtype=float)
    ldd = np.asarray(l_ddot, dtype=float)
    ll = l @ l
    if not ll > 0.0:
        raise ToolboxInputError("l", "pointing vector is zero (spacecraft at the target)")
    c = np.cross(l, ld)
    w = c / ll
    w_dot = (np.cross(l, ldd) * ll - 2.0 * (l @ ld) * c) / (ll * ll)
    return w, w_dot


def pointing_frame(l, aux, tol: float = 1e-9) -> Optional[np.ndarray]:
    r"""Desired frame of (7.1)/(7.12)/(7.30) as a rotation matrix ``R^x_d = [x_d, y_d, z_d]``.

    ``z_d = l/|l|``, ``y_d = S(z_d) aux / |S(z_d) aux|``, ``x_d = S(y_d) z_d``, all in the
    coordinates of ``l`` and ``aux``.  Returns ``None`` when ``aux`` is (numerically)
    parallel to ``l`` (``|S(z_d) aux| <= tol |aux|``), the degenerate case of Section 7.1.
    """
    l = np.asarray(l, dtype=float)
    aux = np.asarray(aux, dtype=float)
    z = l / np.linalg.norm(l)
    y = np.cross(z, aux)
    ny = np.linalg.norm(y)
    na = np.linalg.norm(aux)
    if not ny > tol * na or na == 0.0:
        return None
    y = y / ny
    x = np.cross(y, z)
    return np.column_stack((x, y, z))


def leader_pointing_vector(target: Target, t: float, r_l, v_l, a_l) -> PointingVector:
    """Leader pointing vector in ECI (7.11) with (7.13)-(7.14)."""
    r_t, rd_t, rdd_t = target.inertial(t)
    return PointingVector(r_t - r_l, rd_t - v_l, rdd_t - a_l)


def follower_pointing_vector(target: Target, t: float, r_l, v_l, a_l, R_IL, w_IL_L, w_dot_IL_L, p, p_dot, p_ddot) -> PointingVector:
    """Follower pointing vector in ECI (7.29) with (7.32)-(7.33).

    ``R_IL`` is R^i_l; ``w_IL_L``, ``w_dot_IL_L`` the leader-orbit-frame rates in F^l;
    ``p, p_dot, p_ddot`` the relative position and its F^l derivatives.
    """
    r_t, rd_t, rdd_t = target.inertial(t)
    p = np.asarray(p, float)
    pd = np.asarray(p_dot, float)
    pdd = np.asarray(p_ddot, float)
    wp = np.cross(w_IL_L, p)
    rel = R_IL @ p
    rel_d = R_IL @ (pd + wp)
    rel_dd = R_IL @ (pdd + 2.0 * np.cross(w_IL_L, pd) + np.cross(w_dot_IL_L, p) + np.cross(w_IL_L, wp))
    return PointingVector(r_t - r_l - rel, rd_t - v_l - rel_d, rdd_t - a_l - rel_dd)


def rate_in_body(R_BI, w_I, w_dot_I, w_IB_B) -> tuple[np.ndarray, np.ndarray]:
    r"""(7.27)-(7.28): :math:`\omega^b = R^b_i\omega^i`, :math:`\dot\omega^b = -S(\omega^b_{i,b})R^b_i\omega^i + R^b_i\dot\omega^i`.

    The derivative is taken in the body frame (the frame of the dynamics (2.83)).
    """
    R_BI = np.asarray(R_BI, float)
    wb = R_BI @ np.asarray(w_I, float)
    return wb, -np.cross(w_IB_B, wb) + R_BI @ np.asarray(w_dot_I, float)


def relative_rate_in_body(R_FI, R_FLb, w_I_fd, w_dot_I_fd, w_IF_F, w_ILb_Lb, w_dot_ILb_Lb):
    r"""(7.36)-(7.37): follower desired rate relative to the leader body, in the follower body frame.

    .. math:: \omega^{fb}_{lb,fd} = R^{fb}_i\omega^i_{i,fd} - R^{fb}_{lb}\omega^{lb}_{i,lb}

    .. math:: \dot\omega^{fb}_{lb,fd} = -S(\omega^{fb}_{i,fb})R^{fb}_i\omega^i_{i,fd} + R^{fb}_i\dot\omega^i_{i,fd}
              + S(\omega^{fb}_{lb,fb})R^{fb}_{lb}\omega^{lb}_{i,lb} - R^{fb}_{lb}\dot\omega^{lb}_{i,lb}

    Reading: the OCR of (7.37) prints ``S(omega^fb_{lb,fb})`` in the third term; with
    ``d/dt R^fb_lb = -S(omega^fb_{lb,fb}) R^fb_lb`` that is the sign that differentiates
    (7.36).  ``omega^fb_{lb,fb} = w_IF_F - R_FLb w_ILb_Lb``.
    """
    R_FI = np.asarray(R_FI, float)
    R_FLb = np.asarray(R_FLb, float)
    a = R_FI @ np.asarray(w_I_fd, float)
    b = R_FLb @ np.asarray(w_ILb_Lb, float)
    w_rel = np.asarray(w_IF_F, float) - b
    w = a - b
    w_dot = -np.cross(w_IF_F, a) + R_FI @ np.asarray(w_dot_I_fd, float) + np.cross(w_rel, b) - R_FLb @ np.asarray(w_dot_ILb_Lb, float)
    return w, w_dot


def continuous_quaternions(Rs) -> np.ndarray:
    """Quaternions of a sequence of rotation matrices with the sign chosen continuous (q_k . q_{k-1} >= 0)."""
    out = []
    prev = None
    for R in Rs:
        q = from_rotation_matrix(R)
        if prev is not None and q @ prev < 0.0:
            q = -q
        out.append(q)
        prev = q
    return np.array(out)


# ---------------------------------------------------------------------------
# open-loop generation along a given leader orbit and relative path
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class QuinticTransfer:
    """Rest-to-rest relative path p(t) from ``p0`` to ``p1`` over [0, T] (quintic, C^2), constant after.

    A smooth stand-in for the translational manoeuvre of Section 7.3.1 in open-loop tests.
    """

    p0: np.ndarray
    p1: np.ndarray
    T: float

    def __call__(self, t: float):
        p0 = np.asarray(self.p0, float)
        dp = np.asarray(self.p1, float) - p0
        s = min(max(t / self.T, 0.0), 1.0)
        inside = 0.0 < t < self.T
        f = 10 * s**3 - 15 * s**4 + 6 * s**5
        fd = (30 * s**2 - 60 * s**3 + 30 * s**4) / self.T if inside else 0.0
        fdd = (60 * s - 180 * s**2 + 120 * s**3) / self.T**2 if inside else 0.0
        return p0 + f * dp, fd * dp, fdd * dp


class KeplerLeader:
    """Leader ECI state (r, v, a) on a Keplerian orbit, from :mod:`toolbox.orbit.kepler`."""

    def __init__(self, elements):
        from ..orbit.kepler import elements_to_state, propagate_kepler

        self.elements = elements
        self._prop = propagate_kepler
        self._state = elements_to_state

    def __call__(self, t: float):
        r, v = self._state(self._prop(self.elements, t))
        a = -self.elements.mu * r / (r @ r) ** 1.5
        return r, v, a


def leader_orbit_frame(r, v, a):
    """R^i_l (2.17) and the F^l rates omega^l_{i,l}, omega_dot^l_{i,l} ((2.67)-(2.68) rotated to F^l)."""
    e_r = r / np.linalg.norm(r)
    h = np.cross(r, v)
    e_h = h / np.linalg.norm(h)
    R = np.column_stack((e_r, np.cross(e_h, e_r), e_h))
    rr = r @ r
    w = h / rr
    w_dot = (rr * np.cross(r, a) - 2.0 * (r @ v) * h) / rr**2
    return R, R.T @ w, R.T @ w_dot


@dataclass(frozen=True)
class GeneratedReference:
    """Sampled reference of one spacecraft: q_ID (scalar first), omega^d_{i,d}, its D-frame derivative, boresight."""

    t: np.ndarray
    q_ID: np.ndarray
    w_D: np.ndarray
    w_dot_D: np.ndarray
    w_I: np.ndarray
    w_dot_I: np.ndarray
    boresight_I: np.ndarray
    r_I: np.ndarray  # spacecraft position (ECI)


def _propagate_attitude(rate_fn, q0, t_eval, rtol=1e-12, atol=1e-13):
    """Integrate q_dot = T(q) R(q)^T omega^i(t) (kinematics (3.1) with omega in ECI)."""
    from scipy.integrate import solve_ivp

    def f(t, q):
        w_I = rate_fn(t)
        return _kinematics(q, _rotation_matrix(q).T @ w_I)

    t_eval = np.asarray(t_eval, float)
    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), q0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:  # pragma: no cover
        from ..errors import SimulationError

        raise SimulationError(f"reference propagation failed: {sol.message}")
    return sol.y.T


def _sample(pv_fn, aux_fn, pos_fn, t_eval, rtol, atol) -> GeneratedReference:
    t_eval = np.asarray(t_eval, float)
    pv0 = pv_fn(t_eval[0])
    R0 = pointing_frame(pv0.l, aux_fn(t_eval[0]))
    if R0 is None:
        raise ToolboxInputError("reference", "the pointing vector is parallel to the orbit normal at t0")
    q = _propagate_attitude(lambda t: pv_fn(t).rates()[0], from_rotation_matrix(R0), t_eval, rtol, atol)
    n = len(t_eval)
    w_D, wd_D, w_I, wd_I, b, pos = (np.empty((n, 3)) for _ in range(6))
    for k, t in enumerate(t_eval):
        pv = pv_fn(t)
        w_I[k], wd_I[k] = pv.rates()
        R_DI = _rotation_matrix(q[k]).T
        w_D[k], wd_D[k] = R_DI @ w_I[k], R_DI @ wd_I[k]
        b[k] = pv.boresight
        pos[k] = pos_fn(t)
    return GeneratedReference(t_eval, q, w_D, wd_D, w_I, wd_I, b, pos)


def generate_target_reference(target: Target, leader, t_eval, relative_path=None, *, rtol=1e-12, atol=1e-13):
    """Open-loop Section 7.2 references along a leader trajectory and an optional relative path.

    ``leader(t) -> (r_l, v_l, a_l)`` in ECI (e.g. :class:`KeplerLeader`);
    ``relative_path(t) -> (p, p_dot, p_ddot)`` in F^l (e.g. :class:`QuinticTransfer`).
    Returns ``(leader_ref, follower_ref)`` (:class:`GeneratedReference`; ``follower_ref`` is
    None without a path).  Attitudes are propagated from the (7.12)/(7.30) frames at t0.
    """

    def lead_pv(t):
        r, v, a = leader(t)
        return leader_pointing_vector(target, t, r, v, a)

    def lead_aux(t):
        r, v, _ = leader(t)
        return -np.cross(r, v)

    lead = _sample(lead_pv, lead_aux, lambda t: leader(t)[0], t_eval, rtol, atol)
    if relative_path is None:
        return lead, None

    def foll_state(t):
        r, v, a = leader(t)
        R, w, wd = leader_orbit_frame(r, v, a)
        p, pd, pdd = relative_path(t)
        return r, v, a, R, w, wd, p, pd, pdd

    def foll_pv(t):
        return follower_pointing_vector(target, t, *foll_state(t))

    def foll_pos(t):
        r, v, a, R, w, wd, p, pd, pdd = foll_state(t)
        return r + R @ p

    def foll_aux(t):
        r, v, a, R, w, wd, p, pd, pdd = foll_state(t)
        rf = r + R @ p
        vf = v + R @ (pd + np.cross(w, p))
        return -np.cross(rf, vf)

    foll = _sample(foll_pv, foll_aux, foll_pos, t_eval, rtol, atol)
    return lead, foll
