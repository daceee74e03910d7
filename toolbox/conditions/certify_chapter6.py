r"""Tight certificates of the Chapter 6 theorems 6.1, 6.2, 6.4, 6.5 (and 6.3, from
:mod:`toolbox.conditions.chapter6_hybrid`): the worst case of each closed-form bound over the
compact region, by CasADi/IPOPT multistart plus seeded sampling, each rechecked in NumPy
against an exact reduction.

* **6.1** (B.248): the growth constant of the interconnection ``g(x) = J^-1 [k_fp T_le^T, k_fd R^fb_lb]``
  (B.239).  Tight: ``zeta* = max_x ||g(x)||_2`` over ``eta~_l >= 0`` and every relative rotation
  ``R`` (NLP on ``lambda_min(-g g^T)``).  Exactly ``zeta* = (k_fp^2 + 4 k_fd^2)^{1/2} / (2 j_m)``
  because ``T^T T = I/4`` and ``R R^T = I``; the closed form uses ``||J^-1||_F >= ||J^-1||_2 = 1/j_m``,
  so ``zeta* <= zeta`` always.  The other conditions (positivity) are already exact.
* **6.2** (B.249)-(B.258): the leader's tight residual is Theorem 3.5's
  (:func:`chapter3.certify_3_5`); the follower sees ``s_f^T (tau_d + k_fq T_le^T e_lq + k_fw R s_l)``
  in ``V_f_dot`` ((B.249), ``J^-1`` cancels) with ``zeta_V* = max ||[k_fq T^T, k_fw R]||`` (NLP;
  exactly ``(k_fq^2 + 4 k_fw^2)^{1/2}/2``, the closed form), so once the leader is in its tight
  ball ``|x2| <= R_l*`` the follower's tight residual is Theorem 3.5's with the disturbance
  ``beta_d + zeta_V R_l*``.  ``Q_f(x) = diag{gamma_f k_fq (1 + eta)/8 I_4, k_fw I_3}`` on ``eta >= 0``
  (Lemma 3.1 exactly) is certified as in Theorem 4.2.  All tight residuals are <= the closed ones.
* **6.4** (B.278)-(B.282): ``V_dot = -k_d |s|^2 - gamma k_p |p~|^2 + s^T F`` exactly (``C_t``
  skew-symmetric), with ``|F| <= sigma``; the closed form bounds ``s^T F <= sigma |x|``.  Tight:
  ``delta* = sup{|x| : k_d |s|^2 + gamma k_p |p~|^2 <= sigma |s|}`` (NLP over ``(|s|, |p~|)``), exact
  value: ``sigma/k_d`` if ``k_d <= 2 gamma k_p`` else ``sigma / (2 sqrt(gamma k_p (k_d - gamma k_p)))``,
  never above ``sigma / min{k_d, gamma k_p}``.
* **6.5** (B.292): ``V_dot <= -gamma k_p |p~|^2 - k_d |s|^2 + s^T b(t)``, the same structure with
  ``a_d`` for ``sigma``.  (B.287) is exponential, so only ``delta`` is reported, as in the closed form.
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from ..control.gains import SlidingGains
from . import certificate as cert
from ..symbolic import error_kinematics_matrix, rotation_matrix
from .certificate import max_norm_over_region
from .chapter3 import certify_3_5
from .chapter6_hybrid import certify_6_3
from .params import Bounds, CascadeGains
from .theorems import check
from .verdict import Certificate, Verdict

__all__ = ["certify_chapter6", "CERTIFIABLE_6", "tight_translational_residual"]

#: the Chapter 6 theorems :func:`certify_chapter6` certifies
CERTIFIABLE_6 = ("6.1", "6.2", "6.3", "6.4", "6.5")


def tight_translational_residual(k_s, k_p, sigma):
    r"""Exact ``sup{sqrt(a^2 + b^2) : k_s a^2 + k_p b^2 <= sigma a, a, b >= 0}`` (a = |s|, b = |p~|).

    ``b^2 = (sigma a - k_s a^2)/k_p``; ``f(a) = a^2 (1 - k_s/k_p) + sigma a/k_p`` on ``[0, sigma/k_s]``:
    the end point ``a = sigma/k_s`` (value ``sigma/k_s``) unless ``k_s > 2 k_p``, where the vertex gives
    ``sigma / (2 sqrt(k_p (k_s - k_p)))``.
    """
    if sigma == 0:
        return 0.0
    if k_s <= 2.0 * k_p:
        return sigma / k_s
    return sigma / (2.0 * math.sqrt(k_p * (k_s - k_p)))


def _certify_translational(name, k_s, k_p, sigma, *, seed, n_starts, n_samples):
    """IPOPT multistart + seeded boundary samples of the residual set, rechecked against the exact value."""
    exact = tight_translational_residual(k_s, k_p, sigma)
    opts = dict(cert.IPOPT_OPTIONS)
    tol = {"ipopt_tol": opts["ipopt.tol"], "recheck_rtol": 1e-6, "n_starts": n_starts, "n_samples": n_samples,
           "seed": seed}
    if sigma == 0:
        return Certificate(name, True, None, 0.0, "closed form", "-", "optimal", tol, recheck_ok=True,
                           recheck_value=0.0, sampled_value=0.0), 0.0
    rng = np.random.default_rng(seed)
    a_s = rng.random(n_samples) * sigma / k_s  # samples on the boundary k_s a^2 + k_p b^2 = sigma a
    b_s = np.sqrt(np.maximum(0.0, sigma * a_s - k_s * a_s * a_s) / k_p)
    sampled = float(np.sqrt(np.max(a_s * a_s + b_s * b_s)))
    # scaled: a = (sigma/k_s) u, b = sigma/sqrt(k_s k_p) w turns the set into u^2 + w^2 <= u
    z = ca.SX.sym("z", 2)
    nlp = {"x": z, "f": -(z[0] ** 2 + (k_s / k_p) * z[1] ** 2), "g": z[0] ** 2 + z[1] ** 2 - z[0]}
    solver = ca.nlpsol("trans_residual", "ipopt", nlp, opts)
    scale = sigma / k_s
    best = None
    for _ in range(n_starts):
        x0 = rng.random(2) * np.array([1.0, 0.5])
        try:
            sol = solver(x0=x0, lbx=[0.0, 0.0], ubx=[1.0, 0.5], lbg=-ca.inf, ubg=0.0)
        except RuntimeError:
            continue
        st = cert._status(solver.stats())
        f = scale * math.sqrt(max(0.0, -float(sol["f"])))
        if best is None or (st == "optimal" and (best[1] != "optimal" or f > best[0])):
            zz = np.array(sol["x"]).ravel()
            best = (f, st, np.array([scale * zz[0], sigma / math.sqrt(k_s * k_p) * zz[1]]))
    if best is None:
        return Certificate(name, True, None, max(sampled, exact), "ipopt (casadi)", ca.__version__, "solver_error",
                           tol, sampled_value=sampled, recheck_value=exact), max(sampled, exact)
    f, st, zz = best
    ok = abs(f - exact) <= 1e-6 * (1.0 + exact) and sampled <= exact * (1 + 1e-9)
    value = max(f, exact, sampled)
    c = Certificate(name, True, None, value, "ipopt (casadi)", ca.__version__,
                    st if ok or st != "optimal" else "recheck_failed", tol, recheck_ok=ok, recheck_value=exact,
                    sampled_value=sampled, argopt={"s_norm": float(zz[0]), "p_norm": float(zz[1])})
    return c, value


def _cons_residual(closed, tight):
    if tight and math.isfinite(tight) and tight > 0:
        return closed / tight
    return 1.0 if closed == tight else math.nan


def _finish(v: Verdict, certs, delta_tight, cons, notes=()):
    return replace(v, certificates=tuple(certs), delta_tight=delta_tight, conservatism=cons,
                   notes=tuple(v.notes) + tuple(notes))


def _certify_6_1(g: CascadeGains, b: Bounds, v, kw):
    J = ca.DM(np.asarray(b.inertia))
    Ji = ca.inv(J)
    exact = math.sqrt(g.kfp ** 2 + 4 * g.kfd ** 2) / (2.0 * b.j_m)
    region = [("quat", "q_l", 0.0), ("quat", "q_s", -1.0)]
    jmin_actual = float(np.linalg.eigvalsh(np.asarray(b.inertia))[0])
    exact_J = math.sqrt(g.kfp ** 2 + 4 * g.kfd ** 2) / (2.0 * jmin_actual)
    def build(s):
        return Ji @ ca.horzcat(g.kfp * error_kinematics_matrix(s["q_l"], 1.0).T, g.kfd * rotation_matrix(s["q_s"]))

    c, z_J = max_norm_over_region("growth constant zeta of g(x) (B.248), max over the region", build, region, exact_J,
                                  **kw)
    zeta_t = max(z_J, exact)
    zeta_c = v.condition("interconnection linear growth (Assumption A.2)").value
    cons = {"zeta_closed": zeta_c, "zeta_tight": zeta_t, "zeta_ratio": zeta_c / zeta_t,
            "tight_feasible": bool(v.feasible and c.certified)}
    return _finish(v, [c], None, cons, (f"tight growth constant zeta* = {zeta_t:.6g} = (kfp^2 + 4 kfd^2)^1/2/(2 j_m) "
                                        f"(B.248 with ||J^-1||_2 for ||J^-1||_F)",))


def _certify_6_2(g: CascadeGains, b: Bounds, v, kw):
    lg, fg = SlidingGains(g.kp, g.kd, g.gamma), SlidingGains(g.kfp, g.kfd, g.gamma_f)
    c_l, dl_t = certify_3_5(lg, b, seed=kw["seed"], n_starts=kw["n_starts"])
    c6l, c7l = 0.5 * min(g.kp, b.j_m), 0.5 * max(g.kp, b.j_M)
    R_l_t = math.sqrt(c7l / c6l) * dl_t
    zeta_exact = 0.5 * math.sqrt(g.kfp ** 2 + 4 * g.kfd ** 2)
    c_z, zeta_t = max_norm_over_region("interconnection constant zeta_V (B.252)-(B.253), max over the region",
                                    lambda s: ca.horzcat(g.kfp * error_kinematics_matrix(s["q_l"], 1.0).T,
                                                         g.kfd * rotation_matrix(s["q_s"])),
                                    [("quat", "q_l", 0.0), ("quat", "q_s", -1.0)], zeta_exact, **kw)
    c_f, df_t = certify_3_5(fg, replace(b, disturbance=b.disturbance + zeta_t * R_l_t), seed=kw["seed"],
                            n_starts=kw["n_starts"])
    c_f = replace(c_f, name="follower tight residual (B.249)-(B.256), disturbance beta_d + zeta_V R_l*")
    c_l = replace(c_l, name="leader tight residual (B.41)")

    def build_Q(s):
        eta = s["q"][0]
        return ca.diag(ca.vertcat(g.gamma_f * g.kfp * (1 + eta) / 8.0 * ca.DM.ones(4), g.kfd * ca.DM.ones(3)))

    c_q = cert.min_eig_over_region("follower flow matrix Q_f(x) (Assumption A.6, B.41)", build_Q,
                                   [("quat", "q", 0.0)], n_samples=min(kw["n_samples"], 1000),
                                   n_starts=kw["n_starts"], seed=kw["seed"])
    c6f, c7f = 0.5 * min(g.kfp, b.j_m), 0.5 * max(g.kfp, b.j_M)
    R_f_t = math.sqrt(c7f / c6f) * df_t
    delta_t = max(dl_t, df_t)
    others = [c for c in v.conditions if c.required and c.name not in _REPLACED_6_2]
    ok = (all(c.holds for c in others) and c_q.certified and c_q.margin > 0 and R_l_t < math.sqrt(2.0)
          and R_f_t < math.sqrt(2.0) and (b.residual is None or delta_t <= b.residual))
    certs = [c_l, c_z, c_f, c_q]
    cons = {"residual_ratio": _cons_residual(v.delta, delta_t), "delta_leader_tight": dl_t, "R_leader_tight": R_l_t,
            "delta_follower_tight": df_t, "R_follower_tight": R_f_t, "zeta_V_tight": zeta_t,
            "tight_feasible": bool(ok and all(c.certified for c in certs))}
    return _finish(v, certs, delta_t, cons)


#: closed-form conditions of 6.2 that the tight residuals re-evaluate
_REPLACED_6_2 = {"leader ultimate bound keeps eta sign", "leader residual below target",
                 "follower ultimate bound keeps eta sign", "residual below target"}


def _certify_6_4(g: CascadeGains, b: Bounds, v, kw):
    c, dt = _certify_translational("tight residual (B.278)-(B.281)", g.kdt, g.gamma_t * g.kpt, b.force, **kw)
    ratio = max(g.m_f, g.kpt) / min(g.m_f, g.kpt)
    R_t = math.sqrt(ratio) * dt
    replaced = ("translational ultimate bound in position region", "residual below target")
    others = [x for x in v.conditions if x.required and x.name not in replaced]
    ok = (all(x.holds for x in others) and R_t < b.pos_err and (b.residual is None or dt <= b.residual))
    cons = {"residual_ratio": _cons_residual(v.delta, dt), "R_tight": R_t, "tight_feasible": bool(ok and c.certified)}
    return _finish(v, [c], dt, cons)


def _certify_6_5(g: CascadeGains, b: Bounds, v, kw):
    c, dt = _certify_translational("tight residual (B.291)-(B.292)", g.kdt, g.gamma_t * g.kpt, b.force, **kw)
    others = [x for x in v.conditions if x.required and x.name != "residual below target"]
    ok = all(x.holds for x in others) and (b.residual is None or dt <= b.residual)
    cons = {"residual_ratio": _cons_residual(v.delta, dt), "tight_feasible": bool(ok and c.certified)}
    return _finish(v, [c], dt, cons)


def certify_chapter6(theorem, gains, bounds: Bounds, *, seed: int = 0, n_samples: int = 3000,
                     n_starts: int = 6) -> Verdict:
    """Tight level of Theorems 6.1-6.5 (module docstring): the closed-form verdict with the
    certificates, ``delta_tight`` and ``conservatism`` (``tight_feasible``: the theorem's conditions
    with the tight worst cases in place of the closed-form bounds)."""
    t = str(theorem)
    v = check(t, gains, bounds)
    kw = {"seed": seed, "n_samples": n_samples, "n_starts": n_starts}
    if t == "6.3":
        return certify_6_3(gains, bounds, v, **kw)
    return {"6.1": _certify_6_1, "6.2": _certify_6_2, "6.4": _certify_6_4, "6.5": _certify_6_5}[t](gains, bounds, v, kw)
