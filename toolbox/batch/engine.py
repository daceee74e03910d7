r"""Batched fixed-step simulation of many closed loops that differ in their initial state.

:func:`simulate_batch` is the array-level entry point the campaign runner uses:
one :class:`~toolbox.sim.simulate.ClosedLoop` (plant, law, gains, reference,
parametric disturbance), N initial states, and a per-run equilibrium sign.
All runs share the law (its family and Table 3.1 function codes); the packed
law parameters are shared, or one row per run (``gains``, for gain studies).
It integrates with the
compiled kernels of :mod:`toolbox.batch._kernels` (classical RK4 at ``dt``, the
thesis's ODE4), which reproduce ``simulate(loop, q0, w0, t_final,
solver="RK4", dt=dt)`` run by run to rounding.

Hybrid laws (Chapter 4): pass a :class:`HybridLoop` (``hybrid-pd+`` (4.9)-(4.11) or
``hybrid-sliding`` (4.15)-(4.17)); every run carries its own h, the jump set is
evaluated at every step start on the measured state and h -> -h applied there,
exactly as the fixed-step path of :func:`toolbox.sim.hybrid_attitude.simulate_hybrid_attitude`
(``solver="RK4"``), which the batched runs reproduce to rounding, jump counts included.

Measurement noise (Section 2.8.1, uniform in the balls sigma_q B^4, sigma_w B^3, or with
``distribution = "box"`` per component in [-sigma/2, sigma/2], held over each step): with
``loop.noise`` the kernels draw it from a counter-based stream keyed by (noise seed, global
run index) (:mod:`toolbox.batch.noise_stream`),
so a run's noise does not depend on chunking, workers or block placement;
``noise_samples`` (N, n_samples, 7) feeds given samples instead (e.g.
``MeasurementNoise.samples``, to reproduce the single-run simulator).

Design metrics over the RK4 grid t_k = k dt (k = 0..n), per run: ``peak_torque``
max_k |tau(t_k)|_2 and ``peak_torque_axis`` max_k max_i |tau_i(t_k)| of the applied
torque (the law's torque at each step start, after a jump for a hybrid law, and at
t_n), and ``settling_time``: t_{k*+1} with k* the last grid index at which the
principal angle 2 acos|eta~| of the true error quaternion exceeds ``settle_deg``
(0 if it never does, +inf if it does at t_n).

Not supported in batch (raises :class:`~toolbox.errors.ToolboxInputError`): a
Python disturbance callable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numba
import numpy as np

from ..attitude.dynamics import RigidBody
from ..budget import DEFAULT_MAX_STEPS, check_run
from ..control.hybrid import HybridLaw, HybridLawSpec
from ..errors import SimulationError, ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference
from ..sim.simulate import ClosedLoop
from ._kernels import (
    BLOCK, HYB_NONE, HYB_PD, HYB_SLIDING, IJP, IJQ, IJUMPS, IJW, IPK2, IPKAX, ISETTLE, NOISE_ARRAY, NOISE_NONE,
    GAINS_ALL, GAINS_LAW, GAINS_NONE, NOISE_BOX, NOISE_STREAM, NP, NREC, NS, get_kernels,
)
from .noise_stream import run_keys

__all__ = ["BatchRun", "HybridLoop", "simulate_batch", "equilibrium_signs", "kernels_for"]

#: jump-set tolerance of the hybrid kernels (AttitudeHybridSystem.event_tol)
EVENT_TOL = 1e-10


@dataclass(frozen=True)
class HybridLoop:
    """A closed loop with a Chapter 4 hybrid law for :func:`simulate_batch`.

    ``law``: a :class:`~toolbox.control.hybrid.HybridLawSpec` of ``hybrid-pd+`` or
    ``hybrid-sliding`` (the other hybrid laws have observers or supervisors and run
    through :func:`toolbox.sim.hybrid_attitude.simulate_hybrid_attitude`).
    """

    body: RigidBody = field(default_factory=RigidBody)
    law: HybridLawSpec = field(default_factory=HybridLawSpec)
    reference: Reference = field(default_factory=Reference)
    disturbance: Optional[Disturbance] = None
    noise: Optional[MeasurementNoise] = None

    def __post_init__(self):
        if not isinstance(self.body, RigidBody):
            raise ToolboxInputError("body", "must be a RigidBody")
        if not isinstance(self.law, HybridLawSpec):
            raise ToolboxInputError("law", "must be a HybridLawSpec (toolbox.control.hybrid.law_spec)")
        if self.law.law not in (HybridLaw.HYBRID_PD, HybridLaw.HYBRID_SLIDING):
            raise ToolboxInputError("law", f"the batched kernels run 'hybrid-pd+' and 'hybrid-sliding', not {self.law.law.value!r}")
        if not isinstance(self.reference, Reference):
            raise ToolboxInputError("reference", "must be a Reference")
        if self.disturbance is not None and not isinstance(self.disturbance, Disturbance):
            raise ToolboxInputError("disturbance", "must be a Disturbance or None")
        if self.noise is not None and not isinstance(self.noise, MeasurementNoise):
            raise ToolboxInputError("noise", "must be a MeasurementNoise or None")

    def packed(self):
        """(law family, p, c, hyb kind, H = [sigma, tol], known)."""
        kind, pA, _, c, H = self.law.packed()
        from ..core.laws import LAW_PD, LAW_SLIDING

        fam, hyb = (LAW_PD, HYB_PD) if self.law.law is HybridLaw.HYBRID_PD else (LAW_SLIDING, HYB_SLIDING)
        return fam, pA, c, hyb, np.array([H[0], EVENT_TOL]), 1.0 if self.law.disturbance_known else 0.0

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class BatchRun:
    """Result of :func:`simulate_batch`: per-run arrays (length N).

    ``trajectories`` maps a run index to a dict with ``t`` (nrec,), ``x``
    (nrec, 14, the single-run layout of :mod:`toolbox.sim.engine`) and ``tau``
    (nrec, 3), for the runs asked for in ``record`` (samples at the step grid; for a
    hybrid loop the pre-jump state at each sample).  Hybrid loops: ``sign`` is h(0),
    ``h_f`` h(t_f) and ``jumps`` the number of jumps per run.  ``peak_torque``,
    ``peak_torque_axis`` and ``settling_time``: the design metrics of the module
    docstring.
    """

    J_q: np.ndarray
    J_w: np.ndarray
    J_p: np.ndarray
    q_f: np.ndarray
    w_f: np.ndarray
    sign: np.ndarray
    trajectories: dict
    jumps: Optional[np.ndarray] = None
    h_f: Optional[np.ndarray] = None
    peak_torque: Optional[np.ndarray] = None
    peak_torque_axis: Optional[np.ndarray] = None
    settling_time: Optional[np.ndarray] = None

    @property
    def eps_f(self) -> np.ndarray:
        """|eps(t_f)| of q_IB(t_f) (regulation to the identity); small when converged."""
        return np.linalg.norm(self.q_f[:, 1:4], axis=1)


def _steps(t_final: float, dt: float, max_steps, n_runs: int, n_record: int, record_every: int,
           n_samples: int) -> int:
    """Steps of each run, after the budget (:func:`toolbox.budget.check_run`): t_final / dt within
    ``max_steps`` per run and the batch's memory (work arrays, given noise, recorded runs) within the cap."""
    if not (np.isfinite(dt) and dt > 0):
        raise ToolboxInputError("simulation.dt", f"must be > 0, got {dt}")
    if not (np.isfinite(t_final) and t_final > 0):
        raise ToolboxInputError("simulation.t_final", f"must be > 0, got {t_final}")
    # per run: the state blocks (packed, out, copies), gains, keys and given noise; per recorded step:
    # the block of records, q_d, and each recorded run's x and tau
    fixed = 8.0 * n_runs * (3 * NS + 2 * NP + 4 + 7 * n_samples)
    step = 8.0 * (NREC * BLOCK + 5 + 17 * n_record) / record_every if n_record else 0.0
    check_run(t_final, dt, max_steps, what="each run", step_bytes=step, fixed_bytes=fixed,
              memory_hint=f"{n_runs} runs, {n_record} recorded; reduce t_final, record fewer runs or raise record_every")
    n = int(round(t_final / dt))
    if abs(n * dt - t_final) > 1e-9 * max(1.0, t_final):
        raise ToolboxInputError("simulation.dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")
    return n


def _is_regulation(loop) -> bool:
    """Regulation to the identity with no disturbance: the kernels fold the zero reference away."""
    return (not np.any(loop.reference.amplitude) and np.array_equal(loop.reference.q_d0, _IDENTITY)
            and (loop.disturbance is None or not np.any(loop.disturbance.packed())))


def _packed(loop):
    """(law family, p, c, hyb kind, H, known) of a ClosedLoop or HybridLoop."""
    if isinstance(loop, HybridLoop):
        return loop.packed()
    law, p, c = loop.controller.packed()
    return law, p, c, HYB_NONE, np.array([0.0, EVENT_TOL]), 1.0 if loop.controller.disturbance_known else 0.0


def kernels_for(loop, record: bool = False, noise: int = NOISE_NONE, gains=None):
    """The compiled (run_block, run_blocks) pair for this loop's law and options
    (``gains``: the per-run parameter rows (N, 10), or None for the shared ones)."""
    law, p, c, hyb, _, _ = _packed(loop)
    J, Ji = loop.body.J_B, loop.body.J_inv
    diag = not (np.any(J - np.diag(np.diag(J))) or np.any(Ji - np.diag(np.diag(Ji))))
    track = not _is_regulation(loop)
    # the saturation is compiled in if any run has a finite per-axis limit p[9]
    sat = bool(np.isfinite(p[9])) if gains is None else bool(np.any(np.isfinite(gains[:, 9])))
    return get_kernels(law, tuple(c), track=track, diag=diag, record=record, sat=sat, hyb=hyb, noise=noise,
                       J=J, J_inv=Ji, gains=_gains_mode(gains))


def _gains_mode(gains) -> int:
    """How the kernel takes per-run rows: GAINS_LAW when every run has the same torque limit
    (column 9 shared, the loop stays vectorised), GAINS_ALL when the limits differ."""
    if gains is None:
        return GAINS_NONE
    lim = gains[:, 9]
    return GAINS_LAW if len(lim) == 0 or np.all(lim == lim[0]) else GAINS_ALL


def _check_gains(gains, n):
    """Per-run packed law parameters (n, 10): finite, the per-axis limit (column 9) > 0 or +inf."""
    g = np.asarray(gains, dtype=float)
    if g.shape != (n, NP):
        raise ToolboxInputError("gains", f"must have shape ({n}, {NP}) (one packed parameter row per run), "
                                f"got {g.shape}")
    if not np.all(np.isfinite(g[:, :9])):
        raise ToolboxInputError("gains", "law parameters (columns 0-8) must be finite")
    if not np.all(g[:, 9] > 0):
        raise ToolboxInputError("gains", "the torque limit (column 9) must be > 0 (+inf: no limit)")
    return np.ascontiguousarray(g)


def equilibrium_signs(loop, q0: np.ndarray, w0: np.ndarray, equilibrium=None) -> np.ndarray:
    """Per-run equilibrium sign (+1 / -1) for the initial states (h(0) for a :class:`HybridLoop`).

    ``equilibrium``: ``"+"``, ``"-"``, ``"shortest"`` (sign of eta~(t0), +1 at 0;
    vectorised), an array of signs, or None for the controller's own selector
    (other registered selectors are evaluated run by run through
    :meth:`ClosedLoop.choose_sign`; a hybrid loop's default is ``"shortest"``, as
    ``simulate_hybrid_attitude``'s h0).
    """
    n = len(q0)
    if isinstance(loop, HybridLoop):
        spec = "shortest" if equilibrium is None else equilibrium
    else:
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


def _blocked(A, nb, fill):
    """(N, k) per-run rows -> (nb, k, BLOCK) blocks, padded with ``fill`` rows."""
    n, k = A.shape
    P = np.empty((nb * BLOCK, k), dtype=A.dtype)
    P[:] = fill
    P[:n] = A
    return np.ascontiguousarray(P.reshape(nb, BLOCK, k).transpose(0, 2, 1))


def _pack(q0, w0, sign, nb):
    n = len(q0)
    X = np.zeros((nb * BLOCK, NS))
    X[:, 0] = 1.0  # padding runs sit at the equilibrium
    X[:, ISETTLE] = -1.0  # no grid point outside the settling cone yet
    X[:n, 0:4] = q0
    X[:n, 4:7] = w0
    S = np.ones(nb * BLOCK)
    S[:n] = sign
    return np.ascontiguousarray(X.reshape(nb, BLOCK, NS).transpose(0, 2, 1)), S.reshape(nb, BLOCK)


def _noise_blocks(noise_samples, n, nb):
    """Given samples (N, ns, 7) -> (nb, ns, 7, BLOCK), zero-padded."""
    ns = noise_samples.shape[1]
    Z = np.zeros((nb * BLOCK, ns, 7))
    Z[:n] = noise_samples
    return np.ascontiguousarray(Z.reshape(nb, BLOCK, ns, 7).transpose(0, 2, 3, 1))


def simulate_batch(
    loop,
    q0,
    w0,
    t_final: float,
    *,
    dt: float = 0.01,
    sign=None,
    threads: Optional[int] = None,
    record: Sequence[int] = (),
    record_every: int = 1,
    noise_samples=None,
    run_index=None,
    gains=None,
    settle_deg: float = 1.0,
    max_steps: int = DEFAULT_MAX_STEPS,
) -> BatchRun:
    """Integrate N closed loops from q0 (N, 4), w0 (N, 3) over [0, t_final] with RK4 at dt.

    ``loop``: a :class:`~toolbox.sim.simulate.ClosedLoop` (Chapter 3 laws) or a
    :class:`HybridLoop` (hybrid PD+ / hybrid sliding).  ``sign``: see
    :func:`equilibrium_signs` (h(0) for a hybrid loop; with noise the default uses the
    true attitude).  ``threads``: Numba threads (default: all).  ``record``: run indices
    whose trajectories are kept (every ``record_every`` steps); the others keep only
    their final state, so memory is O(N) for the results and O(block) for the integration.
    ``noise_samples``: (N, n_samples, 7) measurement noise held over each step (sample
    min(k, n_samples - 1) at step k), instead of the stream of ``loop.noise``.
    ``run_index``: global run indices (N,) that key the noise stream (default 0..N-1;
    the campaign passes its run numbers, so chunking never changes a run's noise).
    ``gains``: (N, 10) per-run packed law parameters in the layout of
    ``loop.controller.packed()[1]`` (of ``loop.packed()[1]`` for a HybridLoop; column 9
    is the per-axis torque limit), or None for the loop's shared ones.
    ``settle_deg``: the principal-angle threshold of ``settling_time`` (degrees).
    ``max_steps``: each run's t_final / dt past it, or the batch's memory (initial states, given noise,
    recorded trajectories) past :data:`toolbox.budget.MEMORY_CAP_BYTES`, is refused before anything is
    allocated (:func:`toolbox.budget.check_run`; the limit is per run, as a campaign's
    ``[simulation] max_steps``).
    """
    if not isinstance(loop, (ClosedLoop, HybridLoop)):
        raise ToolboxInputError("loop", "must be a ClosedLoop or a HybridLoop")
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
    n = len(q0)
    try:
        record = sorted(set(int(r) for r in record))
    except (TypeError, ValueError):
        raise ToolboxInputError("record", "must be run indices (integers)") from None
    if record:
        if record[0] < 0 or record[-1] >= n:
            raise ToolboxInputError("record", f"run indices must lie in [0, {n})")
        if int(record_every) != record_every or record_every < 1:
            raise ToolboxInputError("record_every", "must be a positive integer")
    n_samples = np.shape(noise_samples)[1] if noise_samples is not None and np.ndim(noise_samples) == 3 else 0
    n_steps = _steps(float(t_final), float(dt), max_steps, n, len(record), int(record_every) if record else 1,
                     n_samples)
    if gains is not None:
        gains = _check_gains(gains, n)
    try:
        settle = float(settle_deg)
    except (TypeError, ValueError):
        raise ToolboxInputError("settle_deg", f"must be a number, got {settle_deg!r}") from None
    if not (np.isfinite(settle) and 0.0 < settle < 180.0):
        raise ToolboxInputError("settle_deg", f"must be finite, in (0, 180) degrees, got {settle_deg!r}")
    cset = float(np.cos(np.radians(settle) / 2.0))
    s = equilibrium_signs(loop, q0, w0, sign)
    law, p, c, hyb, H, known = _packed(loop)
    if _gains_mode(gains) == GAINS_LAW and n:
        p = np.array(p, dtype=float)
        p[9] = gains[0, 9]  # the runs' common torque limit, shared (rows 0-8 per run)
    # noise: given samples, the loop's stream, or none
    sq = sw = 0.0
    mode = NOISE_NONE
    if noise_samples is not None:
        noise_samples = np.asarray(noise_samples, dtype=float)
        if noise_samples.ndim != 3 or noise_samples.shape[0] != n or noise_samples.shape[2] != 7 \
                or noise_samples.shape[1] < 1 or not np.all(np.isfinite(noise_samples)):
            raise ToolboxInputError("noise_samples", f"must be finite, shape ({n}, n_samples >= 1, 7)")
        mode = NOISE_ARRAY
    elif loop.noise is not None:
        # the in-kernel stream of the noise's distribution ("ball" or "box")
        mode = NOISE_BOX if loop.noise.distribution == "box" else NOISE_STREAM
        sq, sw = float(loop.noise.sigma_q), float(loop.noise.sigma_w)
    if run_index is None:
        run_index = np.arange(n, dtype=np.int64)
    run_index = np.asarray(run_index, dtype=np.int64).reshape(-1)
    if len(run_index) != n or (n and run_index.min() < 0):
        raise ToolboxInputError("run_index", f"needs {n} non-negative run indices")
    seed = int(loop.noise.seed) if loop.noise is not None else 0
    J, Ji = np.ascontiguousarray(loop.body.J_B), np.ascontiguousarray(loop.body.J_inv)
    ref = loop.reference.packed()
    dist = loop.disturbance.packed() if loop.disturbance is not None else np.zeros(12)
    qd0 = np.ascontiguousarray(loop.reference.q_d0, dtype=float)

    def blocks(sel, nb):
        X, S = _pack(q0[sel], w0[sel], s[sel], nb)
        Z = _noise_blocks(noise_samples[sel], len(sel), nb) if mode == NOISE_ARRAY else np.zeros((nb, 0, 7, BLOCK))
        keys = run_keys(seed, run_index[sel]) if mode in (NOISE_STREAM, NOISE_BOX) \
            else np.zeros(len(sel), dtype=np.uint64)
        K = _blocked(keys[:, None], nb, np.uint64(0))[:, 0, :].copy()
        G = _blocked(gains[sel], nb, p) if gains is not None else np.zeros((nb, 0, BLOCK))
        return X, S, Z, K, G

    out_X = np.empty((n, NS))
    out_S = np.empty(n)
    if n:
        nb = -(-n // BLOCK)
        X, S, Z, K, G = blocks(np.arange(n), nb)
        _, run_blocks = kernels_for(loop, noise=mode, gains=gains)
        old = numba.get_num_threads()
        try:
            if threads is not None:
                numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
            run_blocks(X, S, n_steps, float(dt), p, J, Ji, ref, dist, known, qd0, H, Z, K, sq, sw, G, cset)
        finally:
            numba.set_num_threads(old)
        out_X = X.transpose(0, 2, 1).reshape(nb * BLOCK, NS)[:n]
        out_S = S.reshape(-1)[:n]
        if not np.all(np.isfinite(out_X)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(out_X), axis=1))[0])
            raise SimulationError(f"RK4 produced a non-finite state (run {bad}); reduce dt")
    trajectories = {}
    if record:
        run_block, _ = kernels_for(loop, record=True, noise=mode, gains=gains)
        idx = np.array(record)
        for k0 in range(0, len(idx), BLOCK):
            sel = idx[k0:k0 + BLOCK]
            X, S, Z, K, G = blocks(sel, 1)
            nrec = (n_steps + record_every - 1) // record_every + 1
            REC = np.empty((nrec, NREC, BLOCK))
            QD = np.empty((nrec, 4))
            m = run_block(X[0], S[0], n_steps, float(dt), p, J, Ji, ref, dist, known, qd0, H, Z[0], K[0], sq, sw,
                          G[0], cset, int(record_every), REC, QD)
            t = np.array([k * dt for k in range(0, n_steps, record_every)] + [n_steps * dt])[:m]
            for j, r in enumerate(sel):
                x = np.empty((m, 14))
                x[:, 0:7] = REC[:m, 0:7, j]
                x[:, 7:11] = QD[:m]
                x[:, 11:14] = REC[:m, 7:10, j]
                trajectories[int(r)] = {"t": t, "x": x, "tau": REC[:m, 10:13, j].copy(), "sign": int(s[r])}
    hybrid = isinstance(loop, HybridLoop)
    kstar = out_X[:, ISETTLE]
    settling = np.where(kstar < 0, 0.0, np.where(kstar >= n_steps, np.inf, (kstar + 1.0) * float(dt)))
    return BatchRun(
        J_q=out_X[:, IJQ].copy(), J_w=out_X[:, IJW].copy(), J_p=out_X[:, IJP].copy(),
        q_f=out_X[:, 0:4].copy(), w_f=out_X[:, 4:7].copy(), sign=s, trajectories=trajectories,
        jumps=out_X[:, IJUMPS].astype(np.int64) if hybrid else None, h_f=out_S.copy() if hybrid else None,
        peak_torque=np.sqrt(out_X[:, IPK2]), peak_torque_axis=out_X[:, IPKAX].copy(), settling_time=settling,
    )
