r"""Vectorised (batched NumPy) versions of the Chapter 5 selection rules.

Each function takes ``q`` (N, 4) error quaternions ``[eta~, eps~]`` and ``w``
(N, 3) angular-velocity errors (body frame) and returns an ``int8`` array of
choices, ``+1`` (e_q+) or ``-1`` (e_q-).  They implement *the same decision*
as the scalar rules, branch for branch and with the same tie-breaking:

* :func:`shortest_choices` -- ``select_equilibrium(..., method="shortest")``;
* :func:`statistical_choices` -- :func:`~toolbox.selection.statistical_rule`, (5.13)-(5.17);
* :func:`optimal_choices` -- :func:`~toolbox.selection.optimal_rule` (``model="lq"``
  with either error reading, or ``model="pd_plus"``); H of (5.34) and the
  closed-loop Gramians are computed once for all runs;
* :func:`energy_choices` -- :func:`~toolbox.selection.energy_rule` (both variants);
* :func:`rollout_choices` -- the cheaper of the two batched RK4 rollouts
  (:func:`toolbox.batch.simulate_batch`; the scalar :func:`~toolbox.selection.rollout_rule`
  uses the adaptive solver, so the two can differ only where P+ ~ P-).

The arithmetic is written in the scalar rules' order (sequential 3-term sums),
so the floating-point values agree with the scalar rules' and the choices
agree except, at most, at exact ties that occur with probability zero;
``tests/selection/test_table_5_1.py`` checks the agreement on a seeded sample.
The inputs are not re-validated run by run: the caller passes finite unit
quaternions (as :mod:`toolbox.batch.distributions` draws them).
"""

from __future__ import annotations

import math

import numpy as np

from ..budget import DEFAULT_MAX_STEPS
from ..validate import finite_float, inertia as _inertia, nonnegative, positive
from ..errors import ToolboxInputError
from .energy import EnergyVariant
from .linear_models import _key, closed_loop_gramians
from .optimal import ErrorReading, OptimalModel, rule_options

__all__ = [
    "shortest_choices",
    "statistical_choices",
    "optimal_choices",
    "energy_choices",
    "rollout_choices",
]


def _states(q, w):
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    w = np.asarray(w, dtype=float).reshape(-1, 3)
    if len(q) != len(w):
        raise ToolboxInputError("w", f"needs one row per run: {len(q)} attitudes, {len(w)} rates")
    return q, w


def _dot3(a, b):
    """Row-wise a . b summed left to right, like ``np.dot`` of two 3-vectors."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _norm3(a):
    return np.sqrt(_dot3(a, a))


def _sign(mask) -> np.ndarray:
    return np.where(mask, 1, -1).astype(np.int8)


def shortest_choices(q, w=None) -> np.ndarray:
    """sgn(eta~(t0)), +1 at eta~ = 0 (Section 3.1)."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    return _sign(q[:, 0] >= 0.0)


def statistical_choices(q, w, *, k_eta: float = 1.0, k_eta_dot: float = 70.0, w_c1: float = 0.1,
                        w_c2: float = 0.4, return_case: bool = False):
    """(5.13)-(5.17) for every run; ``return_case=True`` also returns the case (1, 2, 3) per run."""
    q, w = _states(q, w)
    k_eta = finite_float(k_eta, "k_eta")
    k_eta_dot = finite_float(k_eta_dot, "k_eta_dot")
    w_c1 = nonnegative(w_c1, "w_c1")
    w_c2 = nonnegative(w_c2, "w_c2")
    if w_c2 < w_c1:
        raise ToolboxInputError("w_c2", f"must be >= w_c1 = {w_c1}, got {w_c2}")
    eta = q[:, 0]
    etad = -0.5 * _dot3(q[:, 1:], w)
    wn = _norm3(w)
    case = np.where(wn < w_c1, 1, np.where(wn < w_c2, 2, 3)).astype(np.int8)
    c1 = (k_eta * eta + k_eta_dot * etad) >= 0.0
    c2 = np.where(etad != 0.0, etad > 0.0, eta >= 0.0)
    c3 = np.where(eta != 0.0, eta < 0.0, etad >= 0.0)
    choice = _sign(np.where(case == 1, c1, np.where(case == 2, c2, c3)))
    return (choice, case) if return_case else choice


def _angle_axis(q):
    """theta in [0, 2 pi] and axis k, as :func:`toolbox.attitude.quaternion.to_angle_axis`."""
    s = _norm3(q[:, 1:])
    theta = 2.0 * np.arctan2(s, q[:, 0])
    small = s < 1e-15
    k = np.empty((len(q), 3))
    k[~small] = q[~small, 1:] / s[~small, None]
    k[small] = (1.0, 0.0, 0.0)
    return theta, k, s


def _quad(G, z):
    """Row-wise z^T G z."""
    return np.einsum("ij,ij->i", z @ G.T, z)


def optimal_choices(q, w, inertia=(4.35, 4.33, 3.664), *, kp: float = 1.0, kd: float = 2.0,
                    t_final: float = 30.0, Q=None, R=None, error_reading: ErrorReading | str = "angle",
                    model: OptimalModel | str = "lq", theta: float = 1.0) -> np.ndarray:
    """Section 5.3 for every run: e_f+- = H^-1 [e0+- + (tf/2) w0] (5.33), H (5.34) computed once.

    H, the transition matrix and the closed-loop Gramians come from the symbolic linearization
    (:func:`toolbox.symbolic.rigid_body_linearization`, :func:`toolbox.symbolic.closed_loop_linearization`)
    once per inertia and gains; the runs are then processed with NumPy alone.

    Same arguments and decision as :func:`~toolbox.selection.optimal_rule`: for
    ``model="lq"``, ``w0 = 0`` or ``|e_f+| == |e_f-|`` fall back to sgn(eta)
    (+1 at 0), otherwise the smaller ``|e_f|`` wins.
    """
    q, w = _states(q, w)
    J, kp, kd, tf, reading, mdl, th, Qt, Rm, lq = rule_options(inertia, kp, kd, t_final, error_reading, model,
                                                                theta, Q, R)
    eta = q[:, 0]
    if reading is ErrorReading.EPS:
        e0p = q[:, 1:].copy()
        e0m = -q[:, 1:]
    else:
        ang, k, s = _angle_axis(q)
        wn = _norm3(w)
        flip = (s < 1e-15) & (wn > 0.0)
        if np.any(flip):
            sgn = np.where(q[flip, 0] > 0, 1.0, -1.0)
            k[flip] = sgn[:, None] * w[flip] / wn[flip, None]
        e0p = (0.5 * ang)[:, None] * k
        e0m = (0.5 * (ang - 2.0 * math.pi))[:, None] * k
    fallback = eta >= 0.0
    if mdl is OptimalModel.LQ:
        lp, lm = lq
        efp = np.linalg.solve(lp.H, (e0p @ lp.Phi[:3, :3].T + w @ lp.Phi[:3, 3:].T).T).T
        efm = np.linalg.solve(lm.H, (e0m @ lm.Phi[:3, :3].T + w @ lm.Phi[:3, 3:].T).T).T
        a, b = _norm3(efp), _norm3(efm)
        use_fallback = ~np.any(w != 0.0, axis=1) | (a == b)
        return _sign(np.where(use_fallback, fallback, a < b))
    Gp_tau, Gp_eps = closed_loop_gramians(_key(J), kp, kd, tf, 1)
    Gm_tau, Gm_eps = closed_loop_gramians(_key(J), kp, kd, tf, -1)
    zp = np.hstack((e0p, w))
    zm = np.hstack((e0m, w))
    sp = th * _quad(Gp_tau, zp) + (1 - th) * _quad(Gp_eps, zp)
    sm = th * _quad(Gm_tau, zm) + (1 - th) * _quad(Gm_eps, zm)
    return _sign(np.where(sp == sm, fallback, sp < sm))


def energy_choices(q, w, inertia=(4.35, 4.33, 3.664), kp: float = 1.0, *,
                   variant: EnergyVariant | str = "lyapunov") -> np.ndarray:
    """Section 9.2.1 energetic rule for every run (see :mod:`toolbox.selection.energy`)."""
    q, w = _states(q, w)
    J = _inertia(inertia, "inertia")
    kp = positive(kp, "kp")
    try:
        var = EnergyVariant(variant)
    except ValueError:
        raise ToolboxInputError("variant", f"unknown value {variant!r}; expected one of "
                                           f"{[v.value for v in EnergyVariant]}") from None
    eta = q[:, 0]
    etad = -0.5 * _dot3(q[:, 1:], w)
    if var is EnergyVariant.LYAPUNOV:
        kin = 0.5 * _dot3(w @ J, w)
        a = kin + 0.5 * kp * ((1.0 - eta) * (1.0 - eta) + q[:, 1] ** 2 + q[:, 2] ** 2 + q[:, 3] ** 2)
        b = kin + 0.5 * kp * ((1.0 + eta) * (1.0 + eta) + q[:, 1] ** 2 + q[:, 2] ** 2 + q[:, 3] ** 2)
    else:
        s = _norm3(q[:, 1:])
        wn = _norm3(w)
        k = np.tile(np.array([1.0, 0.0, 0.0]), (len(q), 1))
        toward = np.zeros(len(q), dtype=bool)
        away = np.zeros(len(q), dtype=bool)
        m1 = s > 1e-12
        k[m1] = q[m1, 1:] / s[m1, None]
        toward[m1] = etad[m1] > 0.0
        away[m1] = etad[m1] < 0.0
        m2 = ~m1 & (wn > 0.0)
        k[m2] = w[m2] / wn[m2, None]
        toward[m2] = ~(eta[m2] > 0)
        away[m2] = eta[m2] > 0
        theta_dot = _dot3(k, w)
        t_par = 0.5 * _dot3(k @ J, k) * theta_dot ** 2
        a = kp * (1.0 - eta) + np.where(away, t_par, 0.0)
        b = kp * (1.0 + eta) + np.where(toward, t_par, 0.0)
    tie = (eta > 0) | ((eta == 0) & (etad >= 0))
    return _sign(np.where(a < b, True, np.where(b < a, False, tie)))


def rollout_choices(q, w, loop=None, *, t_final: float = 30.0, dt: float = 0.01, threads=None,
                    max_steps: int = DEFAULT_MAX_STEPS):
    """Batched RK4 rollouts toward both equilibria; returns (choice, P_plus, P_minus).

    ``loop``: a :class:`~toolbox.sim.simulate.ClosedLoop` (default PD+ kp = 1,
    kd = 2 on the Section 2.8.1 body); ``q`` is the attitude q_IB(0).  The
    choice is the cheaper rollout by J_p = int tau^T tau dt, +1 on a tie (as
    :func:`~toolbox.selection.rollout_rule`).  ``max_steps``: each rollout's t_final / dt past it
    is refused before either batch runs (:func:`toolbox.batch.simulate_batch`).
    """
    from ..batch import simulate_batch
    from ..control.gains import PDPlusGains
    from ..control.law import Controller
    from ..sim.simulate import ClosedLoop

    q, w = _states(q, w)
    if loop is None:
        loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(1.0, 2.0)))
    t_final = positive(t_final, "t_final")
    P_plus = simulate_batch(loop, q, w, t_final, dt=dt, sign=1, threads=threads, max_steps=max_steps).J_p
    P_minus = simulate_batch(loop, q, w, t_final, dt=dt, sign=-1, threads=threads, max_steps=max_steps).J_p
    return _sign(P_plus <= P_minus), P_plus, P_minus
