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
:class:`~toolbox.sim.integrate.Cause` codes :class:`Termination` mirrors;
:func:`fixed_step_solution` turns its output into a :class:`HybridSolution`.

Scenario layer: what to call per law name
-----------------------------------------
``traj = simulate_hybrid_attitude(body, law_spec(name, gains), q0, w0, t_final, reference=...,
noise=..., disturbance=..., h0=..., q_e0=..., z0=...)`` then ``traj.summary()`` (keys: law, J_q,
J_w, J_p, [J_eq], jumps, jump_times, jump_kinds, h (final), h0, final_mode, final_q, final_w,
t_final, termination, message, solver).

=========================  ==========================================  ==========================
name                       gains dict (defaults)                        initial-state options
=========================  ==========================================  ==========================
``hybrid-pd+``             kp=1, kd=2, sigma=0.1 in (0,1)               h0 (default sgn eta~(t0), +1 at 0)
``hybrid-sliding``         kq=1, kw=2, gamma=1, sigma=0.1 (0 < s < kq)   h0
``supervisor``             pd={kp:4,kd:5}, sliding={kq:.5,kw:1,gamma:1}, (h from the region, (4.24))
                           partition=(-.8,.05,.85), hysteresis=(-.85,-.05,.8),
                           laws=(sliding,pd+,pd+,sliding), signs=(-1,-1,1,1)
``output-feedback``        kp=49, kd=11, lp=240, ld=150 (3.30)-(3.32)   h0 = fixed sign s; q_e0 (q0), z0 (0)
``output-feedback-exp``    kp=10, kd=7, lp=100, ld=75, k1=k2=k3=1       h0 = s; q_e0, z0
``hybrid-output-feedback`` kp=1, kd=3, lp=40, ld=25, sigma=0.1,         h0; q_e0 (q0), z0 (0)
                           delta=0.9 (reset when eta_eb <= delta), lam=0
=========================  ==========================================  ==========================

``law_spec(name, gains, disturbance_known=False, torque_limit=inf)``; ``sign_feedback=True`` in the
gains admits sigma = 0 for the two state-feedback hybrid laws.  With ``noise`` the compiled RK4 runs
(``dt`` = 0.01 s; use ``record_every`` for long runs, jumps are always recorded).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np

from .._validate import finite_float, positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..errors import SimulationError, ToolboxInputError
from .integrate import Cause

__all__ = [
    "HybridSystem",
    "HybridSolution",
    "Termination",
    "Priority",
    "ZenoGuard",
    "simulate_hybrid",
    "check_solution",
    "SolutionCheck",
    "AttitudeHybridSystem",
    "HybridTrajectory",
    "simulate_hybrid_attitude",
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
    in_C_cache = {}

    def in_C(i):
        if i not in in_C_cache:
            in_C_cache[i] = system.in_flow_set(t[i], x[i])
        return in_C_cache[i]

    sampled = sol.solver.get("solver") == "RK4"
    for i in flows:
        if not in_C(i):
            v.append(f"flow from sample {i} (t = {t[i]:.12g}) starts outside C")
        if not sampled and not in_C(i + 1):
            v.append(f"flow to sample {i + 1} (t = {t[i + 1]:.12g}) ends outside C")
        if sol.priority is Priority.JUMPS and not system.outside_jump_set(t[i], x[i]):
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
) -> HybridSolution:
    """Simulate ``system`` from x0 over tspan = (t0, tf), jspan = (j0, jmax).

    ``solver``: ``"RK45"`` / ``"DOP853"`` / ``"LSODA"`` (adaptive, event-located jumps,
    default rtol = atol = 1e-9 as the thesis's ODE45) or ``"RK4"`` (fixed step ``dt``;
    jumps checked at every step start).  ``t_eval``: output times for the adaptive
    solvers (event points and segment ends are always added).  ``zeno``: a
    :class:`ZenoGuard` (default 100 jumps within 1e-6 s).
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
    if solver == "RK4":
        return _simulate_fixed(system, x, t0, tf, j0, jmax, prio, positive(dt, "dt"), zeno)
    if solver not in ("RK45", "DOP853", "LSODA", "Radau", "BDF"):
        raise ToolboxInputError("solver", f"unknown solver {solver!r}")
    from scipy.integrate import solve_ivp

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
        sol = solve_ivp(
            system.flow_map, (t, tf), x, method=solver, rtol=rtol, atol=atol, max_step=ms,
            events=events_cache["ev"], t_eval=te,
        )
        nfev += int(sol.nfev)
        if sol.status == -1:
            if not np.all(np.isfinite(sol.y)):
                cause, msg = Termination.NONFINITE, f"solver: {sol.message}"
                break
            raise SimulationError(f"solve_ivp ({solver}) failed at t = {t}: {sol.message}")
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


def _simulate_fixed(system, x, t0, tf, j0, jmax, prio, dt, zeno):
    """Generic fixed-step RK4 with (t, j) semantics (Python loop; attitude systems use a compiled one)."""
    n = int(round((tf - t0) / dt))
    if n < 1 or abs(t0 + n * dt - tf) > 1e-9 * max(1.0, abs(tf)):
        raise ToolboxInputError("dt", f"tspan {tf - t0} is not a whole number of steps dt = {dt}")
    rec = _Recorder()
    j = j0
    rec.add(t0, j, x)
    cause, msg = Termination.TSPAN, f"reached tf = {tf}"
    jump_t = []
    f = system.flow_map
    for k in range(n + 1):
        t = t0 + k * dt
        if k > 0:
            rec.add(t, j, x)
        if not np.all(np.isfinite(x)):
            cause, msg = Termination.NONFINITE, f"non-finite state at t = {t}"
            break
        if k == n:
            break
        stop = False
        while system.in_jump_set(t, x) and (prio is Priority.JUMPS or not system.in_flow_set(t, x)):
            if j >= jmax:
                cause, msg, stop = Termination.JSPAN, f"reached jmax = {jmax}", True
                break
            x = np.array(system.jump_map(t, x), dtype=float)
            j += 1
            rec.add(t, j, x)
            jump_t.append(t)
            m = zeno.jumps
            if len(jump_t) >= m and jump_t[-1] - jump_t[-m] < zeno.window:
                cause, msg, stop = Termination.ZENO, f"Zeno: {m} jumps within {zeno.window:g} s at t = {t}", True
                break
        if stop:
            break
        if not system.in_flow_set(t, x):
            cause, msg = Termination.OUTSIDE, f"state left C u D at t = {t}"
            break
        k1 = np.asarray(f(t, x))
        k2 = np.asarray(f(t + dt / 2, x + dt / 2 * k1))
        k3 = np.asarray(f(t + dt / 2, x + dt / 2 * k2))
        k4 = np.asarray(f(t + dt, x + dt * k3))
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return HybridSolution(
        t=np.array(rec.t), j=np.array(rec.j, dtype=np.int64), x=np.array(rec.x), termination=cause, message=msg,
        priority=prio, solver={"solver": "RK4", "dt": dt},
    )


def fixed_step_solution(T, JJ, X, cause, *, t_final, dt, n, k_end, jmax, jcap, zeno_jumps, record_every=1,
                        noise_seed=None) -> HybridSolution:
    """The :class:`HybridSolution` of a compiled :func:`toolbox.sim.integrate.hybrid_rk4_run` run.

    ``cause`` is the loop's :class:`~toolbox.sim.integrate.Cause` code; the message says what it
    means for this run (the same wording for every model).
    """
    term = Termination.from_cause(cause)
    t_end = float(T[-1]) if len(T) else float("nan")
    msgs = {
        Termination.TSPAN: f"reached tf = {t_final}",
        Termination.JSPAN: f"reached jmax = {jmax} (or the jump record capacity {jcap})",
        Termination.OUTSIDE: f"state left C u D at t = {t_end:.6g}",
        Termination.NONFINITE: f"non-finite state near t = {k_end * dt:.6g}; reduce dt",
        Termination.ZENO: f"Zeno: {zeno_jumps} jumps at one sample time t = {t_end:.6g}",
    }
    return HybridSolution(t=T, j=JJ, x=X, termination=term, message=msgs[term], priority=Priority.JUMPS,
                          solver={"solver": "RK4", "dt": dt, "steps": int(n), "record_every": int(record_every),
                                  "noise_seed": noise_seed})


# ---------------------------------------------------------------------------
# attitude hybrid systems
# ---------------------------------------------------------------------------
from ..control import hybrid as _hc  # noqa: E402
from ..control._kernels import _reference_rate  # noqa: E402
from ..attitude.quaternion import _qconj, _qmul, _rotation_matrix  # noqa: E402
from .disturbance import Disturbance  # noqa: E402
from .noise import MeasurementNoise  # noqa: E402
from .reference import Reference  # noqa: E402

_JUMP_KIND = {1: "h", 2: "reset", 3: "mode-up", 4: "mode-down"}


class AttitudeHybridSystem(HybridSystem):
    r"""Closed loop of a rigid spacecraft with a Chapter 4 law, as a :class:`HybridSystem`.

    State (``NXH = 24``): 0:4 q_IB, 4:7 omega_IB_B, 7:11 q_ID (desired, (3.1)),
    11 J_q, 12 J_w, 13 J_p (2.124, integrated as states), 14 h, 15 supervisor region p,
    16:20 q_IE (estimated attitude), 20:23 z (observer), 23 J_eq (3.33).

    With ``noise`` (for the fixed-step solver), measured values at a grid time
    t_k = t0 + k dt use noise sample k, so :func:`check_solution` sees exactly what the
    simulated controller saw.  ``max_step`` defaults to 0.05 s (a crossing of the
    jump surface and back within one step would need |d/dt eta~| ~ 40 sigma rad/s).
    """

    def __init__(self, body: RigidBody, spec, reference: Reference, disturbance=None, noise_samples=None,
                 dt: float = 0.01, t0: float = 0.0, max_step: float = 0.05, event_tol: float = 1e-10):
        self.body, self.spec, self.reference = body, spec, reference
        self.kind, self.pA, self.pB, self.c, self.H = spec.packed()
        self.J = np.ascontiguousarray(body.J_B, dtype=float)
        self.J_inv = np.ascontiguousarray(np.linalg.inv(self.J))
        self.ref = reference.packed()
        self.dist = disturbance.packed() if disturbance is not None else np.zeros(12)
        self.dist_extra = disturbance.torque if disturbance is not None else None
        self.known = 1.0 if spec.disturbance_known else 0.0
        self.noise = noise_samples
        self.dt, self.t0 = float(dt), float(t0)
        self.max_step = float(max_step)
        self.event_tol = float(event_tol)
        self._z4, self._z3 = np.zeros(4), np.zeros(3)

    def _noise_at(self, t):
        if self.noise is None or len(self.noise) == 0:
            return self._z4, self._z3
        k = int(round((t - self.t0) / self.dt))
        k = min(max(k, 0), len(self.noise) - 1)
        return self.noise[k, 0:4], self.noise[k, 4:7]

    def _tau_ext(self, t, x):
        if self.dist_extra is None:
            return self._z3
        return np.asarray(self.dist_extra(t, x[0:4], x[4:7]), dtype=float)

    def flow_map(self, t, x):
        nq, nw = self._noise_at(t)
        return _hc._hyb_rhs(float(t), x, self.kind, self.pA, self.pB, self.c, self.H, self.J, self.J_inv,
                            self.ref, self.dist, self._tau_ext(t, x), self.known, nq, nw)

    def torque(self, t, x):
        nq, nw = self._noise_at(t)
        return _hc._hyb_rhs_tau(float(t), x, self.kind, self.pA, self.pB, self.c, self.H, self.J, self.J_inv,
                                self.ref, self.dist, self._tau_ext(t, x), self.known, nq, nw)[1]

    def jump_distance(self, t, x):
        nq, nw = self._noise_at(t)
        return _hc._hyb_dist(float(t), np.asarray(x, float), self.kind, self.pA, self.pB, self.H, self.J,
                             self.J_inv, self.ref, nq, nw)

    def flow_distance(self, t, x):
        # C is the closure of the complement of D for every Chapter 4 law: C = {min d >= 0}
        return self.jump_distance(t, x)

    def jump_map(self, t, x):
        return self._jump(t, x)[0]

    def _jump(self, t, x):
        nq, nw = self._noise_at(t)
        return _hc._hyb_jump(float(t), np.asarray(x, float), self.kind, self.pA, self.pB, self.H, self.J,
                             self.J_inv, self.ref, nq, nw, self.event_tol)

    def jump_kind(self, t, x) -> str:
        return _JUMP_KIND.get(int(self._jump(t, x)[1]), "none")


@dataclass(frozen=True)
class HybridTrajectory:
    """Result of :func:`simulate_hybrid_attitude`.

    ``t, j, x`` the hybrid solution (layout of :class:`AttitudeHybridSystem`), ``tau``
    the applied torque per sample, ``h`` the switching variable per sample, ``jumps``
    the number of jumps, ``jump_times`` their times and ``jump_kinds`` ("h", "reset",
    "mode-up", "mode-down"), ``termination`` the cause, and the functionals at the end.
    """

    solution: HybridSolution
    tau: np.ndarray
    jump_kinds: tuple
    law: str
    system: AttitudeHybridSystem = field(repr=False, compare=False)
    info: dict = field(default_factory=dict)

    t = property(lambda self: self.solution.t)
    j = property(lambda self: self.solution.j)
    x = property(lambda self: self.solution.x)
    termination = property(lambda self: self.solution.termination)
    q = property(lambda self: self.solution.x[:, 0:4])
    w = property(lambda self: self.solution.x[:, 4:7])
    q_d = property(lambda self: self.solution.x[:, 7:11])
    h = property(lambda self: self.solution.x[:, 14])
    mode = property(lambda self: self.solution.x[:, 15].astype(int))
    q_e = property(lambda self: self.solution.x[:, 16:20])
    z = property(lambda self: self.solution.x[:, 20:23])
    jumps = property(lambda self: self.solution.jumps)
    jump_times = property(lambda self: self.solution.jump_times)
    final_h = property(lambda self: int(round(self.solution.x[-1, 14])))
    J_q = property(lambda self: float(self.solution.x[-1, 11]))
    J_w = property(lambda self: float(self.solution.x[-1, 12]))
    J_p = property(lambda self: float(self.solution.x[-1, 13]))
    J_eq = property(lambda self: float(self.solution.x[-1, 23]))

    def jump_times_of(self, kind: str) -> np.ndarray:
        """Jump times of one kind ("h", "reset", "mode-up", "mode-down")."""
        jt = self.jump_times
        return np.array([tt for tt, k in zip(jt, self.jump_kinds) if k == kind])

    @property
    def q_err(self) -> np.ndarray:
        return np.array([_qmul(_qconj(qd), q) for qd, q in zip(self.q_d, self.q)])

    @property
    def e_w(self) -> np.ndarray:
        ref = self.system.ref
        out = np.empty((len(self.t), 3))
        for i, (tt, xx) in enumerate(zip(self.t, self.x)):
            wdD, _ = _reference_rate(float(tt), ref)
            qt = _qmul(_qconj(xx[7:11]), xx[0:4])
            out[i] = xx[4:7] - _rotation_matrix(qt).T @ wdD
        return out

    @property
    def functionals(self) -> dict:
        d = {"J_q": self.J_q, "J_w": self.J_w, "J_p": self.J_p}
        if self.system.spec.is_output_feedback:
            d["J_eq"] = self.J_eq
        return d

    def summary(self) -> dict:
        """Plain-JSON summary: functionals, jumps, jump_times, jump_kinds, h (final), termination."""
        return {
            "law": self.law,
            **self.functionals,
            "jumps": int(self.jumps),
            "jump_times": [float(v) for v in self.jump_times],
            "jump_kinds": list(self.jump_kinds),
            "h": self.final_h,
            "h0": int(round(self.x[0, 14])),
            "final_mode": int(self.mode[-1]) if self.law == "supervisor" else None,
            "final_q": self.q[-1].tolist(),
            "final_w": self.w[-1].tolist(),
            "t_final": float(self.t[-1]),
            "termination": self.termination.value,
            "message": self.solution.message,
            "solver": dict(self.solution.solver),
        }


def _initial_state(spec, body, reference, q0, w0, h0, q_e0, z0, noise0):
    q0 = unit_quaternion(q0, "q0")
    w0 = vector(w0, "w0", 3)
    x0 = np.zeros(_hc.NXH)
    x0[0:4] = q0
    x0[4:7] = w0
    x0[7:11] = reference.q_d0
    qm = q0 if noise0 is None else (q0 + noise0[0:4]) / np.linalg.norm(q0 + noise0[0:4])
    eta0 = float(_qmul(_qconj(reference.q_d0), qm)[0])
    law = spec.law
    if law is _hc.HybridLaw.SUPERVISOR:
        if h0 is not None:
            raise ToolboxInputError("h0", "the supervisor sets h from its region (4.24); do not pass h0")
        p = spec.gains.initial_mode(eta0)
        x0[15] = p
        x0[14] = spec.gains.signs[p]
    else:
        if h0 is None:
            h = 1.0 if eta0 >= 0.0 else -1.0  # sign of eta~(t0), +1 at 0
        else:
            if isinstance(h0, bool) or h0 not in (1, -1):
                raise ToolboxInputError("h0", f"must be +1 or -1, got {h0!r}")
            h = float(h0)
        x0[14] = h
    if spec.is_output_feedback:
        x0[16:20] = q0 if q_e0 is None else unit_quaternion(q_e0, "q_e0")
        x0[20:23] = np.zeros(3) if z0 is None else vector(z0, "z0", 3)
    else:
        if q_e0 is not None:
            raise ToolboxInputError("q_e0", f"law {law.value!r} has no observer")
        if z0 is not None:
            raise ToolboxInputError("z0", f"law {law.value!r} has no observer")
        x0[16] = 1.0
    return x0


def simulate_hybrid_attitude(
    body: RigidBody,
    law_spec,
    q0,
    w0,
    t_final: float,
    *,
    reference: Optional[Reference] = None,
    noise: Optional[MeasurementNoise] = None,
    disturbance: Optional[Disturbance] = None,
    h0: Optional[int] = None,
    q_e0=None,
    z0=None,
    solver: str = "auto",
    dt: float = 0.01,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_step: float = 0.05,
    t_eval=None,
    record_every: int = 1,
    jmax: int = 10**6,
    zeno: Optional[ZenoGuard] = None,
) -> HybridTrajectory:
    """Simulate a spacecraft under a Chapter 4 hybrid law (or a Section 3.4 output-feedback law).

    Parameters
    ----------
    body : RigidBody (Section 2.8.1 default inertia).
    law_spec : :class:`toolbox.control.hybrid.HybridLawSpec` (build one with
        :func:`toolbox.control.hybrid.law_spec`).
    q0, w0 : initial q_IB (unit, scalar first) and omega_IB_B [rad/s].
    t_final : horizon [s] (t0 = 0).
    reference : desired motion (default regulation to the identity).
    noise : Section 2.8.1 measurement noise; needs the fixed-step solver (auto-selected).
    disturbance : external torque tau_d (cancelled only with ``disturbance_known``).
    h0 : initial h (default: sign of eta~(t0), +1 at 0; measured with noise).
        For the continuous output-feedback laws it is the fixed sign s.
    q_e0, z0 : observer initial estimate (default q_e0 = q0, z0 = 0; output feedback only).
    solver : ``"auto"`` (RK45 with event location without noise, compiled RK4 with),
        ``"RK45"``, ``"DOP853"``, ``"RK4"``.
    dt : RK4 step (0.01 s, the thesis's ODE4).  record_every : RK4 decimation (jumps
        are always recorded).  max_step : adaptive step cap [s].
    jmax : jspan limit.  zeno : :class:`ZenoGuard`.
    """
    if not isinstance(body, RigidBody):
        raise ToolboxInputError("body", "must be a RigidBody")
    if not isinstance(law_spec, _hc.HybridLawSpec):
        raise ToolboxInputError("law_spec", "must be a HybridLawSpec (see toolbox.control.hybrid.law_spec)")
    reference = reference if reference is not None else Reference()
    if not isinstance(reference, Reference):
        raise ToolboxInputError("reference", "must be a Reference")
    if noise is not None and not isinstance(noise, MeasurementNoise):
        raise ToolboxInputError("noise", "must be a MeasurementNoise or None")
    if disturbance is not None and not isinstance(disturbance, Disturbance):
        raise ToolboxInputError("disturbance", "must be a Disturbance or None")
    t_final = positive(t_final, "t_final")
    if solver == "auto":
        solver = "RK4" if noise is not None else "RK45"
    if solver not in ("RK4", "RK45", "DOP853"):
        raise ToolboxInputError("solver", f"unknown solver {solver!r}; expected auto, RK45, DOP853 or RK4")
    if noise is not None and solver != "RK4":
        raise ToolboxInputError("solver", f"measurement noise needs the fixed-step RK4 solver, got {solver}")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ToolboxInputError("record_every", f"must be a positive integer, got {record_every!r}")
    zeno = zeno if zeno is not None else ZenoGuard()
    law = law_spec.law.value
    t_start = _time.perf_counter()
    if solver == "RK4":
        dt = positive(dt, "dt")
        n = int(round(t_final / dt))
        if abs(n * dt - t_final) > 1e-9 * max(1.0, t_final):
            raise ToolboxInputError("dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")
        ns = noise.samples(n + 1) if noise is not None else np.zeros((0, 7))
        x0 = _initial_state(law_spec, body, reference, q0, w0, h0, q_e0, z0, ns[0] if len(ns) else None)
        system = AttitudeHybridSystem(body, law_spec, reference, disturbance, ns if len(ns) else None, dt=dt,
                                      max_step=max_step)
        if system.dist_extra is not None:
            raise ToolboxInputError("disturbance.torque", "a Python torque callable is not supported by the compiled RK4 loop")
        jcap = int(min(jmax, 50000))
        T, JJ, X, TAU, JC, cause, kend = _hc._hyb_rk4_run(
            x0, 0.0, dt, n, int(record_every), system.kind, system.pA, system.pB, system.c, system.H, system.J,
            system.J_inv, system.ref, system.dist, system.known, ns, system.event_tol, int(jmax), int(zeno.jumps), jcap,
        )
        sol = fixed_step_solution(T, JJ, X, cause, t_final=t_final, dt=dt, n=n, k_end=kend, jmax=jmax, jcap=jcap,
                                  zeno_jumps=zeno.jumps, record_every=record_every,
                                  noise_seed=None if noise is None else noise.seed)
        kinds = tuple(_JUMP_KIND.get(int(c), "none") for c in JC[sol.jump_index])
        info = {"wall_s": _time.perf_counter() - t_start}
        return HybridTrajectory(solution=sol, tau=TAU, jump_kinds=kinds, law=law, system=system, info=info)

    x0 = _initial_state(law_spec, body, reference, q0, w0, h0, q_e0, z0, None)
    system = AttitudeHybridSystem(body, law_spec, reference, disturbance, None, max_step=max_step)
    sol = simulate_hybrid(system, x0, (0.0, t_final), (0, jmax), solver=solver, rtol=rtol, atol=atol,
                          t_eval=t_eval, zeno=zeno)
    tau = np.array([system.torque(tt, xx) for tt, xx in zip(sol.t, sol.x)]) if len(sol.t) else np.zeros((0, 3))
    kinds = tuple(system.jump_kind(sol.t[i - 1], sol.x[i - 1]) for i in sol.jump_index)
    info = {"wall_s": _time.perf_counter() - t_start}
    return HybridTrajectory(solution=sol, tau=tau, jump_kinds=kinds, law=law, system=system, info=info)
