r"""Section 6.3.1: hybrid relative-attitude control of a leader-follower formation (Theorem 6.3).

The leader runs the hybrid sliding law (4.15)-(4.17) on its own tracking error (the kernel
:func:`toolbox.core.laws.law_torque` with the sign s replaced by h_l, as in
:mod:`toolbox.control.hybrid`).  The follower works in relative coordinates:

* relative attitude (2.86) ``q = q_l^* (x) q_f`` and rate (2.88) ``omega = omega_f - R^fb_lb omega_l``;
* error quaternion (6.8) ``q~_f = q_fd^* (x) q`` for a reference q_fd(t) *relative to the leader*;
* hybrid error (6.9)-(6.12) ``e_fhq = [1 - h_f eta~_f, eps~_f]``, ``T_fh^T e_fhq = h_f eps~_f/2``,
  ``e_fhw = omega - R(q~_f)^T omega_fd``;
* law (6.13): ``omega_fr = R(q~_f)^T omega_fd - gamma_f T_fh^T e_fhq``, ``s_fh = e_fhw + gamma_f T_fh^T e_fhq``,

  .. math:: \Upsilon_{fa} = J_f\dot\omega_{fr} + C_r(\omega)\omega_{fr} + n_r(\omega)
            - k_{fq} T_{fh}^T e_{fhq} - k_{fw} s_{fh}

  with C_r (2.91) and n_r (2.92).  We evaluate the kernel (which gives
  ``J_f omega_fr_dot - S(J_f omega) omega_fr - k_fq T^T e - k_fw s``) at the relative state and add
  ``S(J_f omega) omega_fr + C_r omega_fr + n_r``.  The follower applies ``tau_f = Upsilon_fa``;
  the leader's torque then enters the relative dynamics (2.90) through
  ``Upsilon_a = tau_f - J_f R^fb_lb J_l^-1 tau_l`` (2.89) as the bounded interconnection of
  (B.261)-(B.264).  With ``leader_torque_feedforward = True`` the follower adds
  ``J_f R^fb_lb J_l^-1 tau_l`` (communicated leader torque), removing the interconnection.
* flow/jump sets (6.14): ``C_f = {h_f (k_fq eta~_f - gamma_f/2 eps~_f^T J_f e_fhw) >= -sigma_f}``,
  D_f its complement's closure; jump map (6.15) ``h_f -> -h_f``.  The leader's sets are (4.17).

Lyapunov functions: leader (B.191) ``V_l = 1/2 s_lh^T J_l s_lh + k_lq (1 - h_l eta~_l)`` and
follower (B.270) ``V_f = 1/2 s_fh^T J_f s_fh + k_fq (1 - h_f eta~_f)``; by (B.274) a jump of h_f
changes V_f by ``2 h_f (k_fq eta~_f - gamma_f/2 eps~_f^T J_f e_fhw) <= -2 sigma_f``.  Along flows
without disturbance, V_l is nonincreasing (B.195) and, with the leader-torque feed-forward, so
is V_f, hence their sum (the hybrid counterpart of (B.254)); without it, V_f sees the
interconnection and may rise while the leader works (measured in the tests, not hidden).

The simulation uses the HyEQ engine :func:`toolbox.sim.hybrid.simulate_hybrid` (event-located
jumps, (t, j) hybrid time, :func:`toolbox.sim.hybrid.check_solution`).

Measurement noise (Figure 6.4's caption: "including measurement noise"): with a
:class:`toolbox.sim.noise.MeasurementNoise` the run takes the fixed-step path with the semantics
of the engine's RK4 solver for the single-body laws (the shared loop of :mod:`toolbox.sim.integrate`):
both controllers see ``q_m = (q + 0.05 b4)/|.|`` and ``omega_m = omega + 0.01 b3`` per body
(leader seed s, follower s + 1), the noise sample k is held over [t_k, t_k + dt), the jump sets
(4.17)/(6.14) are evaluated at t_k on the measured state and jumps happen at t_k.  The system keeps
the samples, so :func:`check_solution` sees exactly what the controllers saw (C and D sampled at
the step starts, x+ = G(x) at each jump).
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numba import njit

from ..budget import DEFAULT_MAX_STEPS, check_run
from ..validate import finite_float, positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..core.quaternion import (
    kinematics as _kinematics,
    measured_q as _measured_q,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..core.vec3 import dot3 as _dot3, mtv3 as _mtv3, mv3 as _mv3
from ..core.laws import (
    LAW_SLIDING,
    P_SIZE,
    disturbance as _disturbance,
    law_torque as _law_torque,
    reference_rate as _reference_rate,
)
from ..control.gains import SlidingGains
from ..errors import SimulationError, ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.hybrid import HybridSystem, Termination, ZenoGuard, check_solution, fixed_step_solution, simulate_hybrid
from ..sim.integrate import hybrid_rk4_run, no_projection
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference

__all__ = ["HybridSyncGains", "FormationAttitudeSystem", "FormationAttitudeRun", "simulate_formation_attitude", "NXR"]

NXR = 30
# 0:4 q_l  4:7 w_l  7:11 q_f (inertial)  11:14 w_f  14:18 q_d (leader ref)  18:22 q_fd (relative ref)
# 22 h_l  23 h_f  24 J_q_l  25 J_p_l  26 J_q_f  27 J_p_f  28 J_w_l  29 J_w_f


@dataclass(frozen=True)
class HybridSyncGains:
    """k_q, k_w, gamma > 0 of (4.15)/(6.13) and the hysteresis sigma > 0 of (4.17)/(6.14)."""

    kq: float = 1.0
    kw: float = 2.0
    gamma: float = 1.0
    sigma: float = 0.1

    def __post_init__(self):
        for f in ("kq", "kw", "gamma", "sigma"):
            object.__setattr__(self, f, positive(getattr(self, f), f))

    def packed(self):
        p = np.zeros(P_SIZE)
        p[0], p[1], p[8], p[9] = self.kq, self.kw, self.gamma, math.inf
        return p


@njit(cache=True)
def _rel(x):
    """(q = q_l^* (x) q_f, omega = omega_f - R^fb_lb omega_l, R^lb_fb = R(q)); R^fb_lb v = ``mtv3(R, v)``."""
    q = _qmul(_qconj(x[0:4]), x[7:11])
    R = _rotation_matrix(q)
    return q, x[11:14] - _mtv3(R, x[4:7]), R


@njit(cache=True)
def _measured(x, nl, nf):
    """The state as the controllers see it: Section 2.8.1 noise on q_l, w_l (nl) and q_f, w_f (nf)."""
    xm = x.copy()
    xm[0:4] = _measured_q(x[0:4], nl[0:4])
    xm[4:7] = x[4:7] + nl[4:7]
    xm[7:11] = _measured_q(x[7:11], nf[0:4])
    xm[11:14] = x[11:14] + nf[4:7]
    return xm


@njit(cache=True)
def formation_torques(t, x, pl, pf, Jl, Jl_inv, Jf, ref, rref, tkl, ff):
    """(tau_l, tau_f) of (4.15) and (6.13) evaluated at x (pass the *measured* state)."""
    hl, hf = x[22], x[23]
    ql, wl, q_d = x[0:4], x[4:7], x[14:18]
    wd, wdd = _reference_rate(t, ref)
    c = np.array([5, 5, 5], dtype=np.int64)
    # law_torque (not the inlined scalar law_torque_s) at both calls: one compiled copy of the law
    tau_l = _law_torque(LAW_SLIDING, pl, c, hl, Jl, ql, wl, q_d, wd, wdd, tkl)
    q, w, R = _rel(x)
    q_fd = x[18:22]
    wr, wrd = _reference_rate(t, rref)
    b = _law_torque(LAW_SLIDING, pf, c, hf, Jf, q, w, q_fd, wr, wrd, np.zeros(3))
    qt = _qmul(_qconj(q_fd), q)
    v = _mtv3(_rotation_matrix(qt), wr) - pf[8] * 0.5 * hf * qt[1:4]  # omega_fr (6.13b)
    W = _mtv3(R, wl)  # R^fb_lb omega_l
    # C_r v of (2.91), C_r = J_f S(W) + S(W) J_f - S(J_f (omega + W)), applied to v as cross products
    Crv = _mv3(Jf, np.cross(W, v)) + np.cross(W, _mv3(Jf, v)) - np.cross(_mv3(Jf, w + W), v)
    nr = np.cross(W, _mv3(Jf, W)) - _mv3(Jf, _mtv3(R, _mv3(Jl_inv, np.cross(wl, _mv3(Jl, wl)))))  # (2.92)
    ups = np.array([b[0], b[1], b[2]]) + np.cross(_mv3(Jf, w), v) + Crv + nr
    tau_f = ups + ff * _mv3(Jf, _mtv3(R, _mv3(Jl_inv, tau_l)))
    return tau_l, tau_f


@njit(cache=True)
def _flow(t, x, pl, pf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, ff, nl, nf):
    tdl = _disturbance(t, dl)
    tdf = _disturbance(t, df)
    tau_l, tau_f = formation_torques(t, _measured(x, nl, nf), pl, pf, Jl, Jl_inv, Jf, ref, rref, tdl * known, ff)
    wd, _ = _reference_rate(t, ref)
    wr, _ = _reference_rate(t, rref)
    dx = np.zeros(30)
    wl, wf = x[4:7], x[11:14]
    dx[0:4] = _kinematics(x[0:4], wl)
    dx[4:7] = _mv3(Jl_inv, tau_l + tdl - np.cross(wl, _mv3(Jl, wl)))
    dx[7:11] = _kinematics(x[7:11], wf)
    dx[11:14] = _mv3(Jf_inv, tau_f + tdf - np.cross(wf, _mv3(Jf, wf)))
    dx[14:18] = _kinematics(x[14:18], wd)
    dx[18:22] = _kinematics(x[18:22], wr)
    qtl = _qmul(_qconj(x[14:18]), x[0:4])
    e_lw = wl - _mtv3(_rotation_matrix(qtl), wd)
    q, w, R = _rel(x)
    qtf = _qmul(_qconj(x[18:22]), q)
    e_fw = w - _mtv3(_rotation_matrix(qtf), wr)
    dx[24] = _dot3(qtl[1:4], qtl[1:4])
    dx[25] = _dot3(tau_l, tau_l)
    dx[26] = _dot3(qtf[1:4], qtf[1:4])
    dx[27] = _dot3(tau_f, tau_f)
    dx[28] = _dot3(e_lw, e_lw)
    dx[29] = _dot3(e_fw, e_fw)
    return dx


@njit(cache=True)
def _errors(t, x, ref, rref):
    """(q~_l, e_lw, q~_f, e_fhw) of (3.2)/(6.8)-(6.12)."""
    wd, _ = _reference_rate(t, ref)
    wr, _ = _reference_rate(t, rref)
    qtl = _qmul(_qconj(x[14:18]), x[0:4])
    e_lw = x[4:7] - _mtv3(_rotation_matrix(qtl), wd)
    q, w, R = _rel(x)
    qtf = _qmul(_qconj(x[18:22]), q)
    e_fw = w - _mtv3(_rotation_matrix(qtf), wr)
    return qtl, e_lw, qtf, e_fw


@njit(cache=True)
def formation_jump_distance(t, x, pl, pf, Jl, Jf, ref, rref, sl, sf, nl, nf):
    """Jump distances: (4.17) for the leader, (6.14) for the follower (x in D_i iff d_i <= 0), measured state."""
    qtl, e_lw, qtf, e_fw = _errors(t, _measured(x, nl, nf), ref, rref)
    out = np.empty(2)
    out[0] = x[22] * (pl[0] * qtl[0] - 0.5 * pl[8] * _dot3(qtl[1:4], _mv3(Jl, e_lw))) + sl
    out[1] = x[23] * (pf[0] * qtf[0] - 0.5 * pf[8] * _dot3(qtf[1:4], _mv3(Jf, e_fw))) + sf
    return out


@njit(cache=True, inline="always")
def _held(P, k):
    """Noise samples (leader, follower) held over step k (zeros without noise)."""
    noise = P[14]
    if noise.shape[0] == 0:
        return P[15], P[15]
    kk = min(k, noise.shape[0] - 1)
    return noise[kk, 0:7], noise[kk, 7:14]


@njit(cache=True, inline="always")
def _model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: :func:`_flow` with the noise of step k held; no output row."""
    nl, nf = _held(P, k)
    dx = _flow(t, x, P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11], nl, nf)
    return dx, P[16]


@njit(cache=True, inline="always")
def _model_distance(t, x, k, P):
    """``jump_distance`` = ``flow_distance``: (4.17) and (6.14) on the measured state (C = {min d >= 0})."""
    nl, nf = _held(P, k)
    return formation_jump_distance(t, x, P[0], P[1], P[2], P[4], P[6], P[7], P[12], P[13], nl, nf)


@njit(cache=True, inline="always")
def _model_jump(t, x, k, P, tol):
    """``jump`` (4.16)/(6.15b): h_l -> -h_l and/or h_f -> -h_f where d_i <= tol; code 1 leader, 2 follower, 3 both."""
    d = _model_distance(t, x, k, P)
    xp = x.copy()
    code = 0
    if d[0] <= tol:
        xp[22] = -x[22]
        code += 1
    if d[1] <= tol:
        xp[23] = -x[23]
        code += 2
    return xp, code


@njit(cache=True)
def _formation_rk4(x0, dt, n, rec, pl, pf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, ff, sl, sf, noise, tol,
                   jmax, zeno):
    """Fixed-step RK4 (ODE4) with (t, j) semantics: the shared loop :func:`toolbox.sim.integrate.hybrid_rk4_run`.

    At each step start t_k the jump distances are evaluated on the state measured with noise
    sample k; h_l / h_f flip where d <= tol (jumps at t_k, pre- and post-jump states recorded);
    the step then flows with sample k held.  Returns (T, J, X, jump_code, cause, k_end) with
    ``cause`` a :class:`toolbox.sim.integrate.Cause` code.
    """
    P = (pl, pf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, ff, sl, sf, noise, np.zeros(7), np.empty(0))
    T, JJ, X, _, C, cause, kend = hybrid_rk4_run(_model_flow, _model_distance, _model_distance, _model_jump,
                                                 no_projection, x0, 0.0, dt, n, rec, P, 0, tol, jmax, zeno, jmax)
    return T, JJ, X, C, cause, kend


class FormationAttitudeSystem(HybridSystem):
    """Leader (4.15)-(4.17) in cascade with the follower (6.13)-(6.15), as a HyEQ hybrid system."""

    def __init__(self, leader: RigidBody, follower: RigidBody, leader_gains: HybridSyncGains,
                 follower_gains: HybridSyncGains, reference: Reference, relative_reference: Reference,
                 leader_disturbance: Optional[Disturbance] = None, follower_disturbance: Optional[Disturbance] = None,
                 disturbance_known: bool = False, leader_torque_feedforward: bool = False,
                 max_step: float = 0.05, event_tol: float = 1e-10, noise_samples=None, dt: float = 0.01):
        for name, v, cls in (("leader", leader, RigidBody), ("follower", follower, RigidBody),
                             ("leader_gains", leader_gains, HybridSyncGains), ("follower_gains", follower_gains, HybridSyncGains),
                             ("reference", reference, Reference), ("relative_reference", relative_reference, Reference)):
            if not isinstance(v, cls):
                raise ToolboxInputError(name, f"must be a {cls.__name__}")
        self.leader, self.follower = leader, follower
        self.gl, self.gf = leader_gains, follower_gains
        self.pl, self.pf = leader_gains.packed(), follower_gains.packed()
        self.Jl = np.ascontiguousarray(leader.J_B)
        self.Jf = np.ascontiguousarray(follower.J_B)
        self.Jl_inv, self.Jf_inv = np.linalg.inv(self.Jl), np.linalg.inv(self.Jf)
        self.ref, self.rref = reference.packed(), relative_reference.packed()
        self.reference, self.relative_reference = reference, relative_reference
        z = np.zeros(12)
        self.dl = leader_disturbance.packed() if leader_disturbance is not None else z
        self.df = follower_disturbance.packed() if follower_disturbance is not None else z
        self.known = 1.0 if disturbance_known else 0.0
        self.ff = 1.0 if leader_torque_feedforward else 0.0
        self.max_step = float(max_step)
        self.event_tol = float(event_tol)
        self.dt = positive(dt, "dt")
        self.noise = None
        if noise_samples is not None:
            ns = np.ascontiguousarray(noise_samples, dtype=float)
            if ns.ndim != 2 or ns.shape[1] != 14:
                raise ToolboxInputError("noise_samples", "must have shape (n, 14): leader (q 4, w 3), follower (q 4, w 3)")
            self.noise = ns
        self._z7 = np.zeros(7)

    def with_noise(self, noise_samples, dt: float) -> "FormationAttitudeSystem":
        """A copy that measures with ``noise_samples[k]`` on [t_k, t_k + dt) (t_k = k dt), for the RK4 path."""
        import copy

        new = copy.copy(self)
        ns = np.ascontiguousarray(noise_samples, dtype=float)
        if ns.ndim != 2 or ns.shape[1] != 14:
            raise ToolboxInputError("noise_samples", "must have shape (n, 14): leader (q 4, w 3), follower (q 4, w 3)")
        new.noise, new.dt = ns, positive(dt, "dt")
        return new

    def _noise_at(self, t):
        """Noise samples (leader, follower) held at t: sample k = round(t / dt) (exact at the step starts)."""
        if self.noise is None:
            return self._z7, self._z7
        k = min(max(int(round(float(t) / self.dt)), 0), len(self.noise) - 1)
        return self.noise[k, 0:7], self.noise[k, 7:14]

    def flow_map(self, t, x):
        nl, nf = self._noise_at(t)
        return _flow(float(t), np.asarray(x, float), self.pl, self.pf, self.Jl, self.Jl_inv, self.Jf, self.Jf_inv,
                     self.ref, self.rref, self.dl, self.df, self.known, self.ff, nl, nf)

    def jump_distance(self, t, x):
        nl, nf = self._noise_at(t)
        return formation_jump_distance(float(t), np.asarray(x, float), self.pl, self.pf, self.Jl, self.Jf, self.ref, self.rref,
                     self.gl.sigma, self.gf.sigma, nl, nf)

    def flow_distance(self, t, x):
        return self.jump_distance(t, x)

    def jump_map(self, t, x):
        d = self.jump_distance(t, x)
        xp = np.array(x, dtype=float)
        if d[0] <= self.event_tol:
            xp[22] = -xp[22]
        if d[1] <= self.event_tol:
            xp[23] = -xp[23]
        return xp

    def torques(self, t, x):
        """(tau_l, tau_f) applied at (t, x) (from the state measured with the noise held at t)."""
        nl, nf = self._noise_at(t)
        return formation_torques(float(t), _measured(np.asarray(x, float), nl, nf), self.pl, self.pf, self.Jl, self.Jl_inv,
                        self.Jf, self.ref, self.rref, _disturbance(float(t), self.dl) * self.known, self.ff)

    def lyapunov(self, t, x) -> tuple[float, float]:
        """(V_l (B.191), V_f (B.270)) at one state."""
        qtl, e_lw, qtf, e_fw = _errors(float(t), np.asarray(x, float), self.ref, self.rref)
        hl, hf = x[22], x[23]
        s_l = e_lw + self.gl.gamma * 0.5 * hl * qtl[1:4]
        s_f = e_fw + self.gf.gamma * 0.5 * hf * qtf[1:4]
        Vl = 0.5 * s_l @ self.Jl @ s_l + self.gl.kq * (1.0 - hl * qtl[0])
        Vf = 0.5 * s_f @ self.Jf @ s_f + self.gf.kq * (1.0 - hf * qtf[0])
        return float(Vl), float(Vf)


@dataclass(frozen=True)
class FormationAttitudeRun:
    system: FormationAttitudeSystem
    solution: object  # toolbox.sim.hybrid.HybridSolution

    @property
    def t(self):
        return self.solution.t

    @property
    def x(self):
        return self.solution.x

    def jumps_of(self, idx: int) -> int:
        """Number of jumps of h_l (idx 22) or h_f (idx 23)."""
        h = self.x[:, idx]
        return int(np.sum(h[1:] != h[:-1]))

    def lyapunov(self) -> np.ndarray:
        return np.array([self.system.lyapunov(t, x) for t, x in zip(self.t, self.x)])

    def errors(self):
        out = [_errors(float(t), x, self.system.ref, self.system.rref) for t, x in zip(self.t, self.x)]
        return (np.array([o[0] for o in out]), np.array([o[1] for o in out]),
                np.array([o[2] for o in out]), np.array([o[3] for o in out]))

    def metrics(self, settle_deg: float = 1.0) -> dict:
        """The design metrics (:mod:`toolbox.sim.metrics`) on the recorded samples: ``peak_torque``,
        ``peak_torque_axis`` of the follower's torque (6.13), ``settling_time`` of its relative attitude
        error (the q~_f of Theorem 6.3) to ``settle_deg``, and the leader's ``peak_torque_leader``."""
        from ..sim.metrics import attitude_metrics

        taus = [self.system.torques(t, x) for t, x in zip(self.t, self.x)]
        tl = np.array([a for a, _ in taus]).reshape(-1, 3)
        tf = np.array([b for _, b in taus]).reshape(-1, 3)
        qtf = self.errors()[2]
        out = attitude_metrics(self.t, qtf[:, 0], tf, settle_deg)
        out["peak_torque_leader"] = float(np.max(np.linalg.norm(tl, axis=1)))
        return out

    def summary(self) -> dict:
        x = self.x[-1]
        qtl, e_lw, qtf, e_fw = _errors(float(self.t[-1]), x, self.system.ref, self.system.rref)
        return {"equations": "leader (4.15)-(4.17), follower (6.13)-(6.15)", "t_final": float(self.t[-1]),
                "termination": self.solution.termination.value, "solver": self.solution.solver.get("solver"),
                "noise": self.system.noise is not None and bool(np.any(self.system.noise)),
                "jump_times_follower": [float(self.t[i]) for i in self.solution.jump_index
                                        if self.x[i, 23] != self.x[i - 1, 23]],
                "jumps_leader": self.jumps_of(22), "jumps_follower": self.jumps_of(23),
                "h_leader": int(x[22]), "h_follower": int(x[23]),
                "J_q_leader": float(x[24]), "J_p_leader": float(x[25]), "J_q_follower": float(x[26]),
                "J_p_follower": float(x[27]), "J_w_leader": float(x[28]), "J_w_follower": float(x[29]),
                "final_leader_attitude_error": float(np.linalg.norm(qtl[1:4])),
                "final_leader_rate_error": float(np.linalg.norm(e_lw)),
                "final_relative_attitude_error": float(np.linalg.norm(qtf[1:4])),
                "final_relative_rate_error": float(np.linalg.norm(e_fw))}


def _run_rk4(system, x0, T, dt, noise, record_every, jmax, zeno, max_steps=DEFAULT_MAX_STEPS):
    dt = positive(dt, "dt")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ToolboxInputError("record_every", f"must be a positive integer, got {record_every!r}")
    # a recorded sample (t, j, x) per record_every steps; the two bodies' noise (or its zeros) per step
    check_run(T, dt, max_steps, what="rotational formation run", step_bytes=8.0 * (NXR + 2) / record_every + 112.0,
              memory_hint="reduce t_final, raise dt or raise record_every")
    n = int(round(T / dt))
    if n < 1 or abs(n * dt - T) > 1e-9 * max(1.0, T):
        raise ToolboxInputError("simulation.dt", f"t_final = {T} is not a whole number of steps dt = {dt}")
    if noise is not None:
        a = noise.samples(n + 1)
        b = dataclasses.replace(noise, seed=noise.seed + 1).samples(n + 1)
        ns = np.ascontiguousarray(np.hstack((a, b)))
        system = system.with_noise(ns, dt)
    else:
        ns = np.zeros((0, 14))
        system = system.with_noise(np.zeros((n + 1, 14)), dt)
    T_, J_, X_, _, cause, kend = _formation_rk4(
        x0, dt, n, int(record_every), system.pl, system.pf, system.Jl, system.Jl_inv, system.Jf, system.Jf_inv,
        system.ref, system.rref, system.dl, system.df, system.known, system.ff, system.gl.sigma, system.gf.sigma,
        ns, system.event_tol, jmax, zeno.jumps)
    sol = fixed_step_solution(T_, J_, X_, cause, t_final=T, dt=dt, n=n, k_end=kend, jmax=jmax, jcap=jmax,
                              zeno_jumps=zeno.jumps, record_every=record_every,
                              noise_seed=None if noise is None else noise.seed)
    if sol.termination is Termination.NONFINITE:
        raise SimulationError(f"rotational formation run: {sol.message}")
    return sol, system


def simulate_formation_attitude(system: FormationAttitudeSystem, q_l0, w_l0, q_rel0, w_rel0, t_final: float, *,
                                h_l0=None, h_f0=None, rtol: float = 1e-9, atol: float = 1e-9, n_samples: int = 2001,
                                check: bool = True, noise: Optional[MeasurementNoise] = None, solver: str = "auto",
                                dt: float = 0.01, record_every: int = 1, jmax: int = 50000,
                                zeno: Optional[ZenoGuard] = None,
                                max_steps: int = DEFAULT_MAX_STEPS) -> FormationAttitudeRun:
    """Simulate the cascade from the leader's inertial state and the follower's *relative* state.

    ``q_rel0 = q_l^* (x) q_f`` and ``w_rel0 = omega_f - R^fb_lb omega_l`` at t0 (Section 6.5.2 gives
    the follower's initial attitude and rate in these relative coordinates).  ``h_l0``/``h_f0``:
    initial h (default: sign of eta~(t0), +1 at 0).  With ``check`` the solution is verified by
    :func:`check_solution` (flows in C, jumps from D with x+ = G(x)); a failure raises.

    ``noise``: Section 2.8.1 measurement noise on both bodies' q and omega (leader seed, follower
    seed + 1), as in :func:`toolbox.formation.sync.simulate_sync`; it needs the fixed-step path.
    ``solver``: ``"auto"`` (event-located RK45 without noise, compiled RK4 at ``dt`` with),
    ``"RK45"`` or ``"RK4"``.  On the RK4 path jumps are decided at the step starts t_k on the state
    measured with noise sample k (held over the step), the engine's RK4 semantics of
    :mod:`toolbox.sim.hybrid`; ``record_every`` decimates flow samples (jumps always recorded).
    The initial h uses the noise-free eta~(t0).  ``jmax``: jspan limit (on the RK4 path also the jump
    record capacity); ``zeno``: :class:`toolbox.sim.hybrid.ZenoGuard` (default 100 jumps within 1e-6 s;
    on the RK4 path ``zeno.jumps`` jumps at one sample time).  ``max_steps``: a run of more than
    ``t_final / dt`` steps (RK45 estimated at ``dt``, as in a scenario file), or one whose record would
    pass the memory cap, is refused before anything is allocated (:func:`toolbox.budget.check_run`).
    """
    ql0 = unit_quaternion(q_l0, "leader.q")
    qr0 = unit_quaternion(q_rel0, "follower.q")
    wl0 = vector(w_l0, "leader.w", 3)
    wr0 = vector(w_rel0, "follower.w", 3)
    T = positive(t_final, "t_final")
    # the budget before any compiled helper runs (the RK4 path checks its record size again)
    rk4 = solver == "RK4" or (solver == "auto" and noise is not None)
    check_run(T, positive(dt, "dt"), max_steps, what="rotational formation run", adaptive=not rk4)
    qf0 = _qmul(ql0, qr0)
    R = _rotation_matrix(qr0).T
    wf0 = wr0 + R @ wl0
    x0 = np.zeros(NXR)
    x0[0:4], x0[4:7], x0[7:11], x0[11:14] = ql0, wl0, qf0, wf0
    x0[14:18] = system.reference.q_d0
    x0[18:22] = system.relative_reference.q_d0
    eta_l = _qmul(_qconj(x0[14:18]), ql0)[0]
    eta_f = _qmul(_qconj(x0[18:22]), qr0)[0]

    def h(v, eta, name):
        if v is None:
            return 1.0 if eta >= 0 else -1.0
        if v not in (1, -1):
            raise ToolboxInputError(name, f"must be +1 or -1, got {v!r}")
        return float(v)

    x0[22] = h(h_l0, eta_l, "leader.h0")
    x0[23] = h(h_f0, eta_f, "follower.h0")
    if noise is not None and not isinstance(noise, MeasurementNoise):
        raise ToolboxInputError("noise", "must be a MeasurementNoise or None")
    if solver == "auto":
        solver = "RK4" if noise is not None else "RK45"
    if solver not in ("RK45", "RK4"):
        raise ToolboxInputError("simulation.solver", f"unknown solver {solver!r}; expected auto, RK45 or RK4")
    if noise is not None and solver != "RK4":
        raise ToolboxInputError("simulation.solver", "measurement noise needs the fixed-step RK4 solver")
    if isinstance(jmax, bool) or int(jmax) != jmax or jmax < 0:
        raise ToolboxInputError("jmax", f"must be a nonnegative integer, got {jmax!r}")
    zeno = zeno if zeno is not None else ZenoGuard()
    if not isinstance(zeno, ZenoGuard):
        raise ToolboxInputError("zeno", "must be a ZenoGuard")
    if solver == "RK4":
        sol, system = _run_rk4(system, x0, T, dt, noise, record_every, int(jmax), zeno, max_steps)
    else:
        sol = simulate_hybrid(system, x0, (0.0, T), (0, int(jmax)), solver="RK45", rtol=rtol, atol=atol,
                              t_eval=np.linspace(0.0, T, int(n_samples)), zeno=zeno, dt=dt, max_steps=max_steps)
    if check:
        check_solution(system, sol, jump_tol=1e-12, raise_on_fail=True)
    return FormationAttitudeRun(system, sol)
