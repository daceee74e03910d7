r"""What a force limit allows a pair to keep from a dynamic sphere (8.25): bounds, the escape, and k_o.

Not in the thesis: the design checks behind its Section 8.5.1 runs, where the 27 N limit
makes the collision-avoidance task of (8.23)-(8.27) act too late.  Three statements, each
about a different set of controls:

* :func:`dynamic_sphere_unsafe_band` and :func:`safe_k_o`: **braking along the line of
  sight only**, the direction in which the avoidance velocity (8.26) pushes.  Exact for
  that control (1-D braking from the state at which the sphere first covers the follower),
  sufficient for d, not necessary: a law that also steps aside keeps more.
* :func:`escape_bound`: **any control in the box (or ball), every other acceleration an
  adversarial bounded disturbance**.  A valid reachable-set upper bound for the double
  integrator, loose by the disturbance's ``a_extra t^2 / 2``.
* :func:`hill_escape`: **any control in the box (or ball)** for the linearised relative
  dynamics of (2.62)-(2.66) along the leader's orbit, the frame terms (Coriolis,
  centrifugal, Euler) and the gravity gradient *exact*, known forcing (J2 and drag on the
  followers, evaluated at the leader) propagated, and only the second-order gravity
  remainder bounded.  The upper bound comes with the control that attains it and the
  distance that control keeps, so its tightness is measured, not asserted.

All functions take plain floats and arrays (no scenario objects).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import ToolboxInputError
from ..validate import nonnegative, positive

__all__ = ["dynamic_sphere_unsafe_band", "escape_bound", "hill_escape", "EscapeResult", "safe_k_o",
           "SafeKo", "hill_matrix"]


def dynamic_sphere_unsafe_band(d: float, k_o: float, a_max: float) -> Optional[tuple[float, float]]:
    r"""Closing speeds at which braking along the line of sight cannot stop a sphere (8.25) head-on.

    Head-on towards a non-manoeuvring obstacle at closing speed ``v``, ``-rho_o^T rho_dot_o =
    |rho_o| v``, so the sphere ``d + k_o |rho_o| v`` first covers the follower at
    ``|rho_o| = d / (1 - k_o v)`` (at once if ``k_o v >= 1``).  Braking at ``a_max`` along the
    line of sight from there needs ``v^2 / (2 a_max)``; the room is ``d k_o v / (1 - k_o v)``.
    So the braking approach stays outside ``d`` iff ``k_o v^2 - v + 2 a_max d k_o >= 0``;
    for speeds strictly between the two roots it ends inside ``d``.  No such speed exists
    iff ``k_o >= 1 / sqrt(8 a_max d)``.

    This covers braking only (the direction of (8.26)).  It is sufficient, not necessary
    for keeping ``d``: a control that also moves sideways does better (head-on at d = 10 m,
    k_o = 0.2 s/m, v = 2.81 m/s and 0.27 m/s^2 per axis, braking bottoms out at 8.21 m and
    the best box control keeps 12.80 m, 12.85 m with the frame terms), see :func:`escape_bound` and
    :func:`hill_escape`.

    Returns ``(v_lo, v_hi)`` [m/s], or ``None`` when braking stops every closing speed.
    For two followers braking against each other pass their combined ``a_max``.
    """
    d = positive(d, "d")
    k_o = positive(k_o, "k_o")
    a_max = positive(a_max, "a_max")
    disc = 1.0 - 8.0 * a_max * d * k_o * k_o
    if disc <= 0.0:
        return None
    r = math.sqrt(disc)
    return (1.0 - r) / (2.0 * k_o), (1.0 + r) / (2.0 * k_o)


def escape_bound(rho_o, rho_dot_o, a_max: float, *, box: bool = True, a_extra: float = 0.0,
                 horizon: Optional[float] = None, samples: int = 20001) -> tuple[float, float]:
    r"""Upper bound on the distance any control can keep from a relative state (double integrator).

    For the relative motion ``rho_o'' = u + w`` with the control ``u`` in the box
    ``|u_k| <= a_max`` (``box=True``, a per-axis force limit) or the ball ``|u| <= a_max``,
    and every other acceleration (frame terms, perturbations) an *adversarial* ``|w| <= a_extra``,
    the position at time t lies in ``c(t) + (t^2/2) A + (t^2/2) a_extra B^3`` with
    ``c(t) = rho_o + t rho_dot_o`` (the double integral of a measurable u(s) in the convex
    set A is (t^2/2) times a point of A).  Hence, for every control and every t,

    .. math:: |\rho_o(t)| \le R(t) = \max_{u\in A}|c(t) + \tfrac{t^2}{2}u| + \tfrac{t^2}{2}a_{extra},

    with the box maximum ``sqrt(sum_k (|c_k| + a_max t^2/2)^2)`` and the ball maximum
    ``|c| + a_max t^2/2``, and ``min_t R(t)`` (over ``samples`` times in
    ``[0, horizon]``; any t gives a valid bound) bounds the smallest distance the best
    possible escape can keep.  With ``a_extra = 0`` it is attained (constant bang-bang
    control); the adversarial ``a_extra`` makes it loose by up to ``a_extra t^2 / 2``
    (:func:`hill_escape` propagates those terms instead).  Returns ``(min_t R, argmin t)``.
    ``horizon`` defaults to twice the free-flight time of closest approach plus 10 s.
    """
    r0 = np.asarray(rho_o, dtype=float).reshape(3)
    v0 = np.asarray(rho_dot_o, dtype=float).reshape(3)
    if not (np.all(np.isfinite(r0)) and np.all(np.isfinite(v0))):
        raise ToolboxInputError("rho_o", "relative position and velocity must be finite")
    a_max = positive(a_max, "a_max")
    a_extra = nonnegative(a_extra, "a_extra")
    if horizon is None:
        vv = float(v0 @ v0)
        t_ca = max(0.0, -float(r0 @ v0) / vv) if vv > 0.0 else 0.0
        horizon = 2.0 * t_ca + 10.0
    horizon = positive(horizon, "horizon")
    if int(samples) < 2:
        raise ToolboxInputError("samples", f"need at least 2 sample times, got {samples}")
    t = np.linspace(0.0, horizon, int(samples))
    c = r0[None, :] + t[:, None] * v0[None, :]
    h = 0.5 * t * t
    if box:
        R = np.sqrt(((np.abs(c) + a_max * h[:, None]) ** 2).sum(axis=1))
    else:
        R = np.linalg.norm(c, axis=1) + a_max * h
    R = R + a_extra * h
    k = int(np.argmin(R))
    return float(R[k]), float(t[k])


# --------------------------------------------------------------------------
# the escape with the exact frame terms
# --------------------------------------------------------------------------
def hill_matrix(nu_dot: float, nu_ddot: float, r_l: float, mu: float) -> np.ndarray:
    r"""State matrix of the relative motion (2.62)-(2.66) linearised about the leader, ``x = [rho; rho_dot]``.

    With ``omega = [0, 0, nu_dot]`` and ``n2 = mu / r_l^3``:

    .. math:: \ddot x = 2\dot\nu\dot y + \ddot\nu y + (\dot\nu^2 + 2n_2)x,\quad
        \ddot y = -2\dot\nu\dot x - \ddot\nu x + (\dot\nu^2 - n_2)y,\quad \ddot z = -n_2 z

    (the circular case ``nu_dot^2 = n2``, ``nu_ddot = 0`` is Hill / Clohessy-Wiltshire).
    """
    n2 = mu / r_l**3
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 0], A[3, 1], A[3, 4] = nu_dot**2 + 2.0 * n2, nu_ddot, 2.0 * nu_dot
    A[4, 0], A[4, 1], A[4, 3] = -nu_ddot, nu_dot**2 - n2, -2.0 * nu_dot
    A[5, 2] = -n2
    return A


@dataclass(frozen=True)
class EscapeResult:
    """:func:`hill_escape`: ``bound`` [m], an upper bound on the smallest distance any admissible
    control keeps over ``[0, horizon]``, reached at ``t_bound``; ``attained`` [m], the smallest
    distance the returned control ``u`` (relative acceleration, (N, 3), held over each step of
    ``t``) actually keeps on the same linear model, a lower bound on the best possible;
    ``direction``: the unit vector the escape maximises the distance along at ``t_bound``;
    ``a_rem``: the bounded remainder [m/s^2] included in ``bound``."""

    bound: float
    t_bound: float
    attained: float
    t_attained: float
    direction: np.ndarray
    t: np.ndarray
    u: np.ndarray
    a_rem: float


def _rk4_transition(A_half, h):
    """Phi_j = Phi(t_j, 0) on a grid of step h, from A sampled every h/2 (2M+1 samples)."""
    M = (len(A_half) - 1) // 2
    Phi = np.empty((M + 1, 6, 6))
    X = np.eye(6)
    Phi[0] = X
    for j in range(M):
        A0, A1, A2 = A_half[2 * j], A_half[2 * j + 1], A_half[2 * j + 2]
        k1 = A0 @ X
        k2 = A1 @ (X + 0.5 * h * k1)
        k3 = A1 @ (X + 0.5 * h * k2)
        k4 = A2 @ (X + h * k3)
        X = X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        Phi[j + 1] = X
    return Phi


def _rk4_forced(A_half, f_half, x0, h, u=None):
    """x' = A x + [0; f + u] on the grid; u (M, 3) is held over each step (ZOH)."""
    M = (len(A_half) - 1) // 2
    X = np.empty((M + 1, 6))
    x = np.asarray(x0, dtype=float).copy()
    X[0] = x
    for j in range(M):
        uj = np.zeros(3) if u is None else u[j]
        g = lambda q, x_: A_half[q] @ x_ + np.r_[0.0, 0.0, 0.0, f_half[q] + uj]
        k1 = g(2 * j, x)
        k2 = g(2 * j + 1, x + 0.5 * h * k1)
        k3 = g(2 * j + 1, x + 0.5 * h * k2)
        k4 = g(2 * j + 2, x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        X[j + 1] = x
    return X


def _refine_max_min(u0, c, Phi, W, h, a_max, box, segments: int = 24, samples: int = 120):
    """Raise min_t |rho(t)| over controls piecewise constant on ``segments`` pieces (SLSQP, local).

    The position is affine in the piece values, ``rho(t_j) = c_j + H_j theta``; the start is
    ``u0`` averaged per piece.  Returns the better of ``u0`` and the refined control (per step).
    """
    from scipy.optimize import minimize

    M = len(u0)
    edges = np.unique(np.linspace(0, M, segments + 1).round().astype(int))
    K = len(edges) - 1
    piece = np.searchsorted(edges, np.arange(M), side="right") - 1
    js = np.unique(np.linspace(1, M, min(samples, M)).round().astype(int))
    # H_j: int over step i < j of G(t_j, s) ds ~ h (G_i + G_{i+1}) / 2, summed per piece
    Wm = 0.5 * (W[:-1] + W[1:])  # (M, 6, 3) step means
    H = np.zeros((len(js), 3, 3 * K))
    for q, j in enumerate(js):
        Gs = Phi[j, 0:3] @ Wm[:j]  # (j, 3, 3)
        for kk in range(K):
            sel = piece[:j] == kk
            if sel.any():
                H[q, :, 3 * kk:3 * kk + 3] = h * Gs[sel].sum(axis=0)
    C = c[js]
    theta0 = np.array([u0[piece == kk].mean(axis=0) for kk in range(K)]).ravel()

    def dists(th):
        return np.linalg.norm(C + H @ th, axis=1)

    x0 = np.r_[theta0, dists(theta0).min()]
    cons = [{"type": "ineq", "fun": lambda x: dists(x[:-1]) - x[-1]}]
    if not box:
        cons.append({"type": "ineq", "fun": lambda x: a_max**2 - (x[:-1].reshape(K, 3) ** 2).sum(axis=1)})
    bounds = [(-a_max, a_max)] * (3 * K) + [(0.0, None)]
    sol = minimize(lambda x: -x[-1], x0, method="SLSQP", constraints=cons, bounds=bounds,
                   options={"maxiter": 200, "ftol": 1e-10})
    th = np.clip(sol.x[:-1], -a_max, a_max)
    if not box:
        nrm = np.linalg.norm(th.reshape(K, 3), axis=1)
        th = (th.reshape(K, 3) * np.minimum(1.0, a_max / np.maximum(nrm, 1e-300))[:, None]).ravel()
    if dists(th).min() <= dists(theta0).min():
        return u0
    return th.reshape(K, 3)[piece]


def hill_escape(rho_o, rho_dot_o, a_max: float, nu_dot, nu_ddot, r_l, mu: float, h: float, *,
                box: bool = True, forcing=None, a_rem: float = 0.0) -> EscapeResult:
    r"""Tight reachable-set bound on the distance any control keeps, with the exact frame terms.

    The relative state ``x = [rho_o; rho_dot_o]`` of a pair obeys ``x' = A(t) x + B (f(t) + u)``
    (:func:`hill_matrix` along the leader's orbit, sampled every ``h/2``: ``nu_dot``,
    ``nu_ddot``, ``r_l`` of length ``2M + 1``), ``f`` the known forcing (``forcing``, (2M+1, 3),
    e.g. J2 and drag on a follower against the compensated leader; zero between followers,
    where it cancels) and ``u`` the control in the box ``|u_k| <= a_max`` or the ball
    ``|u| <= a_max``.  With ``G(t, s)`` the position-from-acceleration block of the transition
    matrix and ``c(t)`` the control-free response, the support function of the reachable set
    bounds, for every control and every t,

    .. math:: |\rho_o(t)| = \max_{|\ell|=1}\ell^T\rho_o(t) \le R(t) = \max_{|\ell|=1}
        \Big[\ell^T c(t) + a_{max}\int_0^t \|G(t,s)^T\ell\|_{1\,(box)\ \mathrm{or}\ 2\,(ball)}\,ds\Big]
        + \tfrac{t^2}{2} a_{rem}

    so ``min_t R(t)`` bounds the smallest distance the best escape keeps.  ``a_rem`` bounds what the
    linear model leaves out (the second-order gravity terms, ~1e-8 m/s^2 at 100 m from a LEO
    leader).  The maximum over ``l`` is found by the support-point iteration
    ``l <- p(l) / |p(l)|`` (``p`` the support point, each step raises the value) from the eight
    box corners and ``c / |c|``; the integral is a trapezoid on the grid.  The control
    ``u(s) = a_max sign(G(t*, s)^T l*)`` (box; ``G^T l / |G^T l|`` for the ball) reaches the
    maximising point at ``t*`` (the bound is exact to the trapezoid, ~1e-8 m at h = 0.02 s); it is propagated on the same model, held over each step of ``h``,
    and afterwards pushes straight away (``a_max sign(rho)`` per axis); SLSQP then raises its
    minimum distance over controls piecewise constant on 24 pieces (the position is affine in them),
    and the smallest distance the better control keeps is returned as ``attained`` (a lower bound on the best escape; ``bound - attained`` is
    the measured gap).
    """
    r0 = np.asarray(rho_o, dtype=float).reshape(3)
    v0 = np.asarray(rho_dot_o, dtype=float).reshape(3)
    if not (np.all(np.isfinite(r0)) and np.all(np.isfinite(v0))):
        raise ToolboxInputError("rho_o", "relative position and velocity must be finite")
    a_max = positive(a_max, "a_max")
    a_rem = nonnegative(a_rem, "a_rem")
    h = positive(h, "h")
    nud, nudd, rl = (np.asarray(x, dtype=float).ravel() for x in (nu_dot, nu_ddot, r_l))
    L = len(nud)
    if L < 3 or L % 2 == 0 or len(nudd) != L or len(rl) != L:
        raise ToolboxInputError("nu_dot", "nu_dot, nu_ddot, r_l need the same odd length 2M + 1 >= 3 (samples every h/2)")
    f = np.zeros((L, 3)) if forcing is None else np.asarray(forcing, dtype=float).reshape(L, 3)
    A_half = np.array([hill_matrix(nud[q], nudd[q], rl[q], mu) for q in range(L)])
    M = (L - 1) // 2
    t = np.arange(M + 1) * h
    Phi = _rk4_transition(A_half, h)
    W = np.linalg.inv(Phi)[:, :, 3:6]  # Psi(s)[:, 3:6]: G(t_j, s_i) = Phi_j[0:3] @ W_i
    c = _rk4_forced(A_half, f, np.r_[r0, v0], h)[:, 0:3]

    def value(j, ell):
        if j == 0:
            return float(ell @ c[0]), np.zeros(3)
        g = W[: j + 1].transpose(0, 2, 1) @ (Phi[j, 0:3].T @ ell)  # (j+1, 3): G(t_j, s_i)^T ell
        if box:
            sv, mag = np.sign(g), np.abs(g).sum(axis=1)
        else:
            mag = np.linalg.norm(g, axis=1)
            sv = g / np.where(mag > 0.0, mag, 1.0)[:, None]
        integ = lambda y: h * (0.5 * y[0] + y[1:-1].sum(axis=0) + 0.5 * y[-1])
        pt = c[j] + a_max * (Phi[j, 0:3] @ integ(np.einsum("ikl,il->ik", W[: j + 1], sv)))
        return float(ell @ c[j] + a_max * integ(mag)), pt

    def R(j):
        starts = [np.array(s_, dtype=float) for s_ in np.ndindex(2, 2, 2)]
        starts = [2.0 * s_ - 1.0 for s_ in starts] + ([c[j]] if np.linalg.norm(c[j]) > 0 else [])
        best, best_ell = -math.inf, None
        for ell in starts:
            ell = ell / np.linalg.norm(ell)
            val, pt = value(j, ell)
            for _ in range(50):
                npt = np.linalg.norm(pt)
                if npt == 0.0:
                    break
                nell = pt / npt
                nval, npt_ = value(j, nell)
                if nval <= val + 1e-12:
                    break
                ell, val, pt = nell, nval, npt_
            if val > best:
                best, best_ell = val, ell
        return best + 0.5 * t[j] ** 2 * a_rem, best_ell

    stride = max(1, M // 60)
    coarse = list(range(0, M + 1, stride)) + ([M] if M % stride else [])
    vals = [R(j)[0] for j in coarse]
    kc = int(np.argmin(vals))
    lo, hi = coarse[max(0, kc - 1)], coarse[min(len(coarse) - 1, kc + 1)]
    fine = {j: R(j) for j in range(lo, hi + 1)}
    j_star = min(fine, key=lambda j: fine[j][0])
    bound, ell = fine[j_star]
    # the control that attains it, held over each step (mean of G^T l over the step), then push away
    g = W.transpose(0, 2, 1) @ (Phi[j_star, 0:3].T @ ell)
    gm = 0.5 * (g[:-1] + g[1:])
    if box:
        u = a_max * np.sign(gm)
    else:
        u = a_max * gm / np.maximum(np.linalg.norm(gm, axis=1), 1e-300)[:, None]
    X = _rk4_forced(A_half, f, np.r_[r0, v0], h, u)
    for j in range(j_star, M):  # after t*: straight away from the obstacle, step by step
        p = X[j, 0:3]
        u[j] = a_max * (np.sign(p) if box else p / max(np.linalg.norm(p), 1e-300))
        X[j + 1] = _rk4_forced(A_half[2 * j: 2 * j + 3], f[2 * j: 2 * j + 3], X[j], h, u[j:j + 1])[1]
    u = _refine_max_min(u, c, Phi, W, h, a_max, box)
    X = _rk4_forced(A_half, f, np.r_[r0, v0], h, u)
    dist = np.linalg.norm(X[:, 0:3], axis=1)
    ka = int(np.argmin(dist))
    return EscapeResult(float(bound), float(t[j_star]), float(dist[ka]), float(t[ka]), ell, t[:-1], u, a_rem)


# --------------------------------------------------------------------------
# the growth k_o that lets the scheme's braking keep d
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class SafeKo:
    """:func:`safe_k_o`: ``k_o`` [s/m]; the closing speed ``v_worst`` [m/s] that sets it; the
    ``margin`` [m] braking keeps above d at k_o for the worst closing speed up to ``v_max``; and
    ``any_law_margin`` [m], the head-on reachable-set bound (:func:`escape_bound`, box) minus d
    at ``v_worst``: what a law that also steps aside could keep beyond braking."""

    k_o: float
    v_worst: float
    v_max: float
    a_brake: float
    margin: float
    any_law_margin: float


def _braking_clearance(k_o, v, d, a, dt):
    """Head-on entry distance d/(1 - k_o v) minus one step's travel and the braking distance, minus d."""
    kv = k_o * v
    D = np.where(kv < 1.0, d / np.maximum(1.0 - kv, 1e-300), np.inf)
    return D - v * dt - v * v / (2.0 * a) - d


def safe_k_o(d: float, a_brake: float, v_max: float, dt: float = 0.0, resolution: float = 1e-4) -> SafeKo:
    r"""Smallest sphere growth k_o (8.25) for which braking along the line of sight keeps ``d``.

    Not in the thesis.  Head-on at closing speed ``v <= v_max``, the sphere covers the pair at
    ``|rho_o| = d / (1 - k_o v)`` (:func:`dynamic_sphere_unsafe_band`); the task is evaluated
    every ``dt``, so it may see the entry one step late (``v dt`` less room); braking at
    ``a_brake`` then needs ``v^2 / (2 a_brake)``.  Keeping d for every such v needs

    .. math:: k_o \ge \max_{0 < v \le v_{max}} \frac{1 - d / L(v)}{v},\qquad L(v) = d + v\,dt + \frac{v^2}{2a_{brake}}

    (``= v / (v^2 + 2 a d)`` for ``dt = 0``, whose maximum ``1 / sqrt(8 a d)`` is reached at
    ``v = sqrt(2 a d)``).  The result is rounded up to ``resolution``.  This is the control the
    scheme itself uses to escape ((8.26) pushes along the line of sight), so it is sufficient and
    conservative: the reachable set of the full box lets a law keep more (``any_law_margin``),
    but a k_o sized by that set (0.178 s/m at d = 10 m for Section 8.5.1) leaves (8.7), which
    pushes along the line of sight only, at 9.97 m.
    ``a_brake`` is the braking acceleration of the pair (the smaller member's ``f_max / m`` when
    only one of them can be relied on to brake).
    """
    d = positive(d, "d")
    a = positive(a_brake, "a_brake")
    v_max = positive(v_max, "v_max")
    dt = nonnegative(dt, "dt")
    res = positive(resolution, "resolution")
    v = np.linspace(v_max * 1e-4, v_max, 20001)
    k_v = (1.0 - d / (d + v * dt + v * v / (2.0 * a))) / v
    j = int(np.argmax(k_v))
    # refine the maximum between the neighbouring samples (k_v is smooth and unimodal there)
    lo, hi = v[max(0, j - 1)], v[min(len(v) - 1, j + 1)]
    vv = np.linspace(lo, hi, 2001)
    kk = (1.0 - d / (d + vv * dt + vv * vv / (2.0 * a))) / vv
    jj = int(np.argmax(kk))
    k_o = math.ceil(float(kk[jj]) * (1.0 + 1e-12) / res) * res
    v_worst = float(vv[jj])
    margin = float(np.min(_braking_clearance(k_o, np.r_[v, vv], d, a, dt)))
    D = d / (1.0 - k_o * v_worst) if k_o * v_worst < 1.0 else math.inf
    if math.isfinite(D):
        reach, _ = escape_bound([D, 0.0, 0.0], [-v_worst, 0.0, 0.0], a, box=True)
        any_law = reach - d
    else:
        any_law = math.inf
    return SafeKo(k_o, v_worst, v_max, a, margin, float(any_law))
