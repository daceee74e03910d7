r"""Chapter 8, null-space-based formation control with collision avoidance ((8.50)-(8.60)).

* (8.55): without conflicting tasks ``V_dot = -x^T P x``, ``P = diag{Gamma K_p, K_d, lambda_o lambda_1, lambda_o lambda_2}``.
* (8.56)-(8.57): with the collision-avoidance task active, ``q33 = lambda_o lambda_1``,
  ``q34 = lambda_o lambda_2 J_f J_o^+`` (``||J_f J_o^+|| = 1``), and ``q44,m = 0`` (control of the
  secondary task is lost, reported); ``q33,m >= 2 q34,M`` needs ``lambda_1 > 2 lambda_2``.
* (8.58)-(8.60): the variable task gain must exceed the positive root of
  ``a lambda^2 - b lambda - c = 0`` (8.59), ``lambda_o* = (b + sqrt(b^2 + 4 a c)) / (2 a)`` with
  ``a = k_dm s^2``, ``b = 2 k_dM s (|p~| + |p~_dot|)``,
  ``c = k_dM |p~_dot|^2 + 2 k_dM |p~_dot||p~| + gamma (k_pM + gamma k_dM) |p~|^2`` (reading of the OCR;
  ``s = |sigma~_o|``, ``bounds.task_err``; ``|p~|``, ``|p~_dot|`` are ``bounds.pos_err``, ``bounds.vel_err``;
  ``k_dm, k_dM, k_pM`` are ``kd, kd_max, kp_max``).  ``lambda_o >= lambda_o*`` iff the
  quadratic (8.59) is nonnegative at ``lambda_o``.
"""

from __future__ import annotations

import math

import numpy as np

from .chapter3 import _gd
from .params import Bounds, NSBGains
from .verdict import Condition, Verdict

__all__ = ["theorem_8", "lambda_o_star", "quadratic_8_59", "reconfiguration_from_scenario", "check_reconfiguration",
           "margin_8_58", "certify_8", "LFC_WEIGHTS", "verify_reconfigurations"]


def _abc(g: NSBGains, b: Bounds):
    s, p, v = b.task_err, b.pos_err, b.vel_err
    a = g.kd * s * s
    bb = 2 * g.kd_max * s * (p + v)
    c = g.kd_max * v * v + 2 * g.kd_max * v * p + g.gamma * (g.kp_max + g.gamma * g.kd_max) * p * p
    return a, bb, c


def quadratic_8_59(lam_o, g: NSBGains, b: Bounds) -> float:
    """Left minus right side of (8.59) at ``lam_o``: ``a lam^2 - b lam - c`` (>= 0 wanted)."""
    a, bb, c = _abc(g, b)
    return a * lam_o * lam_o - bb * lam_o - c


def lambda_o_star(g: NSBGains, b: Bounds) -> float:
    """(8.60): the positive root of (8.59); inf if the task error bound ``s`` is 0."""
    a, bb, c = _abc(g, b)
    if a == 0:
        return math.inf if (bb > 0 or c > 0) else 0.0
    return (bb + math.sqrt(bb * bb + 4 * a * c)) / (2 * a)


def theorem_8(gains: NSBGains, bounds: Bounds) -> Verdict:
    g, b = gains, bounds
    lo = lambda_o_star(g, b)
    conds = [
        Condition("P positive definite", "8.55", min(g.gamma * g.kp, g.kd, g.lam_o * g.lam1, g.lam_o * g.lam2), 0.0,
                  "lower", note="P = diag{Gamma K_p, K_d, lambda_o lambda_1, lambda_o lambda_2}"),
        Condition("lambda_1 above 2 lambda_2 (collision avoidance active)", "8.57", g.lam1, 2 * g.lam2, "lower",
                  note="q33,m >= 2 q34,M with ||J_f J_o^+|| = 1"),
        Condition("task gain above lambda_o*", "8.60", g.lam_o, lo, "lower", strict=False),
        Condition("secondary task block while conflicting", "8.57", 0.0, 0.0, "lower", strict=False, required=False,
                  note="q44,m = 0: the formation task is not controlled while the avoidance task is active"),
    ]
    return Verdict("8", "NSB formation control with collision avoidance", tuple(conds), gains=_gd(g),
                   bounds=b.to_dict(), notes=(f"lambda_o* = {lo:.6g} (8.60); margin delta_L = {g.lam_o - lo:.6g}",))


# ---------------------------------------------------------------------------
# a reconfiguration scenario -> Theorem 8
# ---------------------------------------------------------------------------
#: the free weights lambda_1, lambda_2 of the Lyapunov function (8.51) (design parameters, not
#: gains of the law): any lambda_1 > 2 lambda_2 > 0 serves (8.57)
LFC_WEIGHTS = (1.0, 0.4)


def reconfiguration_from_scenario(raw: dict):
    """(theorem "8", NSBGains, Bounds, scenario conditions) of a ``kind = "reconfiguration"`` scenario.

    The scenario is validated as ``simulate`` does (its ``[bounds]`` table aside: ``pos_err``,
    ``vel_err``, ``task_err`` of (8.59)-(8.60)).  Gains: ``K_p, K_d, Gamma`` of (8.6)-(8.7) as
    ``kp, kd, gamma`` (scalar times I, so ``k_pM = k_pm``); ``lam_o`` the avoidance gain
    ``lambda_o`` of (8.19)/(8.26), or for the variable gain (8.60) its value ``lambda_o* + delta``
    at the bounds; ``lam1, lam2`` the weights :data:`LFC_WEIGHTS` of (8.51).  The scenario
    conditions (Theorem 8 assumes the unsaturated law and a start outside every sphere):

    * commanded force at t0 within the limit: ``|f_af(0)|`` per axis (or in norm) of (8.7) from the
      start, ``(m Gamma + K_d)(pdot_d(0) - rho_dot(0))`` with ``pdot_d(0) = Lambda_r (rho_desired -
      rho(0))`` (frame terms, ~1e-3 N, left out), against ``f_max``: required when a limit is set
      (then saturation acts and the theorem does not cover the run), informational without one;
    * initial separation: the smallest distance among the leader, the followers and the fixed
      obstacles at t0 against d (required);
    * dynamic spheres with a force limit: k_o against the braking k_o of
      :func:`toolbox.guidance.reconfiguration_scenario.auto_k_o` (informational: outside the theorem).
    """
    from ..guidance.nsb import AvoidanceMode
    from ..guidance.reconfiguration import Saturation
    from ..guidance.reconfiguration_scenario import auto_k_o, case_from_dict
    from .params import bounds_from_dict

    sc = {k: v for k, v in raw.items() if k != "bounds"}
    case = case_from_dict(sc)
    bounds = bounds_from_dict(raw.get("bounds", {}) or {}, None)
    g = case.gains
    lam_o = g.lambda_o
    base = NSBGains(kp=g.K_p, kd=g.K_d, gamma=g.gamma, lam1=LFC_WEIGHTS[0], lam2=LFC_WEIGHTS[1], lam_o=lam_o)
    if case.avoidance is AvoidanceMode.STATIC_VARIABLE:
        lam_o = lambda_o_star(base, bounds) + g.delta
    gains = NSBGains(kp=g.K_p, kd=g.K_d, gamma=g.gamma, lam1=LFC_WEIGHTS[0], lam2=LFC_WEIGHTS[1], lam_o=lam_o)
    conds = []
    f0 = []
    for m in case.members:
        pdot = g.Lambda_r * (np.array(m.rho_desired) - np.array(m.rho0))
        f = (m.mass * g.gamma + g.K_d) * (pdot - np.array(m.rho_dot0))
        f0.append(float(np.max(np.abs(f))) if case.saturation is not Saturation.NORM else float(np.linalg.norm(f)))
    limited = case.saturation is not Saturation.NONE
    kmax = int(np.argmax(f0))
    conds.append(Condition("commanded force at t0 within the limit", "8.7", max(f0),
                           case.f_max if limited else math.inf, "upper", strict=False, required=limited,
                           note=f"follower {kmax + 1}; " + (f"{case.saturation.value} limit {case.f_max:g} N: above it "
                                                           "saturation acts and Theorem 8 (unsaturated law) does not "
                                                           "cover the run" if limited else "no force limit")))
    pts = [np.zeros(3)] + [np.array(m.rho0) for m in case.members] + [np.array(o) for o in case.obstacles]
    sep = min(float(np.linalg.norm(pts[a] - pts[b])) for a in range(len(pts)) for b in range(a + 1, len(pts)))
    conds.append(Condition("initial separation above d", "8.24", sep, case.d, "lower", strict=False,
                           note="smallest distance among leader, followers and obstacles at t0"))
    if case.avoidance is AvoidanceMode.DYNAMIC and limited:
        info = auto_k_o(case.members, case.d, case.f_max, g.Lambda_r, case.dt, len(case.obstacles))
        conds.append(Condition("k_o at or above the braking k_o", "8.25", case.k_o, info["k_o"], "lower", strict=False,
                               required=False, note=f"braking along the line of sight keeps d for closing speeds up "
                                                    f"to {info['v_max']:.3g} m/s (not in the thesis)"))
    return "8", gains, bounds, tuple(conds)


def check_reconfiguration(raw: dict, tight: bool = False) -> Verdict:
    """``toolbox check`` on a reconfiguration scenario: Theorem 8 plus the scenario conditions."""
    from dataclasses import replace

    _, gains, bounds, extra = reconfiguration_from_scenario(raw)
    v = certify_8(gains, bounds) if tight else theorem_8(gains, bounds)
    notes = (f"lambda_1, lambda_2 = {LFC_WEIGHTS[0]:g}, {LFC_WEIGHTS[1]:g}: free weights of (8.51)",)
    return replace(v, conditions=tuple(v.conditions) + extra, notes=tuple(v.notes) + notes)


# ---------------------------------------------------------------------------
# certify: the vector form of (8.58) over the operating region
# ---------------------------------------------------------------------------
def margin_8_58(lam_o, g: NSBGains, p, pd, s, r_hat=(1.0, 0.0, 0.0)) -> float:
    r"""Left minus right side of (8.58) at one state (reading of the illegible OCR):

    .. math:: (\dot{\tilde p} - \lambda_o\tilde\sigma_o\hat r)^T K_d(\dot{\tilde p} - \lambda_o\tilde\sigma_o\hat r)
        - \gamma\tilde p^T K_d\big(2(\dot{\tilde p} - \lambda_o\tilde\sigma_o\hat r) + \gamma\tilde p\big)
        - \gamma\tilde p^T K_p\tilde p

    with the gains at their bounds (``k_dm`` on the left, ``k_dM, k_pM`` on the right).  Bounding
    it by norms (Cauchy-Schwarz, and dropping ``+k_dm |p~_dot|^2`` into ``+k_dM |p~_dot|^2``) gives
    (8.59) with the printed a, b, c for gamma = 1, which is how this reading was fixed.
    """
    p, pd, r = (np.asarray(x, dtype=float) for x in (p, pd, r_hat))
    e = pd - lam_o * s * r
    return float(g.kd * e @ e - g.gamma * g.kd_max * p @ (2.0 * e + g.gamma * p) - g.gamma * g.kp_max * p @ p)


def _worst_8_58(lam_o, g, b, rng, n_samples):
    """min of :func:`margin_8_58` over |p~| <= pos_err, |p~_dot| <= vel_err, s = task_err (r_hat = e_1 by symmetry)."""
    from scipy.optimize import minimize

    P, V, s = b.pos_err, b.vel_err, b.task_err

    def unpack(x):
        p, q = x[0:3], x[3:6]
        return p * min(1.0, P / max(np.linalg.norm(p), 1e-300)), q * min(1.0, V / max(np.linalg.norm(q), 1e-300))

    def f(x):
        p, q = unpack(x)
        return margin_8_58(lam_o, g, p, q, s)

    X = np.column_stack([rng.normal(size=(n_samples, 3)), rng.normal(size=(n_samples, 3))])
    X[:, 0:3] *= (P * rng.random(n_samples) ** (1 / 3) / np.linalg.norm(X[:, 0:3], axis=1))[:, None]
    X[:, 3:6] *= (V * rng.random(n_samples) ** (1 / 3) / np.linalg.norm(X[:, 3:6], axis=1))[:, None]
    vals = np.array([f(x) for x in X])
    sampled = float(vals.min())
    best, best_x, ok = sampled, X[int(vals.argmin())], False
    for x0 in X[np.argsort(vals)[:4]]:
        cons = [{"type": "ineq", "fun": lambda x: P * P - x[0:3] @ x[0:3]},
                {"type": "ineq", "fun": lambda x: V * V - x[3:6] @ x[3:6]}]
        sol = minimize(lambda x: margin_8_58(lam_o, g, x[0:3], x[3:6], s), x0, method="SLSQP", constraints=cons,
                       options={"ftol": 1e-12, "maxiter": 300})
        ok = ok or bool(sol.success)
        if sol.fun < best:
            best, best_x = float(sol.fun), sol.x
    return best, sampled, best_x, ok


def certify_8(gains: NSBGains, bounds: Bounds, *, seed: int = 0, n_samples: int = 3000, **_ignored) -> Verdict:
    """Tight level of Theorem 8: the smallest ``lambda_o`` for which the vector form (8.58) holds at its
    worst case over the region (:func:`margin_8_58`, seeded sampling plus SLSQP from the best samples,
    bisection on lambda_o), against the closed-form ``lambda_o*`` of (8.60), which must not be smaller
    (the norm bound is conservative); ``tight_feasible``: the other required conditions hold and
    ``lambda_o`` is above the tight threshold."""
    from dataclasses import replace

    import scipy

    from .verdict import Certificate

    v = theorem_8(gains, bounds)
    rng = np.random.default_rng(seed)
    lo_c = lambda_o_star(gains, bounds)
    hi = max(2.0 * lo_c, 1.0) if math.isfinite(lo_c) else 1e6
    if _worst_8_58(hi, gains, bounds, rng, 200)[0] < 0.0:
        hi *= 10.0
    lo = 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _worst_8_58(mid, gains, bounds, np.random.default_rng(seed), 400)[0] >= 0.0:
            hi = mid
        else:
            lo = mid
    lam_t = hi
    worst, sampled, x, ok = _worst_8_58(gains.lam_o, gains, bounds, np.random.default_rng(seed), n_samples)
    recheck = margin_8_58(gains.lam_o, gains, x[0:3], x[3:6], bounds.task_err)
    consistent = lam_t <= lo_c * (1 + 1e-6) if math.isfinite(lo_c) else True
    cert = Certificate("(8.58) worst case at lambda_o", worst >= 0.0, None, worst, "scipy-SLSQP", scipy.__version__,
                       "optimal" if ok else "solver_error", {"ftol": 1e-12, "bisection_steps": 40},
                       recheck_ok=bool(abs(recheck - worst) <= 1e-9 * max(1.0, abs(worst)) and worst <= sampled + 1e-12),
                       recheck_value=recheck, sampled_value=sampled,
                       argopt={"p_tilde": x[0:3].tolist(), "p_tilde_dot": x[3:6].tolist()},
                       info={"lambda_o_tight": lam_t, "lambda_o_closed": lo_c})
    others = all(c.holds for c in v.conditions if c.required and c.name != "task gain above lambda_o*")
    notes = [f"tight lambda_o* = {lam_t:.6g} ((8.58) worst case) against the closed form {lo_c:.6g} (8.60)"]
    if not consistent:
        notes.append("tight threshold above the closed form: the reading of (8.58) is inconsistent, closed form kept")
    cons = {"lambda_o_star_closed": lo_c, "lambda_o_star_tight": lam_t,
            "tight_feasible": bool(others and cert.certified and gains.lam_o >= lam_t)}
    return replace(v, certificates=(cert,), conservatism=cons, notes=tuple(v.notes) + tuple(notes))


# ---------------------------------------------------------------------------
# simulation check: closed-loop random reconfigurations
# ---------------------------------------------------------------------------
def verify_reconfigurations(gains: NSBGains, *, runs: int = 50, seed: int = 0, d: float = 10.0,
                            avoidance: str = "dynamic", saturation: str = "none", f_max: float = 27.0,
                            k_o=0.15, t_final: float = 150.0, dt: float = 0.01, Lambda_r: float = 0.1) -> dict:
    """Seeded random reconfigurations in closed loop ((8.7) on the plant (8.1)-(8.5)), minimum distance against d.

    Each run is :func:`toolbox.guidance.reconfiguration.random_case` (5-10 followers from standstill to
    standstill, every start and slot at least 1.5 d from the others) with the law's ``K_p = kp``,
    ``K_d = kd``, ``Gamma = gamma``, ``lambda_o = lam_o``.  ``k_o = "auto"`` takes each case's
    :func:`toolbox.guidance.reconfiguration_scenario.auto_k_o` (needs a force limit).  Returns the
    per-run minima, the worst, the runs below d with their pairs, and the verdict's feasibility.
    """
    from dataclasses import replace

    from ..errors import ToolboxInputError
    from ..guidance.reconfiguration import ReconfigurationGains, random_case, simulate_reconfiguration
    from ..guidance.reconfiguration_scenario import auto_k_o

    if isinstance(runs, bool) or int(runs) != runs or runs < 1:
        raise ToolboxInputError("runs", f"must be a positive integer, got {runs!r}")
    rg = ReconfigurationGains(K_p=gains.kp, K_d=gains.kd, gamma=gains.gamma, Lambda_r=Lambda_r, lambda_o=gains.lam_o)
    minima, below, k_used = [], [], []
    for k in range(int(runs)):
        case = random_case(seed + k, avoidance=avoidance, d=d, gains=rg, saturation=saturation, f_max=f_max,
                           t_final=t_final, dt=dt, k_o=0.15 if k_o == "auto" else k_o)
        if k_o == "auto":
            if case.saturation.value == "none":
                raise ToolboxInputError("k_o", "'auto' needs a force limit (saturation = 'axis' or 'norm')")
            case = replace(case, k_o=auto_k_o(case.members, d, f_max, Lambda_r, dt)["k_o"])
        r = simulate_reconfiguration(case)
        minima.append(float(r.min_distance))
        k_used.append(case.k_o)
        if r.min_distance < d:
            below.append({"seed": seed + k, "min_distance": float(r.min_distance), "pair": list(r.min_pair)})
    return {"theorem": "8", "feasible": theorem_8(gains, Bounds()).feasible, "runs": int(runs), "d": d,
            "min_distance": minima, "worst": min(minima), "below_d": below, "k_o": k_used,
            "saturation": saturation, "avoidance": avoidance}
