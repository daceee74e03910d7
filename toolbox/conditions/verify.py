r"""Simulation check of a theorem's prediction: seeded Monte Carlo runs in the theorem's region.

For ``runs`` seeded random initial states, each with a random reference (``|w_d| <= beta_w``,
``|w_d_dot| <= beta_w_dot``) and disturbance (constant plus sinusoid, ``|tau_d| <= beta_d``;
Theorem 6.4: a force ``|F_d| <= bounds.force``), simulate (compiled fixed-step RK4) and check
along the trajectory what the proof promises:

* **flows**: the proof's Lyapunov function is nonincreasing wherever ``|x| > delta`` (its
  derivative is taken along the exact closed-loop vector field by a central difference,
  including the disturbance; samples that are followed by a jump are not flow samples);
* **jumps** (Chapter 4): each jump decreases the Lyapunov function by at least the proven
  amount; every hybrid run passes :func:`toolbox.sim.hybrid.check_solution`;
* the trajectory enters ``B_delta``, stays in the ultimate ball ``B_R`` afterwards
  (``R = sqrt(c_M/c_m) delta``), and ends inside ``B_delta``.

Per theorem (state ``x``, Lyapunov function, jump amount):

=========  ==============================================  =========================================
theorem    simulated law, x                                 Lyapunov function checked
=========  ==============================================  =========================================
3.5        sliding (3.17), [e_q; s]                         V (B.31)
3.9, C3.1  PD+ family, [e_q; e_w]                           Y = V + lambda W (B.83)/(B.101)
3.10       nonlinear-gain PD+, [e_q; e_w]                   Y (B.101)
3.11       output-feedback-exp (3.27)-(3.29),              V + lambda W of (B.125) (exponential
           [e_q; e_w; e_eq; e_ew]                           potentials), lambda of :func:`check`
C3.2       output-feedback (3.30)-(3.32), same x            (B.125) with k1 = k2 = k3 = 0
3.12       as 3.11 on the restricted domain R               (B.159); runs start in R (eta, eta_e >=
                                                            delta_q, |e_w| < Delta)
4.1        hybrid PD+ (4.14), [e_hq; e_w]                   flows: V (B.173) (no disturbance) or
                                                            Y = V + lambda W (Corollary 4.2, flow
                                                            conditions of Theorem 3.9); jumps: V,
                                                            ``V(G) - V <= -2 sigma k_p`` (B.177)
4.2        hybrid sliding (4.19), [e_hq; s_h]               V (B.191); jumps ``<= -2 sigma`` (B.199)
4.3        hybrid controller-observer (4.29)-(4.38),       V + lambda W (B.204), lambda of
           [e_hq; e_w; e_eq; e_ew]                          :func:`check` (also used in D1 (4.32));
                                                            h jumps ``<= -2 sigma k_p`` (B.231),
                                                            observer resets ``< 0`` (B.230)
6.4        translational sliding (6.19), [p~; s]            V_t (B.277), ``delta = sigma/p_m`` (B.281)
6.1        leader PD+ (3.14), follower (6.6) (sync.py),     leader V_l (B.10) nonincreasing everywhere;
           [e_lq; e_lw; e_fq; e_fw]                         growth bound (B.248) ``|g(x) x2| <= zeta |x2|``
                                                            at every sample (counted as flow violations);
                                                            UGAS: enters/stays/ends in ``ball``
6.2        leader sliding (3.17), follower (6.7),          leader V_l (B.31) for ``|x2| > delta_l``;
           x1 = [e_fq; s_f], x2 = [e_lq; s_l]               follower V_f for ``|x1| > (beta_d +
                                                            zeta_V |x2|)/q_fm``; (B.254) ``V_f + c V_l``
                                                            outside :func:`chapter6.b254_ball`; x1 in
                                                            ``B_delta_f`` (chapter6), x2 in ``B_delta_l``
6.5        I^2/exponential law (6.23), [p~; s]              (B.285) with z of (B.283), ``delta = a_d/q_m``
                                                            (B.292); no sandwich: ``R = delta``, "stayed"
                                                            = in ``B_delta`` over the last 20 % (limit)
8          kinematic NSB loop (8.12), p = p_d: static       (8.32)/(8.41): formation task error contracts
           variable-gain avoidance (8.20)-(8.22) over a     by ``exp(-Lambda_f dt)`` per step when the
           leader-formation task (8.30); x = sigma~_f       avoidance is inactive ((8.31)-(8.33), (8.49));
                                                            active: ``sigma~_o`` contracts by
                                                            ``exp(-lambda_o(t) dt)`` (8.46); (8.59) >= 0
                                                            at every active sample (``jumps`` = active
                                                            samples, ``jump_violations`` = failures);
                                                            ``solution_check_failures`` = runs with a
                                                            distance below ``d - dt max|p_dot_d|``
=========  ==============================================  =========================================

Theorems 6.1/6.2 sample both bodies like Chapter 3 (``eta~ >= eta_min``, fixed sign +1, rates
``<= Delta/2 sqrt(j_m/j_M)``), q'_d = identity (the errors (6.1)-(6.2)), independent random
disturbances per body (6.1: known and cancelled, as the theorem assumes).  Theorem 6.5: ``|p~(0)| <=
pos_err``, ``|p~_dot(0)| <= vel_err``, ``F_d = a + b(t)`` with ``|a|, |b| <= bounds.force`` (Assumption
6.4), integrators start at 0.  Theorem 8: per run one follower, goal at 2-4 d from the leader, start
3-6 d from the goal, ``n_obstacles`` fixed obstacles (plus the leader) near the straight path;
spheres separated (one covers the follower at a time, the setting of the single ``sigma~_o`` of
Section 8.4.3; ``nsb={"separated": False}`` drops this); the gain is ``lambda_o(t) =
lambda_o*(sigma~_o(t), pos_err, vel_err) + delta_L`` (8.60) with ``delta_L = lam_o - lambda_o*(task_err)``
(the verdict's margin), so an infeasible ``lam_o`` puts the gain below the root of (8.59).

Sampling.  Chapter 3 state feedback: ``eta0 in [eta_min, 1]``, fixed sign +1 (Assumption 3.1),
``|e_w(0)| <= Delta/2 sqrt(j_m/j_M)``.  Output feedback 3.11/C3.2/3.12: random directions and
magnitudes of (e_q, e_w, e_eq, e_ew), scaled onto a random level ``Y(x0) = u level``,
``u ~ U(0.1, 1)``, of the sublevel set ``level = c_m min{Delta^2, 2 (1 - delta_q)}``: since
``Y >= c_m |x|^2``, a nonincreasing Y keeps ``|e_w| <= Delta``, ``eta, eta_eb >= delta_q``
(Assumptions 3.1, 3.5 and the domain R of Theorem 3.12), so ``region_exits == 0`` is part of what
the theorem predicts there (3.12 is the 3.11 check plus the domain check ``eta >= delta_q``).
Chapter 4 laws are global: q0 uniform on S^3, h0 = +-1 at random (states in D jump at t0),
``|e_w(0)| <= Delta/2 sqrt(j_m/j_M)``; 4.3: q_eb(0) uniform on S^3 (states in D2 reset at t0) and
``|z0| <= A_z`` (the bound (B.235) uses).  These starts can lie outside the sublevel set that
keeps ``|e_w| <= Delta``; region exits are then reported, not counted against the prediction.
Theorem 6.4: ``|p~(0)| <= pos_err``, ``|p~_dot(0)| <= vel_err`` on the default orbit.  Without a
disturbance there is no residual: ``ball`` (default 0.05) is the radius used for "enters and
stays", and V_dot <= 0 is checked everywhere.  With no finite residual (infeasible gains,
``q_m <= 0``) V_dot <= 0 is checked outside ``ball``: the behaviour the theorem would predict.

Readings (see the module docstrings of :mod:`toolbox.control.hybrid` and
:mod:`toolbox.control.observer`): the output-feedback law cannot evaluate the true ``e_w`` of
the flow/jump sets (4.32)-(4.34); the simulator uses ``omega_hat - omega_d``.  The jump decrease
of (B.231) is then proven only for ``lambda = 0``; for ``lambda > 0`` the check reports what the
simulation shows (``details["jump_decrease_margin"]``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ToolboxInputError

__all__ = ["verify", "VerifyReport", "VERIFIABLE"]

#: theorems :func:`verify` simulates
VERIFIABLE = ("3.5", "C3.1", "3.9", "3.10", "3.11", "C3.2", "3.12", "4.1", "4.2", "4.3", "6.1", "6.2", "6.4", "6.5", "8")


@dataclass(frozen=True)
class VerifyReport:
    """Outcome of :func:`verify`.

    Flow check: ``v_increase_violations`` flow samples outside ``B_delta`` where the Lyapunov
    function increased (in ``runs_with_violation`` runs).  Jump check (Chapter 4): ``jumps`` in
    total, ``jump_violations`` of them decreased V by less than the proven amount (in
    ``runs_with_jump_violation`` runs); ``solution_check_failures`` runs failed
    :func:`~toolbox.sim.hybrid.check_solution`.  ``entered``/``stayed``/``ended_inside``: runs
    that entered ``B_delta``, stayed in ``B_R`` afterwards, ended in ``B_delta``.
    ``assumption_3_1_violations``: runs where the fixed-sign laws saw ``eta <= 0``;
    ``region_exits``: runs that left the region the bounds were derived on (``|e_w| <= Delta``;
    Assumption 3.5 ``eta_eb >= delta_q``; the domain R of Theorem 3.12; breakdown in
    ``details["region"]``) -- reported, not part of :attr:`prediction_holds`.
    """

    theorem: str
    feasible: bool
    failed_conditions: tuple
    runs: int
    seed: int
    delta: float
    R: float
    v_increase_violations: int
    runs_with_violation: int
    entered: int
    stayed: int
    ended_inside: int
    max_final_norm: float
    assumption_3_1_violations: int
    details: dict = field(default_factory=dict)
    jumps: int = 0
    jump_violations: int = 0
    runs_with_jump_violation: int = 0
    solution_check_failures: int = 0
    region_exits: int = 0

    @property
    def prediction_holds(self) -> bool:
        return (self.runs_with_violation == 0 and self.entered == self.runs and self.stayed == self.runs
                and self.jump_violations == 0 and self.solution_check_failures == 0)

    def to_dict(self):
        from dataclasses import asdict

        d = asdict(self)
        d["prediction_holds"] = self.prediction_holds
        return d


def _flow_violations(Vdot, tol, outside):
    """(samples, runs (0/1), worst dV/dt) where the proof's V grows by more than ``tol`` outside the ball."""
    bad = outside & (Vdot > tol)
    worst = float(np.max(Vdot[outside])) if np.any(outside) else -np.inf
    return int(bad.sum()), int(bad.any()), worst


def _ball_entry(xn, delta, R):
    """(entered B_delta, stayed within R after entering, ended inside B_delta) of one run, each 0 or 1."""
    inside_idx = np.flatnonzero(xn <= delta)
    entered = int(inside_idx.size > 0)
    stayed = int(entered and bool(np.all(xn[inside_idx[0]:] <= R * (1 + 1e-9))))
    return entered, stayed, int(xn[-1] <= delta)


def _qmul_v(a, b):
    e1, v1 = a[:, :1], a[:, 1:]
    e2, v2 = b[:, :1], b[:, 1:]
    return np.hstack((e1 * e2 - np.sum(v1 * v2, 1, keepdims=True), e1 * v2 + e2 * v1 + np.cross(v1, v2)))


def _rotT(q, v):
    """R(q)^T v for rows."""
    e, x = q[:, :1], q[:, 1:]
    c = np.cross(x, v)
    return v - 2 * e * c + 2 * np.cross(x, c)


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def verify(theorem, gains, bounds, *, runs: int = 200, seed: int = 0, t_final=None, dt=None, record_every=None,
           eta_min: float = 0.2, ball: float = 0.05, i2=None, nsb=None) -> VerifyReport:
    """Seeded Monte Carlo check of a theorem's prediction (module docstring).

    ``theorem`` one of :data:`VERIFIABLE`; ``gains``/``bounds`` as for :func:`check` (the
    verdict's ``feasible``/``failed`` are reported next to what the simulation shows).
    ``t_final``/``dt``/``record_every``: horizon [s], RK4 step [s] and recording decimation
    (defaults per theorem: Chapter 3 state feedback 60/0.02/5, output feedback and Chapter 4
    40/0.02/5, Theorem 6.4 200/0.1/10).  ``eta_min``: smallest initial eta~ of the fixed-sign
    laws.  ``ball``: radius used when the theorem has no residual (no disturbance; Theorem 6.1;
    the task-error ball of Theorem 8).  ``i2`` (Theorem 6.5): ``{"k1", "k2", "k_xi"}`` of (6.23)
    (defaults 0.1, 0.1, ``k_dt^2/(8 m_f)``; ``k_i = gamma_t k_xi``).  ``nsb`` (Theorem 8):
    ``{"d", "formation_gain", "n_obstacles"}`` (defaults 10 m, 0.1 1/s, 2).  Defaults of
    ``t_final``/``dt``/``record_every``: 6.1/6.2 60/0.05/4, 6.5 150/0.1/10, 8 150/0.05.
    """
    from .api import _theorem

    t = _theorem(theorem)
    if t not in VERIFIABLE:
        raise ToolboxInputError("theorem", f"verify simulates {', '.join(VERIFIABLE)}; got {t}")
    if isinstance(runs, bool) or int(runs) != runs or runs < 1:
        raise ToolboxInputError("runs", f"must be a positive integer, got {runs!r}")
    runs = int(runs)
    if t in ("3.5", "C3.1", "3.9", "3.10"):
        d = (60.0, 0.02, 5)
    elif t == "6.4":
        d = (200.0, 0.1, 10)
    elif t in ("6.1", "6.2"):
        d = (60.0, 0.05, 4)
    elif t == "6.5":
        d = (150.0, 0.1, 10)
    elif t == "8":
        d = (150.0, 0.05, 1)
    else:
        d = (40.0, 0.02, 5)
    t_final = d[0] if t_final is None else float(t_final)
    dt = d[1] if dt is None else float(dt)
    record_every = d[2] if record_every is None else int(record_every)
    if t in ("3.5", "C3.1", "3.9", "3.10"):
        return _verify_chapter3(t, gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt,
                                record_every=record_every, eta_min=eta_min)
    if i2 is not None and t != "6.5":
        raise TypeError("i2 is an option of Theorem 6.5 only")
    if nsb is not None and t != "8":
        raise TypeError("nsb is an option of Theorem 8 only")
    if t in ("6.1", "6.2"):
        return _verify_sync(t, gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt, record_every=record_every,
                            eta_min=eta_min, ball=ball)
    if t == "6.5":
        return _verify_6_5(gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt, record_every=record_every,
                           ball=ball, i2=i2)
    if t == "8":
        return _verify_8(gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt, ball=ball, nsb=nsb)
    if t == "6.4":
        return _verify_6_4(gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt, record_every=record_every)
    return _verify_attitude_hybrid(t, gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt,
                                   record_every=record_every, eta_min=eta_min, ball=ball)


def _verify_chapter3(t, gains, bounds, *, runs, seed, t_final, dt, record_every, eta_min) -> VerifyReport:
    """Monte Carlo check of Theorem 3.5 / 3.9 / C3.1 / 3.10 (see module docstring)."""
    from ..attitude.dynamics import RigidBody
    from ..core.laws import reference_rate as _reference_rate
    from ..control.gains import ExpGains, Law, NonlinearGains, PDPlusGains, SlidingGains
    from ..control.law import Controller
    from ..sim.engine import rhs as _rhs
    from ..sim.simulate import ClosedLoop, simulate
    from .api import check
    from .chapter3 import pd_lyapunov_bounds

    laws = {"3.5": Law.SLIDING, "3.9": Law.PD_EXP, "C3.1": Law.PD_PLUS, "3.10": Law.PD_NONLINEAR}
    v = check(t, gains, bounds)
    b = bounds
    body = RigidBody(b.inertia)
    J = body.J_B
    ctrl = Controller(law=laws[t], gains=gains, equilibrium="+")
    lam = v.lam if v.lam is not None and math.isfinite(v.lam) else 0.0
    delta = v.delta if v.delta is not None else 0.0
    if t == "3.5":
        c6 = 0.5 * min(gains.kq, b.j_m)
        c7 = 0.5 * max(gains.kq, b.j_M)
        R = math.sqrt(c7 / c6) * delta
    else:
        alpha_hi = 1.0
        if isinstance(gains, ExpGains):
            alpha_hi = math.exp(2 * gains.k1)
        elif isinstance(gains, NonlinearGains):
            alpha_hi = float(gains.alpha(2.0))
        cm, cM = pd_lyapunov_bounds(gains.kp, gains.kp * alpha_hi, lam, b)
        R = math.sqrt(cM / cm) * delta
    _, xi_fn = None, None
    if not isinstance(gains, SlidingGains):
        alpha, _, _ = gains.functions()
        xi_fn = alpha.xi

    rng = np.random.default_rng(seed)
    n_viol = n_runs_viol = entered = stayed = ended = a31 = 0
    max_final = 0.0
    worst = -math.inf
    for k in range(runs):
        ref, dist = _random_reference_disturbance(rng, b)
        loop = ClosedLoop(body=body, controller=ctrl, reference=ref, disturbance=dist)
        eta0 = rng.uniform(eta_min, 1.0)
        d = rng.normal(size=3)
        d *= math.sqrt(1 - eta0 ** 2) / np.linalg.norm(d)
        q0 = np.concatenate(([eta0], d))
        wdir = rng.normal(size=3)
        wd0 = ref.rate(0.0)[0]
        e_w0 = wdir / np.linalg.norm(wdir) * rng.random() * 0.5 * b.delta_w * math.sqrt(b.j_m / b.j_M)
        w0 = e_w0 + _rotT(q0[None], wd0[None])[0]
        traj = simulate(loop, q0, w0, t_final, solver="RK4", dt=dt, record_every=record_every, sign=1)
        args = loop.kernel_args(1)
        Jm, Ji, law, p, cc, sf, refp, distp, known = args
        z3, z4 = np.zeros(3), np.zeros(4)
        T, X = traj.t, traj.x
        F = np.array([_rhs(tt, xx, Jm, Ji, law, p, cc, sf, refp, distp, z3, known, z4, z3) for tt, xx in zip(T, X)])

        def lyap(tt, XX):
            WD = np.array([_reference_rate(s, refp)[0] for s in tt])
            qd = XX[:, 7:11] / np.linalg.norm(XX[:, 7:11], axis=1, keepdims=True)
            qq = XX[:, 0:4] / np.linalg.norm(XX[:, 0:4], axis=1, keepdims=True)
            qe = _qmul_v(qd * np.array([1, -1, -1, -1]), qq)
            ew = XX[:, 4:7] - _rotT(qe, WD)
            eq = np.column_stack((1 - qe[:, 0], qe[:, 1:]))
            r = np.sum(eq * eq, 1)
            if t == "3.5":
                s = ew + gains.gamma * qe[:, 1:] / 2
                Vv = 0.5 * np.einsum("ij,jk,ik->i", s, J, s) + 0.5 * gains.kq * r
                xn = np.sqrt(r + np.sum(s * s, 1))
            else:
                Vv = (0.5 * np.einsum("ij,jk,ik->i", ew, J, ew) + 0.5 * gains.kp * xi_fn(r)
                      + lam * 0.5 * np.einsum("ij,jk,ik->i", qe[:, 1:], J, ew))
                xn = np.sqrt(r + np.sum(ew * ew, 1))
            return Vv, xn, qe[:, 0]

        h = 1e-5
        Vp, _, _ = lyap(T + h, X + h * F)
        Vm, _, _ = lyap(T - h, X - h * F)
        Vdot = (Vp - Vm) / (2 * h)
        V0, xn, eta = lyap(T, X)
        outside = xn > delta * (1 + 1e-9)
        tol = 1e-7 * (1.0 + np.abs(V0))
        nb, ab, w = _flow_violations(Vdot, tol, outside)
        n_viol += nb
        n_runs_viol += ab
        worst = max(worst, w)
        e, st, en = _ball_entry(xn, delta, R)
        entered += e
        stayed += st
        ended += en
        max_final = max(max_final, float(xn[-1]))
        a31 += int(np.any(eta <= 0))
    return VerifyReport(t, v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, a31, {"max_Vdot_outside": worst, "lambda": lam,
                                                                  "t_final": t_final, "dt": dt})


# ---------------------------------------------------------------------------
# shared sampling
# ---------------------------------------------------------------------------
def _random_reference_disturbance(rng, b):
    """A reference with |w_d| <= beta_w, |w_d_dot| <= beta_w_dot and a disturbance with |tau_d| <= beta_d."""
    from ..sim.disturbance import Disturbance
    from ..sim.reference import Reference

    A = rng.normal(size=3)
    A *= b.w_d * rng.random() / max(np.linalg.norm(A), 1e-300)
    nA = np.linalg.norm(A)
    f = (b.w_d_dot / nA) * rng.random() * np.ones(3) if nA > 0 else np.zeros(3)
    ref = Reference(amplitude=A, frequency=f, phase=rng.uniform(0, 2 * np.pi, 3))
    c = rng.normal(size=3)
    c *= 0.5 * b.disturbance / np.linalg.norm(c)
    B = rng.normal(size=3)
    B *= 0.5 * b.disturbance / np.linalg.norm(B)
    dist = Disturbance(constant=c, amplitude=B, frequency=rng.uniform(0.01, 0.5, 3), phase=rng.uniform(0, 6.3, 3))
    return ref, dist


def _unit(rng, n=3):
    d = rng.normal(size=n)
    return d / np.linalg.norm(d)


def _qmul1(a, b):
    return _qmul_v(np.asarray(a, float)[None], np.asarray(b, float)[None])[0]


# ---------------------------------------------------------------------------
# Chapter 4 hybrid laws and the Section 3.4 output-feedback laws (hybrid engine, compiled RK4)
# ---------------------------------------------------------------------------
def _verify_attitude_hybrid(t, gains, b, *, runs, seed, t_final, dt, record_every, eta_min, ball):
    from ..attitude.dynamics import RigidBody
    from ..control import hybrid as hc
    from ..core.laws import reference_rate as _reference_rate
    from ..sim.hybrid import Termination, check_solution
    from ..sim.hybrid_attitude import simulate_hybrid_attitude
    from .api import check
    from .chapter3 import pd_lyapunov_bounds

    v = check(t, gains, b)  # raises on a wrong gains type
    body = RigidBody(b.inertia)
    J = np.asarray(body.J_B, float)
    Ji = np.linalg.inv(J)
    lam = float(v.lam) if (v.lam is not None and math.isfinite(v.lam) and v.lam > 0) else 0.0
    has_res = v.delta is not None and math.isfinite(v.delta) and v.delta > 0
    # V_dot <= 0 is checked for |x| > delta_flow: the theorem's residual; none (no disturbance): everywhere;
    # no finite residual (q_m <= 0, infeasible gains): outside ``ball``, the behaviour the theorem would predict
    if v.delta is None or v.delta == 0:
        delta_flow = 0.0
    elif not math.isfinite(v.delta):
        delta_flow = float(ball)
    else:
        delta_flow = float(v.delta)
    delta = float(v.delta) if has_res else float(ball)
    g = gains
    hybrid = t in ("4.1", "4.2", "4.3")
    observer = t in ("4.3", "3.11", "C3.2", "3.12")
    k1 = k3 = 0.0
    if t == "4.1":
        spec = hc.HybridLawSpec(law=hc.HybridLaw.HYBRID_PD, gains=g)
        lam_flow = lam if b.disturbance > 0 else 0.0  # Corollary 4.2: Y = V + lambda W (Theorem 3.9 flows)
        lam_jump, jump_h = 0.0, 2 * g.sigma * g.kp  # (B.177) on V of (B.173)
        cm, cM = pd_lyapunov_bounds(g.kp, g.kp, lam_flow, b)
        dq = None
    elif t == "4.2":
        spec = hc.HybridLawSpec(law=hc.HybridLaw.HYBRID_SLIDING, gains=g)
        lam_flow = lam_jump = 0.0
        jump_h = 2 * g.sigma  # (B.199)
        cm, cM = 0.5 * min(g.kq, b.j_m), 0.5 * max(g.kq, b.j_M)
        dq = None
    elif t == "4.3":
        # the simulated law carries the lambda the check used ((4.32) and the proof share it)
        spec = hc.HybridLawSpec(law=hc.HybridLaw.HYBRID_OUTPUT_FEEDBACK, gains=replace(g, lam=lam))
        lam_flow = lam_jump = lam
        jump_h = 2 * g.sigma * g.kp  # (B.231)
        c1 = pd_lyapunov_bounds(g.kp, g.kp, lam, b)
        c2 = pd_lyapunov_bounds(g.lp, g.lp, lam, b)
        cm, cM = min(c1[0], c2[0]), max(c1[1], c2[1])
        dq = g.delta
    else:  # 3.11, C3.2, 3.12: continuous output feedback, fixed sign +1
        kk = (g.k1, g.k2, g.k3)  # zero for the constant-gain OutputFeedbackGains
        if isinstance(g, hc.OutputFeedbackGains):
            spec = hc.HybridLawSpec(law=hc.HybridLaw.OUTPUT_FEEDBACK, gains=g)
        else:
            spec = hc.HybridLawSpec(law=hc.HybridLaw.OUTPUT_FEEDBACK_EXP, gains=g)
        k1, k3 = kk[0], kk[2]
        lam_flow = lam_jump = lam
        jump_h = 0.0
        c1 = pd_lyapunov_bounds(g.kp, g.kp * math.exp(2 * k1), lam, b)
        c2 = pd_lyapunov_bounds(g.lp, g.lp * math.exp(2 * kk[2]), lam, b)
        cm, cM = min(c1[0], c2[0]), max(c1[1], c2[1])
        dq = b.eta_e_min
    R = math.sqrt(cM / cm) * delta
    ld = float(getattr(g, "ld", 0.0))

    def lyap(T, X, refp):
        WD = np.array([_reference_rate(float(s), refp)[0] for s in T])
        q = X[:, 0:4] / np.linalg.norm(X[:, 0:4], axis=1, keepdims=True)
        qd = X[:, 7:11] / np.linalg.norm(X[:, 7:11], axis=1, keepdims=True)
        qe = _qmul_v(qd * _CONJ, q)
        ew = X[:, 4:7] - _rotT(qe, WD)
        h = X[:, 14]
        eta, eps = qe[:, 0], qe[:, 1:]
        r = 2.0 * (1.0 - h * eta)  # |e_hq|^2 (4.1)
        Jew = ew @ J.T
        ewJew = np.sum(ew * Jew, 1)
        out = {"eta": h * eta, "ew": np.linalg.norm(ew, axis=1)}
        if t == "4.2":
            s = ew + 0.5 * g.gamma * h[:, None] * eps
            V0 = 0.5 * np.einsum("ij,jk,ik->i", s, J, s) + 0.5 * g.kq * r  # (B.191)
            W = np.zeros_like(V0)
            xn2 = r + np.sum(s * s, 1)
        elif not observer:
            V0 = 0.5 * g.kp * r + 0.5 * ewJew  # (B.173)
            W = 0.5 * h * np.sum(eps * Jew, 1)  # e_hq^T T_h J e_w
            xn2 = r + np.sum(ew * ew, 1)
        else:
            qh = X[:, 16:20] / np.linalg.norm(X[:, 16:20], axis=1, keepdims=True)
            qeb = _qmul_v(qh * _CONJ, q)
            r_e = 2.0 * (1.0 - qeb[:, 0])
            w_hat = X[:, 20:23] + ld * (qeb[:, 1:] @ Ji.T)  # (3.29)/(4.31)
            eew = X[:, 4:7] - w_hat
            pot_q = g.kp / k1 * np.expm1(k1 * r) if k1 > 0 else g.kp * r
            pot_e = g.lp / k3 * np.expm1(k3 * r_e) if k3 > 0 else g.lp * r_e
            V0 = 0.5 * (pot_q + ewJew + pot_e + np.einsum("ij,jk,ik->i", eew, J, eew))  # (B.125)/(B.204)
            W = 0.5 * h * np.sum(eps * Jew, 1) + 0.5 * np.sum(qeb[:, 1:] * (eew @ J.T), 1)
            xn2 = r + np.sum(ew * ew, 1) + r_e + np.sum(eew * eew, 1)
            out["eta_eb"] = qeb[:, 0]
        return V0, W, np.sqrt(xn2), out

    # fixed-sign output feedback: start in the sublevel set {Y <= level}, level = c_m rho^2 with
    # rho^2 = min{Delta^2, 2 (1 - delta_q)}: Y >= c_m |x|^2 keeps |e_w| <= Delta, eta, eta_eb >= delta_q
    # (Assumptions 3.1, 3.5; the domain R of 3.12) as long as Y does not increase outside B_delta.
    level = 0.999 * cm * min(b.delta_w ** 2, 2.0 * (1.0 - dq)) if not hybrid else math.inf

    def _invariant_start(rng, refp, wd0, target):
        th_q = rng.uniform(0.0, 2.0 * math.acos(max(eta_min, 0.0)))
        a_q, a_e = _unit(rng), _unit(rng)
        th_e = rng.uniform(0.0, 2.0 * math.acos(dq))
        ew_r, eew_r = _unit(rng) * rng.uniform(0.0, b.delta_w), _unit(rng) * rng.uniform(0.0, b.delta_w)
        sc = np.linspace(0.0, 1.0, 257)[1:]
        n = len(sc)
        q0 = np.column_stack((np.cos(sc * th_q / 2), np.outer(np.sin(sc * th_q / 2), a_q)))
        q_eb = np.column_stack((np.cos(sc * th_e / 2), np.outer(np.sin(sc * th_e / 2), a_e)))
        Xs = np.zeros((n, 24))
        Xs[:, 0:4] = q0
        Xs[:, 4:7] = sc[:, None] * ew_r + _rotT(q0, np.tile(wd0, (n, 1)))
        Xs[:, 7] = 1.0
        Xs[:, 14] = 1.0
        Xs[:, 16:20] = _qmul_v(q0, q_eb * _CONJ)
        Xs[:, 20:23] = Xs[:, 4:7] - sc[:, None] * eew_r - ld * (q_eb[:, 1:] @ Ji.T)
        Y0 = lyap(np.zeros(n), Xs, refp)
        Y0 = Y0[0] + lam_flow * Y0[1]
        above = np.flatnonzero(Y0 > target)
        k = (above[0] - 1) if above.size else n - 1
        if k < 0:  # even the smallest scale is above the level: shrink further
            Xs[0, 0:4], Xs[0, 16:20] = (1.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
            Xs[0, 4:7] = wd0
            Xs[0, 20:23] = wd0
            k = 0
        x = Xs[k]
        return x[0:4].copy(), x[4:7].copy(), x[16:20].copy(), x[20:23].copy()

    rng = np.random.default_rng(seed)
    rate_max = 0.5 * b.delta_w * math.sqrt(b.j_m / b.j_M)
    n_viol = n_runs_viol = entered = stayed = ended = a31 = 0
    n_jumps = n_jviol = n_runs_jviol = n_fail = n_region = 0
    max_final, worst, jmargin = 0.0, -math.inf, -math.inf
    region = {"e_w above Delta": 0, "eta_eb below delta_q (Assumption 3.5)": 0, "eta below delta_q (domain R)": 0}
    fail_msgs, kinds_count = [], {}
    hpos = 0
    for _k in range(runs):
        ref, dist = _random_reference_disturbance(rng, b)
        wd0 = np.asarray(ref.rate(0.0)[0], float)
        kw = {}
        if hybrid:
            q0 = _unit(rng, 4)
            h0 = int(rng.choice((-1, 1)))
            e_w0 = _unit(rng) * rng.random() * rate_max
            w0 = e_w0 + _rotT(q0[None], wd0[None])[0]  # q_d(0) = identity: q~(0) = q0
            if observer:  # 4.3: any estimate (q_eb0 in D2 resets at t0), |z0| <= A_z as in (B.235)
                q_eb0 = _unit(rng, 4)
                kw = {"q_e0": _qmul1(q0, q_eb0 * _CONJ),  # conj(q_e0) (x) q0 = q_eb0
                      "z0": _unit(rng) * rng.random() * b.A_z}
        else:
            h0 = 1
            q0, w0, q_e0, z0 = _invariant_start(rng, ref.packed(), wd0, level * rng.uniform(0.1, 1.0))
            kw = {"q_e0": q_e0, "z0": z0}
        traj = simulate_hybrid_attitude(body, spec, q0, w0, t_final, reference=ref, disturbance=dist, h0=h0,
                                        solver="RK4", dt=dt, record_every=record_every, **kw)
        sol = traj.solution
        T, X, jj = sol.t, sol.x, sol.j
        chk = check_solution(traj.system, sol)
        ok_run = chk.ok and sol.termination is Termination.TSPAN
        if not ok_run:
            n_fail += 1
            if len(fail_msgs) < 5:
                fail_msgs.append((sol.termination.value, sol.message) + tuple(chk.violations[:3]))
        refp = traj.system.ref
        V0, W, xn, ex = lyap(T, X, refp)
        # flow samples: every sample not followed by a jump at the same t
        nxt_jump = np.zeros(len(T), bool)
        nxt_jump[:-1] = (jj[1:] > jj[:-1])
        fi = np.flatnonzero(~nxt_jump)
        F = np.array([traj.system.flow_map(T[i], X[i]) for i in fi])
        hstep = 1e-5
        Vp0, Wp, _, _ = lyap(T[fi] + hstep, X[fi] + hstep * F, refp)
        Vm0, Wm, _, _ = lyap(T[fi] - hstep, X[fi] - hstep * F, refp)
        Y = V0 + lam_flow * W
        Ydot = ((Vp0 + lam_flow * Wp) - (Vm0 + lam_flow * Wm)) / (2 * hstep)
        outside = xn[fi] > delta_flow * (1 + 1e-9)
        nb, ab, w = _flow_violations(Ydot, 1e-7 * (1.0 + np.abs(Y[fi])), outside)
        n_viol += nb
        n_runs_viol += ab
        worst = max(worst, w)
        # jumps
        ji = sol.jump_index
        if len(ji):
            Vj = V0 + lam_jump * W
            dV = Vj[ji] - Vj[ji - 1]
            kinds = np.array(traj.jump_kinds)
            need = np.where(kinds == "h", -jump_h, 0.0)  # resets (B.230): V(G2) - V < 0
            marg = dV - need
            jbad = marg > 1e-9 * (1.0 + np.abs(Vj[ji - 1]))
            n_jumps += len(ji)
            n_jviol += int(jbad.sum())
            n_runs_jviol += int(jbad.any())
            jmargin = max(jmargin, float(np.max(marg)))
            for kd_ in kinds:
                kinds_count[str(kd_)] = kinds_count.get(str(kd_), 0) + 1
        # region the bounds were derived on (flow samples)
        left = False
        if t != "4.2" and (observer or b.disturbance > 0):
            if np.any(ex["ew"][fi] > b.delta_w):
                region["e_w above Delta"] += 1
                left = True
        if observer and t != "4.3" and np.any(ex["eta_eb"][fi] < dq):
            region["eta_eb below delta_q (Assumption 3.5)"] += 1
            left = True
        if t == "3.12" and np.any(ex["eta"][fi] < dq):
            region["eta below delta_q (domain R)"] += 1
            left = True
        n_region += int(left)
        if not hybrid:
            a31 += int(np.any(ex["eta"] <= 0))
        hpos += int(X[-1, 14] * 1.0 > 0)
        inside_idx = np.flatnonzero(xn <= delta)
        if inside_idx.size:
            entered += 1
            if np.all(xn[inside_idx[0]:] <= R * (1 + 1e-9)):
                stayed += 1
        ended += int(xn[-1] <= delta and ok_run)
        max_final = max(max_final, float(xn[-1]))
    details = {"max_Vdot_outside": worst, "lambda": lam, "t_final": t_final, "dt": dt, "solver": "RK4",
               "record_every": record_every, "jump_kinds": kinds_count, "jump_decrease_margin": jmargin,
               "region": region, "solution_failures": fail_msgs, "delta_flow": delta_flow,
               "lyapunov": {"4.1": "B.173 (jumps), Y = V + lambda W (flows, Corollary 4.2)", "4.2": "B.191",
                            "4.3": "B.204", "3.11": "B.125", "C3.2": "B.125 (k = 0)", "3.12": "B.159"}[t]}
    if hybrid:
        details["runs_ending_h_positive"] = hpos
    if not hybrid:
        details["start_level"] = level
    if not has_res:
        details["ball"] = float(ball)
    return VerifyReport(t, v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, a31, details, n_jumps, n_jviol, n_runs_jviol, n_fail,
                        n_region)


# ---------------------------------------------------------------------------
# Theorem 6.4: translational sliding law (6.19) on the leader-orbit model (2.62)
# ---------------------------------------------------------------------------
def _verify_6_4(gains, b, *, runs, seed, t_final, dt, record_every):
    from ..formation.translational import (
        TranslationalCase,
        TranslationalGains,
        simulate_translational,
        theorem_6_4_bound,
    )
    from ..formation.translational_kernels import translational_rhs as _trans_rhs
    from .api import check

    v = check("6.4", gains, b)
    g = gains
    tg = TranslationalGains(law="sliding", K_p=g.kpt, K_d=g.kdt, gamma=g.gamma_t)
    bd = theorem_6_4_bound(g.m_f, g.kpt, g.kdt, g.gamma_t, b.force)
    has_res = b.force > 0
    delta_flow = float(v.delta)
    delta = delta_flow if has_res else 0.05 * b.pos_err
    R = math.sqrt(bd["sandwich_ratio"]) * delta
    Kp = np.asarray(tg.K_p)
    P = tg.packed()
    z3, z12 = np.zeros(3), np.zeros(12)

    def lyap(Xs, p_d):
        pt = Xs[:, 0:3] - p_d
        s = Xs[:, 3:6] + g.gamma_t * pt
        V = 0.5 * g.m_f * np.sum(s * s, 1) + 0.5 * np.einsum("ij,jk,ik->i", pt, Kp, pt)  # (B.277)
        return V, np.sqrt(np.sum(pt * pt, 1) + np.sum(s * s, 1))

    rng = np.random.default_rng(seed)
    n_viol = n_runs_viol = entered = stayed = ended = 0
    max_final, worst, lyap_err = 0.0, -math.inf, 0.0
    for _k in range(runs):
        c = _unit(rng) * 0.5 * b.force
        Bv = _unit(rng) * 0.5 * b.force
        dist = np.concatenate((c, Bv, rng.uniform(1e-3, 0.1, 3), rng.uniform(0, 2 * np.pi, 3)))
        p_d = np.array([0.0, -1000.0, 500.0])
        pt0 = _unit(rng) * b.pos_err * rng.uniform(0.05, 1.0)
        pdot0 = _unit(rng) * b.vel_err * rng.random()
        case = TranslationalCase(rho0=p_d + pt0, rho_dot0=pdot0, rho_d=p_d, m_f=g.m_f, disturbance=dist)
        traj = simulate_translational(case, tg, t_final, solver="RK4", dt=dt, record_every=record_every)
        el = case.orbit
        T, X = traj.t, traj.x
        args = (P, case.m_f, el.mu, el.a, el.e, case.M0, p_d, dist, z3, z12)
        F = np.array([_trans_rhs(float(tt), xx, *args) for tt, xx in zip(T, X)])
        V, xn = lyap(X, p_d)
        lyap_err = max(lyap_err, float(np.max(np.abs(V - traj.lyapunov()) / (1.0 + np.abs(V)))))
        hstep = 1e-4
        Vdot = (lyap(X + hstep * F, p_d)[0] - lyap(X - hstep * F, p_d)[0]) / (2 * hstep)
        outside = xn > delta_flow * (1 + 1e-9)
        nb, ab, w = _flow_violations(Vdot, 1e-7 * (1.0 + np.abs(V)), outside)
        n_viol += nb
        n_runs_viol += ab
        worst = max(worst, w)
        e, st, en = _ball_entry(xn, delta, R)
        entered += e
        stayed += st
        ended += en
        max_final = max(max_final, float(xn[-1]))
    details = {"max_Vdot_outside": worst, "t_final": t_final, "dt": dt, "solver": "RK4", "record_every": record_every,
               "p_m": bd["p_m"], "sandwich_ratio": bd["sandwich_ratio"], "lyapunov": "B.277",
               "lyapunov_vs_trajectory": lyap_err, "delta_formation_module": bd["delta"]}
    if not has_res:
        details["ball"] = delta
    return VerifyReport("6.4", v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, 0, details)


# ---------------------------------------------------------------------------
# Theorems 6.1 / 6.2: leader-follower attitude synchronization (toolbox.formation.sync)
# ---------------------------------------------------------------------------
def _sync_errors(T, X, refp, sl, sf):
    """Vectorised tracking errors of both bodies (q'_d = identity, omega'_d = 0: q_fd = q_d)."""
    A, f, ph = refp[0:3], refp[3:6], refp[6:9]
    WD = A * np.sin(np.outer(T, f) + ph)
    qd = X[:, 14:18] / np.linalg.norm(X[:, 14:18], axis=1, keepdims=True)
    out = {}
    for name, sl_, i in (("l", sl, 0), ("f", sf, 7)):
        q = X[:, i:i + 4] / np.linalg.norm(X[:, i:i + 4], axis=1, keepdims=True)
        qe = _qmul_v(qd * _CONJ, q)
        ew = X[:, i + 4:i + 7] - _rotT(qe, WD)
        out["q" + name] = qe
        out["ew" + name] = ew
        out["r" + name] = 2.0 * (1.0 - sl_ * qe[:, 0])  # |e_q|^2
        out["T" + name] = 0.5 * sl_ * qe[:, 1:]  # T_e^T e_q (3.6)
        out["eta" + name] = sl_ * qe[:, 0]
    ql = X[:, 0:4] / np.linalg.norm(X[:, 0:4], axis=1, keepdims=True)
    qf = X[:, 7:11] / np.linalg.norm(X[:, 7:11], axis=1, keepdims=True)
    qs = _qmul_v(ql * _CONJ, qf)  # (2.86), the synchronization error (6.1)
    out["q_sync"] = qs
    out["w_sync"] = X[:, 11:14] - _rotT(qs, X[:, 4:7])  # (6.2): omega_f - R^fb_lb omega_l
    out["R_fl_e_lw"] = _rotT(qs, out["ewl"])  # R^fb_lb e_lw
    return out


def _verify_sync(t, gains, b, *, runs, seed, t_final, dt, record_every, eta_min, ball):
    from ..attitude.dynamics import RigidBody
    from ..control.gains import PDPlusGains, SlidingGains
    from ..formation.sync import SyncLoop, sync_rhs as _sync_rhs, simulate_sync
    from .api import check
    from .chapter6 import b254_ball, growth_bound_B248

    v = check(t, gains, b)
    g = gains
    body = RigidBody(b.inertia)
    J = np.asarray(body.J_B, float)
    Ji = np.linalg.inv(J)
    pd = t == "6.1"
    if pd:
        lg, fg = PDPlusGains(g.kp, g.kd), PDPlusGains(g.kfp, g.kfd)
        zeta = growth_bound_B248(g.kfp, g.kfd, J)
        delta = float(ball)
        cm = 0.5 * min(b.j_m, g.kp, g.kfp)
        cM = 0.5 * max(b.j_M, g.kp, g.kfp)
        R = math.sqrt(cM / cm) * delta
        known = True  # Theorem 6.1: the laws (3.14)/(6.6) cancel the (known) disturbances
    else:
        lg, fg = SlidingGains(g.kp, g.kd, g.gamma), SlidingGains(g.kfp, g.kfd, g.gamma_f)
        bb = b254_ball(g, b)
        c = bb["c"]
        c6l, c7l = 0.5 * min(g.kp, b.j_m), 0.5 * max(g.kp, b.j_M)
        c6f, c7f = 0.5 * min(g.kfp, b.j_m), 0.5 * max(g.kfp, b.j_M)
        from .chapter3 import theorem_3_5

        delta_l = float(theorem_3_5(lg, b).delta)
        R_l = math.sqrt(c7l / c6l) * delta_l
        zeta_v = 0.5 * math.sqrt(g.kfp ** 2 + 4 * g.kfd ** 2)
        q_fm = min(g.gamma_f * g.kfp / 8.0, g.kfd)
        q_lm = min(g.gamma * g.kp / 8.0, g.kd)
        delta = (b.disturbance + zeta_v * R_l) / q_fm if q_fm > 0 else math.inf  # chapter6's delta_f
        R = math.sqrt(c7f / c6f) * delta
        known = False
        if delta == 0.0:  # no disturbance: the theorem's residual vanishes; use ``ball``
            delta, R = float(ball), math.sqrt(c7f / c6f) * float(ball)
            delta_l, R_l = float(ball), math.sqrt(c7l / c6l) * float(ball)
    rng = np.random.default_rng(seed)
    rate_max = 0.5 * b.delta_w * math.sqrt(b.j_m / b.j_M)
    n_viol = n_runs_viol = entered = stayed = ended = a31 = 0
    max_final, worst = 0.0, -math.inf
    breakdown = {"leader V": 0, "follower V": 0, "cascade V": 0, "growth bound B.248": 0}
    worst_growth, max_sync = -math.inf, 0.0
    hstep = 1e-5
    for _k in range(runs):
        ref, dist_l = _random_reference_disturbance(rng, b)
        _, dist_f = _random_reference_disturbance(rng, b)
        loop = SyncLoop(leader=body, follower=body, law="pd+" if pd else "sliding", leader_gains=lg,
                        follower_gains=fg, reference=ref, leader_disturbance=dist_l, follower_disturbance=dist_f,
                        disturbance_known=known, leader_sign="+", follower_sign="+")
        wd0 = np.asarray(ref.rate(0.0)[0], float)
        starts = []
        for _b in range(2):  # q_d(0) = identity: q~(0) = q(0)
            eta0 = rng.uniform(eta_min, 1.0)
            q0 = np.concatenate(([eta0], _unit(rng) * math.sqrt(1 - eta0 ** 2)))
            w0 = _unit(rng) * rng.random() * rate_max + _rotT(q0[None], wd0[None])[0]
            starts += [q0, w0]
        traj = simulate_sync(loop, *starts, t_final, solver="RK4", dt=dt, record_every=record_every)
        T, X = traj.t, traj.x
        args = loop._args(1.0, 1.0)
        z7 = np.zeros(7)
        F = np.array([_sync_rhs(float(tt), xx, *args, z7, z7) for tt, xx in zip(T, X)])
        refp = ref.packed()
        E = _sync_errors(T, X, refp, 1.0, 1.0)
        Ep = _sync_errors(T + hstep, X + hstep * F, refp, 1.0, 1.0)
        Em = _sync_errors(T - hstep, X - hstep * F, refp, 1.0, 1.0)

        def quad(e, k):
            return np.einsum("ij,jk,ik->i", e, J, e)

        def lyap(e):
            if pd:  # (B.10) per body
                Vl = 0.5 * (quad(e["ewl"], 0) + g.kp * e["rl"])
                Vf = 0.5 * (quad(e["ewf"], 0) + g.kfp * e["rf"])
                sl, sf = e["ewl"], e["ewf"]
            else:  # (B.31) per body; (B.254) = Vf + c Vl
                sl = e["ewl"] + g.gamma * e["Tl"]
                sf = e["ewf"] + g.gamma_f * e["Tf"]
                Vl = 0.5 * (quad(sl, 0) + g.kp * e["rl"])
                Vf = 0.5 * (quad(sf, 0) + g.kfp * e["rf"])
            x2 = np.sqrt(e["rl"] + np.sum(sl * sl, 1))
            x1 = np.sqrt(e["rf"] + np.sum(sf * sf, 1))
            return Vl, Vf, x1, x2, sl

        Vl, Vf, x1, x2, s_l = lyap(E)
        Vlp, Vfp, _, _, _ = lyap(Ep)
        Vlm, Vfm, _, _, _ = lyap(Em)
        dVl = (Vlp - Vlm) / (2 * hstep)
        dVf = (Vfp - Vfm) / (2 * hstep)
        tol_l = 1e-7 * (1.0 + np.abs(Vl))
        tol_f = 1e-7 * (1.0 + np.abs(Vf))
        if pd:
            bad_l = dVl > tol_l  # (B.10): V_l_dot = -k_d |e_lw|^2 everywhere
            # (B.239)/(B.248): |g(x) x2| = |J^-1 (k_fp T_le^T e_lq + k_fd R^fb_lb e_lw)| <= zeta |x2|
            gx2 = np.linalg.norm((g.kfp * E["Tl"] + g.kfd * E["R_fl_e_lw"]) @ Ji.T, axis=1)
            gm = gx2 - zeta * x2
            bad_g = gm > 1e-12 * (1.0 + zeta * x2)
            worst_growth = max(worst_growth, float(np.max(gm)))
            bad_f = np.zeros_like(bad_l)
            bad_c = np.zeros_like(bad_l)
            xn = np.sqrt(x1 ** 2 + x2 ** 2)
            worst = max(worst, float(np.max(dVl)))
        else:
            out_l = x2 > delta_l * (1 + 1e-9)
            bad_l = out_l & (dVl > tol_l)  # Theorem 3.5 for the leader (B.41)
            # follower (B.249)-(B.253): V_f_dot <= -q_fm |x1|^2 + (beta_d + zeta_V |x2|) |x1|
            thr_f = (b.disturbance + zeta_v * x2) / q_fm
            out_f = x1 > thr_f * (1 + 1e-9)
            bad_f = out_f & (dVf > tol_f)
            Vc = Vf + c * Vl
            dVc = dVf + c * dVl
            xn = np.sqrt(x1 ** 2 + x2 ** 2)
            out_c = xn > bb["delta"] * (1 + 1e-9)
            bad_c = out_c & (dVc > 1e-7 * (1.0 + np.abs(Vc)))  # (B.254) outside its ball (b254_ball)
            bad_g = np.zeros_like(bad_l)
            for o, dv in ((out_l, dVl), (out_f, dVf), (out_c, dVc)):
                if np.any(o):
                    worst = max(worst, float(np.max(dv[o])))
        for key, bad in (("leader V", bad_l), ("follower V", bad_f), ("cascade V", bad_c),
                         ("growth bound B.248", bad_g)):
            breakdown[key] += int(bad.sum())
        nb = int(bad_l.sum() + bad_f.sum() + bad_c.sum() + bad_g.sum())
        n_viol += nb
        n_runs_viol += int(nb > 0)
        a31 += int(np.any(E["etal"] <= 0) or np.any(E["etaf"] <= 0))
        sync = np.sqrt(np.sum(E["q_sync"][:, 1:] ** 2, 1) + np.sum(E["w_sync"] ** 2, 1))
        max_sync = max(max_sync, float(sync[-1]))
        if pd:  # UGAS: x = [x1; x2] enters B_ball, stays in B_R, ends in B_ball (and so do (6.1)-(6.2))
            inside = xn <= delta
            ok_stay = lambda i0: np.all(xn[i0:] <= R * (1 + 1e-9))
            end_ok = xn[-1] <= delta and sync[-1] <= delta
            fin = float(xn[-1])
        else:  # practical: follower in B_delta_f (chapter6), leader in B_delta_l (Theorem 3.5)
            inside = (x1 <= delta) & (x2 <= delta_l)
            ok_stay = lambda i0: np.all(x1[i0:] <= R * (1 + 1e-9)) and np.all(x2[i0:] <= R_l * (1 + 1e-9))
            end_ok = x1[-1] <= delta and x2[-1] <= delta_l
            fin = float(x1[-1])
        idx = np.flatnonzero(inside)
        if idx.size:
            entered += 1
            stayed += int(ok_stay(idx[0]))
        ended += int(end_ok)
        max_final = max(max_final, fin)
    details = {"max_Vdot_outside": worst, "t_final": t_final, "dt": dt, "solver": "RK4", "record_every": record_every,
               "violations": breakdown, "max_final_sync_error": max_sync}
    if pd:
        details.update({"lyapunov": "B.10 (leader, everywhere); growth bound B.248 along the run",
                        "zeta": zeta, "max_growth_margin": worst_growth, "ball": delta,
                        "state": "x = [e_lq, e_lw, e_fq, e_fw]"})
    else:
        details.update({"lyapunov": "B.31 leader (|x2| > delta_l), follower V_f (|x1| > (beta_d + zeta_V |x2|)/q_fm), "
                                    "B.254 V_f + c V_l (|x| > delta_c, chapter6.b254_ball)",
                        "delta_l": delta_l, "R_l": R_l, "R_f": R, "b254": bb, "zeta_V": zeta_v, "q_fm": q_fm,
                        "q_lm": q_lm, "state": "x1 = [e_fq, s_f] (delta = delta_f), x2 = [e_lq, s_l]"})
    return VerifyReport(t, v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, a31, details)


# ---------------------------------------------------------------------------
# Theorem 6.5: translational I^2 / exponential-gain law (6.23)-(6.28)
# ---------------------------------------------------------------------------
def _i2_gains(g, i2):
    """TranslationalGains of (6.23) from the CascadeGains (kpt, kdt, gamma_t = k_i/k_xi) and ``i2``."""
    from ..formation.translational import TranslationalGains

    opts = {"k1": 0.1, "k2": 0.1, "k_xi": None}
    for k, val in dict(i2 or {}).items():
        if k not in opts:
            raise TypeError(f"i2: unknown option {k!r}; expected k1, k2, k_xi")
        opts[k] = val
    k_xi = opts["k_xi"] if opts["k_xi"] is not None else g.kdt ** 2 / (8.0 * g.m_f)
    return TranslationalGains(law="i2-exp", K_p=g.kpt, K_d=g.kdt, k1=float(opts["k1"]), k2=float(opts["k2"]),
                              k_i=g.gamma_t * float(k_xi), k_xi=float(k_xi))


def _verify_6_5(gains, b, *, runs, seed, t_final, dt, record_every, ball, i2):
    from ..formation.translational import TranslationalCase, simulate_translational, theorem_6_5_bound
    from ..formation.translational_kernels import translational_rhs as _trans_rhs
    from .api import check

    v = check("6.5", gains, b)
    g = gains
    tg = _i2_gains(g, i2)
    bd = theorem_6_5_bound(tg, b.force)
    has_res = b.force > 0
    delta_flow = float(v.delta)
    delta = delta_flow if has_res else float(ball)
    R = delta  # (B.287) is exponential: no quadratic sandwich; the theorem's set is B_delta itself
    P = tg.packed()
    z3, z12 = np.zeros(3), np.zeros(12)
    kp, k1, kxi, gam = g.kpt, tg.k1, tg.k_xi, tg.gamma_eff

    def lyap(Xs, p_d, a):
        pt = Xs[:, 0:3] - p_d
        s = Xs[:, 3:6] + gam * pt
        z = Xs[:, 9:12] + gam * Xs[:, 6:9] - a / kxi  # (B.283), the mean a absorbed
        pot = (kp / k1) * np.sum(np.expm1(k1 * pt ** 2), 1) if k1 > 0 else kp * np.sum(pt ** 2, 1)
        V = 0.5 * (pot + g.m_f * np.sum(s * s, 1) + kxi * np.sum(z * z, 1))  # (B.285)
        return V, np.sqrt(np.sum(pt * pt, 1) + np.sum(s * s, 1))

    rng = np.random.default_rng(seed)
    n_viol = n_runs_viol = entered = stayed = ended = 0
    reexit = 0
    max_final, worst, lyap_err = 0.0, -math.inf, 0.0
    tail = 0.8 * t_final
    for _k in range(runs):
        # Assumption 6.4: F_d = a + b(t), |b(t)| <= a_d = bounds.force; the mean |a| <= bounds.force too
        a = _unit(rng) * b.force * rng.random()
        Bv = _unit(rng) * b.force * rng.random()
        dist = np.concatenate((a, Bv, rng.uniform(1e-3, 0.1, 3), rng.uniform(0, 2 * np.pi, 3)))
        p_d = np.array([0.0, -1000.0, 500.0])
        pt0 = _unit(rng) * b.pos_err * rng.uniform(0.05, 1.0)
        pdot0 = _unit(rng) * b.vel_err * rng.random()
        case = TranslationalCase(rho0=p_d + pt0, rho_dot0=pdot0, rho_d=p_d, m_f=g.m_f, disturbance=dist)
        traj = simulate_translational(case, tg, t_final, solver="RK4", dt=dt, record_every=record_every)
        el = case.orbit
        T, X = traj.t, traj.x
        args = (P, case.m_f, el.mu, el.a, el.e, case.M0, p_d, dist, z3, z12)
        F = np.array([_trans_rhs(float(tt), xx, *args) for tt, xx in zip(T, X)])
        V, xn = lyap(X, p_d, a)
        lyap_err = max(lyap_err, float(np.max(np.abs(V - traj.lyapunov()) / (1.0 + np.abs(V)))))
        hstep = 1e-4
        Vdot = (lyap(X + hstep * F, p_d, a)[0] - lyap(X - hstep * F, p_d, a)[0]) / (2 * hstep)
        outside = xn > delta_flow * (1 + 1e-9)
        nb, ab, w = _flow_violations(Vdot, 1e-7 * (1.0 + np.abs(V)), outside)
        n_viol += nb
        n_runs_viol += ab
        worst = max(worst, w)
        inside = xn <= delta
        idx = np.flatnonzero(inside)
        if idx.size:
            entered += 1
            reexit += int(not np.all(inside[idx[0]:]))
            stayed += int(np.all(inside[T >= tail]))  # ||x|| -> B_delta (Barbalat): in B_delta over the tail
        ended += int(xn[-1] <= delta)
        max_final = max(max_final, float(xn[-1]))
    details = {"max_Vdot_outside": worst, "t_final": t_final, "dt": dt, "solver": "RK4", "record_every": record_every,
               "lyapunov": "B.285 (z of B.283)", "q_m": bd["q_m"], "delta_formation_module": bd["delta"],
               "lyapunov_vs_trajectory": lyap_err, "runs_leaving_B_delta_after_entry": reexit,
               "stay_window": (tail, t_final), "i2": {"k1": tg.k1, "k2": tg.k2, "k_i": tg.k_i, "k_xi": kxi},
               "state": "x = [p~, s]"}
    if not has_res:
        details["ball"] = delta
    return VerifyReport("6.5", v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, 0, details)


# ---------------------------------------------------------------------------
# Theorem "8": NSB kinematic loop with the static variable-gain collision avoidance (Section 8.4)
# ---------------------------------------------------------------------------
_NSB_DEFAULTS = {"d": 10.0, "formation_gain": 0.1, "n_obstacles": 2, "separated": True}


def _verify_8(gains, b, *, runs, seed, t_final, dt, ball, nsb):
    from ..guidance.nsb import gain_condition_coefficients, gain_condition_margin
    from .api import check
    from .chapter8 import lambda_o_star

    opts = dict(_NSB_DEFAULTS)
    for k, val in dict(nsb or {}).items():
        if k not in opts:
            raise TypeError(f"nsb: unknown option {k!r}; expected {sorted(opts)}")
        opts[k] = val
    d, lam_f, K = float(opts["d"]), float(opts["formation_gain"]), int(opts["n_obstacles"])
    if not (d > 0 and lam_f > 0 and K >= 0):
        raise ToolboxInputError("nsb", f"needs d > 0, formation_gain > 0, n_obstacles >= 0, got {opts}")
    v = check("8", gains, b)
    g = gains
    gk = (g.kd, g.kd_max, g.kp_max, g.gamma)
    e_p, e_v = b.pos_err, b.vel_err  # the tracking errors (8.58) is designed against (zero in the kinematic loop)
    margin_L = g.lam_o - lambda_o_star(g, b)  # delta_L of the verdict: lambda_o - lambda_o*(task_err)

    def lam_star(s):
        a_, b_, c_ = gain_condition_coefficients(s, e_p, e_v, *gk)
        return (b_ + np.sqrt(b_ * b_ + 4.0 * a_ * c_)) / (2.0 * a_)

    rng = np.random.default_rng(seed)
    starts, goals, obst = np.zeros((runs, 3)), np.zeros((runs, 3)), np.zeros((runs, K + 1, 3))
    for r in range(runs):  # start, goal outside 1.5 d of every obstacle; obstacles near the straight path
        while True:
            gl = _unit(rng) * rng.uniform(2.0 * d, 4.0 * d)
            st = gl + _unit(rng) * rng.uniform(3.0 * d, 6.0 * d)
            u = st - gl
            ob = [np.zeros(3)]  # the leader (origin of F^l)
            for _i in range(K):
                w = _unit(rng)
                w -= (w @ u) / (u @ u) * u
                ob.append(gl + rng.uniform(0.3, 0.7) * u + w / np.linalg.norm(w) * rng.uniform(0.2, 0.8) * d)
            ob = np.array(ob)
            pair = np.linalg.norm(ob[:, None] - ob[None], axis=2) + np.eye(len(ob)) * 1e9
            if opts["separated"] and np.min(pair) <= 2.0 * d:  # one sphere at a time covers the follower
                continue
            if (np.min(np.linalg.norm(ob - st, axis=1)) > 1.5 * d and np.min(np.linalg.norm(ob - gl, axis=1)) > 1.5 * d):
                break
        starts[r], goals[r], obst[r] = st, gl, ob
    n = int(round(t_final / dt))
    Pp = starts.copy()
    ef = np.empty((n + 1, runs))
    act = np.zeros((n + 1, runs), bool)
    so = np.zeros((n + 1, runs))
    lam = np.zeros((n + 1, runs))
    kk = np.full((n + 1, runs), -1)
    dmin = np.full(runs, np.inf)
    vmax = np.zeros(runs)
    q859 = np.full((n + 1, runs), np.inf)
    for k in range(n + 1):
        sf = goals - Pp  # sigma~_f = sigma_fd - sigma_f, J_f = I (8.30)
        ef[k] = np.linalg.norm(sf, axis=1)
        rel = Pp[:, None, :] - obst
        dist = np.linalg.norm(rel, axis=2)
        dmin = np.minimum(dmin, dist.min(1))
        j = np.argmin(dist, 1)
        dj = dist[np.arange(runs), j]
        a_ = dj < d  # static sphere (8.17)
        s_o = np.where(a_, d - dj, 0.0)
        act[k], so[k], kk[k] = a_, s_o, np.where(a_, j, -1)
        vf = lam_f * sf
        vel = vf
        if np.any(a_):
            rh = rel[np.arange(runs), j] / dj[:, None]  # (8.16), J_o = r_hat^T, J_o^+ = r_hat
            ss = np.where(a_, s_o, 1.0)
            lo = lam_star(ss) + margin_L  # (8.60) + delta_L
            lam[k] = np.where(a_, lo, 0.0)
            q859[k] = np.where(a_, gain_condition_margin(lo, ss, e_p, e_v, *gk), np.inf)
            v_act = lo[:, None] * ss[:, None] * rh + vf - rh * np.sum(rh * vf, 1)[:, None]  # (8.50)
            vel = np.where(a_[:, None], v_act, vf)
        if k < n:
            vmax = np.maximum(vmax, np.linalg.norm(vel, axis=1))
            Pp = Pp + dt * vel  # CLIK (8.12), perfect tracking p = p_d (Section 8.4.2)
    tol = 1e-9
    # (8.31)-(8.33)/(8.49): avoidance inactive -> the formation task is the only active one: |s_{k+1}| <= e^{-L dt} |s_k|
    free = ~act[:-1] & ~act[1:]
    bad_f = free & (ef[1:] > np.exp(-lam_f * dt) * ef[:-1] * (1 + tol) + 1e-12)
    # (8.46): the active avoidance task (same static obstacle): s_o_{k+1} <= e^{-lambda_o(t_k) dt} s_o_k
    same = act[:-1] & act[1:] & (kk[:-1] == kk[1:])
    bad_o = same & (so[1:] > np.exp(-lam[:-1] * dt) * so[:-1] * (1 + tol) + 1e-12)
    bad = bad_f | bad_o
    rate_f = np.where(free & (ef[:-1] > 1e-9), -np.log(np.maximum(ef[1:], 1e-300) / np.maximum(ef[:-1], 1e-300)) / dt,
                      np.inf)
    rate_o = np.where(same & (so[1:] > 0), -np.log(np.maximum(so[1:], 1e-300) / np.maximum(so[:-1], 1e-300)) / dt
                      - lam[:-1], np.inf)
    onsets = act[1:] & ~act[:-1]
    viol859 = act & (q859 < 0)
    allowance = d - dt * vmax * (1 + 1e-9)
    collide = dmin < allowance
    inside = ef <= ball
    entered = stayed = 0
    for r in range(runs):
        idx = np.flatnonzero(inside[:, r])
        if idx.size:
            entered += 1
            stayed += int(np.all(inside[idx[0]:, r]))
    ended = int(np.sum(inside[-1]))
    details = {"t_final": t_final, "dt": dt, "solver": "Euler CLIK (8.12), kinematic p = p_d", "ball": float(ball),
               "lyapunov": "8.32/8.41 (primary), 8.47 (secondary, non-conflicting)", "nsb": opts,
               "rate_violations": {"formation (8.31)-(8.33)": int(bad_f.sum()), "avoidance (8.46)": int(bad_o.sum())},
               "min_formation_rate": float(np.min(rate_f)) if np.isfinite(rate_f).any() else math.nan,
               "predicted_formation_rate": lam_f,
               "min_avoidance_rate_excess": float(np.min(rate_o)) if np.isfinite(rate_o).any() else math.nan,
               "activation_onsets": int(onsets.sum()), "active_samples": int(act.sum()),
               "runs_with_activation": int(np.sum(act.any(0))),
               "min_8_59_margin": float(np.min(q859[act])) if act.any() else math.nan,
               "lambda_o_margin_delta_L": margin_L, "min_distance": float(dmin.min()),
               "min_distance_allowance": float(allowance.min()), "collisions": int(collide.sum()),
               "max_Vdot_outside": math.nan}
    details["overlapping_spheres_runs"] = int(sum(
        np.min(np.linalg.norm(o[:, None] - o[None], axis=2) + np.eye(len(o)) * 1e9) <= 2.0 * d for o in obst))
    return VerifyReport("8", v.feasible, tuple(v.failed), runs, seed, float(ball), float(ball), int(bad.sum()),
                        int(np.sum(bad.any(0))), entered, stayed, ended, float(ef[-1].max()), 0, details,
                        int(act.sum()), int(viol859.sum()), int(np.sum(viol859.any(0))), int(collide.sum()), 0)
