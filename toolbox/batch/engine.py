r"""Batched fixed-step simulation of many closed loops that differ in their initial state.

:func:`simulate_batch` is the array-level entry point the campaign runner uses:
one :class:`~toolbox.sim.simulate.ClosedLoop` (plant, law, gains, reference,
parametric disturbance), N initial states, and a per-run equilibrium sign.
All runs share the law and gains; per-run gains are not supported (compare
gain sets as separate variants of a campaign instead).  It integrates with the
compiled kernels of :mod:`toolbox.batch._kernels` (classical RK4 at ``dt``, the
thesis's ODE4), which reproduce ``simulate(loop, q0, w0, t_final,
solver="RK4", dt=dt)`` run by run to rounding.

Not supported in batch (raises :class:`~toolbox.errors.ToolboxInputError`):
measurement noise (it would need an in-kernel random stream) and a Python
disturbance callable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numba
import numpy as np

from ..errors import SimulationError, ToolboxInputError
from ..sim.simulate import ClosedLoop
from ._kernels import BLOCK, IJP, IJQ, IJW, NREC, NS, get_kernels

__all__ = ["BatchRun", "simulate_batch", "equilibrium_signs", "kernels_for"]

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class BatchRun:
    """Result of :func:`simulate_batch`: per-run arrays (length N).

    ``trajectories`` maps a run index to a dict with ``t`` (nrec,), ``x``
    (nrec, 14, the single-run layout of :mod:`toolbox.sim._engine`) and ``tau``
    (nrec, 3), for the runs asked for in ``record``.
    """

    J_q: np.ndarray
    J_w: np.ndarray
    J_p: np.ndarray
    q_f: np.ndarray
    w_f: np.ndarray
    sign: np.ndarray
    trajectories: dict

    @property
    def eps_f(self) -> np.ndarray:
        """|eps(t_f)| of q_IB(t_f) (regulation to the identity); small when converged."""
        return np.linalg.norm(self.q_f[:, 1:4], axis=1)


def _steps(t_final: float, dt: float) -> int:
    if not (np.isfinite(dt) and dt > 0):
        raise ToolboxInputError("simulation.dt", f"must be > 0, got {dt}")
    if not (np.isfinite(t_final) and t_final > 0):
        raise ToolboxInputError("simulation.t_final", f"must be > 0, got {t_final}")
    n = int(round(t_final / dt))
    if abs(n * dt - t_final) > 1e-9 * max(1.0, t_final):
        raise ToolboxInputError("simulation.dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")
    return n


def _is_regulation(loop: ClosedLoop) -> bool:
    return not np.any(loop.reference.amplitude) and (loop.disturbance is None or not np.any(loop.disturbance.packed()))


def kernels_for(loop: ClosedLoop, record: bool = False):
    """The compiled (run_block, run_blocks) pair for this loop's law and options."""
    law, p, c = loop.controller.packed()
    J, Ji = loop.body.J_B, loop.body.J_inv
    diag = not (np.any(J - np.diag(np.diag(J))) or np.any(Ji - np.diag(np.diag(Ji))))
    track = not _is_regulation(loop)
    return get_kernels(law, tuple(c), track=track, diag=diag, record=record)


def equilibrium_signs(loop: ClosedLoop, q0: np.ndarray, w0: np.ndarray, equilibrium=None) -> np.ndarray:
    """Per-run equilibrium sign (+1 / -1) for the initial states.

    ``equilibrium``: ``"+"``, ``"-"``, ``"shortest"`` (sign of eta~(t0), +1 at 0;
    vectorised), an array of signs, or None for the controller's own selector
    (other registered selectors are evaluated run by run through
    :meth:`ClosedLoop.choose_sign`).
    """
    n = len(q0)
    spec = loop.controller.equilibrium if equilibrium is None else equilibrium
    if isinstance(spec, np.ndarray) or isinstance(spec, (list, tuple)):
        s = np.asarray(spec, dtype=float)
        if s.shape != (n,) or not np.all(np.abs(s) == 1.0):
            raise ToolboxInputError("sign", "must be an array of +1 / -1, one per run")
        return s
    if spec in ("+", 1):
        return np.ones(n)
    if spec in ("-", -1):
        return -np.ones(n)
    if spec == "shortest":
        eta = q0 @ loop.reference.q_d0  # eta~ of conj(q_d) (x) q
        return np.where(eta >= 0.0, 1.0, -1.0)
    return np.array([float(loop.choose_sign(q0[i], w0[i])) for i in range(n)]) if n else np.ones(0)


def _pack(q0, w0, sign, nb):
    n = len(q0)
    X = np.zeros((nb * BLOCK, NS))
    X[:, 0] = 1.0  # padding runs sit at the equilibrium
    X[:n, 0:4] = q0
    X[:n, 4:7] = w0
    S = np.ones(nb * BLOCK)
    S[:n] = sign
    return np.ascontiguousarray(X.reshape(nb, BLOCK, NS).transpose(0, 2, 1)), S.reshape(nb, BLOCK)


def simulate_batch(
    loop: ClosedLoop,
    q0,
    w0,
    t_final: float,
    *,
    dt: float = 0.01,
    sign=None,
    threads: Optional[int] = None,
    record: Sequence[int] = (),
    record_every: int = 1,
) -> BatchRun:
    """Integrate N closed loops from q0 (N, 4), w0 (N, 3) over [0, t_final] with RK4 at dt.

    ``sign``: see :func:`equilibrium_signs`.  ``threads``: Numba threads (default:
    all).  ``record``: run indices whose trajectories are kept (every
    ``record_every`` steps); the others keep only their final state, so memory
    is O(N) for the results and O(block) for the integration.
    """
    if not isinstance(loop, ClosedLoop):
        raise ToolboxInputError("loop", "must be a ClosedLoop")
    if loop.noise is not None:
        raise ToolboxInputError("noise", "the batched kernels are noise-free; use toolbox.sim.simulate for noisy runs")
    if loop.disturbance is not None and loop.disturbance.torque is not None:
        raise ToolboxInputError("disturbance.torque", "a Python disturbance callable cannot run in the batched kernels")
    q0 = np.asarray(q0, dtype=float).reshape(-1, 4)
    w0 = np.asarray(w0, dtype=float).reshape(-1, 3)
    if len(q0) != len(w0):
        raise ToolboxInputError("w0", f"needs one row per run: {len(q0)} attitudes, {len(w0)} rates")
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(w0))):
        raise ToolboxInputError("q0", "initial states must be finite")
    if len(q0) and np.max(np.abs(np.linalg.norm(q0, axis=1) - 1.0)) > 1e-6:
        raise ToolboxInputError("q0", "must be unit quaternions (|q| = 1 to 1e-6)")
    n_steps = _steps(float(t_final), float(dt))
    s = equilibrium_signs(loop, q0, w0, sign)
    n = len(q0)
    law, p, c = loop.controller.packed()
    J, Ji = np.ascontiguousarray(loop.body.J_B), np.ascontiguousarray(loop.body.J_inv)
    ref = loop.reference.packed()
    dist = loop.disturbance.packed() if loop.disturbance is not None else np.zeros(12)
    known = 1.0 if loop.controller.disturbance_known else 0.0
    qd0 = np.ascontiguousarray(loop.reference.q_d0, dtype=float)
    out_X = np.empty((n, NS))
    if n:
        nb = -(-n // BLOCK)
        X, S = _pack(q0, w0, s, nb)
        _, run_blocks = kernels_for(loop)
        old = numba.get_num_threads()
        try:
            if threads is not None:
                numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
            run_blocks(X, S, n_steps, float(dt), p, J, Ji, ref, dist, known, qd0)
        finally:
            numba.set_num_threads(old)
        out_X = X.transpose(0, 2, 1).reshape(nb * BLOCK, NS)[:n]
        if not np.all(np.isfinite(out_X)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(out_X), axis=1))[0])
            raise SimulationError(f"RK4 produced a non-finite state (run {bad}); reduce dt")
    trajectories = {}
    record = sorted(set(int(r) for r in record))
    if record:
        if record[0] < 0 or record[-1] >= n:
            raise ToolboxInputError("record", f"run indices must lie in [0, {n})")
        if int(record_every) != record_every or record_every < 1:
            raise ToolboxInputError("record_every", "must be a positive integer")
        run_block, _ = kernels_for(loop, record=True)
        idx = np.array(record)
        for k0 in range(0, len(idx), BLOCK):
            sel = idx[k0:k0 + BLOCK]
            X, S = _pack(q0[sel], w0[sel], s[sel], 1)
            nrec = (n_steps + record_every - 1) // record_every + 1
            REC = np.empty((nrec, NREC, BLOCK))
            QD = np.empty((nrec, 4))
            m = run_block(X[0], S[0], n_steps, float(dt), p, J, Ji, ref, dist, known, qd0, int(record_every), REC, QD)
            t = np.array([k * dt for k in range(0, n_steps, record_every)] + [n_steps * dt])[:m]
            for j, r in enumerate(sel):
                x = np.empty((m, 14))
                x[:, 0:7] = REC[:m, 0:7, j]
                x[:, 7:11] = QD[:m]
                x[:, 11:14] = REC[:m, 7:10, j]
                trajectories[int(r)] = {"t": t, "x": x, "tau": REC[:m, NS:NS + 3, j].copy(), "sign": int(s[r])}
    return BatchRun(
        J_q=out_X[:, IJQ].copy(), J_w=out_X[:, IJW].copy(), J_p=out_X[:, IJP].copy(),
        q_f=out_X[:, 0:4].copy(), w_f=out_X[:, 4:7].copy(), sign=s, trajectories=trajectories,
    )
