r"""Single-run simulation of a rigid spacecraft under a Chapter 3 law.

``simulate(loop, q0, w0, t_final)`` integrates plant (2.82)-(2.83), law,
reference (3.1) and the performance functionals (2.124) together:

* ``solver="DOP853"`` (default without noise): SciPy ``solve_ivp`` adaptive
  Dormand-Prince 8(5,3) at ``rtol = atol = 1e-9``, the thesis's ODE45 tolerance.
* ``solver="RK45"``: SciPy's Dormand-Prince 5(4), the thesis's ODE45 method itself.
* ``solver="RK4"`` (default with noise): compiled classical Runge-Kutta at
  ``dt = 0.01`` s, like the thesis's ODE4.  Noise is held over each step.

Why DOP853 is the default: at the same 1e-9 tolerances it is about twice as fast
on the Chapter 3 loops (fewer, larger steps) and about 10x more accurate.  Over a
1000 s torque-free tumble RK45 at 1e-9 lets |q| drift by 6e-8, DOP853 by 4e-9,
within the toolbox's 1e-8 invariant budget.  Pass ``solver="RK45"`` for the
thesis's exact integrator; the Table 5.2 values agree to 1e-8 either way.

Noise requires a fixed-step solver (a sample-and-hold signal is not smooth), so
asking for an adaptive solver with noise raises.  Integration failure raises
:class:`toolbox.errors.SimulationError`; a wrong answer is never returned quietly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np

from ..validate import positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from ..core.laws import lyapunov as _lyapunov
from ..control.equilibrium import fixed_sign, resolve_sign as _resolve_sign, select_sign
from ..control.law import Controller
from ..errors import SimulationError, ToolboxInputError
from ..budget import DEFAULT_MAX_STEPS, check_run
from .guard import solve_finite
from .engine import NX, attitude_rk4 as _rk4_run, rhs as _rhs, rhs_tau as _rhs_tau
from .integrate import python_rk4_run
from .disturbance import Disturbance
from .noise import MeasurementNoise
from .reference import Reference
from .trajectory import Trajectory

__all__ = ["ClosedLoop", "Solver", "simulate"]


class Solver(str, Enum):
    """The integrator of :func:`simulate`: ``auto``, adaptive DOP853 or RK45, or the fixed-step RK4."""

    AUTO = "auto"
    RK45 = "RK45"
    DOP853 = "DOP853"
    RK4 = "RK4"

    @classmethod
    def parse(cls, name) -> "Solver":
        if isinstance(name, cls):
            return name
        for m in cls:
            if isinstance(name, str) and name.lower() == m.value.lower():
                return m
        raise ToolboxInputError("solver", f"unknown solver {name!r}; expected one of {[m.value for m in cls]}")


@dataclass(frozen=True)
class ClosedLoop:
    """Plant, law, reference, disturbance and measurement noise."""

    body: RigidBody = field(default_factory=RigidBody)
    controller: Controller = field(default_factory=Controller)
    reference: Reference = field(default_factory=Reference)
    disturbance: Optional[Disturbance] = None
    noise: Optional[MeasurementNoise] = None

    def __post_init__(self):
        for name, cls in (("body", RigidBody), ("controller", Controller), ("reference", Reference)):
            if not isinstance(getattr(self, name), cls):
                raise ToolboxInputError(name, f"must be a {cls.__name__}")
        if self.disturbance is not None and not isinstance(self.disturbance, Disturbance):
            raise ToolboxInputError("disturbance", "must be a Disturbance or None")
        if self.noise is not None and not isinstance(self.noise, MeasurementNoise):
            raise ToolboxInputError("noise", "must be a MeasurementNoise or None")

    # -- packing for the kernels ---------------------------------------------
    def kernel_args(self, sign: int):
        """The positional arguments the compiled RHS takes after (t, x)."""
        law, p, c = self.controller.packed()
        dist = self.disturbance.packed() if self.disturbance is not None else np.zeros(12)
        known = 1.0 if self.controller.disturbance_known else 0.0
        return (self.body.J_B, self.body.J_inv, law, p, c, float(sign), self.reference.packed(), dist, known)

    def initial_state(self, q0, w0) -> np.ndarray:
        x0 = np.zeros(NX)
        x0[0:4] = unit_quaternion(q0, "q0")
        x0[4:7] = vector(w0, "w0", 3)
        x0[7:11] = self.reference.q_d0
        return x0

    def choose_sign(self, q0, w0, noise_sample=None, t_final: float = 30.0,
                    max_steps: int = DEFAULT_MAX_STEPS) -> int:
        """Equilibrium sign from the (measured, if noisy) initial error state (``t_final`` and
        ``max_steps``: the horizon and step limit of a selector's rollouts, ``equilibrium = "rollout"``)."""
        q0 = np.asarray(q0, float)
        w0 = np.asarray(w0, float)
        if noise_sample is not None:
            q0 = q0 + noise_sample[0:4]
            q0 = q0 / np.linalg.norm(q0)
            w0 = w0 + noise_sample[4:7]
        q_err = _qmul(_qconj(self.reference.q_d0), q0)
        w_d, _ = self.reference.rate(0.0)
        e_w = w0 - _rotation_matrix(q_err).T @ w_d
        context = {"loop": self, "q0": q0, "w0": w0, "t_final": t_final, "max_steps": max_steps}
        return select_sign(self.controller.equilibrium, q_err, e_w, context)

    def lyapunov(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """The proof's V and its closed-loop dV/dt ((B.10)/(B.12) or (B.31)/(B.35)) along a trajectory."""
        law, p, c = self.controller.packed()
        ref = self.reference.packed()
        V = np.empty(len(traj.t))
        Vd = np.empty(len(traj.t))
        from ..core.laws import reference_rate as _reference_rate

        for i, (t, x) in enumerate(zip(traj.t, traj.x)):
            wd, wdd = _reference_rate(t, ref)
            V[i], Vd[i] = _lyapunov(law, p, c, float(traj.sign), self.body.J_B, x[0:4], x[4:7], x[7:11], wd, wdd)
        return V, Vd

    # -- python-control ------------------------------------------------------
    def to_nlsys(self, sign: Optional[int] = None, name: str = "attitude_loop", *, q0=None, w0=None):
        """This closed loop as a python-control ``NonlinearIOSystem``.

        States: q_IB (4), omega_IB_B (3), q_ID (4).  Input: an external
        disturbance torque (3), added to any configured one.  Outputs: q_IB,
        omega_IB_B and the applied torque tau (10).

        The sign s of e_q (3.5) is the controller's: ``equilibrium = "+"`` or ``"-"``
        fixes it (a contradicting ``sign`` is an error); a selector that chooses from the
        initial state (``"shortest"``, the Chapter 5 rules) needs ``sign`` or the initial
        state ``q0``, ``w0`` it chooses from (:meth:`choose_sign`).  The separate blocks
        (plant, law, reference) are in :mod:`toolbox.interop`.
        """
        import control

        if self.noise is not None:
            raise ToolboxInputError("noise", "a python-control export is deterministic; remove the noise")
        if sign is None and q0 is not None and fixed_sign(self.controller.equilibrium) is None:
            sign = self.choose_sign(q0, w0 if w0 is not None else np.zeros(3))
        args = self.kernel_args(_resolve_sign(self.controller.equilibrium, sign))
        z4, z3 = np.zeros(4), np.zeros(3)
        extra = self.disturbance.torque if self.disturbance is not None else None

        def _full(t, x, u):
            xf = np.zeros(NX)
            xf[:11] = x
            tau_ext = np.asarray(u, float).reshape(3)
            if extra is not None:
                tau_ext = tau_ext + np.asarray(extra(t, x[0:4], x[4:7]), dtype=float)
            return _rhs_tau(float(t), xf, *args[:8], tau_ext, args[8], z4, z3)

        def updfcn(t, x, u, params):
            return _full(t, x, u)[0][:11]

        def outfcn(t, x, u, params):
            dx, tau = _full(t, x, u)
            return np.concatenate((x[0:7], tau))

        states = [f"q{i}" for i in range(4)] + [f"w{i}" for i in range(3)] + [f"qd{i}" for i in range(4)]
        outputs = [f"q{i}" for i in range(4)] + [f"w{i}" for i in range(3)] + [f"tau{i}" for i in range(3)]
        return control.nlsys(
            updfcn, outfcn, states=states, inputs=["tau_d0", "tau_d1", "tau_d2"], outputs=outputs, name=name
        )


def _rk4_python(x0, dt, n, rec, args, noise, extra):
    """The shared RK4 loop (:func:`toolbox.sim.integrate.python_rk4_run`) for a callable disturbance,
    evaluated at every stage (so a state-dependent torque, e.g. gravity gradient, is exact); the
    same stages and records as the compiled ``_rk4_run``."""
    J, J_inv, law, p, c, sf, ref, dist, known = args
    z4, z3 = np.zeros(4), np.zeros(3)

    def flow(t, x, k, stage, P):
        n_q, n_w = z4, z3
        if len(noise):
            kk = min(k, len(noise) - 1)
            n_q, n_w = noise[kk, 0:4], noise[kk, 4:7]
        tau_ext = np.asarray(extra(t, x[0:4], x[4:7]), dtype=float)
        return _rhs_tau(t, x, J, J_inv, law, p, c, sf, ref, dist, tau_ext, known, n_q, n_w)

    return python_rk4_run(flow, x0, 0.0, dt, n, rec, None, 3)


def simulate(
    loop: ClosedLoop,
    q0,
    w0,
    t_final: float,
    *,
    solver="auto",
    rtol: float = 1e-9,
    atol: float = 1e-9,
    dt: float = 0.01,
    t_eval=None,
    record_every: int = 1,
    max_step: float = math.inf,
    sign: Optional[int] = None,
    max_steps: int = DEFAULT_MAX_STEPS,
) -> Trajectory:
    """Simulate ``loop`` from (q0, w0) over [0, t_final].

    Parameters
    ----------
    q0 : unit quaternion q_IB(0), scalar first (``|q0| = 1`` to 1e-6; never rescaled).
    w0 : omega_IB_B(0) [rad/s].
    solver : ``"auto"`` (DOP853 without noise, RK4 with), ``"DOP853"``, ``"RK45"``, ``"RK4"``.
    rtol, atol : adaptive tolerances (default 1e-9, as the thesis's ODE45).
    dt : fixed step of RK4 [s] (default 0.01, as the thesis's ODE4).
    t_eval : optional output times (adaptive solvers); default: the solver's own steps.
    record_every : RK4 records every n-th step (memory for long runs).
    sign : force the equilibrium sign, bypassing the controller's selector.
    max_steps : runs of more than ``t_final / dt`` steps are refused before anything is allocated
        (default 10 million, the ``[simulation] max_steps`` default); an adaptive run is estimated at
        ``dt`` too, as in a scenario file, and a run whose recorded samples would pass the memory cap
        is refused naming ``t_final`` (:func:`toolbox.budget.check_run`).
    """
    if not isinstance(loop, ClosedLoop):
        raise ToolboxInputError("loop", "must be a ClosedLoop")
    t_final = positive(t_final, "t_final")
    solver = Solver.parse(solver)
    if solver is Solver.AUTO:
        solver = Solver.RK4 if loop.noise is not None else Solver.DOP853
    if loop.noise is not None and solver is not Solver.RK4:
        raise ToolboxInputError("solver", f"measurement noise needs the fixed-step RK4 solver, got {solver.value}")
    x0 = loop.initial_state(q0, w0)
    if sign is not None and (isinstance(sign, bool) or sign not in (1, -1)):
        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    if record_every < 1 or int(record_every) != record_every:
        raise ToolboxInputError("record_every", f"must be a positive integer, got {record_every!r}")

    dt = positive(dt, "dt")
    row = 8.0 * (1 + NX + 3)  # a recorded sample: t, x, tau
    if solver is Solver.RK4:
        check_run(t_final, dt, max_steps, step_bytes=row / record_every + (56.0 if loop.noise is not None else 0.0),
                  memory_hint="reduce t_final, raise dt or raise record_every")
        n = int(round(t_final / dt))
        if abs(n * dt - t_final) > 1e-9 * max(1.0, t_final):
            raise ToolboxInputError("dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")
        noise = loop.noise.samples(n) if loop.noise is not None else np.zeros((0, 7))
        s = sign if sign is not None else loop.choose_sign(q0, w0, noise[0] if len(noise) else None, t_final,
                                                           max_steps)
        args = loop.kernel_args(s)
        extra = loop.disturbance.torque if loop.disturbance is not None else None
        if extra is None:
            T, X, TAU = _rk4_run(x0, 0.0, dt, n, int(record_every), *args, noise, np.zeros((0, 6)), 0.0, np.zeros(3))
        elif hasattr(extra, "tabulate") and np.array_equal(extra.J_B, loop.body.J_B):
            # orbital torques: attitude-independent part tabulated once, compiled loop (same equations)
            T, X, TAU = _rk4_run(x0, 0.0, dt, n, int(record_every), *args, noise, extra.tabulate(dt, n),
                                 extra.mu, np.asarray(extra.r_c_B, float))
        else:  # a Python callable cannot enter the compiled loop: same RK4 stages, driven from Python
            T, X, TAU = _rk4_python(x0, dt, n, int(record_every), args, noise, extra)
        if not np.all(np.isfinite(X[-1])):
            raise SimulationError("RK4 produced a non-finite state; reduce dt")
        info = {"solver": "RK4", "dt": dt, "steps": n, "noise_seed": None if loop.noise is None else loop.noise.seed}
        return Trajectory(t=T, x=X, tau=TAU, sign=s, solver=info, reference=loop.reference)


    check_run(t_final, dt, max_steps, adaptive=True, step_bytes=row if t_eval is None else 0.0,
              memory_hint="reduce t_final or pass t_eval (the output times)")
    rtol = positive(rtol, "rtol")
    atol = positive(atol, "atol")
    s = sign if sign is not None else loop.choose_sign(q0, w0, None, t_final, max_steps)
    args = loop.kernel_args(s)
    J, J_inv, law, p, c, sf, ref, dist, known = args
    z4, z3 = np.zeros(4), np.zeros(3)
    extra = loop.disturbance.torque if loop.disturbance is not None else None
    if extra is None:

        def fun(t, x):
            return _rhs(t, x, J, J_inv, law, p, c, sf, ref, dist, z3, known, z4, z3)

    else:

        def fun(t, x):
            tau_ext = np.asarray(extra(t, x[0:4], x[4:7]), dtype=float)
            return _rhs(t, x, J, J_inv, law, p, c, sf, ref, dist, tau_ext, known, z4, z3)

    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or np.any(np.diff(t_eval) <= 0) or t_eval[0] < 0 or t_eval[-1] > t_final:
            raise ToolboxInputError("t_eval", "must be increasing times inside [0, t_final]")
        if t_eval[-1] != t_final:  # the functionals are read at t_final, so it is always an output time
            t_eval = np.append(t_eval, t_final)
    sol = solve_finite(
        f"attitude run ({solver.value})", fun, (0.0, t_final), x0, method=solver.value, rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step
    )
    if not sol.success:
        raise SimulationError(f"the adaptive solver ({solver.value}) failed: {sol.message}")
    X = np.ascontiguousarray(sol.y.T)  # C rows, as the RK4 path's: one compiled signature of _rhs_tau
    TAU = np.empty((len(sol.t), 3))
    for i, (t, x) in enumerate(zip(sol.t, X)):
        tau_ext = np.asarray(extra(t, x[0:4], x[4:7]), float) if extra is not None else z3
        TAU[i] = _rhs_tau(t, x, J, J_inv, law, p, c, sf, ref, dist, tau_ext, known, z4, z3)[1]
    info = {"solver": solver.value, "rtol": rtol, "atol": atol, "nfev": int(sol.nfev)}
    return Trajectory(t=sol.t, x=X, tau=TAU, sign=s, solver=info, reference=loop.reference)
