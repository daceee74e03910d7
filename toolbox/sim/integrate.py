r"""Fixed-step classical RK4 and the hybrid (t, j) loop shared by every compiled model.

This is the bottom layer of the simulators: it imports NumPy and Numba only.  A model
plugs in as a handful of ``@njit`` functions and a parameter tuple ``P``; the loops here
are compiled with ``inline="always"``, so each model's one-line entry point (itself
``@njit(cache=True)``) gets its own specialised copy with the model functions called
directly.  No function object crosses a compiled call boundary, which keeps Numba's
disk cache valid: a fresh process loads the entry point instead of recompiling it.
A model's thin adapters (the ``flow``, ``jump_distance`` and ``jump`` wrappers that unpack
``P``) are ``inline="always"`` too: Numba optimises each compiled function together with
everything linked into it, so every wrapper compiled as a function of its own optimised the
model's whole right-hand side once more (for the pointing model, 83 s of compilation on a
fresh clone became 57-64 s).

Model interface
---------------
``flow(t, x, k, stage, P) -> (dx, aux)``
    The flow map at (t, x) and an output row ``aux`` (for instance the applied torque;
    an empty array when there is none).  ``k`` is the step whose held inputs apply
    (sample-and-hold noise, tabulated data) and ``stage`` the RK4 stage: 0 at t_k,
    1 and 2 at t_k + dt/2, 3 at t_k + dt.  The loops also call it with ``k = n`` at
    the final time for the last output row.  ``stage`` is passed as a run-time int64, not
    a literal: Numba would compile the flow once per literal stage (four times; 4-5 s each
    for the pointing model on a fresh clone).
``jump_distance(t, x, k, P) -> d``
    Signed distances to the jump set: x is in D iff ``min(d) <= tol``.
``flow_distance(t, x, k, P) -> c``
    Signed distances to the flow set: x is in C iff ``min(c) >= -tol``.
``jump(t, x, k, P, tol) -> (x_plus, code)``
    The jump map G and a model-defined jump code (recorded with the post-jump sample).
``project(x, P) -> x``
    Applied after every step (for instance to keep a controller quaternion on S^3);
    :func:`no_projection` leaves x alone.

RK4 step
--------
With ``h = dt / 2``:

.. math:: k_1 = f(t, x),\ k_2 = f(t + h, x + h k_1),\ k_3 = f(t + h, x + h k_2),
          k_4 = f(t + dt, x + dt\,k_3),\quad
          x^+ = x + \tfrac{dt}{6}(k_1 + 2 k_2 + 2 k_3 + k_4)

(the thesis's ODE4), always evaluated in this order and grouping, so that every model
gives bit-identical results through :func:`rk4_run`, :func:`hybrid_rk4_run` or
:func:`rk4_combine` inside a specialised kernel.

Hybrid semantics (:func:`hybrid_rk4_run`)
-----------------------------------------
At each step start t_k = t0 + k dt: a non-finite state stops the run (``NONFINITE``);
the sample is recorded when ``k % rec == 0`` or ``k == n``; while x is in D it jumps
(jump priority), the pre-jump sample (if not yet recorded) and the post-jump sample
both recorded at t_k; ``zeno_n`` jumps at one t_k stop the run (``ZENO``); reaching
``jmax`` jumps or the record capacity ``jcap`` stops it before the jump (``JSPAN``);
a state in neither D nor C stops it (``OUTSIDE``); otherwise one RK4 step flows with
the inputs of step k held.  No jump is taken at the final time t_n.  The result is a
hybrid time domain in which t and j never advance together, which
:func:`toolbox.sim.hybrid.check_solution` verifies.

The loops also run as plain Python (:func:`python_rk4_run`, :func:`python_hybrid_rk4_run`),
with the same source, for a model whose functions are Python callables (for instance a
user-supplied torque, or a :class:`toolbox.sim.hybrid.HybridSystem` subclass).
"""

from __future__ import annotations

import math
import types
from enum import IntEnum

import numpy as np
from numba import int64 as _int64, njit

__all__ = [
    "Cause",
    "TSPAN",
    "JSPAN",
    "OUTSIDE",
    "NONFINITE",
    "ZENO",
    "rk4_combine",
    "rk4_step",
    "rk4_run",
    "hybrid_rk4_run",
    "no_projection",
    "python_rk4_run",
    "python_hybrid_rk4_run",
]


class Cause(IntEnum):
    """Why a fixed-step run ended; the codes every compiled loop returns.

    Mirrored by :class:`toolbox.sim.hybrid.Termination` (``Termination.from_cause``).
    """

    TSPAN = 0  # reached t_final
    JSPAN = 1  # reached jmax (or the jump record capacity)
    OUTSIDE = 2  # the state left C u D
    NONFINITE = 3  # integrator failure: a non-finite state
    ZENO = 4  # Zeno guard: too many jumps at one time


# plain integers for the compiled code
TSPAN = int(Cause.TSPAN)
JSPAN = int(Cause.JSPAN)
OUTSIDE = int(Cause.OUTSIDE)
NONFINITE = int(Cause.NONFINITE)
ZENO = int(Cause.ZENO)


@njit(cache=True, inline="always")
def rk4_combine(x, k1, k2, k3, k4, dt):
    """RK4 update from the four stage derivatives.

    Parameters
    ----------
    x, k1, k2, k3, k4 : ndarray or float
        State at the step start and the stage derivatives (same shape).
    dt : float
        Step.

    Returns
    -------
    ndarray or float
        ``x + dt/6 (k1 + 2 k2 + 2 k3 + k4)``, in that grouping.
    """
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@njit(cache=True, inline="always")
def rk4_step(flow, t, x, k, dt, P, k1):
    """One RK4 step of ``dt`` from (t, x) with the inputs of step k held.

    Parameters
    ----------
    flow : njit function
        Model flow ``flow(t, x, k, stage, P) -> (dx, aux)`` (module docstring).
    t, x : float, ndarray
        Step start.
    k : int
        Step index passed to ``flow`` (held inputs).
    dt : float
        Step.
    P : tuple
        Model parameters.
    k1 : ndarray
        ``flow(t, x, k, 0, P)[0]``, already evaluated by the caller.

    Returns
    -------
    ndarray
        The state at t + dt.
    """
    h = 0.5 * dt
    k2 = flow(t + h, x + h * k1, k, _int64(1), P)[0]
    k3 = flow(t + h, x + h * k2, k, _int64(2), P)[0]
    k4 = flow(t + dt, x + dt * k3, k, _int64(3), P)[0]
    return rk4_combine(x, k1, k2, k3, k4, dt)


@njit(cache=True, inline="always")
def no_projection(x, P):
    """The identity ``project`` hook."""
    return x


@njit(cache=True, inline="always")
def rk4_run(flow, x0, t0, dt, n, rec, P, naux):
    """n RK4 steps of dt from (t0, x0), recording step k when ``k % rec == 0`` and the final step n.

    Parameters
    ----------
    flow : njit function
        Model flow ``flow(t, x, k, stage, P) -> (dx, aux)``.
    x0 : ndarray
        Initial state.
    t0, dt : float
        Initial time and step; t_k = t0 + k dt.
    n, rec : int
        Number of steps and record interval.
    P : tuple
        Model parameters.
    naux : int
        Length of ``aux``.

    Returns
    -------
    T, X, A : ndarray
        Recorded times, states and ``aux`` rows (``aux`` at the recorded time, with that
        step's held inputs).
    """
    nrec = (n + rec - 1) // rec + 1
    T = np.empty(nrec)
    X = np.empty((nrec, x0.shape[0]))
    A = np.empty((nrec, naux))
    x = x0.copy()
    i = 0
    for k in range(n + 1):
        t = t0 + k * dt
        k1, aux = flow(t, x, k, _int64(0), P)
        if k % rec == 0 or k == n:
            T[i] = t
            X[i] = x
            A[i] = aux
            i += 1
        if k == n:
            break
        x = rk4_step(flow, t, x, k, dt, P, k1)
    return T[:i], X[:i], A[:i]


@njit(cache=True, inline="always")
def _finite(x):
    for m in range(x.shape[0]):
        if not math.isfinite(x[m]):
            return False
    return True


@njit(cache=True, inline="always")
def hybrid_rk4_run(flow, jump_distance, flow_distance, jump, project, x0, t0, dt, n, rec, P, naux, tol, jmax, zeno_n,
                   jcap):
    """Fixed-step RK4 with hybrid (t, j) semantics (module docstring), jump priority.

    Parameters
    ----------
    flow, jump_distance, flow_distance, jump, project : njit functions
        The model (module docstring); ``project`` may be :func:`no_projection`.
    x0 : ndarray
        Initial state (j = 0).
    t0, dt : float
        Initial time and step; t_k = t0 + k dt.
    n, rec : int
        Number of steps and record interval (jumps are always recorded).
    P : tuple
        Model parameters.
    naux : int
        Length of ``aux``.
    tol : float
        Membership tolerance of D and C on the distances.
    jmax : int
        jspan limit: a jump that would make j exceed jmax ends the run (``JSPAN``).
    zeno_n : int
        Jumps at one t_k that end the run (``ZENO``).
    jcap : int
        Jumps the record has room for (beyond them the run ends with ``JSPAN``).

    Returns
    -------
    T, Jc, X, A : ndarray
        Times, jump counters, states and ``aux`` rows of the samples.
    C : ndarray
        Jump code of each post-jump sample (0 elsewhere).
    cause : int
        A :class:`Cause` code.
    k_end : int
        The step at which the run ended.
    """
    cap = (n + rec - 1) // rec + 2 + 2 * jcap
    T = np.empty(cap)
    JJ = np.empty(cap, dtype=np.int64)
    X = np.empty((cap, x0.shape[0]))
    A = np.empty((cap, naux))
    C = np.zeros(cap, dtype=np.int64)
    x = x0.copy()
    i = 0
    j = 0
    cause = TSPAN
    k = 0
    for k in range(n + 1):
        t = t0 + k * dt
        if not _finite(x):
            cause = NONFINITE
            break
        k1, aux = flow(t, x, k, _int64(0), P)
        recorded = False
        if k % rec == 0 or k == n:
            T[i] = t
            JJ[i] = j
            X[i] = x
            A[i] = aux
            i += 1
            recorded = True
        if k == n:
            break
        njump = 0
        stop = False
        while True:
            d = jump_distance(t, x, k, P)
            if np.min(d) > tol:
                break
            if j >= jmax or i + 2 > cap:
                cause = JSPAN
                stop = True
                break
            if not recorded:
                T[i] = t
                JJ[i] = j
                X[i] = x
                A[i] = aux
                i += 1
            x, code = jump(t, x, k, P, tol)
            j += 1
            k1, aux = flow(t, x, k, _int64(0), P)
            T[i] = t
            JJ[i] = j
            X[i] = x
            A[i] = aux
            C[i] = code
            i += 1
            recorded = True
            njump += 1
            if njump >= zeno_n:
                cause = ZENO
                stop = True
                break
        if stop:
            break
        c = flow_distance(t, x, k, P)
        if np.min(c) < -tol:  # in neither D (it would have jumped) nor C
            cause = OUTSIDE
            if not recorded:
                T[i] = t
                JJ[i] = j
                X[i] = x
                A[i] = aux
                i += 1
            break
        x = project(rk4_step(flow, t, x, k, dt, P, k1), P)
    return T[:i], JJ[:i], X[:i], A[:i], C[:i], cause, k


_TWINS = None


def _python_twins() -> dict:
    """The loops' sources run by the interpreter: Python functions calling each other."""
    global _TWINS
    if _TWINS is None:
        g = dict(globals())
        for name in ("rk4_combine", "rk4_step", "no_projection", "_finite", "rk4_run", "hybrid_rk4_run"):
            fn = globals()[name].py_func
            g[name] = types.FunctionType(fn.__code__, g, name)
        _TWINS = g
    return _TWINS


def python_rk4_run(flow, x0, t0, dt, n, rec, P, naux):
    """:func:`rk4_run` executed by the interpreter, for a ``flow`` that is a Python callable.

    Parameters
    ----------
    flow : callable
        ``flow(t, x, k, stage, P) -> (dx, aux)`` returning NumPy arrays.
    x0, t0, dt, n, rec, P, naux
        As :func:`rk4_run`.

    Returns
    -------
    T, X, A : ndarray
        As :func:`rk4_run`: the same stages and arithmetic, so the same numbers for the
        same model.
    """
    run = _python_twins()["rk4_run"]
    return run(flow, np.asarray(x0, dtype=float), float(t0), float(dt), int(n), int(rec), P, int(naux))


def python_hybrid_rk4_run(flow, jump_distance, flow_distance, jump, project, x0, t0, dt, n, rec, P, naux, tol, jmax,
                          zeno_n, jcap):
    """:func:`hybrid_rk4_run` executed by the interpreter, for model functions that are Python callables.

    Parameters and returns as :func:`hybrid_rk4_run` (``project`` may be :func:`no_projection`):
    the same loop source, so the same samples, jumps and :class:`Cause` for the same model.
    """
    run = _python_twins()["hybrid_rk4_run"]
    return run(flow, jump_distance, flow_distance, jump, project, np.asarray(x0, dtype=float), float(t0), float(dt),
               int(n), int(rec), P, int(naux), float(tol), int(jmax), int(zeno_n), int(jcap))
