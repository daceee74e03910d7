"""Simulation checks of the Chapter 6 and Chapter 8 theorems: seeded runs in each theorem's region.

Theorems 6.1/6.2 (attitude synchronization), 6.4 and 6.5 (translational laws) and the NSB
conditions of Chapter 8; :func:`toolbox.conditions.verify.verify` dispatches here.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ToolboxInputError
from .verify_common import (
    _CONJ,
    VerifyReport,
    _ball_entry,
    _flow_violations,
    _qmul_v,
    _random_reference_disturbance,
    _rotT,
    _unit,
)


# ---------------------------------------------------------------------------
# Theorems 6.4 and 6.5: one seeded run of (2.62) and its flow-violation tally
# ---------------------------------------------------------------------------
def _translational_run(case, tg, lyap, delta_flow, tally, *, t_final, dt, record_every):
    """Simulate ``case`` with ``tg`` (RK4), tally where the proof's V grows outside |x| > delta_flow.

    ``lyap(X) -> (V, |x|)`` is the theorem's Lyapunov function and state norm, x = [p~, s];
    dV/dt along the closed-loop flow (2.62) is the central difference of V along F(t, x) with
    step 1e-4, tolerance 1e-7 (1 + |V|).  ``tally`` (keys n_viol, n_runs_viol, worst, lyap_err)
    is updated in place; ``lyap_err`` is the largest relative gap between ``lyap`` and the
    trajectory's own :meth:`~toolbox.formation.translational.TranslationalTrajectory.lyapunov`.
    Returns (t, |x|) of the run.
    """
    from ..formation.translational import simulate_translational
    from ..formation.translational_kernels import translational_rhs

    traj = simulate_translational(case, tg, t_final, solver="RK4", dt=dt, record_every=record_every)
    el = case.orbit
    T, X = traj.t, traj.x
    args = (tg.packed(), case.m_f, el.mu, el.a, el.e, case.M0, case.rho_d, case.disturbance, np.zeros(3),
            np.zeros(12))
    F = np.array([translational_rhs(float(tt), xx, *args) for tt, xx in zip(T, X)])
    V, xn = lyap(X)
    tally["lyap_err"] = max(tally["lyap_err"], float(np.max(np.abs(V - traj.lyapunov()) / (1.0 + np.abs(V)))))
    hstep = 1e-4
    Vdot = (lyap(X + hstep * F)[0] - lyap(X - hstep * F)[0]) / (2 * hstep)
    outside = xn > delta_flow * (1 + 1e-9)
    nb, ab, w = _flow_violations(Vdot, 1e-7 * (1.0 + np.abs(V)), outside)
    tally["n_viol"] += nb
    tally["n_runs_viol"] += ab
    tally["worst"] = max(tally["worst"], w)
    return T, xn


def _new_tally() -> dict:
    return {"n_viol": 0, "n_runs_viol": 0, "worst": -math.inf, "lyap_err": 0.0}


# ---------------------------------------------------------------------------
# Theorem 6.4: translational sliding law (6.19) on the leader-orbit model (2.62)
# ---------------------------------------------------------------------------
def _verify_6_4(gains, b, *, runs, seed, t_final, dt, record_every):
    from ..formation.translational import TranslationalCase, TranslationalGains, theorem_6_4_bound
    from .theorems import check

    v = check("6.4", gains, b)
    g = gains
    tg = TranslationalGains(law="sliding", K_p=g.kpt, K_d=g.kdt, gamma=g.gamma_t)
    bd = theorem_6_4_bound(g.m_f, g.kpt, g.kdt, g.gamma_t, b.force)
    has_res = b.force > 0
    delta_flow = float(v.delta)
    delta = delta_flow if has_res else 0.05 * b.pos_err
    R = math.sqrt(bd["sandwich_ratio"]) * delta
    Kp = np.asarray(tg.K_p)

    def lyap(Xs, p_d):
        pt = Xs[:, 0:3] - p_d
        s = Xs[:, 3:6] + g.gamma_t * pt
        V = 0.5 * g.m_f * np.sum(s * s, 1) + 0.5 * np.einsum("ij,jk,ik->i", pt, Kp, pt)  # (B.277)
        return V, np.sqrt(np.sum(pt * pt, 1) + np.sum(s * s, 1))

    rng = np.random.default_rng(seed)
    tally = _new_tally()
    entered = stayed = ended = 0
    max_final = 0.0
    for _k in range(runs):
        c = _unit(rng) * 0.5 * b.force
        Bv = _unit(rng) * 0.5 * b.force
        dist = np.concatenate((c, Bv, rng.uniform(1e-3, 0.1, 3), rng.uniform(0, 2 * np.pi, 3)))
        p_d = np.array([0.0, -1000.0, 500.0])
        pt0 = _unit(rng) * b.pos_err * rng.uniform(0.05, 1.0)
        pdot0 = _unit(rng) * b.vel_err * rng.random()
        case = TranslationalCase(rho0=p_d + pt0, rho_dot0=pdot0, rho_d=p_d, m_f=g.m_f, disturbance=dist)
        _, xn = _translational_run(case, tg, lambda Xs: lyap(Xs, p_d), delta_flow, tally, t_final=t_final, dt=dt,
                                   record_every=record_every)
        e, st, en = _ball_entry(xn, delta, R)
        entered += e
        stayed += st
        ended += en
        max_final = max(max_final, float(xn[-1]))
    details = {"max_Vdot_outside": tally["worst"], "t_final": t_final, "dt": dt, "solver": "RK4",
               "record_every": record_every, "p_m": bd["p_m"], "sandwich_ratio": bd["sandwich_ratio"],
               "lyapunov": "B.277", "lyapunov_vs_trajectory": tally["lyap_err"], "delta_formation_module": bd["delta"]}
    if not has_res:
        details["ball"] = delta
    return VerifyReport("6.4", v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), tally["n_viol"],
                        tally["n_runs_viol"], entered, stayed, ended, max_final, 0, details)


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
    from .theorems import check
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
    from ..formation.translational import TranslationalCase, theorem_6_5_bound
    from .theorems import check

    v = check("6.5", gains, b)
    g = gains
    tg = _i2_gains(g, i2)
    bd = theorem_6_5_bound(tg, b.force)
    has_res = b.force > 0
    delta_flow = float(v.delta)
    delta = delta_flow if has_res else float(ball)
    R = delta  # (B.287) is exponential: no quadratic sandwich; the theorem's set is B_delta itself
    kp, k1, kxi, gam = g.kpt, tg.k1, tg.k_xi, tg.gamma_eff

    def lyap(Xs, p_d, a):
        pt = Xs[:, 0:3] - p_d
        s = Xs[:, 3:6] + gam * pt
        z = Xs[:, 9:12] + gam * Xs[:, 6:9] - a / kxi  # (B.283), the mean a absorbed
        pot = (kp / k1) * np.sum(np.expm1(k1 * pt ** 2), 1) if k1 > 0 else kp * np.sum(pt ** 2, 1)
        V = 0.5 * (pot + g.m_f * np.sum(s * s, 1) + kxi * np.sum(z * z, 1))  # (B.285)
        return V, np.sqrt(np.sum(pt * pt, 1) + np.sum(s * s, 1))

    rng = np.random.default_rng(seed)
    tally = _new_tally()
    entered = stayed = ended = reexit = 0
    max_final = 0.0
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
        T, xn = _translational_run(case, tg, lambda Xs: lyap(Xs, p_d, a), delta_flow, tally, t_final=t_final,
                                   dt=dt, record_every=record_every)
        inside = xn <= delta
        idx = np.flatnonzero(inside)
        if idx.size:
            entered += 1
            reexit += int(not np.all(inside[idx[0]:]))
            stayed += int(np.all(inside[T >= tail]))  # ||x|| -> B_delta (Barbalat): in B_delta over the tail
        ended += int(xn[-1] <= delta)
        max_final = max(max_final, float(xn[-1]))
    details = {"max_Vdot_outside": tally["worst"], "t_final": t_final, "dt": dt, "solver": "RK4",
               "record_every": record_every, "lyapunov": "B.285 (z of B.283)", "q_m": bd["q_m"],
               "delta_formation_module": bd["delta"], "lyapunov_vs_trajectory": tally["lyap_err"],
               "runs_leaving_B_delta_after_entry": reexit,
               "stay_window": (tail, t_final), "i2": {"k1": tg.k1, "k2": tg.k2, "k_i": tg.k_i, "k_xi": kxi},
               "state": "x = [p~, s]"}
    if not has_res:
        details["ball"] = delta
    return VerifyReport("6.5", v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), tally["n_viol"],
                        tally["n_runs_viol"], entered, stayed, ended, max_final, 0, details)


# ---------------------------------------------------------------------------
# Theorem "8": NSB kinematic loop with the static variable-gain collision avoidance (Section 8.4)
# ---------------------------------------------------------------------------
#: ``reconfigurations``: also run that many seeded closed-loop random reconfigurations ((8.7) on the
#: plant (8.1)-(8.5), :func:`toolbox.conditions.chapter8.verify_reconfigurations`) and report their
#: minimum distances against d in ``details["reconfigurations"]`` (0: the kinematic check only)
_NSB_DEFAULTS = {"d": 10.0, "formation_gain": 0.1, "n_obstacles": 2, "separated": True, "reconfigurations": 0}


def _verify_8(gains, b, *, runs, seed, t_final, dt, ball, nsb):
    from ..guidance.nsb import gain_condition_coefficients, gain_condition_margin
    from .theorems import check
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
    n_rec = opts["reconfigurations"]
    if isinstance(n_rec, bool) or int(n_rec) != n_rec or n_rec < 0:
        raise ToolboxInputError("nsb.reconfigurations", f"must be a non-negative integer, got {n_rec!r}")
    if n_rec:
        from .chapter8 import verify_reconfigurations

        details["reconfigurations"] = verify_reconfigurations(gains, runs=int(n_rec), seed=seed, d=d)
    return VerifyReport("8", v.feasible, tuple(v.failed), runs, seed, float(ball), float(ball), int(bad.sum()),
                        int(np.sum(bad.any(0))), entered, stayed, ended, float(ef[-1].max()), 0, details,
                        int(act.sum()), int(viol859.sum()), int(np.sum(viol859.any(0))), int(collide.sum()), 0)
