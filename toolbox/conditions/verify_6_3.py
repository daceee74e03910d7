r"""Simulation check of Theorem 6.3: seeded random cases through the formation simulator
:func:`toolbox.formation.rotational.simulate_formation_attitude` (compiled RK4 with (t, j) semantics).

Per run: a random leader reference and relative reference (``|w_d| <= beta_w``, ``|w_d_dot| <= beta_w_dot``),
independent disturbances per body (``|tau_d| <= beta_d``), leader and relative attitude uniform on
S^3, ``h_l0, h_f0 = +-1`` at random (states in D jump at t0), rate errors ``|e_w(0)| <= Delta``.
Checked along the solution (the Lyapunov functions of the system, (B.191) and (B.270)):

* flows, leader: ``V_l`` nonincreasing where ``|x2| > delta_l`` (B.194/B.41; everywhere without a
  disturbance);
* flows, follower, pointwise (B.271)-(B.272) without Lemma 4.1:
  ``V_f_dot <= -k_fw |s_f|^2 - gamma_f k_fq |eps_f|^2/4 + |s_f| (|tau_fd| + |Upsilon_l|)``,
  ``Upsilon_l = J_f R^fb_lb J_l^-1 (tau_l + tau_ld)`` evaluated at the sample (derivative by a central
  difference along the exact flow map);
* the interconnection bound (B.269): ``|Upsilon_l| <=`` the closed-form bound at every sample;
* jumps (B.199), (B.274): each jump of h_l decreases V_l by at least ``2 sigma``, each jump of h_f
  decreases V_f by at least ``2 sigma_f``; every run passes :func:`toolbox.sim.hybrid.check_solution`;
* the set (6.16): ``|(x1, x2)|`` enters ``B_delta_s``, stays and ends there (``ball`` when ``delta_s = 0``).
"""

from __future__ import annotations

import math

import numpy as np

from .verify_common import VerifyReport, _random_reference_disturbance, _rotT, _unit

__all__ = ["verify_6_3"]


def verify_6_3(gains, b, *, runs, seed, t_final, dt, record_every, ball=0.05):
    from ..attitude.dynamics import RigidBody
    from ..core.quaternion import qconj, qmul, rotation_matrix
    from ..errors import SimulationError
    from ..formation.rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude
    from ..sim.hybrid import check_solution
    from .chapter6_hybrid import interconnection_6_3
    from .theorems import check

    v = check("6.3", gains, b)
    g = gains
    k = interconnection_6_3(g, b)
    Jf = np.asarray(b.inertia, float)
    Jl = Jf if g.leader_inertia is None else np.asarray(g.leader_inertia, float)
    Jli = np.linalg.inv(Jl)
    gl = HybridSyncGains(g.kq, g.kw, g.gamma, g.sigma)
    gf = HybridSyncGains(g.kfq, g.kfw, g.gamma_f, g.sigma_f)
    delta_l, delta_s = k["delta_l"], k["delta_s"]
    if delta_s == 0.0:  # no residual (no disturbance, leader-torque feed-forward): the set (6.16) is the origin
        delta_s = float(ball)
    rng = np.random.default_rng(seed)
    n_viol = n_runs_viol = entered = stayed = ended = 0
    n_jumps = n_jviol = n_runs_jviol = n_fail = 0
    breakdown = {"leader V_l (B.194)": 0, "follower V_f pointwise (B.272)": 0, "interconnection (B.269)": 0}
    worst_l = worst_f = -math.inf
    max_inter, jmargin, max_final = 0.0, -math.inf, 0.0
    jump_counts = {"leader": 0, "follower": 0}
    hstep = 1e-5
    for _r in range(runs):
        ref, dist_l = _random_reference_disturbance(rng, b)
        rref, dist_f = _random_reference_disturbance(rng, b)
        system = FormationAttitudeSystem(RigidBody(Jl), RigidBody(Jf), gl, gf, ref, rref, dist_l, dist_f,
                                         leader_torque_feedforward=g.leader_torque_feedforward)
        q_l0, q_r0 = _unit(rng, 4), _unit(rng, 4)
        wd0 = np.asarray(ref.rate(0.0)[0], float)
        wr0 = np.asarray(rref.rate(0.0)[0], float)
        w_l0 = _unit(rng) * rng.random() * b.delta_w + _rotT(q_l0[None], wd0[None])[0]  # q_d(0) = identity
        w_r0 = _unit(rng) * rng.random() * b.delta_w + _rotT(q_r0[None], wr0[None])[0]
        h0 = [int(x) for x in rng.choice((-1, 1), 2)]
        try:
            run = simulate_formation_attitude(system, q_l0, w_l0, q_r0, w_r0, t_final, h_l0=h0[0], h_f0=h0[1],
                                              solver="RK4", dt=dt, record_every=record_every, check=False)
        except SimulationError:
            n_fail += 1
            continue
        sol = run.solution
        sysr = run.system
        n_fail += int(not check_solution(sysr, sol, jump_tol=1e-12).ok)
        T, X, jj = sol.t, sol.x, sol.j
        V = run.lyapunov()
        qtl, e_lw, qtf, e_fw = run.errors()
        hl, hf = X[:, 22], X[:, 23]
        s_l = e_lw + 0.5 * g.gamma * hl[:, None] * qtl[:, 1:]
        s_f = e_fw + 0.5 * g.gamma_f * hf[:, None] * qtf[:, 1:]
        x2 = np.sqrt(2.0 * (1.0 - hl * qtl[:, 0]) + np.sum(s_l * s_l, 1))
        x1 = np.sqrt(2.0 * (1.0 - hf * qtf[:, 0]) + np.sum(s_f * s_f, 1))
        nxt = np.zeros(len(T), bool)
        nxt[:-1] = jj[1:] > jj[:-1]
        fi = np.flatnonzero(~nxt)
        F = np.array([sysr.flow_map(T[i], X[i]) for i in fi])
        Vp = np.array([sysr.lyapunov(T[i] + hstep, X[i] + hstep * f) for i, f in zip(fi, F)])
        Vm = np.array([sysr.lyapunov(T[i] - hstep, X[i] - hstep * f) for i, f in zip(fi, F)])
        dV = (Vp - Vm) / (2 * hstep)
        # interconnection and disturbances at the flow samples
        ups = np.empty(len(fi))
        tfd = np.empty(len(fi))
        for n, i in enumerate(fi):
            tau_l, _ = sysr.torques(T[i], X[i])
            q = X[i, 0:4]
            R = rotation_matrix(qmul(qconj(q), X[i, 7:11])).T
            u = tau_l * (0.0 if g.leader_torque_feedforward else 1.0) + dist_l(float(T[i]))
            ups[n] = np.linalg.norm(Jf @ (R @ (Jli @ u)))
            tfd[n] = np.linalg.norm(dist_f(float(T[i])))
        tol_l = 1e-6 * (1.0 + np.abs(V[fi, 0]))
        tol_f = 1e-6 * (1.0 + np.abs(V[fi, 1]))
        out_l = x2[fi] > delta_l * (1 + 1e-9)
        bad_l = out_l & (dV[:, 0] > tol_l)
        sf2 = np.sum(s_f[fi] ** 2, 1)
        bound_f = (-g.kfw * sf2 - g.gamma_f * g.kfq * np.sum(qtf[fi, 1:] ** 2, 1) / 4.0
                   + np.sqrt(sf2) * (tfd + ups))
        bad_f = dV[:, 1] > bound_f + tol_f
        bad_i = ups > k["interconnection"] * (1 + 1e-9)
        worst_l = max(worst_l, float(np.max(dV[out_l, 0])) if np.any(out_l) else -math.inf)
        worst_f = max(worst_f, float(np.max(dV[:, 1] - bound_f)))
        max_inter = max(max_inter, float(np.max(ups)))
        for key, bad in zip(breakdown, (bad_l, bad_f, bad_i)):
            breakdown[key] += int(bad.sum())
        nb = int(bad_l.sum() + bad_f.sum() + bad_i.sum())
        n_viol += nb
        n_runs_viol += int(nb > 0)
        # jumps: V(G(x)) - V(x) <= -2 sigma for the body whose h flipped
        ji = np.asarray(sol.jump_index, int)
        jbad_run = False
        for i in ji:
            for col, hidx, sig, name in ((0, 22, g.sigma, "leader"), (1, 23, g.sigma_f, "follower")):
                if X[i, hidx] != X[i - 1, hidx]:
                    n_jumps += 1
                    jump_counts[name] += 1
                    marg = (V[i, col] - V[i - 1, col]) + 2.0 * sig
                    jmargin = max(jmargin, float(marg))
                    if marg > 1e-9 * (1.0 + abs(V[i - 1, col])):
                        n_jviol += 1
                        jbad_run = True
        n_runs_jviol += int(jbad_run)
        xn = np.sqrt(x1 ** 2 + x2 ** 2)
        idx = np.flatnonzero(xn <= delta_s)
        if idx.size:
            entered += 1
            stayed += int(np.all(xn[idx[0]:] <= delta_s * (1 + 1e-9)))
        ended += int(xn[-1] <= delta_s)
        max_final = max(max_final, float(xn[-1]))
    details = {"t_final": t_final, "dt": dt, "solver": "RK4 (t, j)", "record_every": record_every,
               "lyapunov": "V_l (B.191) flows outside delta_l, V_f (B.270) pointwise (B.272), jumps (B.199)/(B.274)",
               "violations": breakdown, "max_leader_Vdot_outside": worst_l,
               "max_follower_Vdot_minus_bound": worst_f, "max_interconnection": max_inter,
               "interconnection_bound": k["interconnection"], "jump_decrease_margin": jmargin,
               "jumps_by_body": jump_counts, "delta_l": delta_l, "delta_f": k["delta_f"],
               "state": "x1 = [e_fhq, s_fh], x2 = [e_lhq, s_lh]", "ball": delta_s,
               "max_Vdot_outside": max(worst_l, worst_f)}
    return VerifyReport("6.3", v.feasible, tuple(v.failed), runs, seed, float(delta_s), float(delta_s), n_viol,
                        n_runs_viol, entered, stayed, ended, max_final, 0, details, n_jumps, n_jviol, n_runs_jviol,
                        n_fail)
