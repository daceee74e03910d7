r"""Sections 6.3.2 and 6.4: relative translational control on the leader-orbit model (2.62).

Plant (2.62)-(2.66), leader orbit frame F^l, forces in N:

.. math:: m_f\ddot p + C_t(\omega)\dot p + D_t(\dot\omega,\omega,r_f)p + n_t(r_l,r_f) = F_a + F_d

with ``C_t = 2 m_f S(omega)``, ``D_t = m_f [S(omega)^2 + S(omega_dot) + mu/r_f^3 I]``,
``n_t = mu m_f (1/r_f^3 - 1/r_l^3) r_l^l`` (the same equations as
:func:`toolbox.orbit.relative.euclidean_matrices`, re-written here allocation-free for the compiled
batch; a test checks the two agree).  The leader is perfectly controlled (Section 6.3.2:
``f_la = -f_ld``), so it flies a Kepler orbit, ``r_l^l = [r_l, 0, 0]`` and
``omega^l_{i,l} = [0, 0, nu_dot]``; the composite disturbance is then ``F_d = R^l_i f_fd``.

Laws (gains: :class:`toolbox.formation.translational_gains.TranslationalGains`;
``p~ = p - p_d``, ``p_d`` constant, ``p_r_dot = -gamma p~``, ``s = p~_dot + gamma p~``):

* ``sliding`` (6.19)-(6.21), Theorem 6.4, K_p and K_d constant symmetric positive definite:
  ``F_a = m_f p_r_ddot + C_t p_r_dot + D_t p + n_t - K_p p~ - K_d s``.
* ``i2-exp`` (6.23)-(6.28), Theorem 6.5, per-axis exponential gains
  ``K_p = k_p diag{exp(k_1 p~_i^2)}``, ``K_d = k_d diag{exp(k_2 s_i^2)}`` and I^2 action
  ``- k_i zeta - k_xi xi`` with ``zeta_dot = p~`` (6.24) (integral of the position error) and
  ``xi_dot = p~_dot`` (6.25) (integral of the velocity error), ``gamma = k_i/k_xi``.
  Reading of the OCR: the proof's change of coordinates (B.283) ``z = xi + (k_i/k_xi) zeta``
  gives ``z_dot = s``, so ``k_i zeta + k_xi xi = k_xi z`` and (B.284)
  ``m_f s_dot = -(C_t + K_d) s - K_p p~ - k_xi z + b(t)`` once the constant mean a of (6.22) is
  absorbed in z; Remark 6.6 (``-(K_d k_i/k_xi + K_p) p~``) confirms gamma = k_i/k_xi.  With
  ``k_i = k_xi = 0`` (no integral action) gamma is the separately given ``gamma``.
* ``pd+``: (6.19) with ``gamma = 0`` (``s = p~_dot``), the PD+ of Section 7.3.1.
* ``scalar-exp`` (6.31): ``- k_p exp(k_1 |p~|^2) p~ - k_d exp(k_2 |s|^2) s``.

Lyapunov functions (checked by the tests):

* (B.277) ``V = 1/2 s^T m_f s + 1/2 p~^T K_p p~``, ``V_dot = -x^T P x + s^T F_d`` (B.280) with
  ``x = [p~, s]`` and ``P = diag{gamma K_p, K_d}`` (the OCR's ``diag{K_d, gamma K_p}`` on
  ``[s, p~]``); so ``V_dot <= -p_m |x|^2 + alpha |x|`` (B.281) and the ultimate bound (B.282)
  ``|x| <= sqrt(max{m_f, k_pM}/min{m_f, k_pm}) delta``, ``delta = alpha/p_m``
  (:func:`theorem_6_4_bound`).
* (B.285) ``V = 1/2 [k_p/k_1 sum(exp(k_1 p~_i^2) - 1) + s^T m_f s + k_xi z^T z]``,
  ``V_dot <= -gamma k_p |p~|^2 - k_d |s|^2 + s^T b`` (B.292), ``delta = alpha_b / min{gamma k_p, k_d}``.

Functionals (2.125): ``J_pos = int p~^T p~``, ``J_vel = int p~_dot^T p~_dot``, ``J_pow = int F_a^T F_a``.

Measurement noise (Section 6.5.2): ``r_l + 0.01 B^3``, ``p + 0.01 B^3``, ``v_l + 5e-3 B^3``,
``p_dot + 5e-3 B^3`` (m, m/s); the law computes omega and omega_dot from the measured leader
state, ``omega = S(r) v / r^T r`` (2.67) and ``omega_dot = -2 (r^T v) S(r) v/(r^T r)^2`` (2.68)
for a Kepler leader.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..budget import DEFAULT_MAX_STEPS, check_run
from ..validate import nonnegative, positive, vector
from ..errors import SimulationError, ToolboxInputError
from ..sim.guard import solve_finite
from ..orbit.kepler import OrbitalElements, elements_from_altitudes, elements_to_state
from ..orbit.perturbations import PerturbationModel, Spacecraft
from ..orbit.relative import inertial_from_relative
from ..sim.noise import uniform_ball
from .translational_gains import TransLaw, TranslationalGains, spd_matrix
from .translational_kernels import (
    kepler_leader,
    translational_batch_rk4,
    translational_rhs,
    translational_rhs_force,
    translational_rk4,
)

__all__ = [
    "TransLaw",
    "TranslationalGains",
    "TranslationalCase",
    "TranslationalTrajectory",
    "simulate_translational",
    "theorem_6_4_bound",
    "theorem_6_5_bound",
    "batch_translational",
    "spd_matrix",
    "default_orbit",
]

NXT = 15  # rho(3) rho_dot(3) zeta(3) xi(3) J_pos J_vel J_pow


def default_orbit() -> OrbitalElements:
    """Section 2.8.1: 600 x 750 km, i = 71 deg (other angles 0)."""
    return elements_from_altitudes(600e3, 750e3, 71.0)


def theorem_6_4_bound(m_f: float, K_p, K_d, gamma: float, alpha: float) -> dict:
    r"""Ultimate bound of Theorem 6.4 from (B.281)-(B.282).

    ``p_m = lambda_min(diag{gamma K_p, K_d})``, ``delta = alpha/p_m`` (V_dot < 0 outside the ball
    |x| > delta, x = [p~, s]) and the ultimate radius
    ``sqrt(max{m_f, k_pM}/min{m_f, k_pm}) delta`` (sandwich bounds of (B.277)).
    ``alpha``: bound on |F_d| [N] (with a perfectly controlled leader, sup |R^l_i f_fd|).
    Computed locally: toolbox.conditions.chapter6.theorem_6_4 takes scalar gains only.
    """
    Kp = spd_matrix(K_p, "K_p")
    Kd = spd_matrix(K_d, "K_d")
    m = positive(m_f, "m_f")
    g = positive(gamma, "gamma")
    a = nonnegative(alpha, "alpha")
    lp = np.linalg.eigvalsh(Kp)
    p_m = float(min(g * lp[0], np.linalg.eigvalsh(Kd)[0]))
    delta = a / p_m
    ratio = max(m, lp[-1]) / min(m, lp[0])
    return {"p_m": p_m, "delta": delta, "radius": math.sqrt(ratio) * delta, "sandwich_ratio": ratio,
            "equation": "(B.281)-(B.282)"}


def theorem_6_5_bound(gains: TranslationalGains, alpha_b: float) -> dict:
    """delta of Theorem 6.5 (B.292): alpha_b / min{gamma k_p, k_d}, with k_p, k_d the smallest eigenvalues of the bases."""
    kp = float(np.linalg.eigvalsh(gains.K_p)[0])
    kd = float(np.linalg.eigvalsh(gains.K_d)[0])
    q_m = min(gains.gamma_eff * kp, kd)
    return {"q_m": q_m, "delta": nonnegative(alpha_b, "alpha_b") / q_m, "equation": "(B.292)"}


# ---------------------------------------------------------------------------
# user-facing
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class TranslationalCase:
    """A relative-translation problem on (2.62).

    ``orbit``: the (perfectly controlled, hence Keplerian) leader's elements at t = 0;
    ``rho0``/``rho_dot0``: initial relative state in F^l [m, m/s]; ``rho_d``: constant desired
    relative position [m]; ``m_f``, ``m_l``: masses [kg] (> 0, Assumption 6.2);
    ``disturbance``: composite F_d in F^l [N], ``constant + amplitude sin(frequency t + phase)``
    (Assumption 6.4: constant mean a plus bounded b(t)); ``perturbations``: orbital perturbations
    of the follower (Section 2.8.1), rotated into F^l (adaptive solver only);
    ``noise``: the Section 6.5.2 measurement noise on/off (fixed-step solver only); ``seed``.
    """

    orbit: OrbitalElements = field(default_factory=default_orbit)
    rho0: np.ndarray = field(default_factory=lambda: np.array([0.0, -100.0, 0.0]))
    rho_dot0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rho_d: np.ndarray = field(default_factory=lambda: np.array([0.0, -1000.0, 500.0]))
    m_f: float = 100.0
    m_l: float = 100.0
    disturbance: np.ndarray = field(default_factory=lambda: np.zeros(12))
    perturbations: PerturbationModel = field(default_factory=PerturbationModel)
    noise: bool = False
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.orbit, OrbitalElements):
            raise ToolboxInputError("orbit", "must be an OrbitalElements")
        for f in ("rho0", "rho_dot0", "rho_d"):
            object.__setattr__(self, f, vector(getattr(self, f), f"follower.{f}", 3))
        object.__setattr__(self, "m_f", positive(self.m_f, "follower.mass"))
        object.__setattr__(self, "m_l", positive(self.m_l, "leader.mass"))
        object.__setattr__(self, "disturbance", vector(self.disturbance, "disturbance", 12))
        if not isinstance(self.perturbations, PerturbationModel):
            raise ToolboxInputError("perturbations", "must be a PerturbationModel")
        # Remark 6.4: (2.62) is singular at r_f = 0; a follower inside the Earth is not physical.
        r0 = self.orbit.a * (1 - self.orbit.e**2) / (1 + self.orbit.e * math.cos(self.orbit.nu))
        for f in ("rho0", "rho_d"):
            rf = float(np.linalg.norm(np.array([r0, 0.0, 0.0]) + getattr(self, f)))
            if not rf > self.orbit.body_radius:
                raise ToolboxInputError(f"follower.{f}", f"puts the follower at |r_f| = {rf:.6g} m, inside the Earth "
                                        f"(R_e = {self.orbit.body_radius:.6g} m); (2.62) is singular at the centre (Remark 6.4)")

    @property
    def M0(self) -> float:
        return self.orbit.mean_anomaly


@dataclass(frozen=True)
class TranslationalTrajectory:
    """Samples: ``t``, ``x`` (N, 15) = [rho, rho_dot, zeta, xi, J_pos, J_vel, J_pow]; ``force`` (N, 3)."""

    case: TranslationalCase
    gains: TranslationalGains
    t: np.ndarray
    x: np.ndarray
    force: np.ndarray

    @property
    def rho(self):
        return self.x[:, 0:3]

    @property
    def rho_dot(self):
        return self.x[:, 3:6]

    @property
    def p_err(self):
        return self.x[:, 0:3] - self.case.rho_d

    @property
    def s(self):
        return self.x[:, 3:6] + self.gains.gamma_eff * self.p_err

    def functionals(self) -> dict:
        return {"J_pos": float(self.x[-1, 12]), "J_vel": float(self.x[-1, 13]), "J_pow": float(self.x[-1, 14])}

    def lyapunov(self) -> np.ndarray:
        """(B.277) for 'sliding' and 'pd+' (s = p~_dot); (B.285) with z = xi + gamma zeta - a/k_xi for 'i2-exp' (a: constant mean)."""
        g = self.gains
        pt, s = self.p_err, self.s
        m = self.case.m_f
        if g.law in (TransLaw.SLIDING, TransLaw.PD_PLUS):
            return 0.5 * m * np.einsum("ni,ni->n", s, s) + 0.5 * np.einsum("ni,ij,nj->n", pt, g.K_p, pt)
        kp = float(g.K_p[0, 0])
        if g.law is TransLaw.I2_EXP:
            pot = (kp / g.k1) * np.sum(np.expm1(g.k1 * pt**2), axis=1) if g.k1 > 0 else kp * np.sum(pt**2, axis=1)
        else:
            pot = (kp / g.k1) * np.expm1(g.k1 * np.sum(pt**2, axis=1)) if g.k1 > 0 else kp * np.sum(pt**2, axis=1)
        V = 0.5 * (pot + m * np.einsum("ni,ni->n", s, s))
        if g.k_xi > 0:
            z = self.x[:, 9:12] + g.gamma_eff * self.x[:, 6:9] - self.case.disturbance[0:3] / g.k_xi
            V = V + 0.5 * g.k_xi * np.einsum("ni,ni->n", z, z)
        return V

    def metrics(self, settle_m: float = 0.1) -> dict:
        """peak_force, peak_force_axis [N] and settling_time of |p~| to ``settle_m`` [m] (:mod:`toolbox.sim.metrics`)."""
        from ..sim.metrics import translational_metrics

        return translational_metrics(self.t, self.p_err, self.force, settle_m)

    def summary(self) -> dict:
        pe = self.p_err[-1]
        return {"equation": self.gains.equation, "t_final": float(self.t[-1]), **self.functionals(),
                "final_position_error": float(np.linalg.norm(pe)),
                "final_velocity_error": float(np.linalg.norm(self.rho_dot[-1])),
                "final_state_norm": float(np.linalg.norm(np.r_[pe, self.s[-1]]))}


def _forces_along(case, gains, t, X, P, a, e, M0):
    out = np.empty((len(t), 3))
    z3, z12 = np.zeros(3), np.zeros(12)
    for k in range(len(t)):
        out[k] = translational_rhs_force(float(t[k]), X[k], P, case.m_f, case.orbit.mu, a, e, M0, case.rho_d,
                              case.disturbance, z3, z12)[1]
    return out


def _unsaturated(gains) -> None:
    if not isinstance(gains, TranslationalGains):
        raise ToolboxInputError("gains", "must be a TranslationalGains")
    if gains.saturated:
        raise ToolboxInputError("controller.force_limit", "the Chapter 6 simulation of (2.62) applies the law "
                                                          "unsaturated; force_limit belongs to the pointing runs")


def simulate_translational(case: TranslationalCase, gains: TranslationalGains, t_final: float, *,
                           solver: str = "auto", dt: float = 0.1, rtol: float = 1e-10, atol: float = 1e-10,
                           n_samples: int = 2001, record_every: int = 10,
                           max_steps: int = DEFAULT_MAX_STEPS) -> TranslationalTrajectory:
    """Simulate (2.62) in closed loop with one of the Chapter 6 laws.

    ``solver``: ``"auto"`` (RK4 with noise, else DOP853), ``"DOP853"``/``"RK45"`` (adaptive; orbital
    perturbations allowed) or ``"RK4"`` (compiled fixed step ``dt``, noise held over each step).
    ``max_steps``: a run of more than ``t_final / dt`` steps (the adaptive solvers estimated at ``dt``,
    as in a scenario file), or one whose record and noise would pass the memory cap, is refused before
    anything is allocated (:func:`toolbox.budget.check_run`).
    Raises SimulationError if the integrator fails or the follower reaches the Earth.
    """
    if not isinstance(case, TranslationalCase):
        raise ToolboxInputError("case", "must be a TranslationalCase")
    _unsaturated(gains)
    T = positive(t_final, "t_final")
    P = gains.packed()
    el = case.orbit
    a, e, M0, mu = el.a, el.e, case.M0, el.mu
    x0 = np.zeros(NXT)
    x0[0:3], x0[3:6] = case.rho0, case.rho_dot0
    if solver == "auto":
        solver = "RK4" if case.noise else "DOP853"
    if case.noise and solver != "RK4":
        raise ToolboxInputError("simulation.solver", "measurement noise needs the fixed-step RK4 solver")
    dt = positive(dt, "simulation.dt")
    if solver == "RK4":
        if not case.perturbations.is_empty:
            raise ToolboxInputError("perturbations", "orbital perturbations need an adaptive solver (DOP853/RK45)")
        # a recorded sample (t, x) per record_every steps, 12 noise numbers per step
        check_run(T, dt, max_steps, what="translational formation run",
                  step_bytes=8.0 * (NXT + 1) / max(1, int(record_every)) + (96.0 if case.noise else 0.0),
                  memory_hint="reduce t_final, raise dt or raise record_every")
        n = int(round(T / dt))
        if case.noise:
            rng = np.random.default_rng(case.seed)
            noise = np.hstack((uniform_ball(rng, n, 3, 0.01), uniform_ball(rng, n, 3, 0.01),
                               uniform_ball(rng, n, 3, 5e-3), uniform_ball(rng, n, 3, 5e-3)))
        else:
            noise = np.zeros((0, 12))
        t, X = translational_rk4(x0, dt, n, max(1, int(record_every)), P, case.m_f, mu, a, e, M0, case.rho_d,
                        case.disturbance, np.ascontiguousarray(noise))
        if not np.all(np.isfinite(X)):
            raise SimulationError("translational formation run: non-finite state; reduce [simulation] dt or the gains")
        return TranslationalTrajectory(case, gains, t, X, _forces_along(case, gains, t, X, P, a, e, M0))
    if solver not in ("DOP853", "RK45"):
        raise ToolboxInputError("simulation.solver", f"unknown solver {solver!r}; expected auto, DOP853, RK45, RK4")
    check_run(T, dt, max_steps, what="translational formation run", adaptive=True)
    z3, z12 = np.zeros(3), np.zeros(12)
    pert = case.perturbations
    sc = Spacecraft(mass=case.m_f)

    def f_ext(t, x):
        if pert.is_empty:
            return z3
        r, r_dot, nu_dot, nu_ddot, nu = kepler_leader(t, a, e, M0, mu)
        r_l, v_l = elements_to_state(el.with_true_anomaly(nu))
        r_f, v_f = inertial_from_relative(r_l, v_l, x[0:3], x[3:6])
        from ..orbit.frames import R_eci_orbit_from_state

        return R_eci_orbit_from_state(r_l, v_l).T @ (case.m_f * pert.acceleration(t, r_f, v_f, sc))

    def rhs(t, x):
        return translational_rhs(t, x, P, case.m_f, mu, a, e, M0, case.rho_d, case.disturbance, f_ext(t, x), z12)

    def crash(t, x):
        r, *_ = kepler_leader(t, a, e, M0, mu)
        return math.sqrt((r + x[0]) ** 2 + x[1] ** 2 + x[2] ** 2) - el.body_radius

    crash.terminal = True
    sol = solve_finite("translational formation run", rhs, (0.0, T), x0, method=solver, rtol=rtol, atol=atol, t_eval=np.linspace(0.0, T, int(n_samples)),
                    events=crash)
    if not sol.success:
        raise SimulationError(f"translational formation run: the integrator failed: {sol.message}")
    if sol.status == 1:
        raise SimulationError(f"translational formation run: the follower reached the Earth at t = {sol.t_events[0][0]:.6g} s")
    X = sol.y.T.copy()
    return TranslationalTrajectory(case, gains, sol.t, X, _forces_along(case, gains, sol.t, X, P, a, e, M0))


def batch_translational(gains: TranslationalGains, rho0s, rho_dot0s, *, t_final: float = 1000.0, dt: float = 0.5,
                        orbit: Optional[OrbitalElements] = None, rho_d=(10.0, 20.0, -30.0), m_f: float = 100.0,
                        rtol: float = 1e-8, atol: float = 1e-8, max_steps: int = DEFAULT_MAX_STEPS) -> dict:
    """Compiled, parallel RK4 over many initial relative states (no disturbance, no noise), e.g. Table 6.4.

    Each run uses RK4 with step doubling (maximum step ``dt``, local tolerances ``rtol``/``atol``
    on the Richardson estimate), so that the stiff tail of the exponential gains (large initial
    |s|) is refined rather than diverging.  Returns arrays J_pos, J_vel, J_pow (one per run), the
    final position-error norms, the accepted steps per run and ``refined_runs`` (runs that needed
    steps below ``dt``).  ``max_steps``: each run's ``t_final / dt`` steps past it are refused before
    any run starts (the limit is per run, as ``[translational] max_steps``; :func:`toolbox.budget.check_run`).
    """
    _unsaturated(gains)
    el = orbit if orbit is not None else default_orbit()
    X0 = np.zeros((len(rho0s), NXT))
    X0[:, 0:3] = np.asarray(rho0s, dtype=float)
    X0[:, 3:6] = np.asarray(rho_dot0s, dtype=float)
    T, h = positive(t_final, "t_final"), positive(dt, "dt")
    check_run(T, h, max_steps, what="each run", fixed_bytes=8.0 * len(X0) * (2 * NXT + 1))
    n = int(round(T / h))
    pd = vector(rho_d, "rho_d", 3)
    out, steps = translational_batch_rk4(X0, dt, n, gains.packed(), positive(m_f, "m_f"), el.mu, el.a, el.e, el.mean_anomaly, pd,
                            np.zeros(12), positive(rtol, "rtol"), positive(atol, "atol"))
    if not np.all(np.isfinite(out)):
        raise SimulationError("translational campaign: non-finite state in some run; reduce [translational] dt or the gains")
    return {"J_pos": out[:, 12], "J_vel": out[:, 13], "J_pow": out[:, 14],
            "final_error": np.linalg.norm(out[:, 0:3] - pd, axis=1), "steps": steps,
            "refined_runs": int(np.sum(steps > n))}
