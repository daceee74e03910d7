r"""Chapter 6 (leader-follower formations, proofs B.19-B.23), as far as the conditions are algebraic.

* Theorem 6.1 (B.19): leader PD+ (3.14) and follower (6.6), both *attitude* loops; the follower
  error system is ``x1_dot = f(x1) + g(x) x2`` (B.237) with ``x2`` the leader's errors, which
  converge exponentially (Theorem 3.3: ``k_p, k_d > 0``, Assumption A.3).  Assumption A.1 holds
  with the constants (B.244), (B.247) for any positive follower gains; Assumption A.2 is the growth
  bound (B.248): ``||g(x)|| <= zeta = 1/2 [(1/J_x^2 + 1/J_y^2 + 1/J_z^2)(k_fp^2 + 4 k_fd^2)]^{1/2}``
  (reading: the OCR lost the squares; ``||J^-1||_F ||[k_fp T, k_fd R]||`` with ``||T|| = 1/2``
  gives exactly this, see tests/proofs).  Checked: positivity of both gain pairs; zeta reported.
* Theorem 6.2 (B.20): leader sliding (3.17) and follower (6.7) with disturbances.  Leader: the
  Theorem 3.5 conditions.  Follower: ``Q_f = diag{gamma_f k_fq/8, k_fw}`` (Assumption A.6,
  defined like (B.41)) with the interconnection of (B.252) bounded (Assumption A.4, (B.253)) by
  ``zeta_V |x2|``, ``zeta_V = 1/2 (k_fq^2 + 4 k_fw^2)^{1/2}`` in ``V_f_dot`` (the ``J^-1`` of (B.249)
  cancels against ``s^T J``).  Once the leader is in its ball ``|x2| <= R_l`` the follower sees the
  disturbance ``beta_d + zeta_V R_l``: ``delta_f = (beta_d + zeta_V R_l)/q_fm`` (our reading of
  Assumptions A.6-A.7, (B.254)-(B.260), which state only existence), ultimate bound
  ``R_f = sqrt(c7/c6) delta_f < sqrt 2`` (Assumption 3.1 for the follower).
* Theorem 6.3 (B.21): the hybrid formation attitude loop, :mod:`toolbox.conditions.chapter6_hybrid`.
* Theorem 6.4 (B.22): translational sliding law (6.19), ``V_dot <= -p_m |x|^2 + sigma |x|`` (B.281)
  with ``P = diag{K_d, gamma K_p}``; ``delta = sigma/p_m`` and the sandwich ratio
  ``max{m_f, k_pM}/min{m_f, k_pm}`` of (B.282).  ``sigma = a_fd + m_f/m_l (a_ld + a_la)`` is
  ``bounds.force`` [N] (the total, leader terms included).
* Theorem 6.5 (B.23): (6.23) after the change of coordinates (B.283); ``V_dot <= -x^T Q x + a_d |x|``
  (B.292) with ``Q = diag{gamma k_p, k_d}``, ``gamma = k_i/k_2`` (``gamma_t``); ``a_d`` bounds only the
  oscillating part ``b(t)`` of Assumption 6.4 (``bounds.force`` here: conservative), the mean is
  removed by the integral action.  The lower Lyapunov bound (B.290) ``c16 = 1/2 min{k_p, m_f, 1}``.
  The upper bound (B.287) is exponential, so no quadratic sandwich / ultimate-bound ratio exists:
  only ``delta`` is reported.
"""

from __future__ import annotations

import math

import numpy as np

from ..validate import positive
from ..control.gains import SlidingGains
from ..errors import ToolboxInputError
from .chapter3 import _check_type, _gd, _residual_target, theorem_3_5
from .params import Bounds, CascadeGains
from .verdict import Condition, Verdict

__all__ = ["theorem_6_1", "theorem_6_2", "theorem_6_4", "theorem_6_5", "growth_bound_B248", "b254_ball",
           "cascade_from_scenario"]

SQRT2 = math.sqrt(2.0)


def growth_bound_B248(kfp, kfd, inertia) -> float:
    """zeta of (B.248): ``1/2 [||J^-1||_F^2 (k_fp^2 + 4 k_fd^2)]^{1/2}`` (``||J^-1||_F^2 = sum 1/J_i^2``)."""
    Ji = np.linalg.inv(np.asarray(inertia, float))
    return 0.5 * math.sqrt(float(np.sum(Ji * Ji)) * (kfp * kfp + 4.0 * kfd * kfd))


def b254_ball(gains: CascadeGains, bounds: Bounds, c=None) -> dict:
    r"""A residual for the cascade function (B.254), ``V = V_f + c V_l`` (our derivation; the proof of
    Assumption A.7 only states that differentiating (B.254) gives (A.82)).

    Along Theorem 6.2's loop (eta~_l, eta~_f >= 0, so ``|T^T e_q|^2 >= |e_q|^2/8`` and
    ``|T^T e_q| <= |e_q|/2``): ``V_dot <= -y^T M y + beta_d (|s_f| + c |s_l|)`` with
    ``y = (|e_fq|, |s_f|, |e_lq|, |s_l|)``,
    ``M = [[gamma_f k_fq/8, 0, 0, 0], [0, k_fw, -k_fq/4, -k_fw/2], [0, -k_fq/4, c gamma k_q/8, 0],
    [0, -k_fw/2, 0, c k_w]]``.  With ``mu = lambda_min(M) > 0``: ``V_dot <= 0`` for
    ``|x| >= delta = beta_d sqrt(1 + c^2)/mu``; the sandwich of (B.255)-(B.256) with the weight gives
    ``R = sqrt(c_M/c_m) delta``.  ``c=None``: c = 1 ((B.254) as printed) if M(1) > 0, else the c
    on a grid maximising ``mu / sqrt(1 + c^2)``.
    """
    g, b = gains, bounds

    def mu_of(cc):
        M = np.array([[g.gamma_f * g.kfp / 8.0, 0, 0, 0], [0, g.kfd, -g.kfp / 4.0, -g.kfd / 2.0],
                      [0, -g.kfp / 4.0, cc * g.gamma * g.kp / 8.0, 0], [0, -g.kfd / 2.0, 0, cc * g.kd]])
        return float(np.linalg.eigvalsh(M)[0])

    if c is None:
        c = 1.0
        if mu_of(1.0) <= 0:
            grid = np.geomspace(1e-2, 1e4, 600)
            score = [mu_of(x) / math.sqrt(1 + x * x) for x in grid]
            c = float(grid[int(np.argmax(score))])
    c = float(c)
    mu = mu_of(c)
    delta = b.disturbance * math.sqrt(1 + c * c) / mu if mu > 0 else math.inf
    cm = 0.5 * min(b.j_m, g.kfp, c * b.j_m, c * g.kp)
    cM = 0.5 * max(b.j_M, g.kfp, c * b.j_M, c * g.kp)
    return {"c": c, "mu": mu, "delta": delta, "R": math.sqrt(cM / cm) * delta, "c_m": cm, "c_M": cM}


def _translational(g: CascadeGains, b: Bounds, eq="B.281"):
    p_m = min(g.kdt, g.gamma_t * g.kpt)
    delta = b.force / p_m
    ratio = max(g.m_f, g.kpt) / min(g.m_f, g.kpt)
    R = math.sqrt(ratio) * delta
    conds = [
        Condition("translational P positive definite", eq, p_m, 0.0, "lower", note="P = diag{K_d, gamma K_p}"),
        Condition("translational ultimate bound in position region", "B.282", R, b.pos_err, "upper",
                  note="sqrt(max{m_f, k_p}/min{m_f, k_p}) delta < |p~| region"),
    ]
    return conds, delta


def theorem_6_1(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.1: leader PD+ (3.14), follower (6.6); cascade Theorem A.11 (Assumptions A.1-A.3)."""
    _check_type(gains, CascadeGains, "6.1")
    g, b = gains, bounds
    zeta = growth_bound_B248(g.kfp, g.kfd, b.inertia)
    conds = [
        Condition("leader PD+ gains positive (Theorem 3.3, Assumption A.3)", "B.9", min(g.kp, g.kd), 0.0, "lower"),
        Condition("follower gains positive (Assumption A.1)", "B.238", min(g.kfp, g.kfd), 0.0, "lower",
                  note="f(x1) of (B.238) is the UES PD+ loop of Theorem 3.3"),
        Condition("interconnection linear growth (Assumption A.2)", "B.248", zeta, math.inf, "upper",
                  required=False, note="||g(x)|| <= zeta, zeta = 1/2 [sum 1/J_i^2 (kfp^2 + 4 kfd^2)]^1/2"),
    ]
    return Verdict("6.1", "leader-follower attitude synchronization, PD+ (6.6)", tuple(conds),
                   gains=_gd(g), bounds=b.to_dict(), notes=(f"growth constant zeta = {zeta:.6g} (B.248)",))


def theorem_6_2(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.2: leader sliding (3.17), follower (6.7) with disturbances; Theorem A.12 (A.4-A.7)."""
    _check_type(gains, CascadeGains, "6.2")
    g, b = gains, bounds
    vl = theorem_3_5(SlidingGains(g.kp, g.kd, g.gamma), b)
    c6l, c7l = 0.5 * min(g.kp, b.j_m), 0.5 * max(g.kp, b.j_M)
    R_l = math.sqrt(c7l / c6l) * vl.delta
    zeta_v = 0.5 * math.sqrt(g.kfp ** 2 + 4 * g.kfd ** 2)
    q_fm = min(g.gamma_f * g.kfp / 8.0, g.kfd)
    delta_f = (b.disturbance + zeta_v * R_l) / q_fm
    c6f, c7f = 0.5 * min(g.kfp, b.j_m), 0.5 * max(g.kfp, b.j_M)
    R_f = math.sqrt(c7f / c6f) * delta_f
    conds = [Condition("leader " + c.name, c.equation, c.value, c.bound, c.kind, c.strict, c.required,
                       note=c.note) for c in vl.conditions]
    conds += [
        Condition("follower Q positive definite (Assumption A.6)", "B.41", q_fm, 0.0, "lower",
                  note="Q_f = diag{gamma_f kfq/8, kfw}"),
        Condition("follower ultimate bound keeps eta sign", "B.258", R_f, SQRT2, "upper",
                  note="R_f = sqrt(c7/c6) (beta_d + zeta_V R_l)/q_fm < sqrt 2 (Assumption 3.1)"),
    ] + _residual_target(max(vl.delta, delta_f), b, "B.254")
    return Verdict("6.2", "leader-follower attitude synchronization, sliding (6.7)", tuple(conds),
                   delta=max(vl.delta, delta_f), delta_equation="B.254", gains=_gd(g), bounds=b.to_dict(),
                   notes=(f"leader delta = {vl.delta:.6g}, R_l = {R_l:.6g}; follower delta = {delta_f:.6g} "
                          f"(zeta_V = {zeta_v:.6g})", "leader gains read as kq = kp, kw = kd; follower kfq = kfp, kfw = kfd"))


def theorem_6_4(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.4: translational sliding law with disturbance, (B.276)-(B.282)."""
    _check_type(gains, CascadeGains, "6.4")
    t, delta = _translational(gains, bounds)
    conds = t + _residual_target(delta, bounds, "B.281")
    return Verdict("6.4", "translational sliding surface, unknown disturbance (6.19)", tuple(conds), delta=delta,
                   delta_equation="B.281", gains=_gd(gains), bounds=bounds.to_dict())


def theorem_6_5(gains: CascadeGains, bounds: Bounds) -> Verdict:
    """Theorem 6.5: (6.23) after the change of coordinates (B.283); (B.290), (B.292)."""
    _check_type(gains, CascadeGains, "6.5")
    g, b = gains, bounds
    q_m = min(g.gamma_t * g.kpt, g.kdt)
    delta = b.force / q_m
    conds = [
        Condition("Q positive definite", "B.292", q_m, 0.0, "lower", note="Q = diag{gamma kp I, kd I}, gamma = ki/k2"),
        Condition("lower Lyapunov bound positive", "B.290", 0.5 * min(g.kpt, g.m_f, 1.0), 0.0, "lower",
                  note="c16 = 1/2 min{kp, m_f, 1}"),
    ] + _residual_target(delta, b, "B.292")
    return Verdict("6.5", "translational law with integral action (6.23)", tuple(conds), delta=delta,
                   delta_equation="B.292", gains=_gd(g), bounds=b.to_dict(),
                   notes=("bounds.force is used for a_d (bound of b(t), Assumption 6.4): conservative",
                          "upper Lyapunov bound (B.287) is exponential: no ultimate-bound ratio"))


# ---------------------------------------------------------------------------
# scenario files of kind "synchronization" / "formation" -> the Chapter 6 theorem and its gains
# ---------------------------------------------------------------------------
_SYNC_THEOREM = {"pd+": "6.1", "sliding": "6.2"}
_TRANS_THEOREM = {"sliding": "6.4", "i2-exp": "6.5"}


def _scalar_gain(K, field: str) -> float:
    K = np.asarray(K, float)
    k = float(K[0, 0])
    if not np.allclose(K, k * np.eye(3), rtol=1e-12, atol=0.0):
        raise ToolboxInputError(field, "the Theorem 6.4/6.5 conditions take a scalar gain (K = k I); got a matrix")
    return k


def _hybrid_formation_gains(L: dict, F: dict):
    """(HybridFormationGains, follower inertia) of a ``formation`` scenario's rotational part: the
    keys ``kq, kw, gamma, sigma`` of [leader] and [follower] with the simulator's defaults
    (:mod:`toolbox.formation.scenario`, 1, 2, 1, 0.1), the leader's inertia and
    ``[follower] torque_feedforward``."""
    from .params import HybridFormationGains

    def num(section, t, key, default):
        return positive(t.get(key, default), f"{section}.{key}")

    ff = F.get("torque_feedforward", False)
    if not isinstance(ff, bool):
        raise ToolboxInputError("follower.torque_feedforward", f"must be true or false, got {ff!r}")
    d = {"kq": 1.0, "kw": 2.0, "gamma": 1.0, "sigma": 0.1}
    try:
        g = HybridFormationGains(**{k: num("leader", L, k, v) for k, v in d.items()},
                                 kfq=num("follower", F, "kq", 1.0), kfw=num("follower", F, "kw", 2.0),
                                 gamma_f=num("follower", F, "gamma", 1.0), sigma_f=num("follower", F, "sigma", 0.1),
                                 leader_inertia=L.get("inertia"), leader_torque_feedforward=ff)
    except ToolboxInputError as e:
        raise ToolboxInputError(e.field if "." in e.field else f"leader.{e.field}", e.problem) from None
    return g, F.get("inertia", L.get("inertia"))


def cascade_from_scenario(raw: dict):
    """(theorem, CascadeGains, inertia) of a ``synchronization`` or ``formation`` scenario.

    The gains are read under the scenario's own names (the keys ``simulate`` reads, with the
    simulator's defaults): synchronization ``pd+`` -> Theorem 6.1 with leader ``kp, kd`` and
    follower ``kp, kd`` as ``kfp, kfd``; ``sliding`` -> Theorem 6.2 with ``kq, kw, gamma`` of
    leader and follower.  Formation ``mode = "rotation"`` (the hybrid law of Section 6.3.1) ->
    Theorem 6.3 with :class:`~toolbox.conditions.params.HybridFormationGains` from ``kq, kw, gamma,
    sigma`` of [leader] and [follower] (``mode = "6dof"`` with ``[controller] theorem = "6.3"`` checks
    its rotational part).  Formation ``mode = "translation"`` (or the translational part of
    ``"6dof"``): ``sliding`` (6.19) -> Theorem 6.4, ``i2-exp`` (6.23) -> Theorem 6.5, with
    ``K_p = k I``, ``K_d``, ``gamma`` (6.5: ``k_i/k_xi``) and the follower mass.  A
    ``[controller] theorem`` must be that theorem.  The inertia of the bounds is the
    follower's (the leader's if the follower gives none): (B.248) and the follower's
    ultimate bound use it.  Kinds and laws without a Chapter 6 theorem raise
    ToolboxInputError naming the key.
    """
    from ..formation.scenario import check_pair_sections

    kind = raw.get("kind")
    ctrl = check_pair_sections(raw)
    L, F = raw.get("leader", {}), raw.get("follower", {})
    if kind == "synchronization":
        law = ctrl.get("law", "pd+")
        if F.get("feedback", "state") == "output":
            raise ToolboxInputError("follower.feedback", "output-feedback synchronization (future work 9.2.2) has no "
                                                         "Chapter 6 theorem to check")
        theorem = _SYNC_THEOREM[law]

        def num(section, t, key, default):
            return positive(t.get(key, default), f"{section}.{key}")

        if law == "pd+":
            g = CascadeGains(kp=num("leader", L, "kp", 1.0), kd=num("leader", L, "kd", 2.0),
                             kfp=num("follower", F, "kp", 1.0), kfd=num("follower", F, "kd", 2.0))
        else:
            g = CascadeGains(kp=num("leader", L, "kq", 1.0), kd=num("leader", L, "kw", 2.0),
                             gamma=num("leader", L, "gamma", 1.0), kfp=num("follower", F, "kq", 1.0),
                             kfd=num("follower", F, "kw", 2.0), gamma_f=num("follower", F, "gamma", 1.0))
        inertia = F.get("inertia", L.get("inertia"))
    elif kind == "formation":
        from ..formation.translational import TranslationalGains

        mode = raw.get("mode", "translation")
        if mode == "rotation" or (mode == "6dof" and str(ctrl.get("theorem", "")).strip() == "6.3"):
            return ("6.3",) + _hybrid_formation_gains(L, F)
        law = ctrl.get("law", "sliding")
        if law not in _TRANS_THEOREM:
            raise ToolboxInputError("controller.law", f"law {law!r} has no Chapter 6 theorem; laws with one: "
                                                      f"{list(_TRANS_THEOREM)}")
        theorem = _TRANS_THEOREM[law]
        kw = {k: ctrl[k] for k in ("K_p", "K_d", "gamma", "k1", "k2", "k_i", "k_xi") if k in ctrl}
        tg = TranslationalGains(law, **kw)
        g = CascadeGains(kpt=_scalar_gain(tg.K_p, "controller.K_p"), kdt=_scalar_gain(tg.K_d, "controller.K_d"),
                         gamma_t=tg.gamma_eff, m_f=positive(F.get("mass", 100.0), "follower.mass"))
        inertia = None
    else:
        raise ToolboxInputError("kind", f"toolbox check takes attitude, synchronization and formation scenarios; "
                                        f"kind {kind!r} has no theorem mapping")
    if "theorem" in ctrl and str(ctrl["theorem"]).strip() != theorem:
        raise ToolboxInputError("controller.theorem", f"a {kind!r} scenario with law {law!r} is Theorem {theorem}, "
                                                      f"got {ctrl['theorem']!r}")
    return theorem, g, inertia
