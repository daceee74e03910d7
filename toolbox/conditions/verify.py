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

=========  ===============================================  =========================================
theorem    simulated law, x                                 Lyapunov function checked
=========  ===============================================  =========================================
3.5        sliding (3.17), [e_q; s]                         V (B.31)
3.9, C3.1  PD+ family, [e_q; e_w]                           Y = V + lambda W (B.83)/(B.101)
3.10       nonlinear-gain PD+, [e_q; e_w]                   Y (B.101)
3.11       output-feedback-exp (3.27)-(3.29),               V + lambda W of (B.125) (exponential
           [e_q; e_w; e_eq; e_ew]                           potentials), lambda of :func:`check`
C3.2       output-feedback (3.30)-(3.32), same x            (B.125) with k1 = k2 = k3 = 0
3.12       as 3.11 on the restricted domain R               (B.159); runs start in R (eta, eta_e >=
                                                            delta_q, |e_w| < Delta)
4.1        hybrid PD+ (4.14), [e_hq; e_w]                   flows: V (B.173) (no disturbance) or
                                                            Y = V + lambda W (Corollary 4.2, flow
                                                            conditions of Theorem 3.9); jumps: V,
                                                            ``V(G) - V <= -2 sigma k_p`` (B.177)
4.2        hybrid sliding (4.19), [e_hq; s_h]               V (B.191); jumps ``<= -2 sigma`` (B.199)
4.3        hybrid controller-observer (4.29)-(4.38),        V + lambda W (B.204), lambda of
           [e_hq; e_w; e_eq; e_ew]                          :func:`check` (also used in D1 (4.32));
                                                            h jumps ``<= -2 sigma k_p`` (B.231),
                                                            observer resets ``< 0`` (B.230)
6.3        hybrid leader (4.15)-(4.17), follower            flows: V_l (B.191) outside delta_l, V_f
           (6.13)-(6.15) (rotational.py),                  pointwise (B.272) with the sampled
           x1 = [e_fhq; s_fh], x2 = [e_lhq; s_lh]           interconnection, which must stay below
                                                            (B.269); jumps ``<= -2 sigma`` (B.199),
                                                            (B.274); set (6.16) ``B_delta_s``
                                                            (:mod:`~toolbox.conditions.verify_6_3`)
6.4        translational sliding (6.19), [p~; s]            V_t (B.277), ``delta = sigma/p_m`` (B.281)
6.1        leader PD+ (3.14), follower (6.6) (sync.py),     leader V_l (B.10) nonincreasing everywhere;
           [e_lq; e_lw; e_fq; e_fw]                         growth bound (B.248) ``|g(x) x2| <= zeta |x2|``
                                                            at every sample (counted as flow violations);
                                                            UGAS: enters/stays/ends in ``ball``
6.2        leader sliding (3.17), follower (6.7),           leader V_l (B.31) for ``|x2| > delta_l``;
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
=========  ===============================================  =========================================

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
from dataclasses import replace

import numpy as np

from ..errors import ToolboxInputError
from .verify_formation import _verify_6_4, _verify_sync, _verify_6_5, _verify_8
from .verify_6_3 import verify_6_3
from .verify_common import (
    VerifyReport,
    _CONJ,
    _ball_entry,
    _flow_violations,
    _qmul1,
    _qmul_v,
    _random_reference_disturbance,
    _rotT,
    _unit,
)

__all__ = ["verify", "VerifyReport", "VERIFIABLE"]

#: theorems :func:`verify` simulates
VERIFIABLE = ("3.5", "C3.1", "3.9", "3.10", "3.11", "C3.2", "3.12", "4.1", "4.2", "4.3", "6.1", "6.2", "6.3", "6.4", "6.5",
              "8")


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
    ``t_final``/``dt``/``record_every``: 6.1/6.2 60/0.05/4, 6.3 30/0.02/5, 6.5 150/0.1/10, 8 150/0.05.
    """
    from .theorems import theorem_id as _theorem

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
    elif t == "6.3":
        d = (30.0, 0.02, 5)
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
    if t == "6.3":  # toolbox.conditions.verify_6_3 (hybrid formation attitude)
        return verify_6_3(gains, bounds, runs=runs, seed=seed, t_final=t_final, dt=dt, record_every=record_every,
                          ball=ball)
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
    from .theorems import check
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
# Chapter 4 hybrid laws and the Section 3.4 output-feedback laws (hybrid engine, compiled RK4)
# ---------------------------------------------------------------------------
def _verify_attitude_hybrid(t, gains, b, *, runs, seed, t_final, dt, record_every, eta_min, ball):
    from ..attitude.dynamics import RigidBody
    from ..control import hybrid as hc
    from ..core.laws import reference_rate as _reference_rate
    from ..sim.hybrid import Termination, check_solution
    from ..sim.hybrid_attitude import simulate_hybrid_attitude
    from .theorems import check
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


