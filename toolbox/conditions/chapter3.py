r"""Gain conditions of the Chapter 3 theorems (proofs in Appendix B.6 and B.10-B.13).

One function per theorem; each returns a :class:`~toolbox.conditions.verdict.Verdict`.
Readings of the OCR (each re-derived from the proof, see the docstrings):

* Theorem 3.9, (B.87)-(B.91).  ``q12 = lambda/2 T_e [k_d e^{k2|e_w|^2} I - S(J w)]`` and
  ``||T_e|| = 1/2`` give ``||p12|| <= lambda/4 (k_d e^{k2 Delta^2} + j_M A)``, and Lemma 3.1 gives
  ``p11,m = lambda k_p/8``.  (B.89) then needs ``k_p >= 4 (k_d e^{k2 Delta^2} + j_M A)`` and
  ``lambda <= 4 k_d / (j_M + 2 k_d e^{k2 Delta^2} + 2 j_M A)``.  The printed (B.91) has the
  factor 2 and ``4 k_d/(j_M A + k_d e^{..} + j_M)``: a factor 2 less strict, what one gets with
  ``||T_e|| = 1/4``; we use the re-derived (valid) form.  The Schur form (B.97),
  ``lambda < 4 k_d / (j_M + 2 (k_d^2 e^{2 k2 Delta^2} + j_M^2 A^2)/k_p)``, matches the print.
* ``A = Delta + beta_w`` bounds ``|w|`` (text after (B.87)).
* Positive definiteness of the proofs' ``Y = V + lambda W`` ((B.83), (B.132), (B.207)):
  ``[[k_p I, lambda T_e J], [lambda J T_e^T, J]] > 0  <=>  lambda < 2 sqrt(k_p / j_M)``
  (Schur complement with ``T_e^T T_e = I/4``; the square root covers ``k_p/j_M``).
* Theorem 3.11, (B.140): ``phi = k_d e^{-2 k2} - beta_J (6 beta_w + Delta)/2`` (printed 6),
  ``psi = l_d delta_q - k_d - beta_J (4 beta_w + Delta)/2`` (re-derived from (B.133)-(B.138):
  the |e_ew|^2 terms sum to ``beta_J (4 beta_w + |e_w|)/2``; the print shows ``2 beta_w``).
  The thresholds of (B.154)-(B.156) are re-derived from (B.152) with the sub-block bounds
  (norms of (B.142)-(B.151)), see :func:`_output_feedback_closed`.
* Practical stability (Theorem A.10): the state ends in the smallest level set containing
  ``B_delta``, of radius ``R = sqrt(c_M/c_m) delta`` (``c_m |x|^2 <= V <= c_M |x|^2``).  We require
  ``R < Delta`` (the region the bounds were derived on, (B.227)-(B.228)) and ``R < sqrt 2``
  (``|e_q| < sqrt 2`` keeps ``eta > 0``, Assumption 3.1 / (3.11)).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..control.gains import ExpGains, NonlinearGains, PDPlusGains, SlidingGains
from ..errors import ToolboxInputError
from .. import symbolic as sym
from . import certificate as cert
from .params import Bounds, ExpOutputFeedbackGains, OutputFeedbackGains
from .verdict import Condition, Verdict

__all__ = [
    "theorem_3_5",
    "theorem_3_9",
    "corollary_3_1",
    "theorem_3_10",
    "theorem_3_11",
    "corollary_3_2",
    "theorem_3_12",
    "certify_3_5",
    "certify_3_9",
    "certify_3_10",
    "certify_3_11",
    "pd_lyapunov_bounds",
]

SQRT2 = math.sqrt(2.0)


def _check_type(gains, cls, theorem):
    if not isinstance(gains, cls):
        names = " or ".join(c.__name__ for c in cls) if isinstance(cls, tuple) else cls.__name__
        raise ToolboxInputError("gains", f"Theorem {theorem} takes {names}, got {type(gains).__name__}")


def _j_grid(b: Bounds):
    return np.linspace(b.j_m, b.j_M, 9)


def pd_lyapunov_bounds(kp_lo, kp_hi, lam, b: Bounds, j_grid=None):
    r"""(c_m, c_M) with ``c_m |x|^2 <= 1/2 (k_p xi + e_w^T J e_w) + lambda e_q^T T_e J e_w <= c_M |x|^2``.

    The quadratic form is ``1/2 [[k I, lambda T_e J], [lambda J T_e^T, J]]`` with
    ``k in [kp_lo, kp_hi]``; on each eigen-direction of J it reduces to
    ``1/2 [[k, lambda j/2], [lambda j/2, j]]`` (``|T_e v| = |v|/2``) plus a ``k/2`` direction.
    """
    js = np.asarray(_j_grid(b) if j_grid is None else j_grid, dtype=float)
    off = 0.25 * lam * js  # 1/2 * lambda j/2
    # eigenvalues of the symmetric 2x2 1/2 [[k, lambda j/2], [lambda j/2, j]], in closed form
    lo_k = 0.25 * (kp_lo + js) - np.sqrt((0.25 * (kp_lo - js)) ** 2 + off ** 2)
    hi_k = 0.25 * (kp_hi + js) + np.sqrt((0.25 * (kp_hi - js)) ** 2 + off ** 2)
    return float(min(kp_lo / 2.0, lo_k.min())), float(max(kp_hi / 2.0, hi_k.max()))


def _two_by_two_min(a, b, c):
    """lambda_min([[a, -b], [-b, c]]): lower bound on x^T P x/|x|^2 when ||p12|| <= b (numbers or arrays)."""
    return 0.5 * (a + c) - np.sqrt(0.25 * (a - c) ** 2 + b * b)


def _best_lambda(fun, lam_max, n=400, vectorized=False):
    """argmax of a scalar lower bound fun(lambda) over (0, lam_max] on a dense grid.

    ``vectorized``: ``fun`` takes the whole grid (an array) and returns an array.
    """
    if not lam_max > 0:
        return math.nan, -math.inf
    grid = lam_max * np.concatenate((np.geomspace(1e-4, 1.0, n // 2), np.linspace(0.0025, 1.0, n // 2)))
    vals = np.asarray(fun(grid), dtype=float) if vectorized else np.array([fun(l) for l in grid])
    i = int(np.argmax(vals))
    return float(grid[i]), float(vals[i])


def _region_conditions(R, b: Bounds, eq_region, extra=()):
    conds = [
        Condition("ultimate bound inside operating region", eq_region, R, b.delta_w, "upper",
                  note="R = sqrt(c_M/c_m) delta must lie in |e_w| <= Delta (Theorem A.10)"),
        Condition("ultimate bound keeps eta sign", "3.11", R, SQRT2, "upper",
                  note="|e_q| < sqrt 2 <=> eta > 0 (Assumption 3.1)"),
    ]
    return conds + list(extra)


def _residual_target(delta, b: Bounds, eq):
    if b.residual is None:
        return []
    return [Condition("residual below target", eq, delta, b.residual, "upper", strict=False)]


# ---------------------------------------------------------------------------
# Theorem 3.5 (sliding surface, unknown disturbance): (B.40)-(B.42)
# ---------------------------------------------------------------------------
def theorem_3_5(gains: SlidingGains, bounds: Bounds) -> Verdict:
    r"""Theorem 3.5 / (3.17): ``V_dot <= -x^T Q x + |x| beta_d``, ``Q = diag{gamma k_q/8 I, k_w I}`` (B.41).

    ``x = [e_q; s]``, ``delta = beta_d / q_m`` with ``q_m = min{gamma k_q/8, k_w}`` (B.41); the
    sandwich of (B.37)-(B.38), ``c_6 = min{k_q, j_m}/2``, ``c_7 = max{k_q, j_M}/2`` gives the
    ultimate bound ``R = sqrt(c_7/c_6) delta`` of (B.42)/Theorem A.10.  The proof holds in the
    large (no operating region), so only the Assumption 3.1 ball is checked.
    """
    _check_type(gains, SlidingGains, "3.5")
    b = bounds
    q_m = min(gains.gamma * gains.kq / 8.0, gains.kw)
    delta = b.disturbance / q_m
    c6 = 0.5 * min(gains.kq, b.j_m)
    c7 = 0.5 * max(gains.kq, b.j_M)
    R = math.sqrt(c7 / c6) * delta
    conds = [
        Condition("Q positive definite", "B.41", q_m, 0.0, "lower", note="q_m = min{gamma kq/8, kw}"),
        Condition("ultimate bound keeps eta sign", "B.42", R, SQRT2, "upper",
                  note="R = sqrt(c7/c6) delta < sqrt 2 keeps eta > 0 (Assumption 3.1, (3.11))"),
    ] + _residual_target(delta, b, "B.41")
    return Verdict("3.5", "sliding surface, unknown disturbance (3.17)", tuple(conds), delta=delta,
                   delta_equation="B.41", gains=_gd(gains), bounds=b.to_dict(), sandwich=(c6, c7),
                   notes=("proof holds in the large; delta_w is not used",))


def _tight_residual_3_5_exact(g: SlidingGains, beta_d):
    """sup |x| over {k_w r^2 + gamma k_q |eps|^2/4 <= beta_d r} (r = |s|, eta >= 0): 1-D, exact."""
    if beta_d == 0:
        return 0.0
    gk = g.gamma * g.kq
    r = np.linspace(0.0, beta_d / g.kw, 20001)
    gr = np.maximum(0.0, beta_d * r - g.kw * r * r)
    u = np.minimum(1.0, 4.0 * gr / gk)  # 1 - eta^2 <= u
    x2 = r * r + 2.0 * (1.0 - np.sqrt(1.0 - u))
    return float(np.sqrt(x2.max()))


def certify_3_5(gains: SlidingGains, bounds: Bounds, *, seed=0, n_starts=6):
    r"""Tight residual of Theorem 3.5: ``delta* = sup{|x| : -k_w|s|^2 - gamma k_q|T_e^T e_q|^2 + beta_d|s| >= 0}``.

    This drops the two norm steps of (B.41) (``|s| <= |x|`` and Lemma 3.1's 1/8, which is
    ``(1 + eta)/8`` exactly).  NLP over ``(|s|, q)`` by IPOPT, rechecked against the exact 1-D
    reduction.  Returns (Certificate, delta_tight).
    """
    g, b = gains, bounds
    exact = _tight_residual_3_5_exact(g, b.disturbance)
    opts = dict(cert.IPOPT_OPTIONS)
    tol = {"ipopt_tol": opts["ipopt.tol"], "recheck_rtol": 1e-4, "n_starts": n_starts, "seed": seed}
    if b.disturbance == 0:
        return cert.Certificate("tight residual (B.41)", True, None, 0.0, "closed form", "-", "optimal", tol,
                                recheck_ok=True, recheck_value=0.0), 0.0
    r = ca.SX.sym("r")
    q = ca.SX.sym("q", 4)
    gk = g.gamma * g.kq
    nlp = {"x": ca.vertcat(r, q), "f": -(r * r + 2 * (1 - q[0])),
           "g": ca.vertcat(g.kw * r * r + gk * ca.sumsqr(q[1:4]) / 4 - b.disturbance * r, ca.sumsqr(q))}
    solver = ca.nlpsol("t35", "ipopt", nlp, opts)
    rng = np.random.default_rng(seed)
    best = None
    for k in range(n_starts):
        eta = rng.random()
        d = rng.normal(size=3)
        d *= math.sqrt(1 - eta * eta) / np.linalg.norm(d)
        x0 = np.concatenate(([rng.random() * b.disturbance / g.kw], [eta], d))
        sol = solver(x0=x0, lbx=[0, 0, -1, -1, -1], ubx=[b.disturbance / g.kw, 1, 1, 1, 1],
                     lbg=[-ca.inf, 1], ubg=[0, 1])
        st = cert._status(solver.stats())
        f = math.sqrt(max(0.0, -float(sol["f"])))
        if best is None or (st == "optimal" and f > best[0]):
            best = (f, st, np.array(sol["x"]).ravel())
    f, st, z = best
    ok = abs(f - exact) <= 1e-4 * (1 + exact)
    value = max(f, exact)
    c = cert.Certificate("tight residual (B.41)", True, None, value, "ipopt (casadi)", ca.__version__,
                         st if ok or st != "optimal" else "recheck_failed", tol, recheck_ok=ok, recheck_value=exact,
                         sampled_value=exact, argopt={"s_norm": float(z[0]), "q": z[1:].tolist()})
    return c, value


# ---------------------------------------------------------------------------
# PD+ family with unknown disturbance: Theorems 3.9, 3.10, Corollary 3.1
# ---------------------------------------------------------------------------
def _pd_practical(kp, kd, alpha_hi, beta_M, nu_m, b: Bounds, *, route, eqs, lemma_c=1.0 / 8.0):
    """Shared closed-form conditions of (B.81)-(B.97) / (B.98)-(B.110).

    ``alpha_hi``: sup of alpha over the hemisphere (upper Lyapunov bound); ``beta_M = beta(Delta^2)``;
    ``nu_m``: inf of nu.  ``route``: "schur" ((B.93)-(B.97) required, (B.88)-(B.91) informational) or
    "triangulated" (the reverse).  ``lemma_c``: the constant of Lemma 3.1/4.1 (1/8).
    Returns (conditions, delta, lam, R, parts).
    """
    jM, A = b.j_M, b.A_bar
    cross = kd * beta_M + j_M_A(jM, A)
    kp_star = cross / (2.0 * lemma_c)  # lemma_c kp >= 2 * cross/4  <=>  kp >= cross/(2 lemma_c) = 4 cross
    lam_tri = kd * nu_m / (jM / 4.0 + cross / 2.0)
    Mnorm2 = (kd * beta_M) ** 2 + (jM * A) ** 2
    lam_schur = kd * nu_m / (jM / 4.0 + Mnorm2 / (16.0 * lemma_c * kp))
    lam_Y = 2.0 * math.sqrt(kp / jM)
    schur = route == "schur"
    lam_route = lam_schur if schur else lam_tri
    lam_max = min(lam_route, lam_Y, 1.0)

    def p_m(lam):
        return _two_by_two_min(lam * kp * lemma_c, lam / 4.0 * math.sqrt(Mnorm2), kd * nu_m - lam * jM / 4.0)

    route_ok = schur or kp >= kp_star
    lam, pm = _best_lambda(p_m, lam_max, vectorized=True)
    if pm > 0:  # the 2x2 norm bound is valid whichever route's thresholds hold
        delta = 2.0 * b.disturbance / pm
        c_m, c_M = pd_lyapunov_bounds(kp, kp * alpha_hi, lam, b)
        R = math.sqrt(c_M / c_m) * delta
    else:
        delta, R = math.inf, math.inf
        c_m = c_M = None
    conds = [
        Condition("kp above triangulation threshold", eqs["kp"], kp, kp_star, "lower", strict=False,
                  required=not schur, note="kp >= 4 (kd beta(Delta^2) + j_M A), re-derived (B.89)"),
        Condition("lambda interval (triangulated)", eqs["lam_tri"], lam_tri, 0.0, "lower", required=False,
                  lambda_max=min(lam_tri, lam_Y, 1.0)),
        Condition("lambda interval (Schur)", eqs["lam_schur"], lam_schur, 0.0, "lower", required=schur,
                  lambda_max=min(lam_schur, lam_Y, 1.0)),
        Condition("Y positive definite", eqs["Y"], lam_Y, 0.0, "lower", required=False, lambda_max=lam_Y,
                  note="lambda < 2 sqrt(kp/j_M)"),
    ]
    conds += _region_conditions(R, b, eqs["delta"])
    conds += _residual_target(delta, b, eqs["delta"])
    parts = {"kp_star": kp_star, "lam_tri": lam_tri, "lam_schur": lam_schur, "lam_Y": lam_Y, "p_m": pm,
             "lam_max": lam_max, "sandwich": None if c_m is None else (c_m, c_M)}
    return conds, delta, lam, R, parts


def j_M_A(jM, A):
    return jM * A


def theorem_3_9(gains, bounds: Bounds) -> Verdict:
    r"""Theorem 3.9 / (3.20), exponential gains, unknown disturbance: (B.81)-(B.97).

    ``Y = V + lambda W``, ``Y_dot <= -x^T P x + 2 beta_d |x|`` (B.86) with P of (B.87); the
    Schur-complement route (B.93)-(B.97) bounds lambda alone (required); the triangulated route
    (B.88)-(B.91) also bounds kp (reported, informational).  ``delta' = 2 beta_d/p_m`` (B.92),
    p_m from the 2x2 norm bound of P at the lambda that maximises it.
    """
    if isinstance(gains, PDPlusGains):
        gains = ExpGains(gains.kp, gains.kd, 1e-300, 1e-300)
    _check_type(gains, ExpGains, "3.9")
    b = bounds
    beta_M = math.exp(gains.k2 * b.delta_w ** 2)
    conds, delta, lam, R, parts = _pd_practical(
        gains.kp, gains.kd, math.exp(2 * gains.k1), beta_M, 1.0, b, route="schur",
        eqs={"kp": "B.91", "lam_tri": "B.91", "lam_schur": "B.97", "Y": "B.83", "delta": "B.92"})
    return Verdict("3.9", "PD+ with exponential gains, unknown disturbance (3.20)", tuple(conds), delta=delta,
                   delta_equation="B.92", lam=lam, gains=_gd(gains), bounds=b.to_dict(), sandwich=parts["sandwich"],
                   notes=(f"p_m = {parts['p_m']:.6g} at lambda = {lam:.6g}",))


def corollary_3_1(gains: PDPlusGains, bounds: Bounds) -> Verdict:
    """Corollary 3.1 / (3.15): PD+ with unknown disturbance, 'along the lines of Theorem 3.9' (k1 = k2 = 0)."""
    _check_type(gains, PDPlusGains, "C3.1")
    v = theorem_3_9(gains, bounds)
    return Verdict("C3.1", "PD+, unknown disturbance (3.15)", v.conditions, delta=v.delta, delta_equation="B.92",
                   lam=v.lam, gains=_gd(gains), bounds=v.bounds, notes=v.notes, sandwich=v.sandwich)


def theorem_3_10(gains: NonlinearGains, bounds: Bounds) -> Verdict:
    r"""Theorem 3.10 / (3.21), general nonlinear gains: (B.98)-(B.110).

    P of (B.105); (B.107) needs ``k_p >= 4 (k_d beta(Delta^2) + j_M A)`` and
    ``lambda <= 4 k_d nu(4) / (j_M + 2 k_d beta(Delta^2) + 2 j_M A)`` (re-derived like (B.91); the
    print has ``2 k_d nu(4) / (zeta + k_d beta(Delta^2) + beta_J)``).  ``nu`` is taken at
    ``|e_q|^2 = 4`` as printed (valid on all of S^3).  The thesis proof is the triangulated one, so
    those conditions are required here; the Schur form is reported.
    """
    _check_type(gains, NonlinearGains, "3.10")
    b = bounds
    beta_M = float(gains.beta(b.delta_w ** 2))
    nu_m = float(gains.nu(4.0))
    alpha_hi = float(gains.alpha(2.0))
    conds, delta, lam, R, parts = _pd_practical(
        gains.kp, gains.kd, alpha_hi, beta_M, nu_m, b, route="triangulated",
        eqs={"kp": "B.109", "lam_tri": "B.109", "lam_schur": "B.97", "Y": "B.101", "delta": "B.110"})
    conds = list(conds)
    # in the triangulated route the lambda interval carries the admissible lambda
    conds[1] = Condition("lambda interval (triangulated)", "B.109", parts["lam_tri"], 0.0, "lower", required=True,
                         lambda_max=min(parts["lam_tri"], parts["lam_Y"], 1.0))
    conds[2] = Condition("lambda interval (Schur)", "B.97", parts["lam_schur"], 0.0, "lower", required=False,
                         lambda_max=min(parts["lam_schur"], parts["lam_Y"], 1.0))
    return Verdict("3.10", "PD+ with nonlinear gains, unknown disturbance (3.21)", tuple(conds), delta=delta,
                   delta_equation="B.110", lam=lam, gains=_gd(gains), bounds=b.to_dict(), sandwich=parts["sandwich"],
                   notes=(f"p_m = {parts['p_m']:.6g} at lambda = {lam:.6g}",))


# ---- tight level for Theorem 3.9 ------------------------------------------------
def _sym(M):
    return 0.5 * (M + M.T)


def _pd_gain_fns(g):
    """(kp, kd, alpha, beta, nu) of a PD-family gain set as CasADi callables of r = |x|^2 (Table 3.1,
    :mod:`toolbox.symbolic.gain_functions`; constant functions for PD+, exponentials for (3.20))."""
    if not isinstance(g, (PDPlusGains, ExpGains, NonlinearGains)):
        raise ToolboxInputError("gains", f"not a PD-family gain set: {type(g).__name__}")
    a, bt, n = g.functions()
    return (g.kp, g.kd, (lambda r: sym.alpha(a.code, a.k, a.a, r)), (lambda r: sym.alpha(bt.code, bt.k, bt.a, r)),
            (lambda r: sym.nu(n.code, n.k, n.a, r)))


def _blocks_3_9(g, J, syms):
    """Blocks of P(x) of (B.87) (Theorem 3.9) / (B.105) (Theorem 3.10, alpha, beta, nu general)."""
    q, ew, wd = syms["q"], syms["e_w"], syms["w_d"]
    eta, eps = q[0], q[1:4]
    r_q = 2 * (1 - eta)
    kp, kd, fa, fb, fn = _pd_gain_fns(g)
    d = kp * fa(r_q) * (1 + eta) / 8.0  # |T_e^T e_q|^2 = (1 + eta)/8 |e_q|^2 exactly
    cw = kd * fb(ca.sumsqr(ew)) * fn(r_q)
    Mx = cw * ca.DM.eye(3) - sym.skew(ca.mtimes(J, ew + wd))
    A = eta * ca.DM.eye(3) + sym.skew(eps)
    Rjj = -0.25 * _sym(ca.mtimes(A.T, J))
    return d, cw, Mx, Rjj, sym.error_kinematics_matrix(q, 1.0)


def certify_3_9(gains, bounds: Bounds, *, lam=None, seed=0, n_samples=3000, n_starts=6):
    r"""Tight level of Theorem 3.9 (and Corollary 3.1, Theorem 3.10): the largest lambda with
    ``P(x; lambda) > 0`` on the region and ``min lambda_min P(x; lambda)`` there (hemisphere,
    ``|e_w| <= Delta``, ``|w_d| <= beta_w``).

    P of (B.87) with ``p11 = lambda k_p alpha(|e_q|^2) (1 + eta)/8 I`` (Lemma 3.1's exact ratio)
    and ``c = k_d beta(|e_w|^2) nu(|e_q|^2)`` (``alpha = e^{k1 r}``, ``beta = e^{k2 r}``, ``nu = 1`` for
    3.9; the Table 3.1 functions for 3.10, (B.105), at the actual state instead of ``beta(Delta^2)``
    and ``nu(4)``).  ``P = [[lambda d I, lambda/2 T_e M], [., c I + lambda R]]`` so ``P > 0`` iff
    ``lambda < 1 / lambda_max(c^-1 (-R + M^T M/(16 d))``.  Returns (cert_lambda, cert_pm, lam_tight, p_m_tight).
    """
    if isinstance(gains, PDPlusGains):
        gains = ExpGains(gains.kp, gains.kd, 1e-300, 1e-300)
    b = bounds
    J = ca.DM(b.inertia)
    region = [("quat", "q", 0.0), ("ball", "e_w", b.delta_w, 3), ("ball", "w_d", b.w_d, 3)]
    which = "B.105" if isinstance(gains, NonlinearGains) else "B.87"

    def build_MC(s):
        d, cw, Mx, Rjj, _ = _blocks_3_9(gains, J, s)
        Meff = -Rjj + ca.mtimes(Mx.T, Mx) / (16.0 * d)
        return Meff, cw * ca.DM.ones(3)

    c1 = cert.max_gen_eig_over_region(f"lambda_max of P(x) ({which})", build_MC, region, n_samples=n_samples,
                                      n_starts=n_starts, seed=seed)
    jM_true = float(np.linalg.eigvalsh(b.inertia)[-1])
    lam_t = min(1.0 / c1.margin if c1.margin > 0 else math.inf, 2 * math.sqrt(gains.kp / jM_true), 1.0)
    if lam is None:
        lam = (theorem_3_10(gains, b) if isinstance(gains, NonlinearGains) else theorem_3_9(gains, b)).lam
    if not (lam is not None and math.isfinite(lam) and lam > 0):
        lam = 0.5 * lam_t
    lam_eval = lam

    def build_Q(s):
        d, cw, Mx, Rjj, T = _blocks_3_9(gains, J, s)
        top = ca.horzcat(lam_eval * d * ca.DM.eye(4), 0.5 * lam_eval * ca.mtimes(T, Mx))
        bot = ca.horzcat(0.5 * lam_eval * ca.mtimes(T, Mx).T, cw * ca.DM.eye(3) + lam_eval * Rjj)
        return ca.vertcat(top, bot)

    c2 = cert.min_eig_over_region(f"p_m of P(x; lambda) ({'B.110' if which == 'B.105' else 'B.92'})", build_Q, region,
                                  n_samples=n_samples, n_starts=n_starts, seed=seed + 1)
    return c1, c2, lam_t, c2.margin


def certify_3_10(gains: NonlinearGains, bounds: Bounds, *, lam=None, seed=0, n_samples=3000, n_starts=6):
    """Tight level of Theorem 3.10: :func:`certify_3_9` on P of (B.105) with the actual alpha, beta, nu."""
    _check_type(gains, NonlinearGains, "3.10")
    return certify_3_9(gains, bounds, lam=lam, seed=seed, n_samples=n_samples, n_starts=n_starts)


# ---------------------------------------------------------------------------
# Output feedback: Theorem 3.11, Corollary 3.2, Theorem 3.12 (and Theorem 4.3 reuses it)
# ---------------------------------------------------------------------------
def _output_feedback_closed(kp, kd, lp, ld_eff, delta_q, b: Bounds, *, kd_lo, kp_hi, lp_hi, c_phi, eqs,
                            lam_fixed=None, lemma_c=1.0 / 8.0):
    r"""Closed-form conditions of (B.152)-(B.156) / (B.220)-(B.226).

    Sub-block norm bounds (``||T|| = 1/2``, ``||eta I + S(eps)|| = 1``, ``A = Delta + beta_w``):
    ``q12 <= lambda/4 (k_d + j_M A + j_M beta_w)``, ``q14 <= lambda/4 (j_M beta_w + k_d)``,
    ``q23 <= lambda/4 (k_d + j_M beta_w)``, ``q34 <= lambda/4 (j_M beta_w + l + k_d)``,
    ``q11 >= lambda k_p/8``, ``q33 >= lambda l_p/8``, ``q22 >= phi - lambda j_M/4``,
    ``q44 >= psi - lambda j_M/4`` (``l`` the observer gain multiplying ``eta_e I + S(eps_e)``).
    (B.221) then gives ``k_p >= kp* = 4 (2 k_d + j_M A + 2 j_M beta_w)``,
    ``l_p >= lp* = 4 (2 k_d + 2 j_M beta_w + l)``,
    ``lambda <= phi / (j_M/4 + k_d + j_M (A + 2 beta_w)/2)`` and
    ``lambda <= psi / (j_M/4 + k_d + j_M beta_w + l/2)``; ``q_m = min(q_ii,m)/2`` (B.222).
    """
    jM, A, bw = b.j_M, b.A_bar, b.w_d
    kd_star = 0.5 * jM * (c_phi * bw + b.delta_w) * (kd / kd_lo)
    phi = kd_lo - 0.5 * jM * (c_phi * bw + b.delta_w)
    psi = ld_eff * delta_q - kd - 0.5 * jM * (4 * bw + b.delta_w)
    ld_star = (kd + 0.5 * jM * (4 * bw + b.delta_w)) / delta_q  # in units of ld_eff
    kp_star = 4 * (2 * kd + jM * A + 2 * jM * bw)
    lp_star = 4 * (2 * kd + 2 * jM * bw + ld_eff)
    lam_phi = phi / (jM / 4 + kd + jM * (A + 2 * bw) / 2)
    lam_psi = psi / (jM / 4 + kd + jM * bw + ld_eff / 2)
    lam_P = 2 * math.sqrt(min(kp, lp) / jM)
    lam_Q = min(lam_phi, lam_psi)
    lam_max = min(lam_P, lam_Q, 1.0)

    def q_m(lam):
        # lambda_min of the 4x4 matrix of sub-block norm bounds: valid without (B.221);
        # lam a number or an array (one matrix per value, one batched eigvalsh)
        lam_a = np.atleast_1d(np.asarray(lam, dtype=float))
        c = lam_a / 4.0
        N = np.zeros((len(lam_a), 4, 4))
        N[:, 0, 0] = lam_a * kp * lemma_c
        N[:, 1, 1] = phi - lam_a * jM / 4
        N[:, 2, 2] = lam_a * lp * lemma_c
        N[:, 3, 3] = psi - lam_a * jM / 4
        N[:, 0, 1] = N[:, 1, 0] = -c * (kd + jM * A + jM * bw)
        N[:, 0, 3] = N[:, 3, 0] = -c * (jM * bw + kd)
        N[:, 1, 2] = N[:, 2, 1] = -c * (kd + jM * bw)
        N[:, 2, 3] = N[:, 3, 2] = -c * (jM * bw + ld_eff + kd)
        e = np.linalg.eigvalsh(N)[:, 0]
        return e if np.ndim(lam) else float(e[0])

    if lam_fixed is None:
        lam, qm = _best_lambda(q_m, min(lam_P, 1.0) if lam_Q > 0 else 0.0, vectorized=True)
    else:
        lam, qm = lam_fixed, q_m(lam_fixed)
    if qm > 0:
        delta = 2 * b.disturbance / qm
        c1m, c1M = pd_lyapunov_bounds(kp, kp_hi, lam, b)
        c2m, c2M = pd_lyapunov_bounds(lp, lp_hi, lam, b)
        R = math.sqrt(max(c1M, c2M) / min(c1m, c2m)) * delta
        sandwich = (min(c1m, c2m), max(c1M, c2M))
    else:
        delta = R = math.inf
        sandwich = None
    conds = [
        Condition("phi positive (kd above kd*)", eqs["phi"], kd, kd_star, "lower", note="phi(kd, Delta) > 0"),
        Condition("psi positive (ld above ld*)", eqs["psi"], ld_eff, ld_star, "lower", note="psi(kd, ld, Delta) > 0"),
        Condition("kp above kp*", eqs["kp"], kp, kp_star, "lower", strict=False),
        Condition("lp above lp*", eqs["lp"], lp, lp_star, "lower", strict=False),
        Condition("P positive definite", eqs["P"], lam_P, 0.0, "lower", required=False, lambda_max=lam_P,
                  note="lambda < 2 sqrt(min{kp, lp}/j_M)"),
    ]
    if lam_fixed is None:
        conds.append(Condition("lambda interval nonempty", eqs["lam"], lam_Q, 0.0, "lower", required=False,
                               lambda_max=lam_max, note="implied by phi > 0 and psi > 0"))
    else:
        conds.append(Condition("lambda below P bound", eqs["P"], lam_fixed, lam_P, "upper", lambda_max=lam_P))
        conds.append(Condition("lambda below Q bound", eqs["lam"], lam_fixed, min(lam_Q, 1.0), "upper",
                               lambda_max=min(lam_Q, 1.0)))
    parts = dict(phi=phi, psi=psi, kd_star=kd_star, ld_star=ld_star, kp_star=kp_star, lp_star=lp_star,
                 lam_P=lam_P, lam_phi=lam_phi, lam_psi=lam_psi, lam_max=lam_max, q_m=qm, sandwich=sandwich)
    return conds, delta, lam, R, parts


def theorem_3_11(gains: OutputFeedbackGains, bounds: Bounds, *, _theorem="3.11", _title=None) -> Verdict:
    r"""Theorem 3.11, controller-observer (3.27)-(3.29): P > 0 (B.132), phi/psi (B.140), thresholds
    and lambda bound (B.154)-(B.156), ``delta = 2 beta_d / q_m`` (B.156).

    Assumption 3.5 (``eta_e >= delta_q``, ``bounds.eta_e_min``) enters psi; the ultimate bound must
    also keep ``eta_e >= delta_q``: ``R < sqrt(2 (1 - delta_q))``.
    """
    _check_type(gains, (ExpOutputFeedbackGains, OutputFeedbackGains), _theorem)
    g, b = gains, bounds
    eqs = {"phi": "B.140", "psi": "B.140", "kp": "B.154", "lp": "B.155", "P": "B.132", "lam": "B.156"}
    if _theorem == "3.12":
        eqs = {"phi": "B.140", "psi": "B.140", "kp": "B.161", "lp": "B.162", "P": "B.132", "lam": "B.163"}
    conds, delta, lam, R, parts = _output_feedback_closed(
        g.kp, g.kd, g.lp, g.ld, b.eta_e_min, b, kd_lo=g.kd * math.exp(-2 * g.k2), kp_hi=g.kp * math.exp(2 * g.k1),
        lp_hi=g.lp * math.exp(2 * g.k3), c_phi=6.0, eqs=eqs)
    conds += _region_conditions(R, b, "B.156", extra=[
        Condition("ultimate bound keeps eta_e above delta_q", "Assumption 3.5", R, math.sqrt(2 * (1 - b.eta_e_min)),
                  "upper", note="|e_eq|^2 = 2 (1 - eta_e)")])
    conds += _residual_target(delta, b, "B.156")
    title = _title or "controller-observer with exponential gains (3.27)-(3.29)"
    return Verdict(_theorem, title, tuple(conds), delta=delta, delta_equation="B.156", lam=lam, gains=_gd(g),
                   bounds=b.to_dict(), sandwich=parts["sandwich"], notes=(f"q_m = {parts['q_m']:.6g} at lambda = {lam:.6g}",))


def corollary_3_2(gains: OutputFeedbackGains, bounds: Bounds) -> Verdict:
    """Corollary 3.2, (3.30)-(3.32): the constant-gain controller-observer, by the Theorem 3.11 proof (k1=k2=k3=0)."""
    _check_type(gains, OutputFeedbackGains, "C3.2")
    g = gains  # k1 = k2 = k3 = 0
    return theorem_3_11(g, bounds, _theorem="C3.2", _title="controller-observer, constant gains (3.30)-(3.32)")


def theorem_3_12(gains: OutputFeedbackGains, bounds: Bounds) -> Verdict:
    r"""Theorem 3.12: the Theorem 3.11 structure without Assumptions 3.1/3.5, on the restricted
    domain ``R`` of the statement (``eta, eta_e >= delta_q``, ``|e_w| < a = Delta``); thresholds
    (B.161)-(B.163) have the form of (B.154)-(B.156) with the domain bounds.
    """
    return theorem_3_11(gains, bounds, _theorem="3.12", _title="controller-observer on a restricted domain")


def _blocks_output_feedback(J, jM, s, *, kp, kd, lp, ld_eff, k1, k2, k3, c_phi, h=1.0):
    """CasADi blocks of Q(x) of (B.142)-(B.151) / (B.219) at the actual state (tight level)."""
    q, ew, qe, wd = s["q"], s["e_w"], s["q_e"], s["w_d"]
    eta, eps = q[0], q[1:4]
    etae, epse = qe[0], qe[1:4]
    I3 = ca.DM.eye(3)
    r_q = 2 * (1 - h * eta)
    r_e = 2 * (1 - etae)
    kdn = kd * ca.exp(-k2 * r_q)
    d1 = kp * ca.exp(k1 * r_q) * (1 + h * eta) / 8.0
    d3 = lp * ca.exp(k3 * r_e) * (1 + etae) / 8.0
    T = sym.error_kinematics_matrix(q, h)
    Te = sym.error_kinematics_matrix(qe, 1.0)
    w = ew + wd
    nw = ca.sqrt(ca.sumsqr(ew) + 1e-16)
    nd = ca.sqrt(ca.sumsqr(wd) + 1e-16)
    phi = kdn - 0.5 * jM * (c_phi * nd + nw)
    psi = ld_eff * etae - kdn - 0.5 * jM * (4 * nd + nw)
    A = h * eta * I3 + sym.skew(eps)
    Ae = etae * I3 + sym.skew(epse)
    B12 = 0.5 * ca.mtimes(T, kdn * I3 - sym.skew(ca.mtimes(J, w)) + ca.mtimes(J, sym.skew(wd)))
    B14 = 0.5 * ca.mtimes(T, ca.mtimes(sym.skew(wd), J) - kdn * I3)
    B32 = 0.5 * ca.mtimes(Te, (kdn * I3 - sym.skew(ca.mtimes(J, wd))).T)
    B34 = 0.5 * ca.mtimes(Te, ca.mtimes(sym.skew(wd), J) + ld_eff * Ae - kdn * I3)
    R22 = -0.25 * _sym(ca.mtimes(A.T, J))
    R44 = -0.25 * _sym(ca.mtimes(Ae.T, J))
    return dict(d1=d1, d3=d3, phi=phi, psi=psi, B12=B12, B14=B14, B32=B32, B34=B34, R22=R22, R44=R44)


def certify_output_feedback(blocks_fn, region, lam, *, seed=0, n_samples=3000, n_starts=6, names=("", "")):
    """Tight lambda_max (Schur on the S = (e_q, e_eq) blocks) and p_m at lambda over the region."""

    def build_MC(s):
        k = blocks_fn(s)
        DSR = ca.vertcat(ca.horzcat(k["B12"], k["B14"]), ca.horzcat(k["B32"], k["B34"]))
        Dinv = ca.diag(ca.vertcat(ca.DM.ones(4) / k["d1"], ca.DM.ones(4) / k["d3"]))
        DRR = ca.diagcat(k["R22"], k["R44"])
        Meff = -DRR + ca.mtimes(ca.mtimes(DSR.T, Dinv), DSR)
        return Meff, ca.vertcat(k["phi"] * ca.DM.ones(3), k["psi"] * ca.DM.ones(3))

    c1 = cert.max_gen_eig_over_region(names[0], build_MC, region, n_samples=n_samples, n_starts=n_starts, seed=seed)

    def build_Q(s):
        k = blocks_fn(s)
        Z43, Z33, Z44 = ca.DM.zeros(4, 3), ca.DM.zeros(3, 3), ca.DM.zeros(4, 4)
        r1 = ca.horzcat(lam * k["d1"] * ca.DM.eye(4), lam * k["B12"], Z44, lam * k["B14"])
        r2 = ca.horzcat(lam * k["B12"].T, k["phi"] * ca.DM.eye(3) + lam * k["R22"], lam * k["B32"].T, Z33)
        r3 = ca.horzcat(Z44, lam * k["B32"], lam * k["d3"] * ca.DM.eye(4), lam * k["B34"])
        r4 = ca.horzcat(lam * k["B14"].T, Z33, lam * k["B34"].T, k["psi"] * ca.DM.eye(3) + lam * k["R44"])
        return ca.vertcat(r1, r2, r3, r4)

    c2 = cert.min_eig_over_region(names[1], build_Q, region, n_samples=n_samples, n_starts=n_starts, seed=seed + 1)
    return c1, c2


def certify_3_11(gains: OutputFeedbackGains, bounds: Bounds, *, lam=None, seed=0, n_samples=3000, n_starts=6):
    """Tight level of Theorem 3.11: Q(x) of (B.142)-(B.151) over the hemisphere, |e_w| <= Delta,
    eta_e >= delta_q, |w_d| <= beta_w.  Returns (cert_lambda, cert_qm, lam_tight, q_m_tight)."""
    g, b = gains, bounds
    J = ca.DM(b.inertia)
    jM = float(np.linalg.eigvalsh(b.inertia)[-1])
    region = [("quat", "q", 0.0), ("ball", "e_w", b.delta_w, 3), ("quat", "q_e", b.eta_e_min),
              ("ball", "w_d", b.w_d, 3)]
    if lam is None:
        lam = theorem_3_11(g, b).lam
    if not (lam and lam > 0 and math.isfinite(lam)):
        lam = 1e-3

    def fn(s):
        return _blocks_output_feedback(J, jM, s, kp=g.kp, kd=g.kd, lp=g.lp, ld_eff=g.ld, k1=g.k1, k2=g.k2, k3=g.k3,
                                       c_phi=6.0)

    c1, c2 = certify_output_feedback(fn, region, lam, seed=seed, n_samples=n_samples, n_starts=n_starts,
                                     names=("lambda_max of Q(x) (B.156)", "q_m of Q(x; lambda) (B.156)"))
    lam_t = min(1.0 / c1.margin if c1.feasible and c1.margin > 0 else (0.0 if not c1.feasible else math.inf),
                2 * math.sqrt(min(g.kp, g.lp) / jM), 1.0)
    return c1, c2, lam_t, c2.margin


def _gd(g):
    from dataclasses import asdict, is_dataclass

    if not is_dataclass(g):
        return None
    out = {}
    for k, v in asdict(g).items():
        out[k] = v if isinstance(v, (int, float, str, type(None))) else str(v)
    return out
