r"""Multi-follower formation reconfiguration with NSB collision avoidance (thesis Chapter 8).

Plant (8.1)-(8.5): every follower obeys the leader-orbit-frame model (2.62)-(2.66),

.. math:: m_f\ddot\rho_\iota + C_t(\omega)\dot\rho_\iota + D_t(\dot\omega, \omega, r_f)\rho_\iota
    + n_t(r_l, r_f) = F_{a,\iota} + F_{d,\iota}

(the leader is perfectly controlled on a Keplerian orbit, so ``F_a + F_d = f_af + f_df`` in
F^l, Section 6.3.2's assumption f_al = -f_dl).  :func:`toolbox.orbit.relative.leader_orbit_model`
is the reference implementation; the compiled kernel here repeats its C_t, D_t, n_t and is
tested against it.

Control (8.6)-(8.7), per follower (the Section 6.3.2 sliding law (6.19)-(6.21)).
``toolbox.formation.translational`` implements (6.19) for a *constant* p_d (regulation,
``p_r_dot = -gamma p~``), which does not take the time-varying CLIK reference, so the
tracking form (8.7) lives in this kernel:

.. math:: f_{af} = m_f\ddot\rho_r + C_t\dot\rho_r + D_t\rho + n_t - f_{df} - K_p\tilde\rho - K_d s,\quad
    \dot\rho_r = \dot p_d - \gamma\tilde\rho,\quad s = \dot{\tilde\rho} + \gamma\tilde\rho

with ``tilde rho = rho - p_d``.  The references come from the NSB guidance
(:mod:`toolbox.guidance.nsb`), sampled every ``dt`` (8.11)-(8.12):
``pdot_d(t_k)`` from the task merge (8.14) evaluated at the *measured* states, and
``p_d(t_k) = p_d(t_{k-1}) + dt pdot_d(t_k)``, ``p_d(t_0) = rho(t_0)``.  Between samples
``p_d`` moves with ``pdot_d`` (first-order hold).  ``pddot_d = 0`` in the feed-forward,
as the thesis sets sigma_dot_od = 0 after (8.26): differentiating the guidance output
would differentiate the measurement noise.  The stacked closed loop is then (8.8) driven
by the bounded ``-m_f pddot_d``.

Saturation (Section 8.5): per axis, ``|f_af,k| <= f_max`` (the thesis's "27 N for each
spacecraft" as a Simulink Saturation block: Table 8.1's follower 1, who meets no obstacle,
reproduces within 1 % only so, and only so are followers 4 and 5 involved as the text
says), or on the Euclidean norm ``|f_af| <= f_max``.
Noise (Section 8.5): ``rho_m = rho + 0.1 B^3``, ``rho_dot_m = rho_dot + 0.02 B^3``, a new
sample every step (zero-order hold), seeded.  Disturbances: the selected perturbations
(Section 8.5: J2 and drag) act on each follower; they are evaluated at the leader's position
(over a 100 m baseline their gradient changes them by ~1e-7 relative) and the law cancels
them ("model based", (8.7)); a malfunctioning member drifts under them.

The integrator is fixed-step RK4 (the thesis's ODE4 at 0.01 s), which also steps cleanly
through the switching of the avoidance tasks.  Performance: J_pow = int f_af^T f_af dt
(2.125) per follower.  Distances: every pair among the leader, the followers and the fixed
obstacles, on the true states.

Public API: :class:`ReconfigurationGains`, :class:`Member`, :class:`ReconfigurationCase`,
:func:`simulate_reconfiguration` -> :class:`ReconfigurationResult`; scenario files in
:mod:`toolbox.guidance.reconfiguration_scenario`, :func:`simulate_scenario`
(``kind = "reconfiguration"``), :func:`random_case`, :func:`plot_trajectories_3d`,
:func:`plot_distances`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional, Sequence

import numpy as np

from ..budget import DEFAULT_MAX_STEPS, check_run, step_limit
from ..validate import nonnegative, positive, vector
from ..errors import SimulationError, ToolboxInputError
from ..orbit.kepler import OrbitalElements, elements_from_altitudes, orbit_rate, orbit_rate_dot, true_from_mean_anomaly
from ..orbit.perturbations import PerturbationModel, Spacecraft
from ..sim.noise import uniform_ball
from .nsb import AvoidanceMode, RigidMode, escape_bound, parse_enum
from .nsb_escape import hill_escape, hill_matrix
from .reconfiguration_kernel import reconfiguration_kernel

__all__ = [
    "Saturation",
    "ReconfigurationGains",
    "Member",
    "ReconfigurationCase",
    "ReconfigurationResult",
    "simulate_reconfiguration",
    "pair_escape_bounds",
    "random_case",
    "plot_trajectories_3d",
    "plot_distances",
    "THESIS_8_5_1",
    "SECTION_8_5_ORBIT",
]

class Saturation(str, Enum):
    """Actuator saturation of the Chapter 8 force: none, on the norm |f| or per axis |f_k|."""

    NONE = "none"
    NORM = "norm"  # |f| <= f_max
    AXIS = "axis"  # |f_k| <= f_max per axis


#: Section 8.5: circular LEO at 600 km, i = Omega = omega = 0.
SECTION_8_5_ORBIT = {"perigee_altitude": 600e3, "apogee_altitude": 600e3, "inclination": 0.0}

#: Section 8.5.1: five followers from standstill at rho(t0) to standstill at sigma_rd [m].
THESIS_8_5_1 = {
    "rho0": [(-40.0, -30.0, 0.0), (-15.0, -40.0, 5.0), (0.0, -40.0, 0.0), (15.0, -40.0, -5.0), (30.0, -40.0, 0.0)],
    "rho_desired": [(-20.0, 20.0, 0.0), (0.0, 30.0, 0.0), (-15.0, -20.0, 0.0), (15.0, -20.0, 0.0), (20.0, 20.0, 0.0)],
}


@dataclass(frozen=True)
class ReconfigurationGains:
    """Section 8.5 gains: K_p = 0.8 I, K_d = I, Gamma = I, Lambda_r = 0.1 I, lambda_o = 0.5, delta = 1.

    ``K_p``, ``K_d``, ``gamma``: (8.6)-(8.7) (scalar times identity, so k_pm = k_pM = K_p, ...);
    ``Lambda_r``: rigid-formation CLIK gain; ``lambda_o``: constant avoidance gain (8.19)/(8.26);
    ``delta``: robustness margin added to lambda_o* (8.60).
    """

    K_p: float = 0.8
    K_d: float = 1.0
    gamma: float = 1.0
    Lambda_r: float = 0.1
    lambda_o: float = 0.5
    delta: float = 1.0

    def __post_init__(self):
        for f in ("K_p", "K_d", "gamma", "Lambda_r", "lambda_o", "delta"):
            object.__setattr__(self, f, positive(getattr(self, f), f"controller.{f}"))


@dataclass(frozen=True)
class Member:
    """One follower: ``rho0``/``rho_dot0`` [m, m/s] in F^l at t = 0, its slot ``rho_desired``,
    ``mass`` [kg], and ``malfunction_time`` [s] (from then on it has no control and is only an
    obstacle for the others; ``inf`` = healthy)."""

    rho0: tuple
    rho_desired: tuple
    rho_dot0: tuple = (0.0, 0.0, 0.0)
    mass: float = 100.0
    malfunction_time: float = math.inf

    def __post_init__(self):
        object.__setattr__(self, "rho0", tuple(vector(self.rho0, "rho", 3)))
        object.__setattr__(self, "rho_desired", tuple(vector(self.rho_desired, "rho_desired", 3)))
        object.__setattr__(self, "rho_dot0", tuple(vector(self.rho_dot0, "rho_dot", 3)))
        object.__setattr__(self, "mass", positive(self.mass, "mass"))
        t = float(self.malfunction_time)
        if math.isnan(t) or t < 0.0:
            raise ToolboxInputError("malfunction_time", f"must be >= 0 (or inf), got {self.malfunction_time}")
        object.__setattr__(self, "malfunction_time", t)

    @property
    def healthy(self) -> bool:
        return math.isinf(self.malfunction_time)


def _default_orbit():
    return elements_from_altitudes(**SECTION_8_5_ORBIT)


@dataclass(frozen=True)
class ReconfigurationCase:
    """A validated reconfiguration problem (Sections 8.1-8.5).

    ``avoidance``: :class:`AvoidanceMode`; ``d`` the minimum allowed distance [m] (> 0);
    ``k_o`` the dynamic-sphere growth (8.25) [s/m]; ``rigid``: :class:`RigidMode`;
    ``priority``: ``("avoidance", "formation")`` (the thesis) or the reverse, and
    ``priority_schedule``: ``((t, names), ...)`` for a supervisor that re-ranks the tasks
    during the mission; ``obstacles``: fixed points in F^l [m]; ``f_max`` [N] with
    ``saturation``; ``noise``: ``(sigma_p, sigma_v)`` [m, m/s] or None, ``seed``;
    ``perturbations``: a :class:`PerturbationModel` acting on the followers;
    ``anti_windup`` (not in the thesis, default False): while a follower's actuator saturates,
    its CLIK reference (8.12) advances with the measured velocity instead of ``pdot_d``, so
    ``p_d`` cannot run away from the vehicle and the proportional term ``-K_p rho_tilde``
    cannot pull it toward an obstacle (the failure mode Section 8.4.3 describes).
    ``max_steps``: the step limit of :func:`simulate_reconfiguration` (``[simulation] max_steps``,
    default 10 million; :mod:`toolbox.budget`).

    Remark 8.1 is enforced: distinct slots, no slot within ``d`` of another member's slot,
    of the leader or of an obstacle (a slot inside a sphere can never be reached).
    """

    members: tuple
    avoidance: AvoidanceMode = AvoidanceMode.DYNAMIC
    d: float = 10.0
    k_o: float = 0.15
    rigid: RigidMode = RigidMode.LEADER
    gains: ReconfigurationGains = field(default_factory=ReconfigurationGains)
    orbit: OrbitalElements = field(default_factory=_default_orbit)
    t_final: float = 200.0
    dt: float = 0.01
    saturation: Saturation = Saturation.NONE
    f_max: float = 27.0
    noise: Optional[tuple] = None
    seed: int = 0
    obstacles: tuple = ()
    perturbations: PerturbationModel = field(default_factory=PerturbationModel)
    priority: tuple = ("avoidance", "formation")
    priority_schedule: tuple = ()
    anti_windup: bool = False
    max_steps: int = DEFAULT_MAX_STEPS

    def __post_init__(self):
        if not isinstance(self.anti_windup, bool):
            raise ToolboxInputError("controller.anti_windup", f"must be true or false, got {self.anti_windup!r}")
        members = tuple(self.members)
        if not members:
            raise ToolboxInputError("followers", "at least one follower is needed")
        for k, m in enumerate(members):
            if not isinstance(m, Member):
                raise ToolboxInputError(f"followers[{k}]", "must be a Member")
        object.__setattr__(self, "members", members)
        object.__setattr__(self, "avoidance", parse_enum(AvoidanceMode, self.avoidance, "avoidance.task"))
        object.__setattr__(self, "rigid", parse_enum(RigidMode, self.rigid, "formation.task"))
        object.__setattr__(self, "saturation", parse_enum(Saturation, self.saturation, "controller.saturation"))
        d = positive(self.d, "avoidance.d")
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "k_o", nonnegative(self.k_o, "avoidance.k_o"))
        object.__setattr__(self, "f_max", positive(self.f_max, "controller.f_max"))
        object.__setattr__(self, "t_final", positive(self.t_final, "simulation.t_final"))
        object.__setattr__(self, "dt", positive(self.dt, "simulation.dt"))
        object.__setattr__(self, "max_steps", step_limit(self.max_steps, "simulation.max_steps"))
        if not isinstance(self.gains, ReconfigurationGains):
            raise ToolboxInputError("controller", "must be ReconfigurationGains")
        if not isinstance(self.orbit, OrbitalElements):
            raise ToolboxInputError("orbit", "must be OrbitalElements")
        if not isinstance(self.perturbations, PerturbationModel):
            raise ToolboxInputError("perturbations", "must be a PerturbationModel")
        if self.noise is not None:
            sp, sv = self.noise
            object.__setattr__(self, "noise", (nonnegative(sp, "noise.sigma_p"), nonnegative(sv, "noise.sigma_v")))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ToolboxInputError("noise.seed", f"must be a non-negative integer, got {self.seed!r}")
        obs = tuple(tuple(vector(o, f"obstacles[{k}].position", 3)) for k, o in enumerate(self.obstacles))
        object.__setattr__(self, "obstacles", obs)
        pr = tuple(self.priority)
        if sorted(pr) != ["avoidance", "formation"]:
            raise ToolboxInputError("supervisor.priority", f"must rank 'avoidance' and 'formation', got {list(pr)}")
        object.__setattr__(self, "priority", pr)
        sch = []
        for k, entry in enumerate(self.priority_schedule):
            t, names = entry
            t = nonnegative(t, f"supervisor.schedule[{k}].t")
            if sorted(names) != ["avoidance", "formation"]:
                raise ToolboxInputError(f"supervisor.schedule[{k}].priority", f"must rank 'avoidance' and 'formation', got {list(names)}")
            sch.append((t, tuple(names)))
        if any(b[0] < a[0] for a, b in zip(sch, sch[1:])):
            raise ToolboxInputError("supervisor.schedule", "times must be non-decreasing")
        object.__setattr__(self, "priority_schedule", tuple(sch))
        n_steps = round(self.t_final / self.dt)
        if abs(n_steps * self.dt - self.t_final) > 1e-9 * max(1.0, self.t_final):
            raise ToolboxInputError("simulation.dt", f"t_final = {self.t_final} is not a whole number of steps dt = {self.dt}")
        self._check_slots()

    def _check_slots(self):
        """Remark 8.1: every slot must lie outside every other member's sphere of radius d."""
        d = self.d
        slots = [np.array(m.rho_desired) for m in self.members]
        for i, m in enumerate(self.members):
            if not m.healthy:
                continue
            si = slots[i]
            if np.linalg.norm(si) < d:
                raise ToolboxInputError(f"followers[{i}].rho_desired",
                                        f"lies inside the leader's sphere (|rho_desired| = {np.linalg.norm(si):.6g} m < d = {d} m, Remark 8.1)")
            for k, o in enumerate(self.obstacles):
                if np.linalg.norm(si - np.array(o)) < d:
                    raise ToolboxInputError(f"followers[{i}].rho_desired", f"lies inside obstacle {k}'s sphere (d = {d} m, Remark 8.1)")
            for j in range(i):
                if not self.members[j].healthy:
                    continue
                dist = float(np.linalg.norm(si - slots[j]))
                if dist == 0.0:
                    raise ToolboxInputError(f"followers[{i}].rho_desired", f"equals followers[{j}].rho_desired: two followers share a slot")
                if dist < d:
                    raise ToolboxInputError(f"followers[{i}].rho_desired",
                                            f"lies inside followers[{j}]'s sphere around its slot ({dist:.6g} m < d = {d} m, Remark 8.1)")

    @property
    def n(self) -> int:
        return len(self.members)


@dataclass(frozen=True)
class ReconfigurationResult:
    """Closed-loop run.  Arrays over the N+1 samples ``t``:

    ``rho``, ``rho_dot``, ``p_d``, ``pdot_d``, ``force`` (N+1, n, 3) [m, m/s, m, m/s, N] in F^l;
    ``J_pow`` (N+1, n) running (2.125); ``obstacle`` (N+1, n) index of the active obstacle
    (-1: avoidance inactive; 0 the leader, 1..n followers, n+1.. fixed obstacles);
    ``lambda_o``, ``sigma_tilde``, ``e_p``, ``e_v`` (N+1, n): the avoidance gain and error
    and the tracking-error norms it was computed from (for the (8.58)-(8.60) check);
    ``min_distance`` / ``min_pair``: the smallest pairwise distance over the run and the
    pair's labels; ``labels``: names of the bodies ('leader', 'follower 1', ..., 'obstacle 1').
    """

    case: ReconfigurationCase
    t: np.ndarray
    rho: np.ndarray
    rho_dot: np.ndarray
    p_d: np.ndarray
    pdot_d: np.ndarray
    force: np.ndarray
    J_pow: np.ndarray
    obstacle: np.ndarray
    lambda_o: np.ndarray
    sigma_tilde: np.ndarray
    e_p: np.ndarray
    e_v: np.ndarray
    min_distance: float
    min_pair: tuple
    min_time: float
    labels: tuple

    def positions(self) -> np.ndarray:
        """(N+1, 1 + n + n_obs, 3): leader, followers, fixed obstacles."""
        N = len(self.t)
        obs = np.array(self.case.obstacles, dtype=float).reshape(-1, 3)
        return np.concatenate([np.zeros((N, 1, 3)), self.rho, np.broadcast_to(obs, (N,) + obs.shape)], axis=1)

    def distance(self, a: int, b: int) -> np.ndarray:
        """Distance history between bodies a and b (indices into :attr:`labels`)."""
        X = self.positions()
        return np.linalg.norm(X[:, a] - X[:, b], axis=1)

    def pair_minima(self) -> dict:
        """{(label_a, label_b): min distance} over all pairs."""
        X = self.positions()
        out = {}
        for a in range(X.shape[1]):
            for b in range(a + 1, X.shape[1]):
                out[(self.labels[a], self.labels[b])] = float(np.linalg.norm(X[:, a] - X[:, b], axis=1).min())
        return out

    def metrics(self, settle_m: float = 0.1) -> dict:
        """The design metrics of the formation (:mod:`toolbox.sim.metrics`): ``peak_force`` and
        ``peak_force_axis`` [N] over every follower, and ``settling_time`` [s]: the first time after
        which every follower stays within ``settle_m`` of its slot ``rho_desired`` (the error
        ``final_position_error`` reports at the end)."""
        from ..sim.metrics import settle_m_value, settling_time

        settle_m = settle_m_value(settle_m, "settle_m")
        slots = np.array([m.rho_desired for m in self.case.members], dtype=float)
        outside = np.any(np.linalg.norm(self.rho - slots[None], axis=2) > settle_m, axis=1)
        F = self.force.reshape(-1, 3)
        return {"peak_force": float(np.max(np.linalg.norm(F, axis=1))), "peak_force_axis": float(np.max(np.abs(F))),
                "settling_time": settling_time(self.t, outside), "settle_m": settle_m}

    def summary(self) -> dict:
        c = self.case
        return {
            "kind": "reconfiguration",
            "followers": c.n,
            "avoidance_task": c.avoidance.value,
            "d": c.d,
            "saturation": c.saturation.value,
            "t_final": float(self.t[-1]),
            "J_pow": [float(x) for x in self.J_pow[-1]],
            "min_distance": float(self.min_distance),
            "min_distance_pair": list(self.min_pair),
            "min_distance_time": float(self.min_time),
            "final_position_error": [float(np.linalg.norm(self.rho[-1, i] - np.array(m.rho_desired)))
                                     for i, m in enumerate(c.members)],
            "avoidance_active_time": [float((self.obstacle[:, i] >= 0).sum() * c.dt) for i in range(c.n)],
        }


_MODE = {AvoidanceMode.STATIC: 0, AvoidanceMode.STATIC_VARIABLE: 1, AvoidanceMode.DYNAMIC: 2}
_SAT = {Saturation.NONE: 0, Saturation.NORM: 1, Saturation.AXIS: 2}


def _leader_grid(orbit: OrbitalElements, dt: float, N: int, pert: PerturbationModel):
    """r_l, nu_dot, nu_ddot and the followers' perturbing acceleration (F^l) at t = j dt/2."""
    from ..orbit.frames import R_eci_orbit_from_state
    from ..orbit.kepler import elements_to_state, propagate_kepler

    tg = np.arange(2 * N + 1) * (0.5 * dt)
    a, e, mu = orbit.a, orbit.e, orbit.mu
    n_mean = math.sqrt(mu / a**3)
    M = orbit.mean_anomaly + n_mean * tg
    nu = np.asarray(true_from_mean_anomaly(M, e), dtype=float) if e > 0 else orbit.nu + n_mean * tg
    p = a * (1.0 - e * e)
    rl = p / (1.0 + e * np.cos(nu))
    nud = np.asarray(orbit_rate(nu, a, e, mu), dtype=float) * np.ones_like(tg)
    nudd = np.asarray(orbit_rate_dot(nu, a, e, mu), dtype=float) * np.ones_like(tg)
    adist = np.zeros((len(tg), 3))
    if not pert.is_empty:
        sc = Spacecraft(mass=100.0)
        # the perturbation changes slowly: evaluate every 1 s and interpolate
        stride = max(1, int(round(1.0 / (0.5 * dt))))
        idx = np.unique(np.r_[np.arange(0, len(tg), stride), len(tg) - 1])
        vals = np.empty((len(idx), 3))
        for q, j in enumerate(idx):
            el = propagate_kepler(orbit, float(tg[j]))
            r, v = elements_to_state(el)
            vals[q] = R_eci_orbit_from_state(r, v).T @ pert.acceleration(float(tg[j]), r, v, sc)
        for c in range(3):
            adist[:, c] = np.interp(tg, tg[idx], vals[:, c])
    return rl, nud, nudd, adist


def simulate_reconfiguration(case: ReconfigurationCase) -> ReconfigurationResult:
    """Simulate the closed loop of Chapter 8 (see the module docstring).

    A run of more than ``case.t_final / case.dt`` steps past ``case.max_steps``, or whose per-step
    arrays would pass the memory cap, is refused before anything is allocated (:func:`toolbox.budget.check_run`).
    """
    if not isinstance(case, ReconfigurationCase):
        raise ToolboxInputError("case", "must be a ReconfigurationCase")
    # per step: each follower's 27 recorded numbers and noise, the minimum distance, t, the leader grid (2 points)
    check_run(case.t_final, case.dt, case.max_steps, what="the reconfiguration run",
              step_bytes=8.0 * (27 * case.n + 2) + 96.0, t_name="simulation.t_final", dt_name="simulation.dt")
    n, dt = case.n, case.dt
    N = int(round(case.t_final / dt))
    g = case.gains
    rho0 = np.array([m.rho0 for m in case.members], dtype=float)
    rhod0 = np.array([m.rho_dot0 for m in case.members], dtype=float)
    rho_des = np.array([m.rho_desired for m in case.members], dtype=float)
    mass = np.array([m.mass for m in case.members], dtype=float)
    t_fail = np.array([m.malfunction_time for m in case.members], dtype=float)
    obs = np.array(case.obstacles, dtype=float).reshape(-1, 3)
    rl, nud, nudd, adist = _leader_grid(case.orbit, dt, N, case.perturbations)
    noise = np.zeros((N + 1, n, 6))
    if case.noise is not None:
        rng = np.random.default_rng(case.seed)
        noise[:, :, 0:3] = uniform_ball(rng, (N + 1) * n, 3, case.noise[0]).reshape(N + 1, n, 3)
        noise[:, :, 3:6] = uniform_ball(rng, (N + 1) * n, 3, case.noise[1]).reshape(N + 1, n, 3)
    sched = [(0.0, case.priority)] + list(case.priority_schedule)
    sw_t = np.array([s[0] for s in sched], dtype=float)
    sw_order = np.array([0 if s[1][0] == "avoidance" else 1 for s in sched], dtype=np.int64)
    R = np.zeros((N + 1, n, 3)); RD = np.zeros_like(R); PD = np.zeros_like(R); PDD = np.zeros_like(R); F = np.zeros_like(R)
    JP = np.zeros((N + 1, n)); OB = np.zeros((N + 1, n), dtype=np.int64)
    LAM = np.zeros((N + 1, n)); SIG = np.zeros_like(LAM); EP = np.zeros_like(LAM); EV = np.zeros_like(LAM)
    DMIN = np.zeros(N + 1)
    reconfiguration_kernel(rho0, rhod0, rho_des, mass, t_fail, obs, rl, nud, nudd, adist, noise,
            g.K_p, g.K_d, g.gamma, g.Lambda_r, g.lambda_o, g.delta, case.k_o, case.d, case.f_max, dt, case.orbit.mu,
            _MODE[case.avoidance], 1 if case.rigid is RigidMode.BARYCENTER else 0, _SAT[case.saturation],
            sw_t, sw_order, True, case.anti_windup, R, RD, PD, PDD, F, JP, OB, LAM, SIG, EP, EV, DMIN)
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(JP))):
        raise SimulationError("reconfiguration run: the state left the finite range (reduce dt)")
    labels = ("leader",) + tuple(f"follower {i + 1}" for i in range(n)) + tuple(f"obstacle {k + 1}" for k in range(len(obs)))
    t = np.arange(N + 1) * dt
    k = int(np.argmin(DMIN))
    X = np.concatenate([np.zeros((1, 3)), R[k], obs], axis=0)
    best, pair = math.inf, (labels[0], labels[1])
    for a in range(len(X)):
        for b in range(a + 1, len(X)):
            dd = float(np.linalg.norm(X[a] - X[b]))
            if dd < best:
                best, pair = dd, (labels[a], labels[b])
    return ReconfigurationResult(case, t, R, RD, PD, PDD, F, JP, OB, LAM, SIG, EP, EV,
                                 float(DMIN[k]), pair, float(t[k]), labels)


def pair_escape_bounds(result: ReconfigurationResult, lead: float = 0.0) -> list:
    r"""For each pair that dips below d in a saturated dynamic-sphere run: the best escape possible.

    Not in the thesis.  The avoidance task acts only once the pair's dynamic sphere (8.25)
    covers the follower: in a noise-free run, from the first sample at which the true state is
    inside it.  From the relative state at that sample (or ``lead`` seconds earlier: a margin
    when noisy measurements switch the task), :func:`toolbox.guidance.nsb_escape.hill_escape`
    bounds the distance that *any* control within the force limit keeps, on the relative
    dynamics the kernel integrates:

    * control set: ``f_max / m`` per axis (``Saturation.AXIS``, a box) or in norm (a ball);
      both vehicles manoeuvre for a follower pair (the leader keeps its orbit, fixed obstacles
      stay put; a malfunctioning member is granted its thrust too, which only loosens the bound);
    * the frame and gravity-gradient terms of (2.62)-(2.66) along the leader's orbit, exact
      (linearised about the leader; the second-order gravity remainder, ~1e-8 m/s^2, is a
      bounded ``a_rem``); J2/drag on a follower against the compensated leader as the known
      forcing the run applies (between followers it cancels); a fixed obstacle's offset as
      forcing.

    ``bound`` is that upper bound, ``attained`` the distance its maximising control keeps on the
    same model (a lower bound on the best escape: the gap is the bound's looseness), and
    ``bound_adversarial`` the double-integrator bound of :func:`toolbox.guidance.nsb.escape_bound`
    with every non-control acceleration as an adversarial ``a_extra`` (valid, looser).
    If ``bound`` is below d, no control within the limit keeps the pair at d from the state the
    run reaches when the sphere first covers the follower; if ``attained`` is at least d, one does.
    Returns one dict per pair: labels, entry time, start state, ``a_max``, ``box``, ``bound``,
    ``t_bound``, ``attained``, ``escape_direction``, ``a_rem``, ``bound_adversarial``, ``a_extra``,
    the run's minimum and ``d``.
    """
    case = result.case
    if case.avoidance is not AvoidanceMode.DYNAMIC or case.saturation is Saturation.NONE:
        return []
    lead = nonnegative(lead, "lead")
    mass = np.array([m.mass for m in case.members], dtype=float)
    N = len(result.t) - 1
    rl, nud, nudd, adist = _leader_grid(case.orbit, case.dt, N, case.perturbations)
    gmax = float(np.max(np.abs(nudd)) + np.max(nud) ** 2 + 3.0 * case.orbit.mu / np.min(rl) ** 3)
    a_pert = float(np.max(np.linalg.norm(adist, axis=1)))
    box = case.saturation is Saturation.AXIS
    n = case.n
    P = result.positions()  # leader, followers 1..n, fixed obstacles
    V = np.zeros_like(P)
    V[:, 1:n + 1] = result.rho_dot
    out = []
    for a in range(P.shape[1]):
        for b in range(a + 1, P.shape[1]):
            rel, vrel = P[:, b] - P[:, a], V[:, b] - V[:, a]
            dist = np.linalg.norm(rel, axis=1)
            if dist.min() >= case.d:
                continue
            sphere = np.maximum(case.d - case.k_o * np.einsum("ij,ij->i", rel, vrel), case.d)
            inside = np.flatnonzero(dist < sphere)
            k = max(0, int(inside[0]) - int(round(lead / case.dt)))
            a_max = sum(case.f_max / mass[i - 1] for i in (a, b) if 1 <= i <= n)
            if a_max == 0.0:  # leader and fixed obstacles: nobody manoeuvres
                continue
            a_ctrl = a_max * (math.sqrt(3.0) if box else 1.0)
            _, t_star = escape_bound(rel[k], vrel[k], a_max, box=box)
            T = min(1.5 * t_star + 1.0, (N - k) * case.dt)
            M = max(1, int(round(T / case.dt)))
            T = M * case.dt
            placeholder = 0.1
            v_max = np.linalg.norm(vrel[k]) + (a_ctrl + placeholder) * T
            r_max = dist[k] + np.linalg.norm(vrel[k]) * T + 0.5 * (a_ctrl + placeholder) * T * T
            both_followers = 1 <= a <= n and 1 <= b <= n
            a_extra = 2.0 * float(np.max(nud)) * v_max + gmax * r_max + (0.0 if both_followers else a_pert)
            if a_extra >= placeholder:
                raise SimulationError(f"pair_escape_bounds: a_extra = {a_extra:.3g} m/s^2 exceeds its placeholder")
            bound_adv, _ = escape_bound(rel[k], vrel[k], a_max, box=box, a_extra=a_extra, horizon=T)
            # the exact frame terms: known forcing per pair, second-order gravity as the remainder
            sl = slice(2 * k, 2 * k + 2 * M + 1)
            forcing = np.zeros((2 * M + 1, 3))
            if not both_followers:
                forcing += adist[sl] * (1.0 if a == 0 else -1.0)
            if b > n:  # follower a against fixed obstacle b: rel = obs - rho_a
                A_lin = np.array([hill_matrix(nud[q], nudd[q], rl[q], case.orbit.mu) for q in range(sl.start, sl.stop)])
                forcing -= A_lin[:, 3:6, 0:3] @ P[0, b]
            rho_far = max(np.linalg.norm(P[k, a]), np.linalg.norm(P[k, b])) + float(
                np.max(np.linalg.norm(V[k], axis=1))) * T + 0.5 * (a_ctrl + placeholder) * T * T
            r_min = float(np.min(rl)) - rho_far
            a_rem = (2.0 if both_followers else 1.0) * 7.5 * case.orbit.mu * rho_far**2 / r_min**4
            esc = hill_escape(rel[k], vrel[k], a_max, nud[sl], nudd[sl], rl[sl], case.orbit.mu, case.dt,
                              box=box, forcing=forcing, a_rem=a_rem)
            out.append({"pair": (result.labels[a], result.labels[b]), "t_entry": float(result.t[inside[0]]),
                        "t_start": float(result.t[k]), "rho_o": rel[k].tolist(), "rho_dot_o": vrel[k].tolist(),
                        "a_max": float(a_max), "box": box, "bound": esc.bound, "t_bound": esc.t_bound,
                        "attained": esc.attained, "escape_direction": esc.direction.tolist(), "a_rem": esc.a_rem,
                        "bound_adversarial": bound_adv, "a_extra": float(a_extra),
                        "min_distance": float(dist.min()), "d": case.d})
    return out


# --------------------------------------------------------------------------
# random cases (property tests, Monte Carlo)
# --------------------------------------------------------------------------
def random_case(seed: int, n: Optional[int] = None, *, avoidance=AvoidanceMode.DYNAMIC, d: float = 10.0,
                box: float = 60.0, **kwargs) -> ReconfigurationCase:
    """A seeded random reconfiguration of 5-10 followers from standstill to standstill.

    Start points and slots are drawn in the cube ``[-box, box]^3`` (F^l) by rejection, all
    pairwise separations (the leader at the origin included) at least ``1.5 d``, so the
    problem satisfies Remark 8.1 with margin and nobody starts inside a sphere.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 11)) if n is None else int(n)

    def draw(count):
        pts = [np.zeros(3)]
        while len(pts) < count + 1:
            p = rng.uniform(-box, box, 3)
            if all(np.linalg.norm(p - q) >= 1.5 * d for q in pts):
                pts.append(p)
        return pts[1:]

    starts, slots = draw(n), draw(n)
    members = tuple(Member(tuple(s), tuple(g)) for s, g in zip(starts, slots))
    return ReconfigurationCase(members=members, avoidance=avoidance, d=d, **kwargs)


# --------------------------------------------------------------------------
# figures (Figures 8.3-8.9)
# --------------------------------------------------------------------------
def plot_trajectories_3d(result: ReconfigurationResult, ax=None, title: str = ""):
    """3D paths in F^l: start (o), slot (x), leader (*) and fixed obstacles (s)."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(6, 5))
        ax = fig.add_subplot(projection="3d")
    for i, m in enumerate(result.case.members):
        line, = ax.plot(result.rho[:, i, 0], result.rho[:, i, 1], result.rho[:, i, 2],
                        label=f"follower {i + 1}" + ("" if m.healthy else " (drifting)"))
        ax.scatter(*m.rho0, color=line.get_color(), marker="o")
        if m.healthy:
            ax.scatter(*m.rho_desired, color=line.get_color(), marker="x")
    ax.scatter(0, 0, 0, color="k", marker="*", s=80, label="leader")
    for o in result.case.obstacles:
        ax.scatter(*o, color="grey", marker="s")
    ax.set_xlabel("x (radial) [m]")
    ax.set_ylabel("y (along-track) [m]")
    ax.set_zlabel("z (normal) [m]")
    ax.set_title(title or f"{result.case.avoidance.value} avoidance, d = {result.case.d} m")
    ax.legend(fontsize=7)
    return ax


def plot_distances(result: ReconfigurationResult, pairs: Sequence[tuple], ax=None, title: str = ""):
    """Distance histories of the given body pairs (indices into ``result.labels``) with the d line."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3))
    for a, b in pairs:
        ax.plot(result.t, result.distance(a, b), label=f"{result.labels[a]} - {result.labels[b]}")
    ax.axhline(result.case.d, color="k", ls="--", lw=0.8, label=f"d = {result.case.d} m")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return ax
