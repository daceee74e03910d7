r"""Certified gain tuning: :func:`tune` evaluates a gain grid against the proofs and the budgets.

For every point of the ``[tune]`` grid (log-spaced ranges of the varied gains, the other gains
from ``[controller]``):

1. **The theorem.**  The closed-form check of the law's theorem (:func:`toolbox.conditions.check`,
   the same ``[bounds]``) and the coverage of the scenario's initial states by it (the region of
   the proof's Lyapunov sandwich, :mod:`toolbox.conditions.coverage`).
2. **The run.**  The objectives and constraints: means of ``J_p``, ``J_q``, ``J_w`` (2.124) and
   maxima of ``peak_torque``, ``peak_torque_axis``, ``settling_time`` (:mod:`toolbox.sim.metrics`)
   over the runs: the ``[campaign]`` distribution when the file has one (the same draws for every
   gain point), else the ``[initial]`` manoeuvre.  Laws with a batched kernel run every gain point
   and run in one batched campaign with per-run gains (RK4 at ``[simulation] dt``); the others
   (the controller-observers) run the single-run simulator with RK4 at dt, only at points whose
   conditions hold.
3. **The answer.**  The Pareto front of the objectives over the points that satisfy the theorem,
   cover the scenario and meet the constraints.  With ``torque_limit``, each front point must also
   show that saturation never acts (the torque bound over the sublevel set of V, IPOPT); a point that
   cannot is dropped and the front recomputed.  With ``certify = "tight"`` the front points also
   carry the tight certificates (:func:`toolbox.conditions.certify`).

Every point of the answer therefore satisfies the theorem's conditions, covers the scenario and
meets the constraints; ``best`` is the front point with the smallest first objective.  When no
point in the box qualifies, :attr:`TuneResult.pareto` is empty and :attr:`TuneResult.message` says
which filter emptied it.
"""

from __future__ import annotations

import copy
import itertools
import math
import platform
import time
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from ..errors import ToolboxInputError
from .section import TuneSpec, pareto_mask, tune_section, tune_spec_of

__all__ = ["TuneResult", "tune", "grid_points"]

METRICS = ("J_p", "J_q", "J_w", "peak_torque", "peak_torque_axis", "settling_time")
_MEAN = ("J_p", "J_q", "J_w")


@dataclass
class TuneResult:
    """The evaluated grid and its certified Pareto front."""

    theorem: str
    law: str
    spec: TuneSpec
    names: tuple
    axes: dict  # gain -> grid values
    points: np.ndarray  # (n, len(names)) gain values
    metrics: dict  # name -> (n,) aggregated over runs (nan where not evaluated)
    feasible: np.ndarray  # closed-form conditions hold
    covered: np.ndarray  # the initial states are inside the proof's region (and assumed bounds hold)
    meets: np.ndarray  # the constraints hold
    evaluated: int
    pareto: list
    wall_s: float
    runs: int
    message: str = ""
    provenance: dict = field(default_factory=dict)
    kind: str = "attitude"

    @property
    def candidates(self) -> np.ndarray:
        return self.feasible & self.covered & self.meets

    @property
    def best(self) -> Optional[dict]:
        return self.pareto[0] if self.pareto else None

    def to_json_dict(self) -> dict:
        return {"theorem": self.theorem, "kind": self.kind, "law": self.law, "vary": {k: list(v) for k, v in self.spec.vary.items()},
                "grid": self.spec.grid, "objectives": list(self.spec.objectives),
                "constraints": dict(self.spec.constraints), "lower_limits": sorted(self.spec.lower),
                "certify": self.spec.certify,
                "evaluated": int(self.evaluated), "points": int(len(self.points)),
                "feasible_points": int(np.sum(self.feasible & self.covered)),
                "candidates": int(np.sum(self.candidates)), "runs_per_point": int(self.runs),
                "wall_s": float(self.wall_s), "pareto": list(self.pareto), "best": self.best,
                "message": self.message, "provenance": dict(self.provenance)}


def grid_points(spec: TuneSpec):
    """(names, axes, points): the log-spaced axes of the varied gains and their product."""
    names = tuple(spec.vary)
    axes = {k: np.geomspace(lo, hi, spec.grid) for k, (lo, hi) in spec.vary.items()}
    pts = np.array(list(itertools.product(*(axes[k] for k in names))), dtype=float)
    return names, axes, pts


def _versions() -> dict:
    import casadi
    import numba
    import scipy

    return {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "casadi": casadi.__version__}


def _states(raw: dict, sc, runs_override):
    """(q0 (n, 4), w0 (n, 3), description): the [campaign] draws, or the [initial] manoeuvre."""
    if "campaign" in raw:
        from ..batch.spec import CampaignSpec

        d = copy.deepcopy(raw)
        d.pop("tune", None)
        if runs_override is not None:
            d["campaign"]["runs"] = runs_override
        spec = CampaignSpec.from_dict(d)
        st = spec.initial_states()
        return st["q0"], st["w0"], {"source": "[campaign]", "runs": spec.runs, "seed": spec.seed, "q": spec.q,
                                    "w": spec.w}
    return np.asarray(sc.q0, float)[None, :], np.asarray(sc.w0, float)[None, :], {"source": "[initial]", "runs": 1}


def _batched_loop(sc):
    """The batched loop of the scenario (ClosedLoop or HybridLoop) and its packing function."""
    if sc.hybrid is None:
        return sc.loop, lambda s: s.loop.controller.packed()[1]
    from ..batch.engine import HybridLoop

    def loop_of(s):
        return HybridLoop(body=s.loop.body, law=s.hybrid[0], reference=s.loop.reference,
                          disturbance=s.loop.disturbance, noise=s.loop.noise)

    return loop_of(sc), lambda s: loop_of(s).packed()[1]


def _evaluate_batched(sc, scenarios, idx, q0, w0, progress):
    """Metrics (len(idx), runs) of the gain points ``idx`` by one batched campaign with per-run gains."""
    from ..batch.engine import equilibrium_signs, simulate_batch

    loop, pack = _batched_loop(sc)
    n_runs = len(q0)
    state = sc.hybrid[1] if sc.hybrid is not None else {}
    sign = equilibrium_signs(loop, q0, w0, state.get("h0"))
    out = {m: np.full((len(idx), n_runs), np.nan) for m in METRICS}
    if not len(idx):
        return out
    P = np.array([pack(scenarios[i]) for i in idx])
    per_call = max(1, 65536 // n_runs)  # gain points per kernel call (progress granularity)
    for a in range(0, len(idx), per_call):
        b = min(a + per_call, len(idx))
        G = np.repeat(P[a:b], n_runs, axis=0)
        r = simulate_batch(loop, np.tile(q0, (b - a, 1)), np.tile(w0, (b - a, 1)), sc.t_final, dt=sc.dt,
                           sign=np.tile(sign, b - a), gains=G, settle_deg=sc.settle_deg, max_steps=sc.max_steps,
                           run_index=np.tile(np.arange(n_runs), b - a))
        for m in METRICS:
            out[m][a:b] = np.asarray(getattr(r, m), dtype=float).reshape(b - a, n_runs)
        if progress is not None:
            progress.update(b - a)
    return out


def _evaluate_single(scenarios, idx, q0, w0, progress):
    """Metrics by the single-run simulator, RK4 at dt (laws without a batched kernel)."""
    n_runs = len(q0)
    out = {m: np.full((len(idx), n_runs), np.nan) for m in METRICS}
    for j, i in enumerate(idx):
        s = scenarios[i]
        for r in range(n_runs):
            s_r = replace(s, q0=q0[r], w0=w0[r])
            tr = s_r.simulate(solver="RK4")
            vals = {**tr.functionals, **tr.metrics(s.settle_deg)}
            for m in METRICS:
                out[m][j, r] = vals[m]
        if progress is not None:
            progress.update(1)
    return out


def _aggregate(per_run: dict) -> dict:
    return {m: (np.mean(v, axis=1) if m in _MEAN else np.max(v, axis=1)) for m, v in per_run.items()}


def _progress(progress, total, desc):
    import sys

    use = progress if progress is not None else sys.stderr.isatty()
    if not use:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, unit="point")


def _worst_norm_run(s, gains, q0, w0) -> int:
    """The run with the largest |x0| of the proof's state (the one the region coverage decides on)."""
    from ..conditions.coverage import initial_state_from_scenario, state_norm

    if len(q0) == 1:
        return 0
    gamma = float(getattr(gains, "gamma", 0.0) or 0.0)
    return int(np.argmax([state_norm(initial_state_from_scenario(replace(s, q0=q0[r], w0=w0[r])), gamma)
                          for r in range(len(q0))]))


def _coverage_of_runs(v, theorem_gains, bounds, s, q0, w0, *, torque: bool, worst=None):
    """Coverage of the runs' initial states: the run with the largest |x0| (``worst``, if known) and,
    with ``torque``, the run with the largest V(x0) (the largest sublevel set)."""
    from ..conditions.coverage import coverage, initial_state_from_scenario, lyapunov_value

    gamma = float(getattr(theorem_gains, "gamma", 0.0) or 0.0)
    unknown = bounds.disturbance > 0
    runs = [_worst_norm_run(s, theorem_gains, q0, w0) if worst is None else int(worst)]
    if torque and len(q0) > 1:
        runs.append(int(np.argmax([lyapunov_value(initial_state_from_scenario(replace(s, q0=q0[r], w0=w0[r])))
                                   for r in range(len(q0))])))
    covs = [coverage(v, initial_state_from_scenario(replace(s, q0=q0[k], w0=w0[k])), gamma=gamma,
                     unknown_disturbance=unknown, torque=torque) for k in dict.fromkeys(runs)]
    return min(covs, key=lambda c: (bool(c.covers), -len(c.conditions)))


def _at_gains(sc, g):
    """The scenario ``sc`` with the law's gains replaced by ``g`` (validated by the dataclasses)."""
    if sc.hybrid is None:
        return replace(sc, loop=replace(sc.loop, controller=replace(sc.loop.controller, gains=g)))
    spec, state = sc.hybrid
    return replace(sc, hybrid=(replace(spec, gains=g), state))


def tune(scenario: dict, *, progress=None, grid: Optional[int] = None, runs: Optional[int] = None) -> TuneResult:
    """Tune the gains of a scenario dict with a ``[tune]`` section (module docstring).

    Attitude scenarios vary their ``[controller]`` gains; synchronization, formation and
    reconfiguration scenarios vary ``"section.key"`` gains and score one run of the scenario per
    point (:mod:`toolbox.tune.kinds`).

    ``grid`` and ``runs`` override ``[tune] grid`` and ``runs``; ``progress``: a progress bar
    (default: on a terminal).
    """
    from ..conditions.api import check as closed_form_check, certify, scenario_theorem
    from ..conditions.params import bounds_from_dict
    from ..control.schema import gains_from_table
    from ..scenario import scenario_from_dict

    t0 = time.perf_counter()
    if not isinstance(scenario, dict):
        raise ToolboxInputError("scenario", "must be a table")
    kind = scenario.get("kind", "attitude")
    if kind != "attitude":
        return _tune_kind(scenario, progress, grid, runs, t0)
    law, schema, theorem = scenario_theorem(scenario)
    spec = tune_spec_of(scenario)
    if grid is not None:
        spec = replace(spec, grid=int(grid))
    if runs is not None:
        spec = replace(spec, runs=int(runs))
    base = copy.deepcopy(scenario)
    base.pop("tune", None)
    sc = scenario_from_dict(base, source="tune")
    if sc.solver not in ("RK4", "auto"):
        raise ToolboxInputError("simulation.solver", f"tune integrates with RK4 at dt; {sc.solver!r} is not used here "
                                                     "(set solver = \"RK4\" or \"auto\")")
    bounds = bounds_from_dict(scenario.get("bounds", {}) or {}, (scenario.get("spacecraft") or {}).get("inertia"))
    names, axes, pts = grid_points(spec)
    n = len(pts)
    q0, w0, states_desc = _states(scenario, sc, spec.runs)
    # 1. the theorem at every point (closed form) and the region coverage
    scenarios, gains, verdicts = [None] * n, [None] * n, [None] * n
    feasible = np.zeros(n, bool)
    covered = np.zeros(n, bool)
    bar = _progress(progress, n, "conditions")
    base_gains = gains_from_table(law, base["controller"])
    # the run with the largest |x0|: gain-independent unless gamma (the sliding variable) is varied
    worst = None if "gamma" in names else _worst_norm_run(sc, base_gains, q0, w0)
    for i, x in enumerate(pts):
        try:
            g = replace(base_gains, **{k: float(v) for k, v in zip(names, x)})
            s = _at_gains(sc, g)
        except (ToolboxInputError, ValueError):
            continue  # outside a gain's own domain (e.g. sigma >= 1)
        try:
            v = closed_form_check(theorem, g, bounds)
        except ArithmeticError:  # the closed form overflows at this extreme of the box: not certified
            continue
        scenarios[i], gains[i] = s, g
        verdicts[i] = v
        feasible[i] = v.feasible
        if v.feasible:
            covered[i] = bool(_coverage_of_runs(v, g, bounds, s, q0, w0, torque=False, worst=worst).covers)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    # 2. the runs
    batched = schema.batched
    idx = [i for i in range(n) if scenarios[i] is not None] if batched else \
        [i for i in range(n) if feasible[i] and covered[i]]
    bar = _progress(progress, len(idx), "simulations")
    per_run = (_evaluate_batched(sc, scenarios, idx, q0, w0, bar) if batched
               else _evaluate_single(scenarios, idx, q0, w0, bar))
    if bar is not None:
        bar.close()
    agg = _aggregate(per_run)
    metrics = {m: np.full(n, np.nan) for m in METRICS}
    for m in METRICS:
        metrics[m][idx] = agg[m]
    meets = _meets(spec, metrics, idx, n)
    # 3. the Pareto front, with saturation coverage and (optionally) the tight certificates
    limit = float(sc.loop.controller.torque_limit if sc.hybrid is None else sc.hybrid[0].torque_limit)
    saturated = np.zeros(n, bool)
    recheck = None
    if math.isfinite(limit):
        # necessary for the torque coverage: the runs themselves never reach the limit (the states
        # they pass through lie in the set the bound is taken over)
        saturated = np.nan_to_num(metrics["peak_torque_axis"], nan=math.inf) >= limit * (1.0 - 1e-12)

        def recheck(i):
            return _coverage_of_runs(verdicts[i], gains[i], bounds, scenarios[i], q0, w0, torque=True, worst=worst).covers

    def tight(i):
        tv = certify(theorem, gains[i], bounds)
        return bool((tv.conservatism or {}).get("tight_feasible", tv.feasible)), tv

    pareto, message = _front(spec, names, pts, metrics, feasible, covered, meets, saturated, verdicts, theorem,
                             limit, recheck, tight)
    wall = time.perf_counter() - t0
    prov = {"solver": {"method": "RK4", "dt": sc.dt, "t_final": sc.t_final,
                       "engine": "batched kernels, per-run gains" if batched else "single-run simulator"},
            "initial_states": states_desc, "settle_deg": sc.settle_deg, "versions": _versions(),
            "coverage": "closed-form region + torque bound (IPOPT, seed 0) on the front" if math.isfinite(limit)
            else "closed-form region"}
    return TuneResult(theorem, law, spec, names, axes, pts, metrics, feasible, covered, meets, len(idx), pareto,
                      wall, len(q0), message, prov)


def _meets(spec: TuneSpec, metrics: dict, idx, n: int) -> np.ndarray:
    """Where the constraints hold (False at the points that were not run)."""
    meets = np.ones(n, bool)
    for k in spec.constraints:
        meets &= spec.meets(k, metrics[k])
    ran = np.zeros(n, bool)
    ran[list(idx)] = True
    return meets & ran


def _front(spec, names, pts, metrics, feasible, covered, meets, saturated, verdicts, theorem, limit, recheck, tight):
    """(pareto rows, message): the Pareto front of the candidates, each front point re-checked by
    ``recheck(i)`` (the torque coverage; None: no re-check) until the front holds only points that
    pass, then certified by ``tight(i)`` -> (ok, verdict) with ``certify = "tight"``."""
    cand = list(np.flatnonzero(feasible & covered & meets & ~saturated))
    dropped = set()
    front = []
    while cand:
        F = np.array([[metrics[o][i] for o in spec.objectives] for i in cand])
        fr = [cand[k] for k in pareto_mask(F)]
        bad = [i for i in fr if recheck is not None and i not in dropped and not recheck(i)]
        if not bad:
            front = fr
            break
        dropped.update(bad)
        cand = [i for i in cand if i not in dropped]
    message = ""
    if not front:
        if not np.any(feasible):
            message = f"no gain point in the box satisfies the conditions of Theorem {theorem}"
        elif not np.any(feasible & covered):
            message = "the conditions hold somewhere in the box, but nowhere do they cover the scenario's initial states"
        elif not np.any(feasible & covered & meets):
            message = "no certified gain point in the box meets the constraints " + spec.constraint_text()
        elif not np.any(feasible & covered & meets & ~saturated):
            message = f"every certified point that meets the constraints saturates (reaches torque_limit = {limit:g}) " \
                      "in the simulated runs"
        elif dropped:
            message = "every certified point that meets the constraints lets saturation act (torque bound above " \
                      f"torque_limit = {limit:g})"
        else:
            message = "no point qualifies"
    front.sort(key=lambda i: tuple(metrics[o][i] for o in spec.objectives))
    pareto = []
    for i in front:
        row = {"gains": {k: float(pts[i][j]) for j, k in enumerate(names)}}
        row.update({m: float(v[i]) for m, v in metrics.items()})
        row["certified"] = "closed-form"
        row["delta"] = verdicts[i].delta
        if spec.certify == "tight":
            ok, tv = tight(i)
            row["certified"] = "closed-form+tight" if ok else "closed-form"
            row["tight"] = ok
            row["certificates"] = [c.name for c in tv.certificates if c.certified]
        pareto.append(row)
    return pareto, message


def _tune_kind(scenario: dict, progress, grid, runs, t0) -> TuneResult:
    """:func:`tune` for the synchronization, formation and reconfiguration kinds
    (:mod:`toolbox.tune.kinds`): the kind's ``check`` at every point, one run of the scenario at
    each point whose theorem holds and covers it."""
    from ..conditions.api import check_from_scenario
    from ..errors import SimulationError
    from ..scenario import simulate_any
    from ..sections import check_structure
    from .kinds import kind_tuning, with_gains

    if runs is not None:
        raise ToolboxInputError("runs", f"kind {scenario.get('kind')!r} has no [campaign] draws; tune runs its "
                                        "scenario once per gain point")
    kt = kind_tuning(scenario)  # first: a kind without gains to tune says so, not that [tune] is unknown to it
    check_structure(scenario, "tune")
    spec = tune_spec_of(scenario)
    if grid is not None:
        spec = replace(spec, grid=int(grid))
    base = copy.deepcopy(scenario)
    base.pop("tune", None)
    first = check_from_scenario(base)  # the file as given: its own errors name their fields
    theorem = first.theorem
    names, axes, pts = grid_points(spec)
    n = len(pts)
    dicts, verdicts = [None] * n, [None] * n
    feasible = np.zeros(n, bool)
    covered = np.zeros(n, bool)
    bar = _progress(progress, n, "conditions")
    for i, x in enumerate(pts):
        d = with_gains(base, names, x)
        try:
            v = check_from_scenario(d)
        except (ToolboxInputError, ArithmeticError):
            v = None  # outside a gain's own domain, or the closed form overflows there: not certified
        if v is not None:
            dicts[i], verdicts[i] = d, v
            feasible[i] = v.feasible
            covered[i] = v.covers_scenario is not False
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    idx = [i for i in range(n) if feasible[i] and covered[i]]
    metrics = {m: np.full(n, np.nan) for m in kt.metrics}
    failed = 0
    bar = _progress(progress, len(idx), "simulations")
    for i in idx:
        try:
            vals = kt.values(simulate_any(dicts[i], "tune"))
        except SimulationError:
            failed += 1  # the run diverged: no metrics, so no constraint holds there
            vals = {}
        for m, v in vals.items():
            metrics[m][i] = v
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    meets = _meets(spec, metrics, idx, n)

    def tight(i):
        tv = check_from_scenario(dicts[i], tight=True)
        return bool((tv.conservatism or {}).get("tight_feasible", tv.feasible)), tv

    pareto, message = _front(spec, names, pts, metrics, feasible, covered, meets, np.zeros(n, bool), verdicts,
                             theorem, float("inf"), None, tight)
    sim = base.get("simulation") or {}
    prov = {"solver": {"method": sim.get("solver", "auto"), "dt": sim.get("dt"), "t_final": sim.get("t_final"),
                       "engine": "single-run simulator of the kind"},
            "initial_states": {"source": "the scenario", "runs": 1}, "part": kt.part, "versions": _versions(),
            "coverage": "the theorem's verdict on the scenario (check)", "diverged_runs": failed}
    return TuneResult(theorem, kt.part, spec, names, axes, pts, metrics, feasible, covered, meets, len(idx), pareto,
                      time.perf_counter() - t0, 1, message, prov, kt.kind)
