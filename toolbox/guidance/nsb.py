r"""Null-Space-Based (NSB) behavioural control of a formation (thesis Sections 8.2-8.4).

Notation.  ``n`` followers; positions relative to the leader in the leader orbit
frame F^l are stacked per follower, ``p = [rho_1; ...; rho_n] in R^{3n}`` (arrays
of shape (n, 3) are flattened row-wise).  A task ``sigma = f(p) in R^m`` has the
Jacobian ``J = d sigma / d p`` (8.9) and produces the driving velocity (8.13)

.. math:: \dot p_{j,d} = J_j^\dagger(\dot\sigma_{j,d} + \Lambda_j\tilde\sigma_j),\qquad
    \tilde\sigma_j = \sigma_{j,d} - \sigma_j

with the minimum-norm pseudo-inverse ``J^+ = J^T (J J^T)^{-1}`` (8.10).  Tasks are
merged from the lowest priority ``m`` up to the highest ``1`` (8.14)

.. math:: \dot p^{(j)} = \dot p_{j,d} + (I - J_j^\dagger J_j)\,\dot p^{(j+1)},\quad \dot p^{(m+1)} = 0,

so that a task never disturbs a higher-priority one: ``J_j (I - J_j^+ J_j) = 0``.
Position references follow from CLIK (8.11)-(8.12), ``p_d(t_k) = p_d(t_{k-1}) + dt pdot_d(t_k)``.

Tasks (Section 8.3):

* collision avoidance, built per follower (8.16): ``J_o,i = r_hat_i^T`` with the
  unit vector ``r_hat_i = (rho_i - rho_o)/|rho_i - rho_o|`` from the selected obstacle:

  - :attr:`AvoidanceMode.STATIC`, (8.17)-(8.19): constant gain,
    ``pdot = lambda_o (d - |rho_o,i|) r_hat`` inside the sphere ``|rho_o,i| < d``;
  - :attr:`AvoidanceMode.STATIC_VARIABLE`, (8.20)-(8.22): the same velocity scaled by
    the state-dependent gain ``lambda_o = lambda_o* + delta`` of (8.60) (:func:`variable_gain`);
  - :attr:`AvoidanceMode.DYNAMIC`, (8.23)-(8.27): the sphere radius grows with the closing
    speed, :func:`dynamic_sphere_radius`, ``pdot = lambda_o (sigma_od - |rho_o,i|) r_hat``,
    and the threat with the smallest ``|rho_o| / sigma_od`` among the spheres that cover
    the follower is chosen (8.27), :func:`select_threat`.

  Static modes choose the nearest obstacle (Section 8.3.1).  Obstacles are the leader
  (the origin of F^l), the other followers (a malfunctioning member is just another
  obstacle) and any fixed points.  Stacked over the active followers, ``J_o`` has
  orthonormal rows placed in each follower's own columns, so ``J_o^+ = J_o^T``.

* rigid formation (Section 8.3.2):

  - about the barycenter, (8.28)-(8.29): ``sigma_b,i = rho_i - rho_b``,
    ``rho_b = (1/n) sum rho_i``, ``J_b = A (x) I_3`` with ``A = I_n - (1/n) 1 1^T``
    (per-follower stacking; the thesis prints the coordinate-stacked
    ``blockdiag(A, A, A)``, the same matrix up to a permutation, see
    :func:`barycenter_jacobian`).  ``A`` is symmetric and idempotent (B.24), with one
    zero eigenvalue and ``n - 1`` unit eigenvalues, so ``rank J_b = 3(n - 1)`` (the
    OCR's "2n" holds only for n = 3) and ``J_b^+ = J_b``.  Its null space is the common
    translation of the formation.
  - about the leader, (8.30): ``sigma_r = p``, ``J_r = I_3n``.  Full rank, so
    ``I - J_r^+ J_r = 0`` and every lower-priority task is projected away: **the leader
    task must have the lowest priority** (only then does it leave the others intact).

Stability (Section 8.4): for the highest-priority task, ``sigma_tilde_1' = -Lambda_1
sigma_tilde_1`` (8.30)-(8.33), exponential convergence; a second task converges
likewise when ``J_2 J_1^+ = 0`` (8.35), (8.46)-(8.49).  :func:`simulate_kinematic`
integrates the kinematic loop ``p' = pdot_d`` (the "perfect tracking" assumption of
Section 8.4.2) for checking these statements numerically.

What a force limit lets a pair keep from a dynamic sphere (not in the thesis) is in
:mod:`toolbox.guidance.nsb_escape`: the braking-only band and k_o
(:func:`dynamic_sphere_unsafe_band`, :func:`safe_k_o`, re-exported here) and the
reachable-set bounds (:func:`escape_bound`; ``hill_escape`` with the exact frame terms).

Everything here is plain NumPy, written for clarity; the closed loop in
:mod:`toolbox.guidance.reconfiguration` uses a compiled kernel with the same
equations and is tested against these functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional, Sequence

import numpy as np

from ..budget import DEFAULT_MAX_STEPS, check_run
from ..validate import finite_float, nonnegative, positive
from ..errors import ToolboxInputError
from .nsb_escape import dynamic_sphere_unsafe_band, escape_bound, safe_k_o

__all__ = [
    "AvoidanceMode",
    "RigidMode",
    "pinv",
    "null_projector",
    "clik_velocity",
    "clik_step",
    "nsb_merge",
    "barycenter_matrix",
    "barycenter_jacobian",
    "leader_jacobian",
    "dynamic_sphere_radius",
    "nearest_obstacle",
    "select_threat",
    "dynamic_sphere_unsafe_band",
    "escape_bound",
    "safe_k_o",
    "gain_condition_coefficients",
    "gain_condition_margin",
    "variable_gain",
    "TaskOutput",
    "CollisionAvoidanceTask",
    "BarycenterFormationTask",
    "LeaderFormationTask",
    "Supervisor",
    "nsb_velocity",
    "KinematicResult",
    "simulate_kinematic",
]


class AvoidanceMode(str, Enum):
    """Collision-avoidance task of Section 8.3.1."""

    STATIC = "static"  # (8.17)-(8.19)
    STATIC_VARIABLE = "static-variable"  # (8.20)-(8.22), gain (8.60)
    DYNAMIC = "dynamic"  # (8.23)-(8.27)


class RigidMode(str, Enum):
    """Rigid-formation task of Section 8.3.2."""

    LEADER = "leader"  # (8.30)
    BARYCENTER = "barycenter"  # (8.28)-(8.29)


def parse_enum(cls, value, field_name: str):
    """Enum member from a member or its value; an unknown name raises ToolboxInputError(field_name)."""
    if isinstance(value, cls):
        return value
    try:
        return cls(value)
    except ValueError:
        raise ToolboxInputError(field_name, f"unknown value {value!r}; expected one of {[m.value for m in cls]}") from None


# --------------------------------------------------------------------------
# inverse kinematics (8.9)-(8.15)
# --------------------------------------------------------------------------
def pinv(J, rcond: float = 1e-10) -> np.ndarray:
    r"""Minimum-norm right pseudo-inverse (8.10): ``J^+ = J^T (J J^T)^{-1}``.

    For a rank-deficient ``J`` (e.g. the barycenter Jacobian (8.28)) the Moore-Penrose
    inverse from the SVD is returned, which is the minimum-norm least-squares solution
    and coincides with (8.10) whenever ``J J^T`` is invertible.
    """
    J = np.atleast_2d(np.asarray(J, dtype=float))
    if J.shape[0] == 0:
        return np.zeros((J.shape[1], 0))
    JJt = J @ J.T
    s = np.linalg.svd(JJt, compute_uv=False)
    if s[-1] > rcond * max(1.0, s[0]):
        return J.T @ np.linalg.inv(JJt)
    return np.linalg.pinv(J, rcond=rcond)


def null_projector(J) -> np.ndarray:
    """Null-space projector ``I - J^+ J`` of (8.14); ``J (I - J^+ J) = 0``."""
    J = np.atleast_2d(np.asarray(J, dtype=float))
    return np.eye(J.shape[1]) - pinv(J) @ J


def clik_velocity(J, sigma_tilde, gain, sigma_d_dot=None) -> np.ndarray:
    r"""CLIK / task velocity (8.11), (8.13): ``pdot_d = J^+ (sigma_d_dot + Lambda sigma_tilde)``.

    ``gain`` is a scalar or an (m, m) positive-definite ``Lambda``; ``sigma_d_dot``
    defaults to 0 (fixed formations, and (8.26)'s simplification).
    """
    J = np.atleast_2d(np.asarray(J, dtype=float))
    st = np.atleast_1d(np.asarray(sigma_tilde, dtype=float))
    L = np.asarray(gain, dtype=float)
    drive = L * st if L.ndim == 0 else L @ st
    if sigma_d_dot is not None:
        drive = drive + np.atleast_1d(np.asarray(sigma_d_dot, dtype=float))
    return pinv(J) @ drive


def clik_step(p_d_prev, pdot_d, dt: float) -> np.ndarray:
    """Discrete CLIK integration (8.12): ``p_d(t_k) = p_d(t_{k-1}) + pdot_d(t_k) dt``."""
    return np.asarray(p_d_prev, dtype=float) + np.asarray(pdot_d, dtype=float) * float(dt)


def nsb_merge(velocities: Sequence, jacobians: Sequence) -> np.ndarray:
    r"""Merge prioritised task velocities by null-space projection (8.14)-(8.15).

    ``velocities[0]`` / ``jacobians[0]`` belong to the highest-priority task (j = 1).
    Returns ``v_1 + N_1 (v_2 + N_2 (v_3 + ...))`` with ``N_j = I - J_j^+ J_j``; a task
    with an empty Jacobian (inactive) contributes nothing and projects nothing.
    """
    if len(velocities) != len(jacobians):
        raise ToolboxInputError("jacobians", "need one Jacobian per task velocity")
    if not velocities:
        raise ToolboxInputError("velocities", "at least one task is needed")
    v = np.zeros_like(np.asarray(velocities[0], dtype=float))
    for vj, Jj in zip(reversed(velocities), reversed(jacobians)):
        Jj = np.atleast_2d(np.asarray(Jj, dtype=float))
        if Jj.shape[0] == 0:
            v = np.asarray(vj, dtype=float) + v
        else:
            v = np.asarray(vj, dtype=float) + null_projector(Jj) @ v
    return v


def barycenter_matrix(n: int) -> np.ndarray:
    """``A`` of (8.29): ``1 - 1/n`` on the diagonal, ``-1/n`` elsewhere (= I - 11^T/n)."""
    n = _count(n)
    return np.eye(n) - np.full((n, n), 1.0 / n)


def barycenter_jacobian(n: int, stacking: str = "follower") -> np.ndarray:
    r"""Barycenter task Jacobian (8.28).

    ``stacking="follower"`` (this module's ``p = [rho_1; ...; rho_n]``): ``J_b = A (x) I_3``.
    ``stacking="coordinate"`` (the thesis's printed form, ``p = [x_1..x_n, y_1..y_n, z_1..z_n]``):
    ``blockdiag(A, A, A)``.  Both are symmetric and idempotent (B.24) with rank 3(n-1).
    """
    A = barycenter_matrix(n)
    if stacking == "follower":
        return np.kron(A, np.eye(3))
    if stacking == "coordinate":
        return np.kron(np.eye(3), A)
    raise ToolboxInputError("stacking", f"unknown value {stacking!r}; expected 'follower' or 'coordinate'")


def leader_jacobian(n: int) -> np.ndarray:
    """Leader rigid-formation Jacobian (8.30): ``J_r = I_{3n}`` (full rank, null space {0})."""
    return np.eye(3 * _count(n))


def _count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ToolboxInputError("n", f"must be a positive integer number of followers, got {n!r}")
    return int(n)


# --------------------------------------------------------------------------
# collision avoidance helpers (8.16)-(8.27), (8.58)-(8.60)
# --------------------------------------------------------------------------
def dynamic_sphere_radius(rho_o, rho_dot_o, d: float, k_o: float) -> float:
    r"""Dynamic safety-sphere radius (8.25): ``sigma_od = max{d - k_o rho_o^T rho_dot_o, d}``.

    ``rho_o = rho_i - rho_obstacle``, ``rho_dot_o`` its rate.  ``-rho_o^T rho_dot_o > 0`` on a
    collision course, so the sphere grows with distance times closing speed (k_o in s/m);
    it never shrinks below the minimum radius ``d``.  (Reading of the OCR: no normalisation
    by |rho_o| is printed, and with it k_o = 0.15 s would change the sphere by < 1 m.)
    """
    return max(d - k_o * float(np.dot(rho_o, rho_dot_o)), d)


def nearest_obstacle(rho_i, obstacles) -> tuple[int, float]:
    """(index, distance) of the obstacle nearest to ``rho_i`` (Section 8.3.1); (-1, inf) if none."""
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    if obs.shape[0] == 0:
        return -1, math.inf
    dist = np.linalg.norm(obs - np.asarray(rho_i, dtype=float), axis=1)
    k = int(np.argmin(dist))
    return k, float(dist[k])


def select_threat(rho_i, rho_dot_i, obstacles, obstacle_velocities, d: float, k_o: float) -> tuple[int, float]:
    r"""Threat selection (8.27) for the dynamic spheres: (index, sigma_od) or (-1, d).

    Only obstacles whose sphere (8.24) covers the follower, ``|rho_o| < sigma_od``, are
    threats; among them the one with the smallest ``|rho_o| / sigma_od`` is chosen.
    """
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    vel = np.asarray(obstacle_velocities, dtype=float).reshape(-1, 3)
    best, best_ratio, best_r = -1, math.inf, d
    for k in range(obs.shape[0]):
        ro = np.asarray(rho_i, dtype=float) - obs[k]
        rdo = np.asarray(rho_dot_i, dtype=float) - vel[k]
        r = dynamic_sphere_radius(ro, rdo, d, k_o)
        dist = float(np.linalg.norm(ro))
        if dist < r and dist / r < best_ratio:
            best, best_ratio, best_r = k, dist / r, r
    return best, best_r


def gain_condition_coefficients(sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma):
    r"""(a, b, c) of the variable-gain condition (8.59)-(8.60).

    .. math:: a = k_{dm}\tilde\sigma_o^2,\quad b = 2k_{dM}\tilde\sigma_o(\|\tilde\rho\| + \|\dot{\tilde\rho}\|),\quad
        c = k_{dM}\|\dot{\tilde\rho}\|^2 + 2k_{dM}\|\tilde\rho\|\|\dot{\tilde\rho}\| + \gamma(k_{pM} + \gamma k_{dM})\|\tilde\rho\|^2

    ``e_p = |rho_tilde|`` and ``e_v = |rho_tilde_dot|`` are the norms of the follower's
    position and velocity errors; ``k_dm <= |K_d| <= k_dM``, ``|K_p| <= k_pM``.  The OCR
    of (8.58) is illegible; its norm form (8.59), ``a lambda^2 - b lambda - c > 0``, is what
    the thesis solves and what is implemented (coefficients as printed in (8.60); the
    garbled middle term of c read as ``2 k_dM |rho_tilde| |rho_tilde_dot|``).
    """
    a = k_dm * sigma_tilde**2
    b = 2.0 * k_dM * sigma_tilde * (e_p + e_v)
    c = k_dM * e_v**2 + 2.0 * k_dM * e_p * e_v + gamma * (k_pM + gamma * k_dM) * e_p**2
    return a, b, c


def gain_condition_margin(lam, sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma) -> float:
    """Left side of (8.59), ``a lambda^2 - b lambda - c``; > 0 means (8.58) holds."""
    a, b, c = gain_condition_coefficients(sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma)
    return a * lam * lam - b * lam - c


def variable_gain(sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma, delta) -> float:
    r"""Variable avoidance gain (8.60) plus the robustness margin: ``lambda_o = lambda_o* + delta``.

    .. math:: \lambda_o^* = \frac{b + \sqrt{b^2 + 4ac}}{2a}

    the largest root of (8.59).  ``sigma_tilde`` must be > 0 (the task is active).
    """
    if not sigma_tilde > 0.0:
        raise ToolboxInputError("sigma_tilde", f"must be > 0 (active avoidance task), got {sigma_tilde}")
    a, b, c = gain_condition_coefficients(sigma_tilde, e_p, e_v, k_dm, k_dM, k_pM, gamma)
    return (b + math.sqrt(b * b + 4.0 * a * c)) / (2.0 * a) + delta


# --------------------------------------------------------------------------
# tasks (stacked over the followers)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class TaskOutput:
    """One evaluated task: ``sigma_tilde`` (the error ``sigma_d - sigma``), the Jacobian ``J``
    (rows x 3n; zero rows when inactive) and the driving velocity (3n,) of (8.13)."""

    name: str
    sigma_tilde: np.ndarray
    J: np.ndarray
    velocity: np.ndarray

    @property
    def active(self) -> bool:
        return self.J.shape[0] > 0


def _positions(P, field_name="positions") -> np.ndarray:
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ToolboxInputError(field_name, f"must have shape (n, 3), got {P.shape}")
    return P


@dataclass(frozen=True)
class LeaderFormationTask:
    """Rigid formation about the leader (8.30): ``sigma = p``, ``J = I``, ``pdot = Lambda (sigma_d - p)``."""

    sigma_d: np.ndarray  # (n, 3) desired positions relative to the leader
    gain: float = 0.1
    name: str = "formation"

    def __post_init__(self):
        object.__setattr__(self, "sigma_d", _positions(self.sigma_d, "sigma_d"))
        object.__setattr__(self, "gain", positive(self.gain, "gain"))

    def evaluate(self, P, V=None, controlled=None) -> TaskOutput:
        P = _positions(P)
        st = self.sigma_d - P
        mask = np.ones(len(P), bool) if controlled is None else np.asarray(controlled, bool)
        st = st * mask[:, None]
        J = leader_jacobian(len(P))[np.repeat(mask, 3)]
        return TaskOutput(self.name, st.ravel(), J, clik_velocity(J, st.ravel()[np.repeat(mask, 3)], self.gain)
                          if J.shape[0] else np.zeros(P.size))


@dataclass(frozen=True)
class BarycenterFormationTask:
    """Rigid formation about the barycenter (8.28)-(8.29); ``sigma_d`` is taken relative to its own mean."""

    sigma_d: np.ndarray  # (n, 3) desired positions (any origin; only the shape matters)
    gain: float = 0.1
    name: str = "formation"

    def __post_init__(self):
        s = _positions(self.sigma_d, "sigma_d")
        object.__setattr__(self, "sigma_d", s - s.mean(axis=0))
        object.__setattr__(self, "gain", positive(self.gain, "gain"))

    def evaluate(self, P, V=None, controlled=None) -> TaskOutput:
        P = _positions(P)
        mask = np.ones(len(P), bool) if controlled is None else np.asarray(controlled, bool)
        idx = np.flatnonzero(mask)
        m = len(idx)
        v = np.zeros(P.size)
        st = np.zeros(P.shape)
        Jfull = np.zeros((3 * m, P.size))
        if m:
            Pc = P[idx]
            sd = self.sigma_d[idx] - self.sigma_d[idx].mean(axis=0)
            st_c = sd - (Pc - Pc.mean(axis=0))
            Jb = barycenter_jacobian(m)
            cols = (3 * idx[:, None] + np.arange(3)).ravel()
            Jfull[:, cols] = Jb
            v[cols] = clik_velocity(Jb, st_c.ravel(), self.gain)  # J_b^+ = J_b (B.24)
            st[idx] = st_c
        return TaskOutput(self.name, st.ravel(), Jfull, v)


@dataclass(frozen=True)
class CollisionAvoidanceTask:
    """Per-follower collision avoidance of Section 8.3.1, stacked (Jacobian rows r_hat_i^T).

    ``gains`` (only for :attr:`AvoidanceMode.STATIC_VARIABLE`): ``(k_dm, k_dM, k_pM, gamma)``
    of the tracking law; ``errors`` passed to :meth:`evaluate` then give each follower's
    ``(|rho_tilde|, |rho_tilde_dot|)``.
    """

    mode: AvoidanceMode = AvoidanceMode.DYNAMIC
    d: float = 10.0
    lambda_o: float = 0.5
    k_o: float = 0.15
    delta: float = 1.0
    gains: tuple = (1.0, 1.0, 0.8, 1.0)
    name: str = "avoidance"

    def __post_init__(self):
        object.__setattr__(self, "mode", parse_enum(AvoidanceMode, self.mode, "avoidance.task"))
        object.__setattr__(self, "d", positive(self.d, "avoidance.d"))
        object.__setattr__(self, "lambda_o", positive(self.lambda_o, "avoidance.lambda_o"))
        object.__setattr__(self, "k_o", nonnegative(self.k_o, "avoidance.k_o"))
        object.__setattr__(self, "delta", positive(self.delta, "avoidance.delta"))

    def select(self, i, P, V, obstacles_p, obstacles_v, controlled):
        """(obstacle position, obstacle velocity, sphere radius) for follower i, or None."""
        others_p = [P[j] for j in range(len(P)) if j != i] + [np.zeros(3)] + list(obstacles_p)
        others_v = [V[j] for j in range(len(P)) if j != i] + [np.zeros(3)] + list(obstacles_v)
        if self.mode is AvoidanceMode.DYNAMIC:
            k, r = select_threat(P[i], V[i], others_p, others_v, self.d, self.k_o)
        else:
            k, dist = nearest_obstacle(P[i], others_p)
            r = self.d
            if not dist < self.d:
                k = -1
        if k < 0:
            return None
        return others_p[k], others_v[k], r

    def evaluate(self, P, V=None, controlled=None, obstacles_p=(), obstacles_v=None, errors=None) -> TaskOutput:
        P = _positions(P)
        V = np.zeros_like(P) if V is None else _positions(V, "velocities")
        n = len(P)
        mask = np.ones(n, bool) if controlled is None else np.asarray(controlled, bool)
        obstacles_p = np.asarray(obstacles_p, dtype=float).reshape(-1, 3)
        obstacles_v = np.zeros_like(obstacles_p) if obstacles_v is None else np.asarray(obstacles_v, float).reshape(-1, 3)
        rows, st, v = [], np.zeros(n), np.zeros(3 * n)
        for i in range(n):
            if not mask[i]:
                continue
            sel = self.select(i, P, V, obstacles_p, obstacles_v, mask)
            if sel is None:
                continue
            po, _, radius = sel
            ro = P[i] - po
            dist = float(np.linalg.norm(ro))
            r_hat = ro / dist  # (8.16)
            s = radius - dist  # sigma_tilde > 0 while inside the sphere
            lam = self.lambda_o
            if self.mode is AvoidanceMode.STATIC_VARIABLE:
                e_p, e_v = (0.0, 0.0) if errors is None else errors[i]
                lam = variable_gain(s, e_p, e_v, *self.gains, self.delta)
            row = np.zeros(3 * n)
            row[3 * i:3 * i + 3] = r_hat
            rows.append(row)
            st[i] = s
            v[3 * i:3 * i + 3] = lam * s * r_hat  # (8.19)/(8.22)/(8.26), J_o^+ = r_hat
        J = np.array(rows).reshape(-1, 3 * n)
        return TaskOutput(self.name, st, J, v)


@dataclass(frozen=True)
class Supervisor:
    """Task priorities over the mission (Figure 8.1): ``schedule = ((t_0, names_0), (t_1, names_1), ...)``.

    From time ``t_k`` on, the tasks are ranked as ``names_k`` (highest first).  The first
    entry must start at t = 0 (or earlier).
    """

    schedule: tuple = ((0.0, ("avoidance", "formation")),)

    def __post_init__(self):
        sch = tuple((finite_float(t, "supervisor.schedule.t"), tuple(names)) for t, names in self.schedule)
        if not sch:
            raise ToolboxInputError("supervisor.schedule", "needs at least one entry")
        if sch[0][0] > 0.0:
            raise ToolboxInputError("supervisor.schedule", f"the first entry must start at t <= 0, got {sch[0][0]}")
        if any(b[0] < a[0] for a, b in zip(sch, sch[1:])):
            raise ToolboxInputError("supervisor.schedule", "times must be non-decreasing")
        for _, names in sch:
            if len(set(names)) != len(names) or not names:
                raise ToolboxInputError("supervisor.schedule", f"each ranking lists distinct task names, got {names}")
        object.__setattr__(self, "schedule", sch)

    def order(self, t: float) -> tuple:
        cur = self.schedule[0][1]
        for tk, names in self.schedule:
            if t >= tk:
                cur = names
        return cur


def nsb_velocity(tasks: dict, order: Sequence[str], P, V=None, controlled=None, **kwargs) -> tuple[np.ndarray, dict]:
    """Desired velocities (n, 3) from the tasks ranked by ``order`` (8.14), and each TaskOutput.

    ``kwargs`` (``obstacles_p``, ``obstacles_v``, ``errors``) go to the avoidance tasks.
    """
    outs = {}
    for name in order:
        if name not in tasks:
            raise ToolboxInputError("supervisor.schedule", f"unknown task {name!r}; have {sorted(tasks)}")
        task = tasks[name]
        if isinstance(task, CollisionAvoidanceTask):
            outs[name] = task.evaluate(P, V, controlled, **kwargs)
        else:
            outs[name] = task.evaluate(P, V, controlled)
    v = nsb_merge([outs[k].velocity for k in order], [outs[k].J for k in order])
    return v.reshape(-1, 3), outs


@dataclass(frozen=True)
class KinematicResult:
    """Kinematic NSB run (perfect tracking, Section 8.4.2): ``t`` (N,), ``P`` (N, n, 3),
    ``sigma_tilde[name]`` (N, dim) and ``active[name]`` (N,) booleans."""

    t: np.ndarray
    P: np.ndarray
    sigma_tilde: dict
    active: dict


def simulate_kinematic(tasks: dict, P0, t_final: float, dt: float = 0.01,
                       supervisor: Optional[Supervisor] = None, obstacles_p=(),
                       max_steps: int = DEFAULT_MAX_STEPS) -> KinematicResult:
    """Integrate ``p' = pdot_d(p)`` with the CLIK step (8.12) (forward Euler at ``dt``).

    The followers are assumed to track their references exactly (p = p_d), the
    assumption under which (8.31)-(8.33) and (8.46)-(8.49) are stated; the velocities fed to
    the dynamic spheres are the previous step's commands.  ``t_final / dt`` steps past
    ``max_steps``, or positions and task errors past the memory cap, are refused before the
    first step (:func:`toolbox.budget.check_run`).
    """
    sup = supervisor or Supervisor(((0.0, tuple(tasks)),))
    T = positive(t_final, "t_final")
    h = positive(dt, "dt")
    P = _positions(P0, "P0").copy()
    # per step: the positions, and each task's error and activity (Python lists of arrays)
    check_run(T, h, max_steps, what="the kinematic run", step_bytes=8.0 * P.size * (1 + len(tasks)) + 150.0 * len(tasks))
    N = int(round(T / h))
    V = np.zeros_like(P)
    Ps = np.empty((N + 1,) + P.shape)
    st = {k: [] for k in tasks}
    act = {k: [] for k in tasks}
    for k in range(N + 1):
        Ps[k] = P
        v, outs = nsb_velocity(tasks, sup.order(k * h), P, V, obstacles_p=obstacles_p)
        for name in tasks:
            o = outs.get(name)
            st[name].append(o.sigma_tilde if o is not None else np.full(P.size, np.nan))
            act[name].append(o.active if o is not None else False)
        P = clik_step(P, v, h)
        V = v
    return KinematicResult(np.arange(N + 1) * h, Ps, {k: np.array(x) for k, x in st.items()},
                           {k: np.array(x) for k, x in act.items()})
