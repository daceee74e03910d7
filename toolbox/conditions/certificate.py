r"""Numerical certificates for the state-dependent matrices of the proofs.

Three tools, each returning a :class:`toolbox.conditions.verdict.Certificate`:

* :func:`min_eig_over_region` - ``min_x lambda_min(Q(x))`` over a compact region: a CasADi
  NLP (``min v^T Q(x) v, |v| = 1``) solved by IPOPT from several seeded starts (the best
  samples and random points), cross-checked by dense seeded sampling with NumPy
  ``eigvalsh``.
* :func:`max_gen_eig_over_region` - ``max_x lambda_max(C(x)^-1/2 M(x) C(x)^-1/2)`` (the
  reciprocal of the largest admissible lambda of a matrix ``Q = C + lambda D``), NLP
  ``max v^T M v, v^T C v = 1``.
* :func:`lmi_max_lambda` - cvxpy/Clarabel: the largest lambda with ``P0_i + lambda P1_i >= eps I``
  at the vertices ``i`` of a polytope (exact when P is affine in the vertex parameters).

A certificate counts only when the solver status is ``"optimal"`` and the independent NumPy
recheck agrees (the eigenvalue at the solver's arg-opt equals its objective, and no sample
beats it).  The NLP certificates are *numerical worst cases* (local solver plus sampling),
not interval-arithmetic proofs; the LMI certificate is exact for polytopic dependence.

A region is a list of variables, each ``("quat", name, eta_min)`` (unit quaternion, scalar
first, ``eta >= eta_min``) or ``("ball", name, radius, dim)`` (``|x| <= radius``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from ..symbolic import skew  # re-exported: the cross-product operator of the symbolic layer
from .verdict import Certificate

__all__ = [
    "IPOPT_OPTIONS",
    "skew",
    "min_eig_over_region",
    "max_gen_eig_over_region",
    "lmi_max_lambda",
    "sample_region",
    "max_norm_over_region",
]

#: IPOPT options, passed explicitly (CONVENTIONS item 9); they travel with every result.
IPOPT_OPTIONS = {
    "ipopt.tol": 1e-10,
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.max_iter": 3000,
    "ipopt.mu_strategy": "adaptive",
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}
#: Relative tolerance of the NumPy recheck.
RECHECK_RTOL = 1e-6


def _dim(var):
    return 4 if var[0] == "quat" else int(var[3])


def _symbols(region):
    syms = {}
    parts = []
    for var in region:
        s = ca.SX.sym(var[1], _dim(var))
        syms[var[1]] = s
        parts.append(s)
    return syms, ca.vertcat(*parts)


def sample_region(region, n, rng):
    """Seeded samples of the region, shape (n, sum of dims); half of each ball on its boundary."""
    cols = []
    for var in region:
        if var[0] == "quat":
            eta_min = float(var[2])
            u = rng.random(n)
            # eta spread over [eta_min, 1] with extra mass at both ends
            eta = eta_min + (1.0 - eta_min) * np.where(u < 0.15, 0.0, np.where(u > 0.9, 1.0, rng.random(n)))
            d = rng.normal(size=(n, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            cols.append(np.column_stack((eta, d * np.sqrt(np.maximum(0.0, 1.0 - eta**2))[:, None])))
        else:
            r, k = float(var[2]), int(var[3])
            d = rng.normal(size=(n, k))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            rad = np.where(rng.random(n) < 0.5, 1.0, rng.random(n) ** (1.0 / k)) * r
            cols.append(d * rad[:, None])
    return np.hstack(cols)


def _constraints(region, syms):
    g, lbg, ubg = [], [], []
    lbx, ubx = [], []
    for var in region:
        s = syms[var[1]]
        if var[0] == "quat":
            g.append(ca.sumsqr(s))
            lbg.append(1.0)
            ubg.append(1.0)
            lbx += [float(var[2])] + [-1.0] * 3
            ubx += [1.0] * 4
        else:
            r = float(var[2])
            if r > 0.0:
                g.append(ca.sumsqr(s))
                lbg.append(-ca.inf)
                ubg.append(r * r)
            lbx += [-r] * _dim(var)
            ubx += [r] * _dim(var)
    return g, lbg, ubg, lbx, ubx


def _status(stats) -> str:
    rs = stats.get("return_status", "")
    if rs == "Solve_Succeeded":
        return "optimal"
    if rs in ("Solved_To_Acceptable_Level",):
        return "optimal_inaccurate"
    if "Infeasible" in rs:
        return "infeasible"
    return "solver_error"


def mapped(fun, N, *args):
    """A CasADi function with one (n, m) output evaluated N times in one mapped call -> (N, n, m).

    Each argument either has the function's input size (the same for all N evaluations) or N such
    blocks side by side (one per evaluation)."""
    out = np.array(fun.map(N)(*args))
    return out.reshape(fun.size1_out(0), N, fun.size2_out(0)).transpose(1, 0, 2)


def _batch(fun, X):
    """Evaluate a CasADi function of one parameter vector on the rows of X -> (N, n, m)."""
    return mapped(fun, X.shape[0], X.T)


def _unpack(region, x):
    out, k = {}, 0
    for var in region:
        d = _dim(var)
        out[var[1]] = np.asarray(x[k:k + d], float).ravel().tolist()
        k += d
    return out


def min_eig_over_region(name, build_Q, region, *, n_samples=4000, n_starts=6, seed=0, ipopt_options=None):
    """Certificate for ``m* = min over the region of lambda_min(Q(x))``; ``feasible = m* > 0``.

    ``build_Q(syms) -> SX`` (symmetric).  The returned margin is the smallest value found by
    either the NLP or the samples (so it is never optimistic relative to what was seen).
    """
    opts = dict(IPOPT_OPTIONS if ipopt_options is None else ipopt_options)
    rng = np.random.default_rng(seed)
    syms, p = _symbols(region)
    Q = build_Q(syms)
    Q = 0.5 * (Q + Q.T)
    n = Q.shape[0]
    fQ = ca.Function("Q", [p], [Q])
    X = sample_region(region, n_samples, rng)
    eigs = np.linalg.eigvalsh(_batch(fQ, X))[:, 0]
    order = np.argsort(eigs)
    sampled = float(eigs[order[0]])

    v = ca.SX.sym("v", n)
    g, lbg, ubg, lbx, ubx = _constraints(region, syms)
    g.append(ca.sumsqr(v))
    lbg.append(1.0)
    ubg.append(1.0)
    lbx += [-1.0] * n
    ubx += [1.0] * n
    nlp = {"x": ca.vertcat(p, v), "f": ca.bilin(Q, v, v), "g": ca.vertcat(*g)}
    solver = ca.nlpsol("mineig", "ipopt", nlp, opts)
    best = None
    starts = [X[i] for i in order[: max(1, n_starts // 2)]] + list(sample_region(region, n_starts - n_starts // 2, rng))
    for x0 in starts:
        w, V = np.linalg.eigh(np.array(fQ(x0)))
        z0 = np.concatenate((x0, V[:, 0]))
        try:
            sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            st = _status(solver.stats())
        except RuntimeError:
            continue
        f = float(sol["f"])
        if best is None or (st == "optimal" and (best[1] != "optimal" or f < best[0])) or (
            best[1] != "optimal" and f < best[0]
        ):
            best = (f, st, np.array(sol["x"]).ravel())
    tol = {"ipopt_tol": opts.get("ipopt.tol"), "recheck_rtol": RECHECK_RTOL, "n_samples": n_samples, "n_starts": n_starts, "seed": seed}
    version = ca.__version__
    if best is None:
        return Certificate(name, sampled > 0, None, sampled, "ipopt (casadi)", version, "solver_error", tol,
                           sampled_value=sampled)
    f, st, z = best
    xp = z[: p.shape[0]]
    Qx = np.array(fQ(xp))
    lam_np = float(np.linalg.eigvalsh(Qx)[0])
    scale = 1.0 + abs(lam_np)
    recheck = abs(lam_np - f) <= 1e-5 * scale and sampled >= lam_np - RECHECK_RTOL * scale
    margin = min(lam_np, sampled)
    status = st if recheck or st != "optimal" else "recheck_failed"
    return Certificate(name, margin > 0, Qx, margin, "ipopt (casadi)", version, status, tol, recheck_ok=recheck,
                       recheck_value=lam_np, sampled_value=sampled, argopt=_unpack(region, xp),
                       info={"nlp_objective": f})


def max_gen_eig_over_region(name, build_MC, region, *, n_samples=4000, n_starts=6, seed=0, ipopt_options=None):
    """Certificate for ``mu* = max over the region of lambda_max(C^-1/2 M C^-1/2)``.

    ``build_MC(syms) -> (M, c)`` with ``C = diag(c) > 0``.  For ``Q(lambda) = [[lambda D_SS,
    lambda D_SR], [., C + lambda D_RR]]`` with ``M = -(D_RR - D_RS D_SS^-1 D_SR)`` the largest
    admissible lambda is ``1/mu*`` (Schur complement).  ``margin = mu*`` (largest found).
    """
    opts = dict(IPOPT_OPTIONS if ipopt_options is None else ipopt_options)
    rng = np.random.default_rng(seed)
    syms, p = _symbols(region)
    M, c = build_MC(syms)
    M = 0.5 * (M + M.T)
    n = M.shape[0]
    fM = ca.Function("M", [p], [M])
    fc = ca.Function("c", [p], [c])
    X = sample_region(region, n_samples, rng)
    Ms = _batch(fM, X)
    cs = _batch(fc, X)[:, :, 0]
    if np.any(cs <= 0):
        i = int(np.argmin(cs.min(axis=1)))
        return Certificate(name, False, None, math.inf, "sampling", np.__version__, "infeasible", {"n_samples": n_samples},
                           sampled_value=math.inf, argopt=_unpack(region, X[i]), info={"reason": "C(x) not positive"})
    r = 1.0 / np.sqrt(cs)
    mus = np.linalg.eigvalsh(Ms * r[:, :, None] * r[:, None, :])[:, -1]
    order = np.argsort(-mus)
    sampled = float(mus[order[0]])

    v = ca.SX.sym("v", n)
    g, lbg, ubg, lbx, ubx = _constraints(region, syms)
    g.append(ca.dot(c, v * v))
    lbg.append(1.0)
    ubg.append(1.0)
    lbx += [-ca.inf] * n
    ubx += [ca.inf] * n
    nlp = {"x": ca.vertcat(p, v), "f": -ca.bilin(M, v, v), "g": ca.vertcat(*g)}
    solver = ca.nlpsol("maxgeneig", "ipopt", nlp, opts)
    best = None
    starts = [X[i] for i in order[: max(1, n_starts // 2)]] + list(sample_region(region, n_starts - n_starts // 2, rng))
    for x0 in starts:
        cc = np.array(fc(x0)).ravel()
        rr = 1.0 / np.sqrt(cc)
        w, V = np.linalg.eigh(np.array(fM(x0)) * rr[:, None] * rr[None, :])
        z0 = np.concatenate((x0, V[:, -1] * rr))
        try:
            sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            st = _status(solver.stats())
        except RuntimeError:
            continue
        f = -float(sol["f"])
        if best is None or (st == "optimal" and (best[1] != "optimal" or f > best[0])) or (
            best[1] != "optimal" and f > best[0]
        ):
            best = (f, st, np.array(sol["x"]).ravel())
    tol = {"ipopt_tol": opts.get("ipopt.tol"), "recheck_rtol": RECHECK_RTOL, "n_samples": n_samples, "n_starts": n_starts, "seed": seed}
    if best is None:
        return Certificate(name, True, None, sampled, "ipopt (casadi)", ca.__version__, "solver_error", tol,
                           sampled_value=sampled)
    f, st, z = best
    xp = z[: p.shape[0]]
    Mx = np.array(fM(xp))
    cx = np.array(fc(xp)).ravel()
    if np.any(cx <= 0):
        return Certificate(name, False, Mx, math.inf, "ipopt (casadi)", ca.__version__, "infeasible", tol,
                           sampled_value=sampled, argopt=_unpack(region, xp))
    rr = 1.0 / np.sqrt(cx)
    mu_np = float(np.linalg.eigvalsh(Mx * rr[:, None] * rr[None, :])[-1])
    scale = 1.0 + abs(mu_np)
    recheck = abs(mu_np - f) <= 1e-5 * scale and sampled <= mu_np + RECHECK_RTOL * scale
    margin = max(mu_np, sampled)
    status = st if recheck or st != "optimal" else "recheck_failed"
    return Certificate(name, True, Mx, margin, "ipopt (casadi)", ca.__version__, status, tol, recheck_ok=recheck,
                       recheck_value=mu_np, sampled_value=sampled, argopt=_unpack(region, xp),
                       info={"nlp_objective": f, "c_at_opt": cx.tolist()})


def max_norm_over_region(name, build_M, region, exact=None, *, seed=0, n_samples=3000, n_starts=6):
    """``max_x ||M(x)||_2`` over the region as ``-min_x lambda_min(-M M^T)`` (:func:`min_eig_over_region`:
    NLP multistart + seeded samples).  ``exact``: a closed-form value the result must match (rel.
    1e-6) for the recheck; ``None``: only the NLP-vs-samples recheck.  The certificate's margin is
    the norm; ``feasible`` means finite.  Returns (Certificate, value), value the largest seen."""
    syms, p = _symbols(region)
    fM = ca.Function("M", [p], [build_M(syms)])
    Ms = _batch(fM, sample_region(region, 200, np.random.default_rng(seed + 7919)))
    scale = float(np.max(np.linalg.norm(Ms.reshape(Ms.shape[0], -1), axis=1)))
    scale = scale if scale > 0 else 1.0  # IPOPT's tolerances are absolute: work on M / scale = O(1)
    c = min_eig_over_region(name, lambda s: -(build_M(s) @ build_M(s).T) / (scale * scale), region,
                            n_samples=n_samples, n_starts=n_starts, seed=seed)
    value = scale * math.sqrt(max(0.0, -c.margin))
    ok = exact is None or abs(value - exact) <= 1e-6 * (1.0 + exact)
    status = c.status if (ok or c.status != "optimal") else "recheck_failed"
    info = dict(c.info, norm=value, scale=scale)
    if exact is not None:
        info["exact"] = exact
    best = value if exact is None else max(value, exact)
    return replace(c, feasible=math.isfinite(value), status=status, recheck_ok=bool(c.recheck_ok and ok), margin=value,
                   matrix=None, info=info), best


CLARABEL_OPTIONS = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 200}


def lmi_max_lambda(name, P0s, P1s, *, eps=1e-9, lam_cap=1e6, solver_options=None):
    """Largest lambda in [0, lam_cap] with ``P0_i + lambda P1_i >= eps I`` for all i (cvxpy + Clarabel).

    The NumPy recheck evaluates every vertex at ``lambda* (1 - 1e-6)`` and needs all eigenvalues
    ``>= eps - 1e-9``.
    """
    import cvxpy as cp

    opts = dict(CLARABEL_OPTIONS if solver_options is None else solver_options)
    lam = cp.Variable()
    cons = [lam >= 0, lam <= lam_cap]
    for P0, P1 in zip(P0s, P1s):
        n = P0.shape[0]
        A = P0 + lam * P1
        cons.append(0.5 * (A + A.T) >> eps * np.eye(n))
    prob = cp.Problem(cp.Maximize(lam), cons)
    tol = dict(opts, eps=eps, recheck="eigvalsh at lambda*(1-1e-6)")
    try:
        prob.solve(solver=cp.CLARABEL, **opts)
        st = {"optimal": "optimal", "optimal_inaccurate": "optimal_inaccurate",
              "infeasible": "infeasible", "infeasible_inaccurate": "infeasible"}.get(prob.status, "solver_error")
    except cp.error.SolverError:
        return Certificate(name, False, None, math.nan, "clarabel (cvxpy)", cp.__version__, "solver_error", tol)
    if st != "optimal" or lam.value is None:
        return Certificate(name, False, None, math.nan, "clarabel (cvxpy)", cp.__version__, st, tol)
    lv = float(lam.value)
    lt = lv * (1 - 1e-6)
    mins = [float(np.linalg.eigvalsh(P0 + lt * P1)[0]) for P0, P1 in zip(P0s, P1s)]
    recheck = min(mins) >= eps - 1e-9
    worst = int(np.argmin(mins))
    return Certificate(name, lv > 0, P0s[worst] + lt * P1s[worst], lv, "clarabel (cvxpy)", cp.__version__,
                       st if recheck else "recheck_failed", tol, recheck_ok=recheck, recheck_value=min(mins),
                       info={"n_vertices": len(P0s)})
