r"""Hybrid-system simulation with the semantics of the HyEQ Toolbox (Appendix A.3).

A hybrid system H = (C, F, D, G) has state x, flow map F on the flow set C and
jump map G on the jump set D.  Its solution lives on a hybrid time domain: samples
(t_i, j_i, x_i) where from one sample to the next either t advances (a flow, j
fixed) or j advances by one (a jump, t fixed) -- never both, never neither.

:func:`simulate_hybrid` gives that solution with

* tspan = (t0, tf) and jspan = (j0, jmax) limits;
* priority in C n D: jumps (default, HyEQ ``rule = 1``) or flows (``rule = 2``);
* jump times located by the system's signed distance functions through
  ``solve_ivp`` event location (never a 0/1 indicator sampled at step resolution);
* a recorded termination cause (:class:`Termination`): TSPAN, JSPAN, OUTSIDE
  (the state left C u D), NONFINITE, ZENO;
* a Zeno guard (:class:`ZenoGuard`): a run that makes ``jumps`` jumps within
  ``window`` seconds of hybrid time stops with cause ZENO and a message.

Events and the awkward cases
----------------------------
A system gives ``jump_distance(t, x)`` (x in D iff some component <= 0) and
``flow_distance(t, x)`` (x in C iff every component >= 0).  During a flow the
engine stops at the first down-crossing of a jump distance (priority jumps) or of
a flow distance (leaving C).  Membership is decided with a tolerance
``system.event_tol`` (default 1e-10) on the distances, because a located root sits on
the surface only to round-off; the same tolerance is used by :func:`check_solution`.

* Starting on the surface: under jump priority the initial state is tested for D
  first, so it jumps at t0; under flow priority it flows, and an event that fires at
  dt = 0 (flowing out of C) is handled as a zero-length flow.
* Restarting after a reset: the post-jump state is tested against D again at the same
  t (several jumps at one t are allowed and counted by the Zeno guard); a flow is
  started only from a point strictly outside D (distance > tol), so a located event
  cannot re-fire at dt = 0.
* Several crossings within one step: ``max_step`` (default ``system.max_step``) caps
  the solver step; the attitude systems tie it to the dynamics.
* ``t_eval``: the solver's output at ``t_eval`` omits event points, so the event
  point (and the segment end) are always appended to the record.

Fixed step (``solver="RK4"``): classical RK4 at ``dt`` (the thesis's ODE4 at 0.01 s).
The jump condition is evaluated at every step start t_k, on the *measured* state when
there is noise (the noise sample of step k is held over the step, as a sampled
controller would see it); jumps happen at t_k, flows advance one step.  The (t, j)
semantics and :func:`check_solution` are the same; jump times are then known to dt.
The compiled models (the Chapter 4 attitude laws, the Section 6.3.1 formation, the hybrid
pointing loop) run the one compiled loop :func:`toolbox.sim.integrate.hybrid_rk4_run`, whose
:class:`~toolbox.sim.integrate.Cause` codes :class:`Termination` mirrors; a generic
:class:`HybridSystem` runs the same loop source interpreted
(:func:`~toolbox.sim.integrate.python_hybrid_rk4_run`).  :func:`fixed_step_solution` turns
either output into a :class:`HybridSolution`.  On this path a non-finite state ends the run
before it is recorded, and the Zeno guard counts ``zeno.jumps`` jumps at one step start.

Scenario layer: what to call per law name
-----------------------------------------
``traj = simulate_hybrid_attitude(body, law_spec(name, gains), q0, w0, t_final, reference=...,
noise=..., disturbance=..., h0=..., q_e0=..., z0=...)`` then ``traj.summary()`` (keys: law, J_q,
J_w, J_p, [J_eq], jumps, jump_times, jump_kinds, h (final), h0, final_mode, final_q, final_w,
t_final, termination, message, solver).

==========================  ===================================================  ====================================
name                        gains dict (defaults)                                initial-state options
==========================  ===================================================  ====================================
``hybrid-pd+``              kp=1, kd=2, sigma=0.1 in (0,1)                       h0 (default sgn eta~(t0), +1 at 0)
``hybrid-sliding``          kq=1, kw=2, gamma=1, sigma=0.1 (0 < s < kq)          h0
``supervisor``              pd={kp:4,kd:5}, sliding={kq:.5,kw:1,gamma:1},        (h from the region, (4.24))
                            partition=(-.8,.05,.85), hysteresis=(-.85,-.05,.8),
                            laws=(sliding,pd+,pd+,sliding), signs=(-1,-1,1,1)
``output-feedback``         kp=49, kd=11, lp=240, ld=150 (3.30)-(3.32)           h0 = fixed sign s; q_e0 (q0), z0 (0)
``output-feedback-exp``     kp=10, kd=7, lp=100, ld=75, k1=k2=k3=1               h0 = s; q_e0, z0
``hybrid-output-feedback``  kp=1, kd=3, lp=40, ld=25, sigma=0.1,                 h0; q_e0 (q0), z0 (0)
                            delta=0.9 (reset when eta_eb <= delta), lam=0
==========================  ===================================================  ====================================

``law_spec(name, gains, disturbance_known=False, torque_limit=inf)``; ``sign_feedback=True`` in the
gains admits sigma = 0 for the two state-feedback hybrid laws.  With ``noise`` the compiled RK4 runs
(``dt`` = 0.01 s; use ``record_every`` for long runs, jumps are always recorded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np

from ..budget import DEFAULT_MAX_STEPS, check_run
from ..validate import finite_float, positive
from ..errors import SimulationError, ToolboxInputError
from .guard import NonFiniteDerivative, solve_finite
from .integrate import Cause, no_projection, python_hybrid_rk4_run

__all__ = [
    "HybridSystem",
    "HybridSolution",
    "Termination",
    "Priority",
    "ZenoGuard",
    "simulate_hybrid",
    "check_solution",
    "SolutionCheck",
    "fixed_step_solution",
]


class Termination(str, Enum):
    """How a hybrid run ended; member for member the :class:`toolbox.sim.integrate.Cause` codes."""

    TSPAN = "tspan"  # reached tf
    JSPAN = "jspan"  # reached jmax
    OUTSIDE = "outside"  # the state left C u D
    NONFINITE = "nonfinite"  # NaN/inf state
    ZENO = "zeno"  # too many jumps in too little time

    @property
    def cause(self) -> Cause:
        """The integer code of the compiled loops."""
        return Cause[self.name]

    @classmethod
    def from_cause(cls, code) -> "Termination":
        """The member of a :class:`toolbox.sim.integrate.Cause` code returned by a compiled loop."""
        return cls[Cause(int(code)).name]


class Priority(str, Enum):
    """HyEQ priority on C and D together: jump first (``jumps``) or flow first (``flows``)."""

    JUMPS = "jumps"
    FLOWS = "flows"

    @classmethod
    def parse(cls, v) -> "Priority":
        if isinstance(v, cls):
            return v
        try:
            return cls(v)
        except ValueError:
            raise ToolboxInputError("priority", f"must be 'jumps' or 'flows', got {v!r}") from None


@dataclass(frozen=True)
class ZenoGuard:
    """Stop when ``jumps`` consecutive jumps fit within ``window`` seconds (cause ZENO)."""

    jumps: int = 100
    window: float = 1e-6

    def __post_init__(self):
        if isinstance(self.jumps, bool) or not isinstance(self.jumps, (int, np.integer)) or self.jumps < 2:
            raise ToolboxInputError("zeno.jumps", f"must be an integer >= 2, got {self.jumps!r}")
        object.__setattr__(self, "window", positive(self.window, "zeno.window"))


class HybridSystem:
    """A hybrid system (C, F, D, G), HyEQ style.

    Subclasses implement ``flow_map(t, x)``, ``jump_map(t, x)``, ``flow_distance(t, x)``
    (C = {all components >= 0}) and ``jump_distance(t, x)`` (D = {some component <= 0}).
    ``in_flow_set`` / ``in_jump_set`` follow from the distances with ``event_tol``;
    override them only together with the distances.  ``max_step`` caps solver steps.
    """

    event_tol: float = 1e-10
    max_step: float = math.inf

    def flow_map(self, t, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def jump_map(self, t, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def flow_distance(self, t, x) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def jump_distance(self, t, x) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def in_flow_set(self, t, x) -> bool:
        return bool(np.all(np.asarray(self.flow_distance(t, x)) >= -self.event_tol))

    def in_jump_set(self, t, x) -> bool:
        return bool(np.any(np.asarray(self.jump_distance(t, x)) <= self.event_tol))

    def outside_jump_set(self, t, x) -> bool:
        """Strictly outside D (every jump distance > 0): where a flow may start under jump priority."""
        return bool(np.all(np.asarray(self.jump_distance(t, x)) > 0.0))

    def distances(self, t, x) -> tuple[np.ndarray, np.ndarray]:
        """(flow distances, jump distances) at many samples, one row per sample.

        ``t`` (n,) and ``x`` (n, nx) as in a :class:`HybridSolution`.  The rows are
        :meth:`flow_distance` and :meth:`jump_distance` at each sample; a system with
        compiled distances overrides this with one compiled loop (the same values).
        """
        c = np.array([np.asarray(self.flow_distance(ti, xi), dtype=float) for ti, xi in zip(t, x)])
        d = np.array([np.asarray(self.jump_distance(ti, xi), dtype=float) for ti, xi in zip(t, x)])
        return c.reshape(len(t), -1), d.reshape(len(t), -1)


@dataclass(frozen=True)
class HybridSolution:
    """A hybrid solution: samples (t[i], j[i], x[i]) and how the run ended.

    ``jump_index``: indices i where sample i is the post-jump state of a jump from
    sample i - 1.  ``jump_times``: t at those jumps.
    """

    t: np.ndarray
    j: np.ndarray
    x: np.ndarray
    termination: Termination
    message: str = ""
    priority: Priority = Priority.JUMPS
    solver: dict = field(default_factory=dict)

    @property
    def jump_index(self) -> np.ndarray:
        return np.nonzero(np.diff(self.j) > 0)[0] + 1

    @property
    def jump_times(self) -> np.ndarray:
        return self.t[self.jump_index]

    @property
    def jumps(self) -> int:
        return int(self.j[-1] - self.j[0])


@dataclass(frozen=True)
class SolutionCheck:
    """Result of :func:`check_solution`: ``ok`` and the list of violations found."""

    ok: bool
    violations: tuple
    n_flow_samples: int
    n_jumps: int

    def __bool__(self):
        return self.ok


def _flow_set_membership(system: HybridSystem, t, x, flows, ends: bool):
    """(in_C(i), outside_D(i)) for the samples i of ``flows`` (and i + 1 with ``ends``).

    One :meth:`HybridSystem.distances` call for all of them, unless the system overrides the
    membership tests themselves (then each sample asks them, as they may not follow the distances).
    """
    cls = type(system)
    if cls.in_flow_set is not HybridSystem.in_flow_set or cls.outside_jump_set is not HybridSystem.outside_jump_set:
        return (lambda i: system.in_flow_set(t[i], x[i])), (lambda i: system.outside_jump_set(t[i], x[i]))
    idx = np.union1d(flows, flows + 1) if ends else np.asarray(flows)
    if len(idx) == 0:
        return (lambda i: True), (lambda i: True)
    c, d = system.distances(t[idx], x[idx])
    pos = {int(i): k for k, i in enumerate(idx)}
    inside_c = np.all(c >= -system.event_tol, axis=1)
    outside_d = np.all(d > 0.0, axis=1)
    return (lambda i: bool(inside_c[pos[int(i)]])), (lambda i: bool(outside_d[pos[int(i)]]))


def check_solution(system: HybridSystem, sol: HybridSolution, *, jump_tol: float = 1e-12, raise_on_fail=False):
    """Verify a hybrid solution against its own semantics (HyEQ's checkHybridSolution).

    * t and j nondecreasing, and from each sample to the next exactly one advances
      (t for a flow, j by exactly one for a jump);
    * every sample of a flow (both ends of each flow step) lies in C, and under jump
      priority every flow *start* lies outside D (x in D would have jumped).  For a
      fixed-step (RK4) solution the sets are sampled: C and D are checked at the step
      starts (the sampling instants, with that step's measured values); the state at
      the end of a step may overshoot into D by one step, where it then jumps;
    * every jump starts in D and satisfies x+ = G(x) to ``jump_tol`` (max-abs).

    Returns a :class:`SolutionCheck`; ``raise_on_fail`` raises AssertionError instead.
    """
    t, j, x = sol.t, sol.j, sol.x
    v = []
    if len(t) == 0:
        v.append("empty solution")
    dt = np.diff(t)
    dj = np.diff(j)
    if np.any(dt < 0):
        v.append(f"t decreases at {np.nonzero(dt < 0)[0][:5].tolist()}")
    if np.any(dj < 0):
        v.append(f"j decreases at {np.nonzero(dj < 0)[0][:5].tolist()}")
    both = np.nonzero((dt > 0) & (dj != 0))[0]
    neither = np.nonzero((dt == 0) & (dj == 0))[0]
    if len(both):
        v.append(f"t and j advance together at samples {both[:5].tolist()}")
    if len(neither):
        v.append(f"neither t nor j advances at samples {neither[:5].tolist()}")
    if np.any(dj > 1):
        v.append("j advances by more than one")
    flows = np.nonzero((dt > 0) & (dj == 0))[0]
    jumps = np.nonzero(dj == 1)[0]
    sampled = sol.solver.get("solver") == "RK4"
    in_C, outside_D = _flow_set_membership(system, t, x, flows, ends=not sampled)
    for i in flows:
        if not in_C(i):
            v.append(f"flow from sample {i} (t = {t[i]:.12g}) starts outside C")
        if not sampled and not in_C(i + 1):
            v.append(f"flow to sample {i + 1} (t = {t[i + 1]:.12g}) ends outside C")
        if sol.priority is Priority.JUMPS and not outside_D(i):
            # a flow may start in D only if it is a zero-measure touch: jump priority forbids it
            v.append(f"flow from sample {i} (t = {t[i]:.12g}) starts in D under jump priority")
        if len(v) > 20:
            break
    for i in jumps:
        if not system.in_jump_set(t[i], x[i]):
            v.append(f"jump at sample {i} (t = {t[i]:.12g}) from outside D")
        g = np.asarray(system.jump_map(t[i], x[i]), dtype=float)
        err = float(np.max(np.abs(g - x[i + 1])))
        if not err <= jump_tol:
            v.append(f"jump at sample {i}: |x+ - G(x)| = {err:.3g} > {jump_tol:g}")
        if len(v) > 40:
            break
    res = SolutionCheck(ok=not v, violations=tuple(v), n_flow_samples=int(len(flows)), n_jumps=int(len(jumps)))
    if raise_on_fail and not res.ok:
        raise AssertionError("hybrid solution check failed:\n  " + "\n  ".join(v))
    return res


# ---------------------------------------------------------------------------
# the engine
# ---------------------------------------------------------------------------
def _spans(tspan, jspan):
    try:
        t0, tf = (finite_float(v, "tspan") for v in tspan)
    except TypeError:
        raise ToolboxInputError("tspan", f"must be (t0, tf), got {tspan!r}") from None
    if not tf > t0:
        raise ToolboxInputError("tspan", f"needs tf > t0, got {tspan!r}")
    if jspan is None:
        jspan = (0, 10**9)
    try:
        j0, jmax = (int(v) for v in jspan)
    except (TypeError, ValueError):
        raise ToolboxInputError("jspan", f"must be (j0, jmax) integers, got {jspan!r}") from None
    if jmax < j0:
        raise ToolboxInputError("jspan", f"needs jmax >= j0, got {jspan!r}")
    return t0, tf, j0, jmax


class _Recorder:
    def __init__(self):
        self.t, self.j, self.x = [], [], []

    def add(self, t, j, x):
        self.t.append(float(t))
        self.j.append(int(j))
        self.x.append(np.array(x, dtype=float))


def simulate_hybrid(
    system: HybridSystem,
    x0,
    tspan,
    jspan=None,
    *,
    priority="jumps",
    solver: str = "RK45",
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_step: Optional[float] = None,
    t_eval=None,
    dt: float = 0.01,
    zeno: Optional[ZenoGuard] = None,
    max_steps: int = DEFAULT_MAX_STEPS,
) -> HybridSolution:
    """Simulate ``system`` from x0 over tspan = (t0, tf), jspan = (j0, jmax).

    ``solver``: ``"RK45"`` / ``"DOP853"`` / ``"LSODA"`` (adaptive, event-located jumps,
    default rtol = atol = 1e-9 as the thesis's ODE45) or ``"RK4"`` (fixed step ``dt``;
    jumps checked at every step start).  ``t_eval``: output times for the adaptive
    solvers (event points and segment ends are always added).  ``zeno``: a
    :class:`ZenoGuard` (default 100 jumps within 1e-6 s).  ``max_steps``: a flow of
    more than (tf - t0) / dt steps (the adaptive solvers estimated at ``dt``), or one whose
    record would pass the memory cap, is refused before it starts (:func:`toolbox.budget.check_run`).
    """
    if not isinstance(system, HybridSystem):
        raise ToolboxInputError("system", "must be a HybridSystem")
    t0, tf, j0, jmax = _spans(tspan, jspan)
    prio = Priority.parse(priority)
    zeno = zeno if zeno is not None else ZenoGuard()
    if not isinstance(zeno, ZenoGuard):
        raise ToolboxInputError("zeno", "must be a ZenoGuard")
    x = np.array(x0, dtype=float)
    if x.ndim != 1:
        raise ToolboxInputError("x0", "must be a 1-D state vector")
    if not np.all(np.isfinite(x)):
        raise ToolboxInputError("x0", "must be finite (NaN/inf found)")
    if solver == "RK4":
        dt = positive(dt, "dt")
        check_run(tf - t0, dt, max_steps, t_name="tspan", step_bytes=8.0 * (len(x) + 2))
        return _simulate_fixed(system, x, t0, tf, j0, jmax, prio, dt, zeno)
    if solver not in ("RK45", "DOP853", "LSODA", "Radau", "BDF"):
        raise ToolboxInputError("solver", f"unknown solver {solver!r}")
    # every solver step is recorded: a state array and its (t, j) in Python lists
    check_run(tf - t0, positive(dt, "dt"), max_steps, t_name="tspan", adaptive=True,
              step_bytes=8.0 * (len(x) + 2) + 150.0)

    rtol = positive(rtol, "rtol")
    atol = positive(atol, "atol")
    ms = system.max_step if max_step is None else positive(max_step, "max_step")
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or np.any(np.diff(t_eval) <= 0):
            raise ToolboxInputError("t_eval", "must be increasing")
    rec = _Recorder()
    t, j = t0, j0
    rec.add(t, j, x)
    jump_t = []
    cause, msg = Termination.TSPAN, ""
    nfev = 0
    events_cache = {}

    half = 0.5 * system.event_tol  # events fire half-way into the tolerance band: consistent membership

    def make_events():
        evs = []
        if prio is Priority.JUMPS:
            m = len(np.atleast_1d(system.jump_distance(t, x)))
            for k in range(m):
                f = (lambda tt, xx, k=k: float(np.atleast_1d(system.jump_distance(tt, xx))[k]) - half)
                f.terminal, f.direction = True, -1.0
                evs.append(f)
        m = len(np.atleast_1d(system.flow_distance(t, x)))
        for k in range(m):
            f = (lambda tt, xx, k=k: float(np.atleast_1d(system.flow_distance(tt, xx))[k]) + half)
            f.terminal, f.direction = True, -1.0
            evs.append(f)
        return evs

    stuck = False  # the last flow made no progress (an event fired at dt = 0)
    while True:
        if not np.all(np.isfinite(x)):
            cause, msg = Termination.NONFINITE, f"non-finite state at t = {t}, j = {j}"
            break
        if t >= tf:
            cause, msg = Termination.TSPAN, f"reached tf = {tf}"
            break
        inD = system.in_jump_set(t, x)
        inC = system.in_flow_set(t, x)
        # at (or past) the exit level of a flow distance: it got there by flowing out of C
        if not stuck and np.any(np.atleast_1d(system.flow_distance(t, x)) + half <= 0.0):
            stuck = True
        if inD and (prio is Priority.JUMPS or not inC or stuck):
            if j >= jmax:
                cause, msg = Termination.JSPAN, f"reached jmax = {jmax}"
                break
            x = np.array(system.jump_map(t, x), dtype=float)
            j += 1
            rec.add(t, j, x)
            jump_t.append(t)
            stuck = False
            n = zeno.jumps
            if len(jump_t) >= n and jump_t[-1] - jump_t[-n] < zeno.window:
                cause = Termination.ZENO
                msg = f"Zeno: {n} jumps within {jump_t[-1] - jump_t[-n]:.3g} s (< {zeno.window:g} s) at t = {t:.12g}"
                break
            continue
        if not inC or stuck:
            cause, msg = Termination.OUTSIDE, f"state left C u D at t = {t:.12g}, j = {j}"
            break
        if "ev" not in events_cache:
            events_cache["ev"] = make_events()
        te = None
        if t_eval is not None:
            te = t_eval[(t_eval > t) & (t_eval < tf)]
            te = np.append(te, tf)  # the segment end is always an output
        try:
            sol = solve_finite(
                f"hybrid run ({solver})",
                system.flow_map, (t, tf), x, method=solver, rtol=rtol, atol=atol, max_step=ms,
                events=events_cache["ev"], t_eval=te,
            )
        except NonFiniteDerivative as exc:  # the flow overflowed: the run ends at its last finite point
            cause, msg = Termination.NONFINITE, f"solver: {exc}"
            break
        nfev += int(sol.nfev)
        if sol.status == -1:
            if not np.all(np.isfinite(sol.y)):
                cause, msg = Termination.NONFINITE, f"solver: {sol.message}"
                break
            raise SimulationError(f"the adaptive solver ({solver}) failed at t = {t}: {sol.message}")
        # with t_eval, a segment ended by an event before its first output time has no samples
        # (solve_ivp then returns y as an empty list); the event point below still ends it
        y = np.asarray(sol.y, dtype=float).reshape(len(x), -1)
        ts, ys = list(sol.t), [y[:, i] for i in range(y.shape[1])]
        if sol.status == 1:  # terminal event: the event point is the last sample of the flow
            tev = min(float(a[0]) for a in sol.t_events if len(a))
            yev = None
            for a, b in zip(sol.t_events, sol.y_events):
                if len(a) and float(a[0]) == tev:
                    yev = b[0]
                    break
            while ts and ts[-1] >= tev:  # with t_eval the event point is missing; never duplicate it
                ts.pop()
                ys.pop()
            ts.append(tev)
            ys.append(yev)
        t_before = t
        for tt, yy in zip(ts, ys):
            if tt > t:
                t = float(tt)
                x = np.array(yy, dtype=float)
                rec.add(t, j, x)
        stuck = t == t_before
    return HybridSolution(
        t=np.array(rec.t), j=np.array(rec.j, dtype=np.int64), x=np.array(rec.x), termination=cause, message=msg,
        priority=prio, solver={"solver": solver, "rtol": rtol, "atol": atol, "max_step": ms, "nfev": nfev},
    )


#: jumps the generic fixed-step record holds at least (and at least one per step)
_FIXED_JCAP = 50000


def _simulate_fixed(system, x, t0, tf, j0, jmax, prio, dt, zeno):
    """Fixed-step RK4 with (t, j) semantics on the shared loop :func:`toolbox.sim.integrate.hybrid_rk4_run`.

    The system's Python methods run through the loop's interpreted twin
    (:func:`~toolbox.sim.integrate.python_hybrid_rk4_run`).  Membership is the system's own
    ``in_jump_set`` / ``in_flow_set`` (tolerance ``event_tol``), handed to the loop as distances
    -1/+1 with loop tolerance 0; under flow priority a state in C n D does not jump (its jump
    distance is +1).  Zeno: ``zeno.jumps`` jumps at one step start t_k (jumps at distinct steps are
    dt apart, as in every compiled loop).
    """
    n = int(round((tf - t0) / dt))
    if n < 1 or abs(t0 + n * dt - tf) > 1e-9 * max(1.0, abs(tf)):
        raise ToolboxInputError("dt", f"tspan {tf - t0} is not a whole number of steps dt = {dt}")
    inside, outside, no_aux = np.array([-1.0]), np.array([1.0]), np.zeros(0)

    def flow(t, x, k, stage, P):
        return np.asarray(system.flow_map(t, x), dtype=float), no_aux

    def jump_distance(t, x, k, P):
        jumps = system.in_jump_set(t, x) and (prio is Priority.JUMPS or not system.in_flow_set(t, x))
        return inside if jumps else outside

    def flow_distance(t, x, k, P):
        return outside if system.in_flow_set(t, x) else inside

    def jump(t, x, k, P, tol):
        return np.array(system.jump_map(t, x), dtype=float), 0

    jspan = jmax - j0
    jcap = int(min(jspan, max(_FIXED_JCAP, n + 1)))
    T, JJ, X, _, _, cause, k_end = python_hybrid_rk4_run(flow, jump_distance, flow_distance, jump, no_projection, x,
                                                         t0, dt, n, 1, None, 0, 0.0, jspan, zeno.jumps, jcap)
    return fixed_step_solution(T, JJ + j0, X, cause, t_final=tf, dt=dt, n=n, k_end=k_end, jmax=jmax, jcap=jcap,
                               zeno_jumps=zeno.jumps, priority=prio, t0=t0)


def fixed_step_solution(T, JJ, X, cause, *, t_final, dt, n, k_end, jmax, jcap, zeno_jumps, record_every=1,
                        noise_seed=None, priority=Priority.JUMPS, t0=0.0) -> HybridSolution:
    """The :class:`HybridSolution` of a :func:`toolbox.sim.integrate.hybrid_rk4_run` run (compiled or interpreted).

    ``cause`` is the loop's :class:`~toolbox.sim.integrate.Cause` code; the message says what it
    means for this run (the same wording for every model).  ``priority``: the rule the run
    followed in C n D; ``t0``: its initial time (the step k ends at t0 + k dt).
    """
    term = Termination.from_cause(cause)
    t_end = float(T[-1]) if len(T) else float("nan")
    msgs = {
        Termination.TSPAN: f"reached tf = {t_final}",
        Termination.JSPAN: f"reached jmax = {jmax} (or the jump record capacity {jcap})",
        Termination.OUTSIDE: f"state left C u D at t = {t_end:.6g}",
        Termination.NONFINITE: f"non-finite state near t = {t0 + k_end * dt:.6g}; reduce dt",
        Termination.ZENO: f"Zeno: {zeno_jumps} jumps at one sample time t = {t_end:.6g}",
    }
    return HybridSolution(t=T, j=JJ, x=X, termination=term, message=msgs[term], priority=Priority.parse(priority),
                          solver={"solver": "RK4", "dt": dt, "steps": int(n), "record_every": int(record_every),
                                  "noise_seed": noise_seed})
