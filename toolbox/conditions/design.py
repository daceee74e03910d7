r"""Gains from the conditions alone: :func:`design`.

``design(theorem, bounds, objective=..., margin=..., **pinned)`` returns gains that satisfy the
closed-form conditions of ``theorem`` for ``bounds``, with the pinned gains exactly as given:

* ``objective = "damped"`` (default): among the feasible gains, the smallest whose linearized
  closed loop at the equilibrium (the symbolic layer, :func:`toolbox.symbolic.closed_loop_linearization`)
  has every mode damped at least ``zeta_min = 0.7`` (damping ratio -Re(s)/|s| of each eigenvalue).
  For PD+ that is ``kd >= zeta_min sqrt(j kp)`` on every principal axis (the linearization of
  (3.15) with ``theta = 2 eps`` is ``j theta'' + kd theta' + kp/4 theta = 0``); lightly damped gains (the "min-gains"
  answer for C3.1, kp = 9.37 and kd = 0.57 with these bounds, still turns at 0.028 rad/s after 60 s)
  are avoided.  The controller-observers have no state-feedback linearization here: for them
  "damped" is "min-gains".
* ``objective = "min-gains"``: the smallest feasible gains (smallest product of the searched gains).
* ``objective = "lmi"`` (Theorem 3.5 only): cvxpy minimises ``kq + kw`` subject to
  ``Q = diag{gamma kq/8, kw} >= (beta_d/delta*) I`` (B.41).

The search runs over the law's main gains that are not pinned (kp, kd; kq, kw; and kp, kd, lp, ld
for the controller-observers), on a log grid over ``[1e-3, 1e4]`` (for up to two gains) refined by
bisection along the ray to the chosen point, and then moves ``margin`` (relative) into the feasible
set.  Unknown keywords and objectives raise :class:`~toolbox.errors.ToolboxInputError`, and so does a
box with no feasible gains: ``design`` never returns an infeasible answer.  With a scenario, use
:func:`toolbox.tune.tune` instead: it scores the gains by simulation against torque and settling
budgets and certifies the coverage of the scenario.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import replace

import numpy as np

from ..control.gains import ExpGains, NonlinearGains, PDPlusGains, SlidingGains
from ..errors import ToolboxInputError
from ..validate import finite_float
from . import chapter4 as c4
from .params import Bounds, HybridPDGains, HybridSlidingGains
from .theorems import THEOREMS, check, theorem_id

__all__ = ["design", "DESIGN_OBJECTIVES", "ZETA_MIN", "damping_ratio"]

DESIGN_OBJECTIVES = ("damped", "min-gains", "lmi")
#: the smallest damping ratio of the linearized closed loop that "damped" accepts
ZETA_MIN = 0.7
_LO, _HI, _N = 1e-3, 1e4, 43
#: the main gains searched per gains class (the rest keep their defaults unless pinned)
_MAIN = {"kq": ("kq", "kw"), "kp": ("kp", "kd"), "lp": ("kp", "kd", "lp", "ld")}


def _main_gains(cls) -> tuple:
    names = {f.name for f in dataclasses.fields(cls)}
    if "lp" in names:
        return _MAIN["lp"]
    if "kq" in names:
        return _MAIN["kq"]
    return tuple(k for k in ("kp", "kd", "kpt", "kdt") if k in names)


def damping_ratio(gains, bounds: Bounds):
    """Smallest damping ratio -Re(s)/|s| of the linearized regulation loop (None: no linearization here)."""
    from ..control.gains import Law
    from ..control.law import Controller
    from ..symbolic import closed_loop_linearization

    if isinstance(gains, HybridPDGains):
        gains = PDPlusGains(gains.kp, gains.kd)
    elif isinstance(gains, HybridSlidingGains):
        gains = SlidingGains(gains.kq, gains.kw, gains.gamma)
    law = {PDPlusGains: Law.PD_PLUS, SlidingGains: Law.SLIDING, ExpGains: Law.PD_EXP,
           NonlinearGains: Law.PD_NONLINEAR}.get(type(gains))
    if law is None:
        return None
    fam, p, c = Controller(law=law, gains=gains).packed()
    lin, _ = closed_loop_linearization(fam, tuple(c), p, np.asarray(bounds.inertia, float), 1)
    ev = np.linalg.eigvals(np.asarray(lin.A, float))
    ev = ev[np.abs(ev) > 1e-12]
    if not len(ev):
        return None
    return float(np.min(-ev.real / np.abs(ev)))


def _validated(theorem, bounds, objective, margin, fixed):
    t = theorem_id(theorem)
    if objective not in DESIGN_OBJECTIVES:
        raise ToolboxInputError("objective", f"unknown objective {objective!r}; expected one of {list(DESIGN_OBJECTIVES)}")
    if objective == "lmi" and t != "3.5":
        raise ToolboxInputError("objective", f"'lmi' designs Theorem 3.5 only, not {t}")
    if not isinstance(bounds, Bounds):
        raise ToolboxInputError("bounds", "must be a toolbox.conditions.Bounds")
    m = finite_float(margin, "margin")
    if not 0.0 <= m < 1.0:
        raise ToolboxInputError("margin", f"must lie in [0, 1), got {m}")
    cls = THEOREMS[t][1]
    fields = [f.name for f in dataclasses.fields(cls)]
    for k in fixed:
        if k not in fields:
            raise ToolboxInputError(k, f"not a gain of Theorem {t} ({cls.__name__}); expected one of {fields}")
    try:
        base = cls(**fixed)
    except ToolboxInputError:
        raise
    except (TypeError, ValueError) as e:
        raise ToolboxInputError("gains", str(e)) from None
    if t == "4.3" and "lam" not in fixed:
        base = replace(base, lam=None)  # let the check choose the proof's lambda
    return t, cls, base, m


def _ok(t, g, b, want_zeta):
    if g is None:
        return False
    v = check(t, g, b)
    if not v.feasible:
        return False
    if want_zeta:
        z = damping_ratio(g, b)
        return z is None or z >= ZETA_MIN - 1e-12
    return True


def _at(base, names, x):
    try:
        return replace(base, **{k: float(v) for k, v in zip(names, x)})
    except (ToolboxInputError, ValueError):
        return None


def _grid_search(t, base, names, b, want_zeta):
    """The feasible grid point with the smallest product of the gains (and damping, if wanted)."""
    axis = np.geomspace(_LO, _HI, _N)
    feasible = []
    for x in itertools.product(*([axis] * len(names))):
        g = _at(base, names, x)
        if g is not None and check(t, g, b).feasible:
            feasible.append((float(np.sum(np.log(x))), x))
    feasible.sort(key=lambda r: r[0])
    for _, x in feasible:  # the damping ratio only where needed, smallest gains first
        if not want_zeta or _ok(t, _at(base, names, x), b, True):
            return np.array(x)
    return None


def _refine(t, base, names, x, b, want_zeta, m):
    """Bisection along the ray s * x (log-space origin at _LO) to the feasible edge, then margin inside."""
    lo, hi = 0.0, 1.0  # in log-scale: point(s) = exp(log _LO + s (log x - log _LO))
    la, lx = math.log(_LO), np.log(x)

    def point(s):
        return np.exp(la + s * (lx - la))

    if _ok(t, _at(base, names, point(lo)), b, want_zeta):
        return point(lo) * (1 + m)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _ok(t, _at(base, names, point(mid)), b, want_zeta) else (mid, hi)
    edge = point(hi)
    cand = edge * (1 + m)
    return cand if _ok(t, _at(base, names, cand), b, want_zeta) else edge


def _observer_gains(t, base, b, m, fixed):
    """Constructive thresholds of (B.154)-(B.156) / (B.223)-(B.224), pinned gains kept, then scaled."""
    jM, bw = b.j_M, b.w_d
    A = b.A_bar
    dq = fixed.get("delta", b.eta_e_min if t != "4.3" else base.delta)
    kd = fixed.get("kd", 0.5 * jM * ((4 if t == "4.3" else 6) * bw + b.delta_w) * (1 + m) + 1e-9)
    half = 0.5 if t == "4.3" else 1.0
    ld = fixed.get("ld", (kd + 0.5 * jM * (4 * bw + b.delta_w)) / (dq * half) * (1 + m))
    kp = fixed.get("kp", 4 * (2 * kd + jM * A + 2 * jM * bw) * (1 + m))
    lp = fixed.get("lp", 4 * (2 * kd + 2 * jM * bw + half * ld) * (1 + m))
    if t == "4.3" and "lp" not in fixed:
        lp = max(lp, c4.lp_triple_star(kp, ld, 1.0, dq, b) * (1 + m))
    g = replace(base, kp=kp, kd=kd, lp=lp, ld=ld)
    free = [k for k in ("kp", "kd", "lp", "ld") if k not in fixed]
    s = 1.0
    while not check(t, g, b).feasible and s < 1e4 and free:  # residual too large: scale the free gains
        s *= 1.25
        g = replace(g, **{k: getattr(g, k) * 1.25 for k in free})
    return g


def design(theorem, bounds: Bounds, *, objective: str = "damped", margin: float = 0.05, **fixed):
    """Gains meeting the closed-form conditions of ``theorem`` (module docstring); returns (gains, Verdict).

    ``fixed`` pins gains by name (e.g. ``kd=3.0``); they are returned exactly as given.
    """
    t, cls, base, m = _validated(theorem, bounds, objective, margin, fixed)
    b = bounds
    if objective == "lmi":
        import cvxpy as cp

        target = b.residual
        qm = (b.disturbance / target) if target else 0.0
        gamma = base.gamma
        kq, kw = cp.Variable(), cp.Variable()
        Q = cp.bmat([[gamma * kq / 8, 0], [0, kw]])
        prob = cp.Problem(cp.Minimize(kq + kw), [Q >> max(qm, 1e-6) * np.eye(2)])
        prob.solve(solver=cp.CLARABEL)
        g = replace(base, **{k: v for k, v in (("kq", float(kq.value) * (1 + m)), ("kw", float(kw.value) * (1 + m)))
                             if k not in fixed})
    elif "lp" in {f.name for f in dataclasses.fields(cls)} and "ld" in {f.name for f in dataclasses.fields(cls)}:
        g = _observer_gains(t, base, b, m, fixed)  # the controller-observers (3.11, C3.2, 3.12, 4.3)
    else:
        names = tuple(k for k in _main_gains(cls) if k not in fixed)
        if len(names) > 2:
            raise ToolboxInputError("theorem", f"design searches at most two gains of Theorem {t}; pin the others "
                                               f"(free now: {list(names)})")
        if not names:
            g = base
        else:
            want_zeta = objective == "damped" and damping_ratio(base, b) is not None
            x = _grid_search(t, base, names, b, want_zeta)
            if x is None and want_zeta:
                raise ToolboxInputError("objective", f"no gains in [{_LO:g}, {_HI:g}] satisfy Theorem {t} with every "
                                                     f"mode damped at zeta >= {ZETA_MIN} (pinned: {fixed}); try "
                                                     "objective='min-gains'")
            if x is None:
                raise ToolboxInputError("bounds", f"no gains in [{_LO:g}, {_HI:g}] satisfy Theorem {t} for these "
                                                  f"bounds (pinned: {fixed})")
            g = _at(base, names, _refine(t, base, names, x, b, want_zeta, m))
    v = check(t, g, b)
    if not v.feasible:
        raise ToolboxInputError("bounds", f"no feasible gains for Theorem {t} found (pinned: {fixed}); failing: "
                                          f"{v.failed}")
    return g, v
