"""Chapter 4 attitude laws as hybrid systems: the closed loop, its trajectory and the simulator.

:class:`AttitudeHybridSystem` gives the flow and jump sets and maps of a law from
:mod:`toolbox.control.hybrid`; :func:`simulate_hybrid_attitude` runs it on the engine of
:mod:`toolbox.sim.hybrid` (adaptive, event-located jumps) or on the compiled fixed-step
hybrid loop, and returns a :class:`HybridTrajectory`.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..validate import positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..budget import DEFAULT_MAX_STEPS, check_run
from ..errors import ToolboxInputError
from ..control import hybrid as _hc
from ..control.hybrid_kernels import (NXH, hybrid_jump, hybrid_jump_distance, hybrid_jump_distances, hybrid_rhs,
                                      hybrid_rhs_tau, hybrid_rk4)
from ..core.laws import reference_rate as _reference_rate
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from .disturbance import Disturbance
from .noise import MeasurementNoise
from .reference import Reference
from .hybrid import HybridSolution, HybridSystem, ZenoGuard, fixed_step_solution, simulate_hybrid

__all__ = ["AttitudeHybridSystem", "HybridTrajectory", "simulate_hybrid_attitude"]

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

    def _noise_index(self, t) -> int:
        """The noise sample of time t: the nearest grid step t0 + k dt, within the table."""
        k = int(round((t - self.t0) / self.dt))
        return min(max(k, 0), len(self.noise) - 1)

    def _noise_at(self, t):
        if self.noise is None or len(self.noise) == 0:
            return self._z4, self._z3
        k = self._noise_index(t)
        return self.noise[k, 0:4], self.noise[k, 4:7]

    def _tau_ext(self, t, x):
        if self.dist_extra is None:
            return self._z3
        return np.asarray(self.dist_extra(t, x[0:4], x[4:7]), dtype=float)

    def flow_map(self, t, x):
        nq, nw = self._noise_at(t)
        return hybrid_rhs(float(t), x, self.kind, self.pA, self.pB, self.c, self.H, self.J, self.J_inv,
                            self.ref, self.dist, self._tau_ext(t, x), self.known, nq, nw)

    def torque(self, t, x):
        nq, nw = self._noise_at(t)
        return hybrid_rhs_tau(float(t), x, self.kind, self.pA, self.pB, self.c, self.H, self.J, self.J_inv,
                                self.ref, self.dist, self._tau_ext(t, x), self.known, nq, nw)[1]

    def jump_distance(self, t, x):
        nq, nw = self._noise_at(t)
        return hybrid_jump_distance(float(t), np.asarray(x, float), self.kind, self.pA, self.pB, self.H, self.J,
                             self.J_inv, self.ref, nq, nw)

    def flow_distance(self, t, x):
        # C is the closure of the complement of D for every Chapter 4 law: C = {min d >= 0}
        return self.jump_distance(t, x)

    def distances(self, t, x):
        """(flow, jump) distances at many samples in one compiled loop; both are :meth:`jump_distance`."""
        t = np.ascontiguousarray(t, dtype=float)
        x = np.ascontiguousarray(x, dtype=float)
        noise = self.noise if self.noise is not None and len(self.noise) else np.zeros((0, 7))
        k = np.array([self._noise_index(ti) for ti in t] if len(noise) else np.zeros(len(t)), dtype=np.int64)
        d = hybrid_jump_distances(t, x, k, self.kind, self.pA, self.pB, self.H, self.J, self.J_inv, self.ref,
                                  np.ascontiguousarray(noise, dtype=float))
        return d, d

    def jump_map(self, t, x):
        return self._jump(t, x)[0]

    def _jump(self, t, x):
        nq, nw = self._noise_at(t)
        return hybrid_jump(float(t), np.asarray(x, float), self.kind, self.pA, self.pB, self.H, self.J,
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

    def metrics(self, settle_deg: float = 1.0) -> dict:
        """peak_torque, peak_torque_axis, settling_time (:mod:`toolbox.sim.metrics`) on the samples."""
        from .metrics import attitude_metrics

        return attitude_metrics(self.t, self.q_err[:, 0], self.tau, settle_deg)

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
    x0 = np.zeros(NXH)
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
    max_steps: int = DEFAULT_MAX_STEPS,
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
    max_steps : a run of more than ``t_final / dt`` steps (the adaptive solvers estimated at ``dt``, as
        in a scenario file), or one whose record would pass the memory cap, is refused before anything
        is allocated (default 10 million, the ``[simulation] max_steps`` default; :func:`toolbox.budget.check_run`).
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
    dt = positive(dt, "dt")
    if solver == "RK4":
        # a recorded sample: t, j, x, tau; noise samples of 7 per step
        row = 8.0 * (NXH + 5) / record_every + (56.0 if noise is not None else 0.0)
        check_run(t_final, dt, max_steps, step_bytes=row, memory_hint="reduce t_final, raise dt or raise record_every")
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
        T, JJ, X, TAU, JC, cause, kend = hybrid_rk4(
            x0, 0.0, dt, n, int(record_every), system.kind, system.pA, system.pB, system.c, system.H, system.J,
            system.J_inv, system.ref, system.dist, system.known, ns, system.event_tol, int(jmax), int(zeno.jumps), jcap,
        )
        sol = fixed_step_solution(T, JJ, X, cause, t_final=t_final, dt=dt, n=n, k_end=kend, jmax=jmax, jcap=jcap,
                                  zeno_jumps=zeno.jumps, record_every=record_every,
                                  noise_seed=None if noise is None else noise.seed)
        kinds = tuple(_JUMP_KIND.get(int(c), "none") for c in JC[sol.jump_index])
        info = {"wall_s": _time.perf_counter() - t_start}
        return HybridTrajectory(solution=sol, tau=TAU, jump_kinds=kinds, law=law, system=system, info=info)

    # before the initial state (compiled helpers): the engine checks again with its own record estimate
    check_run(t_final, dt, max_steps, adaptive=True)
    x0 = _initial_state(law_spec, body, reference, q0, w0, h0, q_e0, z0, None)
    system = AttitudeHybridSystem(body, law_spec, reference, disturbance, None, max_step=max_step)
    sol = simulate_hybrid(system, x0, (0.0, t_final), (0, jmax), solver=solver, rtol=rtol, atol=atol,
                          t_eval=t_eval, zeno=zeno, dt=dt, max_steps=max_steps)
    tau = np.array([system.torque(tt, xx) for tt, xx in zip(sol.t, sol.x)]) if len(sol.t) else np.zeros((0, 3))
    kinds = tuple(system.jump_kind(sol.t[i - 1], sol.x[i - 1]) for i in sol.jump_index)
    info = {"wall_s": _time.perf_counter() - t_start}
    return HybridTrajectory(solution=sol, tau=tau, jump_kinds=kinds, law=law, system=system, info=info)
