r"""Nadir-pointing leader, follower pointing at the leader's nadir point (thesis Section 7.1, (7.1)-(7.8)).

The target frame F^t sits on the surface below the leader, at ``r_e r_l/|r_l|``,
aligned with the leader orbit frame F^l (e_r, e_theta, e_h).  The leader points its
boresight (body z) at the centre of the Earth; the follower, at relative position
``p`` (F^l coordinates, the state of (2.62)), points at the same surface point.

* Pointing vector (7.1), with F^f = F^l as the text argues after (7.5):
  ``l = -w(r_l) e_r - p``, ``w(r_l) = |r_l| - r_e`` the orbit height, ``e_r = [1, 0, 0]``.
* Its F^l derivatives (7.6), (7.8): ``l_dot = -w_dot e_r - p_dot``,
  ``l_ddot = -w_ddot e_r - p_ddot``, with ``w_dot = r.v/|r|`` and
  ``w_ddot = (v.v + r.a)/|r| - (r.v)^2/|r|^3``.
* Desired frame (7.1): ``z_d = l/|l|``, ``y_d = S(z_d) p/|S(z_d) p|``, ``x_d = S(y_d) z_d``.
  When ``p`` is parallel to ``e_r`` (the spacecraft line up along r_l, one blocking the
  other's view) or ``p = 0``, ``S(z_d) p = 0``: as the text prescribes, the reference is
  then nadir pointing, the frame :data:`R_L_NADIR` ``= [e_theta, -e_h, -e_r]`` (its z is
  ``-e_r``, which is ``l/|l|`` in that configuration).
* Angular velocity (7.2)-(7.4), desired frame relative to F^t (= F^l), in F^d, with no
  spin about the boresight:

  .. math:: \omega^d_{l,d} = \frac{1}{\|l\|}\,[-\dot l\cdot y_d,\ \dot l\cdot x_d,\ 0]^T
            = R^d_l \frac{S(l)\dot l}{\|l\|^2},

  the same minimum-norm rate as (7.25) written in F^l (``S(z_d) l_dot`` in F^d is
  ``[-l_dot_y, l_dot_x, 0]``).
* Angular acceleration (7.7), derivative of (7.4) in F^d; with ``omega_z = 0`` and
  ``d|l|/dt = l_dot . z_d``:

  .. math:: \dot\omega_x = \frac{-\ddot l\cdot y_d - 2\omega_x \tfrac{d}{dt}\|l\|}{\|l\|},\quad
            \dot\omega_y = \frac{\ddot l\cdot x_d - 2\omega_y \tfrac{d}{dt}\|l\|}{\|l\|},\quad \dot\omega_z = 0.

  Reading: the OCR of (7.7) lost the sign of the ``2 omega |l|dot`` terms; this is the
  sign the differentiation gives, and it equals ``R^d_l`` times (7.26) in F^l
  (:func:`rates_component_form` checks the two agree).

As in :mod:`toolbox.guidance.target`, the construction (7.1) fixes the attitude about
the boresight only at t0; the desired attitude ``q_ld`` is then propagated with
(7.4), so that it has exactly that rate and keeps z_d on l.
"""

from __future__ import annotations

import numpy as np

from ..errors import ToolboxInputError
from ..orbit.constants import R_EARTH
from .target import GeneratedReference, _propagate_attitude, leader_orbit_frame, min_norm_rate, pointing_frame

__all__ = [
    "R_L_NADIR",
    "nadir_pointing_vector",
    "nadir_desired_frame",
    "nadir_rates",
    "rates_component_form",
    "generate_nadir_reference",
]

E_R = np.array([1.0, 0.0, 0.0])
#: Nadir frame in F^l: columns x = e_theta, y = -e_h, z = -e_r (boresight at the Earth's centre).
R_L_NADIR = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _height_derivatives(r, v, a, r_e):
    rn = float(np.linalg.norm(r))
    rv = float(r @ v)
    return rn - r_e, rv / rn, (v @ v + r @ a) / rn - rv * rv / rn**3


def nadir_pointing_vector(r_l, v_l, a_l, p, p_dot, p_ddot, r_e: float = R_EARTH):
    """(l, l_dot, l_ddot) in F^l from (7.1), (7.6), (7.8); leader state in ECI, p in F^l."""
    w, wd, wdd = _height_derivatives(np.asarray(r_l, float), np.asarray(v_l, float), np.asarray(a_l, float), r_e)
    l = -w * E_R - np.asarray(p, float)
    ld = -wd * E_R - np.asarray(p_dot, float)
    ldd = -wdd * E_R - np.asarray(p_ddot, float)
    return l, ld, ldd


def nadir_desired_frame(l_L, p_L, tol: float = 1e-9) -> tuple[np.ndarray, bool]:
    """R^l_d of (7.1) and a flag ``degenerate``; nadir frame :data:`R_L_NADIR` in the line-up case."""
    l = np.asarray(l_L, float)
    if not np.linalg.norm(l) > 0.0:
        raise ToolboxInputError("p", "the follower is at the target point (l = 0)")
    R = pointing_frame(l, p_L, tol)
    if R is None:
        return R_L_NADIR.copy(), True
    return R, False


def nadir_rates(l, l_dot, l_ddot, R_LD) -> tuple[np.ndarray, np.ndarray]:
    """(omega^d_{l,d}, its F^d derivative) of (7.4), (7.7), from F^l vectors and R^l_d."""
    w_L, wd_L = min_norm_rate(l, l_dot, l_ddot)
    R_DL = np.asarray(R_LD, float).T
    return R_DL @ w_L, R_DL @ wd_L


def rates_component_form(l, l_dot, l_ddot, R_LD) -> tuple[np.ndarray, np.ndarray]:
    """(7.4) and (7.7) evaluated literally in components of F^d (cross-check of :func:`nadir_rates`).

    Valid when z_d of ``R_LD`` is along ``l``.
    """
    R_LD = np.asarray(R_LD, float)
    x, y = R_LD[:, 0], R_LD[:, 1]
    n = float(np.linalg.norm(l))
    nd = float(l @ l_dot) / n
    wx, wy = -(l_dot @ y) / n, (l_dot @ x) / n
    wdx = (-(l_ddot @ y) - 2.0 * wx * nd) / n
    wdy = ((l_ddot @ x) - 2.0 * wy * nd) / n
    return np.array([wx, wy, 0.0]), np.array([wdx, wdy, 0.0])


def generate_nadir_reference(leader, relative_path, t_eval, r_e: float = R_EARTH, *, rtol=1e-12, atol=1e-13):
    """Open-loop Section 7.1 follower reference relative to F^l along ``leader`` and ``relative_path``.

    ``leader(t) -> (r, v, a)`` ECI; ``relative_path(t) -> (p, p_dot, p_ddot)`` in F^l.
    Returns a :class:`~toolbox.guidance.target.GeneratedReference` whose ``q_ID`` is
    ``q_ld`` (desired relative to F^l), ``w_D`` = omega^d_{l,d}, ``w_dot_D`` its derivative,
    ``w_I``/``w_dot_I`` the F^l forms, ``boresight_I`` z_d in F^l and ``r_I`` the follower ECI
    position.  Also the attribute ``degenerate0`` tells whether t0 used the nadir fallback.
    """

    def pv(t):
        r, v, a = leader(t)
        p, pd, pdd = relative_path(t)
        return nadir_pointing_vector(r, v, a, p, pd, pdd, r_e)

    t_eval = np.asarray(t_eval, float)
    l0, _, _ = pv(t_eval[0])
    R0, degenerate = nadir_desired_frame(l0, relative_path(t_eval[0])[0])
    from ..attitude.quaternion import from_rotation_matrix
    from ..core.quaternion import rotation_matrix as _rotation_matrix

    q = _propagate_attitude(lambda t: min_norm_rate(*pv(t))[0], from_rotation_matrix(R0), t_eval, rtol, atol)
    n = len(t_eval)
    w_D, wd_D, w_L, wd_L, b, pos = (np.empty((n, 3)) for _ in range(6))
    for k, t in enumerate(t_eval):
        l, ld, ldd = pv(t)
        w_L[k], wd_L[k] = min_norm_rate(l, ld, ldd)
        R_DL = _rotation_matrix(q[k]).T
        w_D[k], wd_D[k] = R_DL @ w_L[k], R_DL @ wd_L[k]
        b[k] = l / np.linalg.norm(l)
        r, v, a = leader(t)
        R_IL, _, _ = leader_orbit_frame(r, v, a)
        pos[k] = r + R_IL @ relative_path(t)[0]
    ref = GeneratedReference(t_eval, q, w_D, wd_D, w_L, wd_L, b, pos)
    object.__setattr__(ref, "degenerate0", degenerate)
    return ref
