r"""Closed-loop tracking of the Chapter 7 pointing references, and the ``kind = "pointing"`` scenario.

Plant (no perturbations, as in Section 7.3): a Keplerian, perfectly controlled
leader (Section 2.8.1); the follower's relative translation by the leader-orbit
model (2.62); both attitudes by (2.82)-(2.83).  The references are generated on
line from the (measured) states: Section 7.1 (``nadir``, :mod:`.nadir`) or Section 7.2
(``target``, :mod:`.target`); the desired attitudes are propagated with their
minimum-norm rates (see the module docstring of :mod:`.target` for why).

Controllers
-----------
* Attitude, ``[controller] attitude_law`` (:class:`AttitudeLaw`; the older key ``law``
  still selects the first two):

  - ``"pd+"`` / ``"sliding"``: the toolbox Chapter 3 laws (:class:`toolbox.control.law.Controller`,
    compiled kernel ``_law_torque``) tracking the inertial desired frame with its rate and
    acceleration as feed-forward, equilibrium fixed at t0 by ``equilibrium`` (no hysteresis).
    ``"pd+"`` is the rotational half of the 3+3DOF PD+ of Section 7.3.1.
  - ``"hybrid-formation"`` (:class:`HybridFormationLaw`, Section 6.3.1, Theorem 6.3): the leader
    by the hybrid sliding law (4.15)-(4.17) on its Chapter 7 reference, the follower by the
    relative hybrid law (6.13) with relative error quaternion (6.8), hybrid errors (6.9)-(6.12)
    and hysteresis switching (6.14)-(6.15), on the relative reference (7.31), (7.36)-(7.37)
    (relative to the *actual* leader body).  The torques and jump distances are those of
    :mod:`toolbox.formation.rotational` (``_torques``, ``_dist``), reached through the adapter
    documented in :mod:`._pointing_kernel`.  Gains ``kq, kw, gamma`` (shared by leader and
    follower, as in Section 7.3.2: k_lq = k_fq = 5, k_lw = k_fw = 10, gamma = 1) and hysteresis
    ``sigma`` in (0, 1); ``equilibrium`` gives h(t0); ``leader_torque_feedforward`` (default
    false: (6.13) as printed) adds the communicated leader torque J_f R^fb_lb J_l^-1 tau_l.
    Without it the interconnection of (2.89) stays: the follower is practically stable with a
    steady |eps~_f| = 2 |J_f R J_l^-1 tau_l| / (k_q + k_w gamma) (measured within 4 %), i.e.
    ~1.7e-5 and a ~130 m footprint offset in the 7.3.2 pass, where the leader's tracking torque
    is ~1e-4 N m; with it the footprints agree to 1e-8 m.  Runs use the HyEQ engine
    :func:`toolbox.sim.hybrid.simulate_hybrid` (adaptive) or the compiled hybrid RK4 (noise);
    the trajectory carries ``hybrid`` (the (t, j, x) solution) and ``check()``.

  ``torque_limit`` saturates each applied torque per axis.
* Translation, (6.19)-(6.21) with constant p_d:

  .. math:: F = m\ddot p_r + C_t\dot p_r + D_t p + n_t - K_p\tilde p - K_d s,\quad
            \dot p_r = -\gamma\tilde p,\ s = \dot{\tilde p} + \gamma\tilde p,

  ``gamma = 0`` is the translational half of the 3+3DOF PD+ of Section 7.3.1
  (``F = D_t p + n_t - K_p p~ - K_d p~_dot``).  Per-axis saturation
  ``|F_i| <= force_limit`` in F^l.

TOML (``kind = "pointing"``)
----------------------------
::

    [reference]
    type = "target"           # or "nadir" (Section 7.1)
    lon = 0.0                 # deg, [-180, 360); target only
    lat = 0.0                 # deg, [-90, 90]; target only
    earth = "sphere"          # or "wgs84" (r_e(lambda, phi)); nadir needs "sphere"
    alpha = 0.0               # ECEF->ECI angle of (2.21) at t = 0 [deg]
    [orbit]                   # required: leader orbit
    perigee_altitude = 600e3  # m
    apogee_altitude = 600e3   # m
    inclination = 79.0        # deg; raan, arg_perigee, true_anomaly (deg) default 0
    [spacecraft]              # optional, Section 2.8.1 defaults
    inertia = [4.35, 4.33, 3.664]
    mass = 100.0
    [leader]                  # optional: omitted q starts the leader on its reference
    q = [...]                 # q_IB (scalar first, unit to 1e-6)
    w = [...]                 # omega_IB_B [rad/s], default 0 with q, reference rate without
    [follower]
    p = [200.0, 100.0, -300.0]      # m, F^l
    p_dot = [0.0, 0.0, 0.0]         # m/s, F^l derivative
    p_d = [-200.0, 1000.0, -300.0]  # desired relative position (constant)
    q = [1.0, 0.0, 0.0, 0.0]        # optional; default: on its reference
    q_frame = "orbit"               # "inertial" (q_IB) or "orbit" (relative to F^l)
    w = [0.0, 0.0, 0.0]             # rad/s
    w_frame = "orbit"               # "inertial" (omega_IB_B) or "orbit" (omega_LB_B)
    [controller]
    attitude_law = "pd+"      # "pd+" (kp, kd), "sliding" (kq, kw, gamma) or "hybrid-formation"
                              #   (kq, kw, gamma, sigma, leader_torque_feedforward); alias: law
    kp = 1.0
    kd = 2.0
    equilibrium = "shortest"  # "+", "-", "shortest"
    torque_limit = 0.05       # N m per axis
    kp_translation = 0.003    # N/m
    kd_translation = 2.0      # N s/m
    gamma_translation = 0.0   # 1/s, (6.20)
    force_limit = 0.2         # N per axis
    [noise]                   # optional; uniform in balls sigma B^3 (Section 7.3.2)
    sigma_r = 0.01            # leader position [m]
    sigma_v = 5e-5            # leader velocity [m/s]
    sigma_p = 0.01            # relative position [m]
    sigma_p_dot = 5e-2        # relative velocity [m/s]
    sigma_q = 0.001           # added to eps, then normalised
    sigma_w = 2e-3            # rad/s
    seed = 0
    [simulation]
    t_final = 5896.0
    solver = "auto"           # DOP853 (adaptive) without noise, RK4 with noise
    dt = 0.01                 # RK4 step (noise held over each step)
    rtol = 1e-11
    sample = 10.0             # output interval [s]
    max_step = 0.5            # hybrid-formation, adaptive: solver step cap [s] (event location)

Summary (``toolbox simulate --json``): ``footprint_error_km`` (distance between the
leader's and follower's footprints at t_final, None if either boresight misses the
Earth), ``footprint_error_max_km`` over the last 10 % of the run, footprints
(``footprint_leader_deg``/``footprint_follower_deg`` = [lat, lon], geocentric),
``follower_first_hit_s``, ``target_elevation_final_deg`` (target mode: when negative the
target is below the horizon and the footprints are where the line of sight meets the
Earth first, so their distance is not a tracking error), functionals (2.124)-(2.125),
final errors, peak force and torque, and the largest boresight component of the desired
rates (``boresight_rate_max_rad_s``, relative to F^l in nadir mode), ``attitude_law``; for
``hybrid-formation`` also ``jumps_leader``/``jumps_follower``, their jump times, final
``h_leader``/``h_follower``, ``h0``, ``sigma`` and the hybrid ``termination``.

Nadir mode on the ellipsoidal Earth: not provided (``earth = "wgs84"`` is rejected for
``type = "nadir"``).  (7.1) defines the follower's pointing vector with the sphere radius r_e
as a constant, l = -(|r_l| - r_e) e_r - p; on an ellipsoid r_e becomes r_e(phi(t)) of the
leader's geocentric latitude, whose first and second time derivatives enter (7.6)-(7.8).  That
is a small extension (r_e = ab/sqrt(b^2 cos^2 phi + a^2 sin^2 phi), chain rule through
sin phi = z/|r|), but the thesis does not state it, and the leader's nadir boresight -e_r would
then not be the ellipsoid normal, so "nadir" needs a definition (geocentric or geodetic) first.
The target mode already uses r_e(lambda, phi) (7.10) on WGS-84.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..budget import DEFAULT_MAX_STEPS, check_run, max_steps as _max_steps
from ..validate import finite_float, positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..attitude.quaternion import from_rotation_matrix
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from ..control.equilibrium import select_sign
from ..formation.rotational import HybridSyncGains
from ..sim.hybrid import HybridSystem, Termination, fixed_step_solution, simulate_hybrid
from ..errors import SimulationError, ToolboxInputError
from ..sim.guard import solve_finite
from ..orbit.constants import OMEGA_EARTH
from ..orbit.kepler import elements_from_altitudes, elements_to_state
from . import _pointing_kernel as K
from .footprint import Earth
from .nadir import R_L_NADIR, nadir_desired_frame, nadir_pointing_vector
from .target import Target, follower_pointing_vector, leader_orbit_frame, leader_pointing_vector, pointing_frame
from .pointing_case import (
    AttitudeLaw,
    HybridFormationLaw,
    PointingCase,
    TRANSLATION_FIELDS,
    PointingNoise,
    ReferenceType,
    TranslationalGains,
    _default_attitude_controller,
    translation_from_dict,
)
from .pointing_trajectory import PointingTrajectory

__all__ = [
    "ReferenceType",
    "AttitudeLaw",
    "HybridFormationLaw",
    "PointingHybridSystem",
    "TranslationalGains",
    "PointingNoise",
    "PointingCase",
    "PointingTrajectory",
    "simulate_pointing",
    "case_from_dict",
    "simulate_scenario",
]


# ---------------------------------------------------------------------------
# initial conditions and packing
# ---------------------------------------------------------------------------
def _initial_references(case: PointingCase, r, v):
    """Initial desired attitudes q_IDl, q_IDf (constructed frames (7.1)/(7.12)/(7.30)) and their rates in ECI."""
    mu = case.orbit.mu
    a = -mu * r / (r @ r) ** 1.5
    R_IL, w_L, wd_L = leader_orbit_frame(r, v, a)
    p, pd = case.p0, case.p_dot0
    if case.reference is ReferenceType.TARGET:
        pv = leader_pointing_vector(case.target, 0.0, r, v, a)
        Rl = pointing_frame(pv.l, -np.cross(r, v))
        rf = r + R_IL @ p
        vf = v + R_IL @ (pd + np.cross(w_L, p))
        # p_ddot at t0 only feeds omega_dot, not the frame: use zero here
        pvf = follower_pointing_vector(case.target, 0.0, r, v, a, R_IL, w_L, wd_L, p, pd, np.zeros(3))
        Rf = pointing_frame(pvf.l, -np.cross(rf, vf))
        if Rl is None or Rf is None:
            raise ToolboxInputError("reference", "the pointing vector is parallel to the orbit normal at t0")
        return Rl, Rf, pv.rates()[0], pvf.rates()[0]
    Rl = R_IL @ R_L_NADIR
    l, ld, _ = nadir_pointing_vector(r, v, a, p, pd, np.zeros(3), case.earth_radius)
    R_LD, _ = nadir_desired_frame(l, p)
    from .target import min_norm_rate

    w_ld = min_norm_rate(l, ld, np.zeros(3))[0]
    return Rl, R_IL @ R_LD, R_IL @ w_L, R_IL @ (w_L + w_ld)


def initial_state(case: PointingCase) -> np.ndarray:
    r, v = elements_to_state(case.orbit)
    mu = case.orbit.mu
    R_IL = leader_orbit_frame(r, v, -mu * r / (r @ r) ** 1.5)[0]
    w_IL_I = np.cross(r, v) / (r @ r)
    Rl, Rf, wl_I, wf_I = _initial_references(case, r, v)
    x = np.zeros(K.NX)
    x[0:3], x[3:6], x[6:9], x[9:12] = r, v, case.p0, case.p_dot0
    q_dl, q_df = from_rotation_matrix(Rl), from_rotation_matrix(Rf)
    x[26:30], x[30:34] = q_dl, q_df
    # leader
    if case.leader_q is None:
        x[12:16] = q_dl
        x[16:19] = Rl.T @ wl_I if case.leader_w is None else case.leader_w
    else:
        x[12:16] = case.leader_q
        x[16:19] = np.zeros(3) if case.leader_w is None else case.leader_w
    # follower
    if case.follower_q is None:
        x[19:23] = q_df
        w = Rf.T @ wf_I if case.follower_w is None else case.follower_w
    else:
        q = case.follower_q
        if case.follower_q_frame == "orbit":
            q = _qmul(from_rotation_matrix(R_IL), q)  # q_IB = q_IL (x) q_LB
        x[19:23] = q
        w = np.zeros(3) if case.follower_w is None else case.follower_w
    if case.follower_w_frame == "orbit":
        w = w + _rotation_matrix(x[19:23]).T @ w_IL_I  # omega_IB_B = omega_LB_B + R^b_i omega_il
    x[23:26] = w
    x[K.IX_HL], x[K.IX_HF] = _signs(case, x)
    return x


def _pack(case: PointingCase):
    g = case.translation
    fp = np.zeros(19)
    fp[0] = case.orbit.mu
    fp[1] = case.body.mass
    fp[2] = case.earth_radius
    if case.target is not None:
        fp[3], fp[4], fp[5:8] = case.target.omega_e, case.target.alpha, case.target.r_E
    else:
        fp[3] = OMEGA_EARTH
    fp[8], fp[9], fp[10], fp[11] = g.isotropic("K_p"), g.isotropic("K_d"), g.gamma, g.force_limit
    fp[12:15] = case.p_d
    a = case.attitude
    if isinstance(a, HybridFormationLaw):
        fp[15], fp[16] = a.leader.sigma, a.follower.sigma
        fp[17] = a.torque_limit
        fp[18] = 1.0 if a.leader_torque_feedforward else 0.0
        from ..core.laws import LAW_SLIDING

        ip = np.array([1 if case.reference is ReferenceType.TARGET else 0, LAW_SLIDING, LAW_SLIDING, 1], dtype=np.int64)
        c = np.array([5, 5, 5], dtype=np.int64)
        return fp, ip, (a.leader.packed(), c), (a.follower.packed(), c)
    law, p, c = a.packed()
    ip = np.array([1 if case.reference is ReferenceType.TARGET else 0, law, law, 0], dtype=np.int64)
    return fp, ip, (p, c), (p, c)


def _signs(case: PointingCase, x0) -> tuple[int, int]:
    """Initial s (Chapter 3 laws) or h (hybrid) of leader and follower from eta~(t0) (3.2)."""
    out = []
    for sl_q, sl_d in ((slice(12, 16), slice(26, 30)), (slice(19, 23), slice(30, 34))):
        q_err = _qmul(_qconj(x0[sl_d]), x0[sl_q])
        out.append(select_sign(case.attitude.equilibrium, q_err, np.zeros(3), {}))
    return out[0], out[1]


def _thin(t, j, sample):
    """Indices kept for output: first, last, both samples of every jump, first sample of each ``sample`` bin."""
    n = len(t)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    dj = np.diff(j) != 0
    keep[1:] |= dj
    keep[:-1] |= dj
    b = np.floor(t / sample + 1e-9)
    keep[1:] |= b[1:] > b[:-1]
    return np.nonzero(keep)[0]


class PointingHybridSystem(HybridSystem):
    """The pointing closed loop with the hybrid formation attitude law, as a HyEQ hybrid system.

    Flow map: :func:`._pointing_kernel.pointing_rhs` (h constant, (6.15a)); distances:
    :func:`._pointing_kernel.pointing_jump_distance` = (d_l, d_f) of (4.17)/(6.14), evaluated by
    :func:`toolbox.formation.rotational.formation_jump_distance` (C = {d >= 0}, D = {d <= 0}); jump map (4.16)/(6.15b):
    h_i -> -h_i for each d_i <= event_tol.  With ``noise`` (n, 26) and ``dt``, distances at t use
    the noise sample round(t/dt), as the fixed-step run does (held over the step).
    """

    def __init__(self, case: PointingCase, max_step: float = 0.5, event_tol: float = 1e-10,
                 noise: Optional[np.ndarray] = None, dt: Optional[float] = None):
        if not isinstance(case, PointingCase) or not case.hybrid:
            raise ToolboxInputError("case", "needs a PointingCase with attitude_law = 'hybrid-formation'")
        self.case = case
        self.fp, self.ip, (self.pl, self.cl), (self.pf, self.cf) = _pack(case)
        self.J, self.J_inv = case.body.J_B, case.body.J_inv
        self.max_step = positive(max_step, "simulation.max_step")
        self.event_tol = float(event_tol)
        self._z = np.zeros(K.NNOISE)
        self._noise, self._dt = noise, dt

    def _nz(self, t):
        if self._noise is None or self._noise.shape[0] == 0:
            return self._z
        k = int(round(float(t) / self._dt))
        return self._noise[min(max(k, 0), self._noise.shape[0] - 1)]

    def flow_map(self, t, x):
        return K.pointing_rhs(float(t), np.asarray(x, float), self.fp, self.ip, self.J, self.J_inv,
                              self.pl, self.cl, self.pf, self.cf, self._nz(t))[0]

    def aux(self, t, x):
        return K.pointing_rhs(float(t), np.asarray(x, float), self.fp, self.ip, self.J, self.J_inv,
                              self.pl, self.cl, self.pf, self.cf, self._nz(t))[1]

    def jump_distance(self, t, x):
        return K.pointing_jump_distance(float(t), np.asarray(x, float), self.fp, self.ip, self.J, self.J_inv,
                                        self.pl, self.cl, self.pf, self.cf, self._nz(t))

    def flow_distance(self, t, x):
        return self.jump_distance(t, x)

    def jump_map(self, t, x):
        d = self.jump_distance(t, x)
        xp = np.array(x, dtype=float)
        if d[0] <= self.event_tol:
            xp[K.IX_HL] = -xp[K.IX_HL]
        if d[1] <= self.event_tol:
            xp[K.IX_HF] = -xp[K.IX_HF]
        return xp


def simulate_pointing(
    case: PointingCase,
    t_final: float,
    *,
    solver: str = "auto",
    dt: float = 0.01,
    rtol: float = 1e-11,
    sample: float = 10.0,
    record_every: Optional[int] = None,
    max_step: float = 0.5,
    jmax: int = 10000,
    max_steps: int = DEFAULT_MAX_STEPS,
) -> PointingTrajectory:
    """Simulate ``case`` over [0, t_final].

    ``solver="auto"``: DOP853 at ``rtol`` (per-state absolute tolerances scaled to the
    state) without noise, fixed-step RK4 at ``dt`` with noise (noise held over a step).
    Output every ``sample`` seconds (RK4: every ``record_every`` steps, default
    ``round(sample/dt)``).  Integration failure raises :class:`SimulationError`.

    ``attitude_law = "hybrid-formation"``: adaptive runs go through the HyEQ engine
    :func:`toolbox.sim.hybrid.simulate_hybrid` (event-located jumps, scalar atol = rtol,
    ``max_step`` caps the step so no double crossing of a jump surface is missed); RK4 runs through
    the compiled :func:`._pointing_kernel.pointing_hybrid_rk4` (jumps at step starts, on the
    measured state).  Both return ``traj.hybrid`` (t, j, x) for :func:`check_solution`; samples
    are the ``sample`` grid plus every event point and every pre/post-jump pair.

    ``max_steps``: a run of more than ``t_final / dt`` steps (the adaptive solvers estimated at ``dt``,
    as in a scenario file), or one whose record would pass the memory cap, is refused before anything
    is allocated (default 10 million, the ``[simulation] max_steps`` default; :func:`toolbox.budget.check_run`).
    """
    if not isinstance(case, PointingCase):
        raise ToolboxInputError("case", "must be a PointingCase")
    t_final = positive(t_final, "simulation.t_final")
    sample = positive(sample, "simulation.sample")
    if solver not in ("auto", "DOP853", "RK45", "RK4"):
        raise ToolboxInputError("simulation.solver", f"unknown solver {solver!r}; expected auto, DOP853, RK45 or RK4")
    if solver == "auto":
        solver = "RK4" if case.noise is not None else "DOP853"
    if case.noise is not None and solver != "RK4":
        raise ToolboxInputError("simulation.solver", "measurement noise needs the fixed-step RK4 solver")
    dt = positive(dt, "simulation.dt")
    rec = record_every if record_every is not None else max(1, int(round(sample / dt)))
    if solver == "RK4":
        # a recorded sample (t, j, x, aux) every rec steps; a noise sample per step
        row = 8.0 * (K.NX + K.NAUX + 2) / max(1, int(rec)) + (8.0 * K.NNOISE if case.noise is not None else 0.0)
        check_run(t_final, dt, max_steps, what="the pointing run", step_bytes=row, t_name="simulation.t_final",
                  dt_name="simulation.dt", memory_hint="reduce simulation.t_final or raise simulation.sample")
    else:  # the hybrid engine records every solver step
        row = (8.0 * (K.NX + 2) + 150.0) if case.hybrid else 0.0
        check_run(t_final, dt, max_steps, what="the pointing run", adaptive=True, t_name="simulation.t_final",
                  dt_name="simulation.dt", step_bytes=row)
    x0 = initial_state(case)
    fp, ip, (pl, cl), (pf, cf) = _pack(case)
    J, J_inv = case.body.J_B, case.body.J_inv
    if solver == "RK4":
        n = int(round(t_final / dt))
        if abs(n * dt - t_final) > 1e-9 * max(1.0, t_final):
            raise ToolboxInputError("simulation.dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")
        noise = case.noise.samples(n + 1) if case.noise is not None else np.zeros((0, K.NNOISE))
        info = {"solver": "RK4", "dt": dt, "steps": n, "noise_seed": None if case.noise is None else case.noise.seed}
        if case.hybrid:
            system = PointingHybridSystem(case, max_step=max_step, noise=noise, dt=dt)
            T, JJ, X, A, cause, kend = K.pointing_hybrid_rk4(x0, dt, n, int(rec), fp, ip, J, J_inv, pl, cl, pf, cf,
                                                            noise, system.event_tol, int(jmax), 100)
            sol = fixed_step_solution(T, JJ, X, cause, t_final=t_final, dt=dt, n=n, k_end=kend, jmax=int(jmax),
                                      jcap=int(jmax), zeno_jumps=100, record_every=int(rec),
                                      noise_seed=info["noise_seed"])
            if sol.termination in (Termination.NONFINITE, Termination.OUTSIDE):
                raise SimulationError(f"hybrid RK4 run ended early ({sol.termination.value}): {sol.message}")
            return PointingTrajectory(case, T, X, A, info, sol, system)
        T, X, A = K.pointing_rk4(x0, dt, n, int(rec), fp, ip, J, J_inv, pl, cl, pf, cf, noise)
        if not np.all(np.isfinite(X[-1])):
            raise SimulationError("RK4 produced a non-finite state; reduce dt")
        return PointingTrajectory(case, T, X, A, info)


    rtol = positive(rtol, "simulation.rtol")
    z = np.zeros(K.NNOISE)
    t_eval = np.arange(0.0, t_final, sample)
    t_eval = np.append(t_eval, t_final)
    if case.hybrid:
        system = PointingHybridSystem(case, max_step=max_step)
        # t_eval=None: simulate_hybrid (toolbox.sim.hybrid, line ~428) fails with AttributeError when a flow
        # segment between two events contains no t_eval point (solve_ivp then returns y as an empty list),
        # so the engine records every solver step and the trajectory is thinned to the sample grid
        # plus every pre/post-jump pair; ``traj.hybrid`` keeps the full solution for check_solution.
        sol = simulate_hybrid(system, x0, (0.0, t_final), (0, int(jmax)), solver=solver, rtol=rtol, atol=rtol, dt=dt,
                              max_steps=max_steps)
        if sol.termination not in (Termination.TSPAN, Termination.JSPAN):
            raise SimulationError(f"hybrid run ended early: {sol.termination.value}: {sol.message}")
        keep = _thin(sol.t, sol.j, sample)
        A = np.array([system.aux(t, x) for t, x in zip(sol.t[keep], sol.x[keep])])
        info = {"solver": solver, "rtol": rtol, "atol": rtol, "max_step": system.max_step, "engine": "toolbox.sim.hybrid",
                "nfev": int(sol.solver.get("nfev", 0))}
        return PointingTrajectory(case, sol.t[keep], sol.x[keep], A, info, sol, system)
    scale = np.concatenate((np.full(3, 7e6), np.full(3, 7e3), np.full(3, 1e3), np.full(3, 1.0), np.ones(28),
                            np.full(3, 1e3), np.ones(2)))
    atol = rtol * scale

    def fun(t, x):
        return K.pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, z)[0]

    sol = solve_finite("pointing run", fun, (0.0, t_final), x0, method=solver, rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:
        raise SimulationError(f"the adaptive solver ({solver}) failed: {sol.message}")
    X = np.ascontiguousarray(sol.y.T)  # C rows: the kernel's one compiled signature
    A = np.array([K.pointing_rhs(t, x, fp, ip, J, J_inv, pl, cl, pf, cf, z)[1] for t, x in zip(sol.t, X)])
    info = {"solver": solver, "rtol": rtol, "nfev": int(sol.nfev)}
    return PointingTrajectory(case, sol.t, X, A, info)


# ---------------------------------------------------------------------------
# scenario files
# ---------------------------------------------------------------------------
_SECTIONS = {"kind", "name", "description", "reference", "orbit", "spacecraft", "leader", "follower",
             "controller", "noise", "simulation"}
_REFERENCE_KEYS = {"type", "lon", "lat", "earth", "alpha"}
_ORBIT_KEYS = {"perigee_altitude", "apogee_altitude", "inclination", "raan", "arg_perigee", "true_anomaly"}
_LEADER_KEYS = {"q", "w"}
_FOLLOWER_KEYS = {"p", "p_dot", "p_d", "q", "q_frame", "w", "w_frame"}
_TRANSLATION_KEYS = set(TRANSLATION_FIELDS)
_NOISE_KEYS = {"sigma_r", "sigma_v", "sigma_p", "sigma_p_dot", "sigma_q", "sigma_w", "seed"}
_SIM_KEYS = {"t_final", "solver", "dt", "rtol", "sample", "max_step", "max_steps"}


def _keys(section: str, table, allowed):
    if not isinstance(table, dict):
        raise ToolboxInputError(section, "must be a table")
    for k in table:
        if k not in allowed:
            raise ToolboxInputError(f"{section}.{k}", f"unknown key; expected one of {sorted(allowed)}")


def _relabel(section: str, fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except ToolboxInputError as exc:
        f = exc.field if exc.field.startswith(section + ".") else f"{section}.{exc.field.split('.')[-1]}"
        raise ToolboxInputError(f, exc.problem) from None


_HYBRID_KEYS = {"attitude_law", "kq", "kw", "gamma", "sigma", "torque_limit", "leader_torque_feedforward", "equilibrium"}


def _attitude_from_dict(ctrl: dict, controller_from_dict):
    """``[controller]`` attitude part: ``attitude_law`` (or the older ``law``) and its gains."""
    if "attitude_law" not in ctrl:
        return controller_from_dict(ctrl) if ctrl else _default_attitude_controller()
    law = AttitudeLaw.parse(ctrl["attitude_law"])
    if "law" in ctrl and ctrl["law"] != law.value:
        raise ToolboxInputError("controller.law", f"conflicts with attitude_law = {law.value!r}; give one of them")
    if law is not AttitudeLaw.HYBRID_FORMATION:
        rest = {k: v for k, v in ctrl.items() if k != "attitude_law"}
        rest["law"] = law.value
        return controller_from_dict(rest)
    _keys("controller", ctrl, _HYBRID_KEYS)
    vals = {}
    for k, d in (("kq", 5.0), ("kw", 10.0), ("gamma", 1.0), ("sigma", 0.1)):
        vals[k] = finite_float(ctrl.get(k, d), f"controller.{k}")
    for k in ("kq", "kw", "gamma"):
        positive(vals[k], f"controller.{k}")
    if not 0.0 < vals["sigma"] < 1.0:
        raise ToolboxInputError("controller.sigma", f"hysteresis margin must lie in (0, 1), got {vals['sigma']}")
    g = HybridSyncGains(vals["kq"], vals["kw"], vals["gamma"], vals["sigma"])
    lim = ctrl.get("torque_limit", math.inf)
    return HybridFormationLaw(g, g, math.inf if lim == math.inf else positive(lim, "controller.torque_limit"),
                              ctrl.get("leader_torque_feedforward", False), ctrl.get("equilibrium", "shortest"))


def case_from_dict(raw: dict) -> tuple[PointingCase, dict]:
    """Validate a ``kind = "pointing"`` scenario dict; returns the case and the simulation options."""
    from ..scenario import controller_from_dict

    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a table")
    _keys("scenario", raw, _SECTIONS)
    if raw.get("kind", "pointing") != "pointing":
        raise ToolboxInputError("kind", f"expected 'pointing', got {raw.get('kind')!r}")
    ref = raw.get("reference")
    if ref is None:
        raise ToolboxInputError("reference", "a pointing scenario needs a [reference] section")
    _keys("reference", ref, _REFERENCE_KEYS)
    rtype = ReferenceType.parse(ref.get("type", "nadir"))
    earth_name = ref.get("earth", "sphere")
    if earth_name not in ("sphere", "wgs84"):
        raise ToolboxInputError("reference.earth", f"unknown Earth model {earth_name!r}; expected 'sphere' or 'wgs84'")
    earth = Earth.sphere() if earth_name == "sphere" else Earth.wgs84()
    alpha = math.radians(finite_float(ref.get("alpha", 0.0), "reference.alpha"))
    target = None
    if rtype is ReferenceType.TARGET:
        for k in ("lon", "lat"):
            if k not in ref:
                raise ToolboxInputError(f"reference.{k}", "is required for a target reference")
        target = Target(ref["lon"], ref["lat"], earth, alpha)
    else:
        for k in ("lon", "lat"):
            if k in ref:
                raise ToolboxInputError(f"reference.{k}", "only applies to type = 'target'")
        if earth_name != "sphere":
            raise ToolboxInputError("reference.earth", "the nadir reference (7.1) uses the spherical Earth")
    if "orbit" not in raw:
        raise ToolboxInputError("orbit", f"a {rtype.value} reference needs an [orbit] section (the leader orbit)")
    o = raw["orbit"]
    _keys("orbit", o, _ORBIT_KEYS)
    for k in ("perigee_altitude", "apogee_altitude", "inclination"):
        if k not in o:
            raise ToolboxInputError(f"orbit.{k}", "is required")
    orbit = _relabel(
        "orbit", elements_from_altitudes,
        o["perigee_altitude"], o["apogee_altitude"], o["inclination"],
        o.get("raan", 0.0), o.get("arg_perigee", 0.0), o.get("true_anomaly", 0.0),
    )
    sc = raw.get("spacecraft", {})
    _keys("spacecraft", sc, {"inertia", "mass"})
    body = _relabel("spacecraft", RigidBody, **({"J_B": sc["inertia"]} if "inertia" in sc else {}),
                    **({"mass": sc["mass"]} if "mass" in sc else {}))
    lead = raw.get("leader", {})
    _keys("leader", lead, _LEADER_KEYS)
    foll = raw.get("follower", {})
    _keys("follower", foll, _FOLLOWER_KEYS)
    ctrl = dict(raw.get("controller", {}))
    if not isinstance(ctrl, dict):
        raise ToolboxInputError("controller", "must be a table")
    trans = {k: ctrl.pop(k) for k in list(ctrl) if k in _TRANSLATION_KEYS}
    att = _attitude_from_dict(ctrl, controller_from_dict)
    tg = translation_from_dict(trans)
    noise = None
    if "noise" in raw:
        nz = raw["noise"]
        _keys("noise", nz, _NOISE_KEYS)
        noise = PointingNoise(**nz)

    def vec(section, table, key, n, default=None):
        if key not in table:
            return default
        return vector(table[key], f"{section}.{key}", n)

    def quat(section, table):
        if "q" not in table:
            return None
        return unit_quaternion(table["q"], f"{section}.q")

    case = PointingCase(
        reference=rtype, orbit=orbit, target=target, body=body,
        p0=vec("follower", foll, "p", 3, np.zeros(3)),
        p_dot0=vec("follower", foll, "p_dot", 3, np.zeros(3)),
        p_d=vec("follower", foll, "p_d", 3, vec("follower", foll, "p", 3, np.zeros(3))),
        leader_q=quat("leader", lead), leader_w=vec("leader", lead, "w", 3),
        follower_q=quat("follower", foll), follower_q_frame=foll.get("q_frame", "inertial"),
        follower_w=vec("follower", foll, "w", 3), follower_w_frame=foll.get("w_frame", "inertial"),
        attitude=att, translation=tg, noise=noise,
    )
    sim = raw.get("simulation", {})
    _keys("simulation", sim, _SIM_KEYS)
    if "t_final" not in sim:
        raise ToolboxInputError("simulation.t_final", "is required")
    opts = {
        "t_final": positive(sim["t_final"], "simulation.t_final"),
        "solver": sim.get("solver", "auto"),
        "dt": positive(sim.get("dt", 0.01), "simulation.dt"),
        "rtol": positive(sim.get("rtol", 1e-11), "simulation.rtol"),
        "sample": positive(sim.get("sample", 10.0), "simulation.sample"),
        "max_steps": _max_steps(sim),
    }
    if "max_step" in sim:
        opts["max_step"] = positive(sim["max_step"], "simulation.max_step")
    return case, opts


def simulate_scenario(raw: dict) -> dict:
    """``kind = "pointing"`` handler for :func:`toolbox.scenario.simulate_any`: validate, simulate, summarise."""
    case, opts = case_from_dict(raw)
    t_final = opts.pop("t_final")
    traj = simulate_pointing(case, t_final, **opts)
    out = traj.summary()
    if "name" in raw:
        out["name"] = str(raw["name"])
    return out
