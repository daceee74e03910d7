r"""Does a verdict cover the scenario that was checked?  The initial state, the actuator, the bounds.

A theorem's conditions are statements about gains and bounds.  They say nothing of the run in
the scenario file unless that run stays where the proof's estimates hold.  :func:`coverage`
turns the scenario's initial state, reference, disturbance and torque limit into conditions of
the same form as the theorem's (:class:`~toolbox.conditions.verdict.Condition`):

* **Operating region.**  With the Lyapunov sandwich ``c_m |x|^2 <= V <= c_M |x|^2`` of the proof
  (Theorem A.10; (B.37)-(B.38), (B.83), (B.132), (B.207)), the solution from x0 stays in
  ``|x(t)| <= R0 = sqrt(c_M / c_m) max(|x0|, delta)``.  The proof's bounds hold in
  ``|e_w| <= Delta`` (``bounds.delta_w``, (B.227)-(B.228)), and ``|e_q| < sqrt 2`` keeps
  ``s eta > 0`` (Assumption 3.1, (3.11)); for the controller-observers ``|e_eq| < sqrt(2 (1 -
  delta_q))`` keeps ``eta_e >= delta_q`` (Assumption 3.5).  So each closed-form condition on the
  ultimate bound R gets its counterpart on R0.  ``x`` is the proof's state: ``(e_q, e_w)`` for the
  PD family, ``(e_q, s)`` with ``s = e_w + gamma T_e^T e_q`` for the sliding laws, and
  ``(e_q, e_w, e_eq, e_ew)`` for the controller-observers (observer errors from q_e0, z0).
* **Assumed bounds.**  The scenario's disturbance must lie within ``bounds.disturbance``
  (beta_d, Assumption 3.4; a disturbance the law cancels does not count) and its reference rate
  within ``bounds.w_d`` (beta_w, Assumption 3.2).
* **The actuator.**  With ``torque_limit``, the theorems assume no saturation.  For the laws with a
  Lyapunov function (PD family (B.10), sliding (B.31), their hybrid forms (B.171), (B.186)) the
  largest per-axis torque the law can command from x0 is bounded by its maximum over the set the
  solution cannot leave: the sublevel set ``{V <= V(x0)}`` without an unknown disturbance (V does
  not increase, along flows nor at jumps), else the ball ``|x| <= R0``.  That maximum is found by
  CasADi/IPOPT from the best of a seeded sample of the set; both numbers are reported.  Below the
  limit, saturation never acts and the theorem applies; above it, the theorem does not cover the
  run.  Regulation only (constant q_d, omega_d = 0): with a moving reference the feed-forward
  terms depend on time and the bound is not formed (the verdict says so).

Scenario kinds other than ``attitude`` are not covered here: :attr:`Coverage.covers` is None and a
note says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from .. import symbolic as sym
from ..core.laws import LAW_PD, LAW_SLIDING
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from .verdict import Condition

__all__ = ["Coverage", "coverage", "torque_bound", "SQRT2"]

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class Coverage:
    """Whether a verdict covers the scenario: its conditions, notes and the torque bound."""

    conditions: tuple = ()
    notes: tuple = ()
    torque: Optional[dict] = None
    evaluated: bool = True

    @property
    def covers(self) -> Optional[bool]:
        """True if every coverage condition holds; None when coverage was not evaluated."""
        if not self.evaluated:
            return None
        return all(c.holds for c in self.conditions)

    @property
    def reasons(self) -> list:
        out = []
        for c in self.conditions:
            rel = "<" if c.kind == "upper" else ">"
            out.append(f"{c.name}: {c.value:.6g} {rel} {c.bound:.6g} {'holds' if c.holds else 'FAILS'}"
                       + (f" ({c.note})" if c.note else ""))
        return out + list(self.notes)

    def to_dict(self) -> dict:
        d = {"covers": self.covers, "reasons": self.reasons, "conditions": [c.to_dict() for c in self.conditions]}
        if self.torque is not None:
            d["torque"] = dict(self.torque)
        return d


@dataclass(frozen=True)
class InitialState:
    """What coverage needs of an attitude scenario (built by :func:`toolbox.conditions.api`)."""

    q0: np.ndarray
    w0: np.ndarray
    q_d0: np.ndarray
    w_d0_D: np.ndarray
    sign: int
    law: int  # LAW_PD / LAW_SLIDING family, or -1 for the controller-observers
    codes: tuple
    p: np.ndarray  # packed parameters (p[9] the torque limit)
    J: np.ndarray
    regulation: bool
    disturbance_peak: float  # 2-norm bound of the scenario disturbance the law does not cancel
    known_peak_axis: float  # per-axis bound of the disturbance the law cancels (adds to the torque)
    reference_peak: float  # bound on |omega_d|
    q_e0: Optional[np.ndarray] = None
    z0: Optional[np.ndarray] = None
    ld: float = 0.0
    extra: dict = field(default_factory=dict)


def _errors(s: InitialState):
    q_err = _qmul(_qconj(s.q_d0), s.q0)
    e_w = s.w0 - _rotation_matrix(q_err).T @ s.w_d0_D
    return q_err, e_w


def state_norm(s: InitialState, gamma: Optional[float] = None) -> float:
    """|x0| of the proof's state (module docstring)."""
    q_err, e_w = _errors(s)
    eq2 = 2.0 * (1.0 - s.sign * q_err[0])
    if s.law == LAW_SLIDING:
        sv = e_w + gamma * 0.5 * s.sign * q_err[1:4]
        return math.sqrt(max(eq2, 0.0) + float(sv @ sv))
    x2 = max(eq2, 0.0) + float(e_w @ e_w)
    if s.law == -1:  # controller-observer: observer errors
        q_eb = _qmul(_qconj(s.q_e0), s.q0)
        eeq2 = 2.0 * (1.0 - q_eb[0])
        w_hat = s.z0 + 2.0 * np.linalg.solve(s.J, s.ld * 0.5 * q_eb[1:4])
        e_ew = s.w0 - w_hat
        x2 += max(eeq2, 0.0) + float(e_ew @ e_ew)
    return math.sqrt(x2)


def _sandwich_conditions(verdict, s: InitialState, gamma):
    sw = verdict.sandwich
    delta = verdict.delta if verdict.delta is not None and math.isfinite(verdict.delta) else 0.0
    x0 = state_norm(s, gamma)
    names = {c.name for c in verdict.conditions}
    region = {"ultimate bound inside operating region"} & names
    eta = {"ultimate bound keeps eta sign"} & names
    eta_e = [c for c in verdict.conditions if c.name == "ultimate bound keeps eta_e above delta_q"]
    if not (region or eta or eta_e):
        return [], x0, None
    if sw is None or not (sw[0] > 0 and math.isfinite(sw[1])):
        R0 = math.inf
    else:
        R0 = math.sqrt(sw[1] / sw[0]) * max(x0, delta)
    b = verdict.bounds or {}
    out = []
    note = f"R0 = sqrt(c_M/c_m) max(|x0|, delta) with |x0| = {x0:.6g}"
    if region:
        out.append(Condition("initial state keeps the run in the operating region", "B.227", R0,
                             float(b.get("delta_w", math.inf)), "upper", note=note))
    if eta:
        out.append(Condition("initial state keeps the eta sign", "3.11", R0, SQRT2, "upper", note=note))
    for c in eta_e:
        out.append(Condition("initial state keeps eta_e above delta_q", "Assumption 3.5", R0, c.bound, "upper",
                             note=note))
    return out, x0, R0


# ---------------------------------------------------------------------------
# torque over the set the solution cannot leave
# ---------------------------------------------------------------------------
_SYM_CACHE: dict = {}


def _sym_functions(law: int, codes: tuple) -> dict:
    """V of (B.10) (PD family, xi of Table 3.1) or (B.31) (sliding) and the law's torque, as CasADi functions."""
    key = (law, codes)
    if key in _SYM_CACHE:
        return _SYM_CACHE[key]
    qe, ew = ca.SX.sym("q", 4), ca.SX.sym("w", 3)
    p, sg, J = ca.SX.sym("p", 10), ca.SX.sym("s"), ca.SX.sym("J", 3, 3)
    V = sym.proof_function(law, codes, p, sg, J, qe, ew, 0.0)
    tau = sym.error_torque(law, codes, p, sg, J, qe, ew, ca.DM.zeros(3), ca.DM.zeros(3))
    fV = ca.Function("V", [qe, ew, p, sg, J], [V])
    ft = ca.Function("tau", [qe, ew, p, sg, J], [tau])
    out = {"tau": ft, "V1": fV, "syms": (qe, ew, p, sg, J, V, tau)}
    _SYM_CACHE[key] = out
    return out


def _sample_set(s: InitialState, inside, wmax, n, seed):
    """Seeded sample of attitudes (uniform on S^3, and concentrated near the equilibrium) and rates in a ball."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # half of the attitudes near the equilibrium s [1, 0, 0, 0]: small rotations
    k = n // 2
    ang = rng.uniform(0.0, 1.0, size=k) ** (1 / 3) * math.pi * rng.uniform(0.05, 1.0, size=k)
    ax = rng.normal(size=(k, 3))
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    q[:k, 0] = s.sign * np.cos(ang / 2)
    q[:k, 1:] = s.sign * np.sin(ang / 2)[:, None] * ax
    w = rng.normal(size=(n, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    w *= wmax * rng.uniform(0.0, 1.0, size=(n, 1)) ** (1 / 3)
    keep = inside(q, w)
    return q[keep], w[keep]


def torque_bound(s: InitialState, *, level: Optional[float] = None, radius: Optional[float] = None, gamma=0.0,
                 n_samples: int = 4000, seed: int = 0, n_starts: int = 4) -> dict:
    r"""Largest per-axis torque of the law over ``{V <= level}`` or over the ball ``|x| <= radius``.

    Returns ``{"bound", "sampled", "set", "level" or "radius", "solver", "status", "tolerances",
    "argmax"}``; ``bound`` is the larger of the IPOPT optimum (started from the best samples) and the
    sampled maximum, ``sampled`` the sampled maximum alone.
    """
    fns = _sym_functions(s.law, tuple(s.codes))
    fV = fns["V1"]
    ftau = fns["tau"]
    J = np.asarray(s.J, dtype=float)
    jm = float(np.linalg.eigvalsh(J)[0])
    p = np.asarray(s.p, dtype=float).copy()
    p[9] = math.inf
    sg = float(s.sign)

    def eq2(q):
        return 2.0 * (1.0 - sg * q[:, 0])

    if level is not None:
        def inside(q, w):
            return np.asarray(fV.map(len(q))(q.T, w.T, p, sg, J)).ravel() <= level
        # |w| bound on the set: V >= 1/2 j_m |e_w|^2 (PD family); sliding: |s| <= sqrt(2 level/j_m)
        wmax = math.sqrt(2.0 * level / jm) + (0.5 * abs(gamma) if s.law == LAW_SLIDING else 0.0)
        what = {"set": "sublevel set {V <= V(x0)}", "level": float(level)}
    else:
        def inside(q, w):
            if s.law == LAW_SLIDING:
                sv = w + gamma * 0.5 * sg * q[:, 1:4]
                return eq2(q) + np.einsum("ij,ij->i", sv, sv) <= radius ** 2
            return eq2(q) + np.einsum("ij,ij->i", w, w) <= radius ** 2
        wmax = radius + (0.5 * abs(gamma) if s.law == LAW_SLIDING else 0.0)
        what = {"set": "ball |x| <= R0", "radius": float(radius)}
    q, w = _sample_set(s, inside, wmax, n_samples, seed)
    # always include the initial state itself
    q_err, e_w = _errors(s)
    q = np.vstack((q, q_err[None, :]))
    w = np.vstack((w, e_w[None, :]))
    T = np.asarray(ftau.map(len(q))(q.T, w.T, p, sg, J)).T  # (n, 3)
    sampled = float(np.max(np.abs(T)))
    # IPOPT: maximise +-tau_i over the set, from the best samples
    qs, ws, p_s, sg_s, J_s, V, tau = fns["syms"]
    z = ca.vertcat(qs, ws)
    subs = [p_s, sg_s, J_s]
    vals = [ca.DM(p), ca.DM(sg), ca.DM(J)]
    tau_n = ca.substitute(tau, ca.vertcat(*[ca.vec(x) for x in subs]), ca.vertcat(*[ca.vec(x) for x in vals]))
    if level is not None:
        g_set = ca.substitute(V, ca.vertcat(*[ca.vec(x) for x in subs]), ca.vertcat(*[ca.vec(x) for x in vals])) - level
    else:
        if s.law == LAW_SLIDING:
            sv = ws + gamma * 0.5 * sg * qs[1:4]
            g_set = 2.0 * (1.0 - sg * qs[0]) + ca.sumsqr(sv) - radius ** 2
        else:
            g_set = 2.0 * (1.0 - sg * qs[0]) + ca.sumsqr(ws) - radius ** 2
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.tol": 1e-10, "ipopt.max_iter": 300,
            "ipopt.sb": "yes"}
    best = sampled
    arg = None
    status = "optimal"
    for i in range(3):
        for sign_obj in (1.0, -1.0):
            nlp = {"x": z, "f": -sign_obj * tau_n[i], "g": ca.vertcat(ca.sumsqr(qs) - 1.0, g_set)}
            solver = ca.nlpsol("tb", "ipopt", nlp, opts)
            order = np.argsort(-sign_obj * T[:, i])[:n_starts]
            for j in order:
                try:
                    r = solver(x0=np.concatenate((q[j], w[j])), lbg=[0.0, -np.inf], ubg=[0.0, 0.0])
                except RuntimeError:
                    continue
                zz = np.asarray(r["x"]).ravel()
                qn = zz[:4] / np.linalg.norm(zz[:4])
                val = float(sign_obj * np.asarray(ftau(qn, zz[4:], p, sg, J)).ravel()[i])
                # accept only points that satisfy the set constraint (to 1e-9)
                if level is not None:
                    ok = float(fV(qn, zz[4:], p, sg, J)) <= level * (1 + 1e-9) + 1e-12
                else:
                    ok = inside(qn[None, :], zz[None, 4:])[0] or float(r["g"][1]) <= 1e-9
                if ok and val > best:
                    best, arg = val, {"q_err": qn.tolist(), "e_w": zz[4:].tolist(), "axis": i}
                if not solver.stats().get("success", False):
                    status = "optimal_inaccurate"
    bound = best + s.known_peak_axis
    return {**what, "bound": float(bound), "sampled": float(sampled + s.known_peak_axis), "samples": int(len(q)),
            "solver": "ipopt (casadi " + ca.__version__ + ")", "status": status,
            "tolerances": {"ipopt.tol": 1e-10}, "argmax": arg, "seed": int(seed)}


def lyapunov_value(s: InitialState) -> float:
    """V(x0) of (B.10) / (B.31) (nan for the laws without one here)."""
    if s.law not in (LAW_PD, LAW_SLIDING):
        return math.nan
    qe, ew = _errors(s)
    return float(_sym_functions(s.law, tuple(s.codes))["V1"](qe, ew, np.asarray(s.p, float), float(s.sign), s.J))


def coverage(verdict, s: Optional[InitialState], *, gamma: float = 0.0, unknown_disturbance: bool = False,
             seed: int = 0, n_samples: int = 4000, torque: bool = True) -> Coverage:
    """Coverage of the scenario by the verdict (module docstring).  ``s`` None: not an attitude scenario.

    ``torque=False`` skips the torque bound (the cheap part only: region and assumed bounds).
    """
    if s is None:
        return Coverage(evaluated=False, notes=("the initial-state coverage is evaluated for attitude scenarios; "
                                                "this verdict covers the gains and bounds only",))
    conds, x0, R0 = _sandwich_conditions(verdict, s, gamma)
    b = verdict.bounds or {}
    notes = []
    conds.append(Condition("scenario disturbance within beta_d", "Assumption 3.4", s.disturbance_peak,
                           float(b.get("disturbance", 0.0)), "upper", strict=False,
                           note="bound on |tau_d| of [disturbance] the law does not cancel"))
    conds.append(Condition("scenario reference rate within beta_w", "Assumption 3.2", s.reference_peak,
                           float(b.get("w_d", 0.0)), "upper", strict=False, note="bound on |omega_d| of [reference]"))
    limit = float(s.p[9])
    want_torque, torque = torque, None
    if want_torque and math.isfinite(limit):
        if s.law not in (LAW_PD, LAW_SLIDING):
            conds.append(Condition("torque bound below torque_limit", "-", math.inf, limit, "upper", strict=False,
                                   note="no Lyapunov torque bound for the controller-observers: saturation may act"))
        elif not s.regulation:
            conds.append(Condition("torque bound below torque_limit", "-", math.inf, limit, "upper", strict=False,
                                   note="the torque bound is formed for regulation only; this scenario tracks a "
                                        "reference, so saturation is not excluded"))
        else:
            if unknown_disturbance or s.disturbance_peak > 0:
                R = R0 if R0 is not None else math.inf
                if not math.isfinite(R):
                    torque = {"bound": math.inf, "sampled": math.nan, "set": "no finite invariant ball"}
                else:
                    torque = torque_bound(s, radius=R, gamma=gamma, seed=seed, n_samples=n_samples)
            else:
                torque = torque_bound(s, level=lyapunov_value(s), gamma=gamma, seed=seed, n_samples=n_samples)
            conds.append(Condition("torque bound below torque_limit", "-", torque["bound"], limit, "upper",
                                   strict=False,
                                   note=f"largest |tau_i| over the {torque['set']} (sampled {torque['sampled']:.6g}); "
                                        "above the limit saturation can act and the theorem does not cover the run"))
    if verdict.sandwich is None and not any(c.name.startswith("initial state") for c in conds):
        notes.append("the proof needs no operating region (global result): the initial state is not restricted")
    return Coverage(tuple(conds), tuple(notes), torque)


def initial_state_from_scenario(sc) -> InitialState:
    """The :class:`InitialState` of a validated attitude :class:`toolbox.scenario.Scenario`."""
    loop = sc.loop
    ref = loop.reference
    w_d0, _ = ref.rate(0.0)
    q0, w0 = np.asarray(sc.q0, float), np.asarray(sc.w0, float)
    q_err0 = _qmul(_qconj(ref.q_d0), q0)
    shortest = 1 if q_err0[0] >= 0.0 else -1
    q_e0 = z0 = None
    ld = 0.0
    if sc.hybrid is None:
        law, p, c = loop.controller.packed()
        known = bool(loop.controller.disturbance_known)
        sign = int(loop.choose_sign(q0, w0, t_final=sc.t_final))
    else:
        from ..control.hybrid import HybridLaw

        spec, state = sc.hybrid
        _, pA, _, c, _ = spec.packed()
        known = bool(spec.disturbance_known)
        sign = int(state.get("h0") or shortest)
        if spec.law is HybridLaw.HYBRID_PD:
            law, p = LAW_PD, pA
        elif spec.law is HybridLaw.HYBRID_SLIDING:
            law, p = LAW_SLIDING, pA
        else:  # controller-observers (and the supervisor, which has no theorem)
            law, p = -1, pA
            q_e0 = q0 if state.get("q_e0") is None else np.asarray(state["q_e0"], float)
            z0 = np.zeros(3) if state.get("z0") is None else np.asarray(state["z0"], float)
            ld = float(getattr(spec.gains, "ld", 0.0))
    dist = loop.disturbance
    peak_axis = np.zeros(3)
    callable_torque = False
    if dist is not None:
        peak_axis = np.abs(np.asarray(dist.constant, float)) + np.abs(np.asarray(dist.amplitude, float))
        callable_torque = dist.torque is not None
    peak = float(np.linalg.norm(peak_axis))
    if callable_torque:
        peak = math.inf  # [perturbations]: the orbit torques are not bounded a priori here
    return InitialState(
        q0=q0, w0=w0, q_d0=np.asarray(ref.q_d0, float), w_d0_D=np.asarray(w_d0, float), sign=sign, law=int(law),
        codes=tuple(int(x) for x in c), p=np.asarray(p, float), J=np.asarray(loop.body.J_B, float),
        regulation=not np.any(ref.amplitude), disturbance_peak=0.0 if known and not callable_torque else peak,
        known_peak_axis=float(np.max(peak_axis)) if known else 0.0,
        reference_peak=float(np.linalg.norm(np.asarray(ref.amplitude, float))), q_e0=q_e0, z0=z0, ld=ld)
