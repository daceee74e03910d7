r"""Theorem 6.3 (Section 6.3.1, proof B.21): hybrid leader (4.15)-(4.17) in cascade with the hybrid
relative-attitude follower (6.13)-(6.15).

The proof, condition by condition (readings marked):

* **Leader** (Theorem 4.2 / Corollary 4.3, Appendix B.17): flow matrix ``min{gamma k_q/8, k_w} > 0``
  (B.194), jump decrease ``V(G(x)) - V(x) <= -2 sigma`` on D (B.199), hysteresis ``sigma < k_q``
  ((4.17): otherwise D is empty at ``e_w = 0``), residual ``delta_l = beta_d/q_lm`` (B.41).
* **Leader state bound** (text after (B.264)): ``V_l`` (B.191) ``= 1/2 s^T J_l s + k_q (1 - h eta)``
  does not increase outside ``B_delta_l`` nor over jumps, so ``V_l(t) <= V_max = max{V_0, V_delta}``
  with ``V_0 = 1/2 j_lM (Delta + gamma/2)^2 + 2 k_q`` (initial ``|e_lw| <= Delta``, ``|T^T e| <= 1/2``,
  ``1 - h eta <= 2``) and ``V_delta = 1/2 max{j_lM, k_q} delta_l^2``; hence ``|s_l| <= A = (2 V_max/j_lm)^{1/2}``
  (the thesis states only that such an A exists), ``|e_lw| <= A + gamma/2`` and
  ``|omega_l| <= A_l = beta_w + A + gamma/2`` (as printed).
* **Leader torque** (B.265)-(B.268), re-derived term by term: ``omega_r_dot = R^T w_d_dot - S(e_w) R^T w_d
  - gamma h/4 (eta I + S(eps)) e_w`` with ``|eta I + S(eps)| <= 1``, so
  ``B_ltau = j_lM [beta_w_dot + (beta_w + gamma/4)(A + gamma/2)] + j_lM A_l (beta_w + gamma/2) + k_q/2 + k_w A``.
* **Interconnection** (B.264), (B.269): in ``V_f_dot`` (B.271)-(B.272) it enters as
  ``s_f^T J_f R^fb_lb J_l^-1 (tau_l + tau_ld)`` (reading: the print drops the ``J_f`` of ``V_f``'s
  ``s^T J_f s``; (B.269) prints ``1/j_m``), bounded by ``(j_fM/j_lm)(beta_d + B_ltau)``.  With the
  leader-torque feed-forward only ``(j_fM/j_lm) beta_d`` remains.
* **Follower** (B.270)-(B.275): ``Q_f = diag{gamma_f k_fq/8 I, k_fw I} > 0`` (B.272, Lemma 4.1),
  ``V_f_dot <= -q_fm |x1|^2 + beta_f |x1|`` with ``beta_f = beta_d + (interconnection)`` (B.273),
  ``delta_f = beta_f/q_fm``; jumps (B.274): ``V_f(G) - V_f = 2 h_f (k_fq eta - gamma_f/2 eps^T J_f e_w)
  <= -2 sigma_f`` on D_f (6.14b) (the OCR's fraction is 1/2, re-derived as for (B.199)); hysteresis
  ``sigma_f < k_fq``.
* **Result**: the set (6.16) with ``delta_s = delta_f + delta_l`` (end of B.21) is UAS in the large;
  ``bounds.residual`` (if given) is compared with ``delta_s``.

Both bodies share ``bounds.disturbance`` (Assumption 3.4) and ``w_d, w_d_dot`` (Assumption 3.2);
``bounds.inertia`` is the follower's (``gains.leader_inertia`` the leader's, default the same).

Tight level (:func:`certify_6_3`): the flow matrices at the actual state on ``h eta >= 0``
(``(1 + h eta)/8`` exactly, as :func:`chapter4.certify_4_2`), the interconnection
``max |J_f R J_l^-1 (tau_l(x) + tau_ld)|`` over ``q~_l in S^3``, ``|s_l| <= A``, ``|w_d| <= beta_w``,
``|w_d_dot| <= beta_w_dot``, ``|tau_ld| <= beta_d`` and every relative rotation (NLP multistart on the
law's own torque expression, so it is <= the term-by-term ``B_ltau``), and the tight residuals of
Theorem 3.5's structure (:func:`chapter3.certify_3_5`) for leader and follower.
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from ..control.gains import SlidingGains
from ..symbolic import rotation_matrix, sliding_torque, te_eq
from . import certificate as cert
from .chapter3 import _check_type, _gd, _residual_target, certify_3_5
from .params import Bounds, HybridFormationGains
from .verdict import Condition, Verdict

__all__ = ["theorem_6_3", "certify_6_3", "interconnection_6_3", "leader_torque_casadi"]


def _jl(g: HybridFormationGains, b: Bounds):
    """(J_l, j_lm, j_lM) of the leader."""
    if g.leader_inertia is None:
        return np.asarray(b.inertia, float), b.j_m, b.j_M
    J = np.asarray(g.leader_inertia, float)
    lam = np.linalg.eigvalsh(J)
    return J, float(lam[0]), float(lam[-1])


def interconnection_6_3(g: HybridFormationGains, b: Bounds) -> dict:
    """The closed-form constants of the proof B.21 (module docstring): q_lm, delta_l, V_max, A, A_l,
    B_ltau, the interconnection bound, beta_f, q_fm, delta_f, delta_s."""
    _, jlm, jlM = _jl(g, b)
    q_lm = min(g.gamma * g.kq / 8.0, g.kw)
    q_fm = min(g.gamma_f * g.kfq / 8.0, g.kfw)
    delta_l = b.disturbance / q_lm
    V0 = 0.5 * jlM * (b.delta_w + g.gamma / 2.0) ** 2 + 2.0 * g.kq
    Vd = 0.5 * max(jlM, g.kq) * delta_l ** 2
    Vmax = max(V0, Vd)
    A = math.sqrt(2.0 * Vmax / jlm)
    Ew = A + g.gamma / 2.0
    A_l = b.w_d + Ew
    B_lt = (jlM * (b.w_d_dot + (b.w_d + g.gamma / 4.0) * Ew) + jlM * A_l * (b.w_d + g.gamma / 2.0)
            + g.kq / 2.0 + g.kw * A)
    ratio = b.j_M / jlm
    inter = ratio * (b.disturbance + (0.0 if g.leader_torque_feedforward else B_lt))
    beta_f = b.disturbance + inter
    delta_f = beta_f / q_fm
    return {"q_lm": q_lm, "q_fm": q_fm, "delta_l": delta_l, "V_0": V0, "V_delta": Vd, "V_max": Vmax, "A": A,
            "A_l": A_l, "B_ltau": B_lt, "inertia_ratio": ratio, "interconnection": inter, "beta_f": beta_f,
            "delta_f": delta_f, "delta_s": delta_f + delta_l}


def theorem_6_3(gains: HybridFormationGains, bounds: Bounds) -> Verdict:
    """Theorem 6.3: leader (4.15)-(4.17), follower (6.13)-(6.15); (B.194), (B.199), (B.264)-(B.275)."""
    _check_type(gains, HybridFormationGains, "6.3")
    g, b = gains, bounds
    k = interconnection_6_3(g, b)
    conds = [
        Condition("leader flow decrease matrix positive", "B.194", k["q_lm"], 0.0, "lower",
                  note="min{gamma kq/8, kw} (Theorem 4.2 / Corollary 4.3)"),
        Condition("leader jump decrease", "B.199", -2.0 * g.sigma, 0.0, "upper",
                  note="V_l(G(x)) - V_l(x) <= -2 sigma on D (4.17b)"),
        Condition("leader hysteresis below switching limit", "4.17", g.sigma, g.kq, "upper",
                  note="sigma < kq: otherwise D is empty at e_w = 0"),
        Condition("follower Q positive definite", "B.272", k["q_fm"], 0.0, "lower",
                  note="Q_f = diag{gamma_f kfq/8 I, kfw I} (Lemma 4.1)"),
        Condition("follower jump decrease", "B.274", -2.0 * g.sigma_f, 0.0, "upper",
                  note="V_f(G_f(x1)) - V_f(x1) = 2 h_f (kfq eta - gamma_f/2 eps^T J_f e_w) <= -2 sigma_f "
                       "on D_f (6.14b)"),
        Condition("follower hysteresis below switching limit", "6.14", g.sigma_f, g.kfq, "upper",
                  note="sigma_f < kfq: otherwise D_f is empty at e_fw = 0"),
        Condition("leader state bound A (sup |s_l|)", "B.264", k["A"], math.inf, "upper", required=False,
                  note="V_l(t) <= max{V_0, V_delta}, |s_l| <= sqrt(2 V_max / j_lm)"),
        Condition("leader torque bound B_ltau", "B.268", k["B_ltau"], math.inf, "upper", required=False,
                  note="term-by-term bound of (4.15a) on the leader's sublevel set"),
        Condition("interconnection uniformly bounded", "B.269", k["interconnection"], math.inf, "upper",
                  required=False, note="|J_f R J_l^-1 (tau_l + tau_ld)| <= (j_fM/j_lm)(beta_d + B_ltau)"),
    ] + _residual_target(k["delta_s"], b, "B.273")
    notes = (f"delta_l = {k['delta_l']:.6g} (B.41), delta_f = beta_f/q_fm = {k['delta_f']:.6g} (B.273), "
             f"delta_s = delta_f + delta_l = {k['delta_s']:.6g} (6.16)",
             "(B.269)/(B.273) read with the J_f of V_f: bound (j_fM/j_lm)(beta_d + B_ltau); the print has 1/j_m",
             "Lemma 4.1 needs h eta >= 0; exact ratio (1 + h eta)/8 (see tests/proofs)")
    if g.leader_torque_feedforward:
        notes += ("leader-torque feed-forward: the interconnection is the leader's disturbance only",)
    return Verdict("6.3", "hybrid leader-follower attitude (4.15)-(4.17), (6.13)-(6.15)", tuple(conds),
                   delta=k["delta_s"], delta_equation="B.273", gains=_gd(g), bounds=b.to_dict(), notes=notes)


def leader_torque_casadi(g: HybridFormationGains, J_l, q, s, wd, wdd):
    """tau_l of (4.15a) (h = +1) as a CasADi expression of the error quaternion q~ (unit), s_lh and
    the desired-frame w_d, w_d_dot: the symbolic layer's :func:`toolbox.symbolic.sliding_torque`
    (``J omega_r_dot - S(J omega) omega_r - k_q T^T e - k_w s``) at ``e_w = s - gamma T^T e``."""
    J = ca.DM(np.asarray(J_l, float))
    Rt = rotation_matrix(q).T  # desired frame -> body
    w_d = Rt @ wd
    e_w = s - g.gamma * te_eq(q, 1.0)
    wdot_d = Rt @ wdd - ca.cross(e_w, w_d)
    p = ca.DM.zeros(10)
    p[0], p[1], p[8] = g.kq, g.kw, g.gamma
    return sliding_torque(p, 1.0, J, q, e_w, w_d, wdot_d)


def certify_6_3(gains: HybridFormationGains, bounds: Bounds, v: Verdict, *, seed=0, n_samples=3000, n_starts=6):
    """Tight level of Theorem 6.3 (module docstring); ``v`` is the closed-form verdict."""
    g, b = gains, bounds
    k = interconnection_6_3(g, b)
    J_l, jlm, _ = _jl(g, b)
    Jli = ca.DM(np.linalg.inv(J_l))
    certs = []

    def flow(name, gk, kw):
        def build(sym):
            eta = sym["q"][0]
            return ca.diag(ca.vertcat(gk * (1 + eta) / 8.0 * ca.DM.ones(4), kw * ca.DM.ones(3)))
        return cert.min_eig_over_region(name, build, [("quat", "q", 0.0)], n_samples=min(n_samples, 1000),
                                        n_starts=n_starts, seed=seed)

    c_lq = flow("leader flow matrix Q(x) (B.194)", g.gamma * g.kq, g.kw)
    c_fq = flow("follower flow matrix Q_f(x) (B.272)", g.gamma_f * g.kfq, g.kfw)
    certs += [c_lq, c_fq]
    # unit balls scaled by the bounds (IPOPT's tolerances are absolute: keep the variables O(1))
    region = [("quat", "q", -1.0), ("ball", "s", 1.0, 3), ("ball", "wd", 1.0, 3), ("ball", "wdd", 1.0, 3),
              ("ball", "d", 1.0, 3)]
    def build(sym):
        d = b.disturbance * sym["d"]
        if g.leader_torque_feedforward:
            return Jli @ d
        return Jli @ (leader_torque_casadi(g, J_l, sym["q"], k["A"] * sym["s"], b.w_d * sym["wd"],
                                           b.w_d_dot * sym["wdd"]) + d)
    # max over the relative rotation of |J_f R y| is j_fM |y|: the NLP runs on y = J_l^-1 (tau_l + tau_ld)
    c_g, y_max = cert.max_norm_over_region("interconnection max |J_f R J_l^-1 (tau_l + tau_ld)| (B.264)", build,
                                           region, None, seed=seed, n_samples=n_samples, n_starts=n_starts)
    inter_t = b.j_M * y_max
    c_g = replace(c_g, margin=inter_t, info=dict(c_g.info, j_fM=b.j_M, y_max=y_max))
    certs.append(c_g)
    c_l, dl_t = certify_3_5(SlidingGains(g.kq, g.kw, g.gamma), b, seed=seed, n_starts=n_starts)
    c_f, df_t = certify_3_5(SlidingGains(g.kfq, g.kfw, g.gamma_f), replace(b, disturbance=b.disturbance + inter_t),
                            seed=seed, n_starts=n_starts)
    certs += [replace(c_l, name="leader tight residual (B.41)"),
              replace(c_f, name="follower tight residual (B.273), disturbance beta_d + interconnection*")]
    ds_t = dl_t + df_t
    others = [c for c in v.conditions if c.required and c.name != "residual below target"]
    ok = (all(c.holds for c in others) and c_lq.margin > 0 and c_fq.margin > 0
          and (b.residual is None or ds_t <= b.residual))
    cons = {"residual_ratio": (v.delta / ds_t) if ds_t > 0 else (1.0 if v.delta == 0 else math.nan),
            "interconnection_closed": k["interconnection"], "interconnection_tight": inter_t,
            "interconnection_ratio": (k["interconnection"] / inter_t) if inter_t > 0 else math.nan,
            "delta_leader_tight": dl_t, "delta_follower_tight": df_t,
            "tight_feasible": bool(ok and all(c.certified for c in certs))}
    return replace(v, certificates=tuple(certs), delta_tight=ds_t, conservatism=cons)
