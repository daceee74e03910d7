r"""Future work 9.2.2: velocity-free (output-feedback) attitude synchronization of two rigid bodies.

The thesis proposes (Section 9.2.2) to extend the synchronizing laws to output feedback "utilizing
the results presented in Section 4.3 for the leader and a similar control structure for the
follower".  This module builds that structure on the Section 6.2 problem (6.1)-(6.4) with the
constant-gain controller-observer of Corollary 3.2, (3.30)-(3.32), for *both* bodies: each body
measures its attitude q only (no rate gyro) and reconstructs its own rate.  It is a
**demonstration by simulation; no stability proof is claimed** (see "What a proof would need").

Leader (Corollary 3.2, the kernel :func:`toolbox.control.observer.output_feedback_law`, unchanged):

.. math:: \tau_l = J_l a_{ld} - S(J_l\hat\omega_l)\omega_{ld} - k_{lp} T_{le}^T e_{lq} - k_{ld}(\hat\omega_l - \omega_{ld}),
          \quad \dot z_l = a_{ld} + J_l^{-1}[l_{lp} T_{le,e}^T e_{le,q} - k_{lp}T_{le}^T e_{lq}],
          \quad \hat\omega_l = z_l + 2 J_l^{-1} l_{ld} T_{le,e}^T e_{le,q}

(``leader_feedback = "state"`` replaces it by the PD+ law (3.15) with a measured rate, i.e. a
gyro on the leader only.)

Follower, the same structure with the synchronizing terms of (6.6) computed from estimates.  The
follower's own part is the same kernel evaluated on its tracking error to q_fd = q_d (x) q'_d
(reference rates of :mod:`.sync`); to it we add the (6.6) coupling with the leader's *estimated*
rate error ``e^_lw = w^_l - R(q~_l)^T w_d`` (communicated by the leader, as e_lw is in (6.6)):

.. math:: \tau_f = \tau_f^{(3.30)} + k_{fp} T_{le}^T e_{lq} + k_{fd} R^{fb}_{lb}\hat e_{lw}
          = J_f a_{fd} - S(J_f\hat\omega_f)\omega_{fd} - k_{fp}(T_{fe}^Te_{fq} - T_{le}^Te_{lq})
            - k_{fd}(\hat e_{fw} - R^{fb}_{lb}\hat e_{lw}),

.. math:: \dot z_f = a_{fd} + J_f^{-1}[l_{fp}T_{fe,e}^Te_{fe,q} - k_{fp}(T_{fe}^Te_{fq} - T_{le}^Te_{lq})],
          \qquad \hat\omega_f = z_f + 2J_f^{-1}l_{fd}T_{fe,e}^Te_{fe,q} .

Reading ("the same structure"): in (3.30)-(3.31) the proportional term k_p T^T e_q appears in both
the law and the observer and the damping k_d(w^ - w_d) in the law only.  We keep that split for the
synchronizing errors: the attitude coupling ``k_fp T_le^T e_lq`` enters z_f (so it cancels in the
follower's observer error, as k_p T^T e_q does in (B.203)); the rate coupling enters tau_f only.
R^fb_lb = R(q_lm^* (x) q_fm)^T is computed from the two measured attitudes.
``follower_mode = "track"`` drops the coupling (the follower runs (3.30)-(3.32) on its own error).

What a proof would need (not given here)
-----------------------------------------
* A cascade argument in the spirit of (B.236)-(B.248): the leader subsystem (plant + observer) is
  Corollary 3.2 itself (UAS on the set where Assumption 3.5 holds); the follower subsystem with the
  leader at rest is again Corollary 3.2 on the synchronization errors; the interconnection
  ``k_fp T_le^T e_lq + k_fd R^fb_lb e^_lw`` and the leader's observer error must be shown to vanish
  with the leader's state and to grow at most linearly in the follower's state (the rotation
  R^fb_lb is bounded, so the growth condition holds; integrability of the leader's errors follows
  from its exponential convergence on compact sets).
* An Assumption 3.5-like bound for *both* observers: eta_eb >= delta > 0 for all t for leader and
  follower (or the hybrid observer reset (4.33)/(4.35)/(4.38) of Section 4.3 to enforce it), with
  the bound (B.235) on l_p at resets; the tests record min eta_eb along the runs.
* Gain conditions as in (B.133) for each body: l_d eta_eb > k_d plus the rate-bound terms of the
  cross terms S(J w^) w_d and S(w) J w, now with the leader's rates entering the follower's through
  R^fb_lb and the reference rate omega_fd; and a condition making the follower's observer error
  robust to the communicated estimate e^_lw (the k_fd R e^_lw term enters the follower's tracking
  dynamics, not its observer error, in the reading above).
* With measurement noise (Section 2.8.1, attitude only) only ultimate boundedness can be expected
  (the tests measure a bounded residual, not convergence).

Comparison: :func:`state_feedback_pair` builds the Theorem 6.1 :class:`toolbox.formation.sync.SyncLoop`
with the same kp, kd (rates measured), for the J_q (6.29) / J_p (6.30) comparison.

State (``NX_OF = 42``): 0:4 q_l, 4:7 omega_l, 7:11 q_f, 11:14 omega_f, 14:18 q_d, 18:22 q'_d,
22:26 q_le (leader estimate), 26:29 z_l, 29:33 q_fe, 33:36 z_f, 36 J_q (6.29), 37 J_p follower
(6.30), 38 J_p leader, 39 int |omega - omega'_d|^2, 40 int |omega_l - w^_l|^2, 41 int |omega_f - w^_f|^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np
from numba import njit

from ..budget import DEFAULT_MAX_STEPS
from ..validate import unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..core.quaternion import (
    kinematics as _kinematics,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..core.vec3 import dot3 as _dot3, mtv3 as _mtv3, mv3 as _mv3
from ..core.laws import (
    LAW_PD,
    disturbance as _disturbance,
    law_torque_s as _law_torque_s,
    reference_rate as _reference_rate,
)
from ..control.gains import PDPlusGains
from ..control.observer import OutputFeedbackGains, output_feedback_law as _of_law
from ..errors import ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.integrate import rk4_run
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference
from .sync import (FollowerMode, SyncLoop, _follower_reference, _meas, _pack, held_pair_noise, integrate_pair,
                   pair_start)

__all__ = [
    "LeaderFeedback",
    "OutputFeedbackSyncLoop",
    "OutputFeedbackSyncTrajectory",
    "simulate_output_feedback_sync",
    "state_feedback_pair",
    "NX_OF",
]

NX_OF = 42


class LeaderFeedback(str, Enum):
    """What the leader of the velocity-free synchronization measures: attitude only (Corollary 3.2) or also rate."""

    OUTPUT = "output"  # Corollary 3.2, (3.30)-(3.32): no rate gyro
    STATE = "state"  # PD+ (3.15) with the measured rate

    @classmethod
    def parse(cls, v) -> "LeaderFeedback":
        if isinstance(v, cls):
            return v
        try:
            return cls(v)
        except ValueError:
            raise ToolboxInputError("leader.feedback", f"unknown feedback {v!r}; expected 'output' or 'state'") from None


# ---------------------------------------------------------------------------
# compiled closed loop
# ---------------------------------------------------------------------------
@njit(cache=True)
def _of_sync_terms(t, x, gl, gf, ppd, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, leader_of, couple, nl, nf):
    """(tau_l, tau_f, zl_dot, qle_dot, zf_dot, qfe_dot, w^_l, w^_f) from the measured attitudes.

    gl, gf: (kp, kd, lp, ld); ppd: packed PD+ gains of a state-feedback leader.
    """
    qlm, wlm = _meas(x[0:4], x[4:7], nl)
    qfm, _ = _meas(x[7:11], x[11:14], nf)
    q_d = x[14:18]
    qr = x[18:22]
    wd, wdd = _reference_rate(t, ref)
    wr, wrd = _reference_rate(t, rref)
    zero3 = np.zeros(3)
    if leader_of:
        tau_l, zl_dot, qle_dot, wh_l = _of_law(qlm, q_d, wd, wdd, x[22:26], x[26:29], sl, gl[0], gl[1], gl[2], gl[3],
                                              0.0, 0.0, 0.0, Jl, Jl_inv)
    else:
        a = _law_torque_s(LAW_PD, ppd, c, sl, Jl, qlm[0], qlm[1], qlm[2], qlm[3], wlm[0], wlm[1], wlm[2],
                          q_d[0], q_d[1], q_d[2], q_d[3], wd[0], wd[1], wd[2], wdd[0], wdd[1], wdd[2], 0.0, 0.0, 0.0)
        tau_l = np.array([a[0], a[1], a[2]])
        zl_dot = zero3
        qle_dot = np.zeros(4)
        wh_l = wlm
    q_fd, w_fd, wd_fd = _follower_reference(q_d, qr, wd, wdd, wr, wrd)
    tau_f, zf_dot, qfe_dot, wh_f = _of_law(qfm, q_fd, w_fd, wd_fd, x[29:33], x[33:36], sf, gf[0], gf[1], gf[2], gf[3],
                                          0.0, 0.0, 0.0, Jf, Jf_inv)
    if couple:  # the (6.6) coupling from the leader's measured attitude and estimated rate
        qtl = _qmul(_qconj(q_d), qlm)
        T_l = 0.5 * sl * qtl[1:4]  # T_le^T e_lq (3.6)
        e_lw = wh_l - _mtv3(_rotation_matrix(qtl), wd)
        R_lf = _rotation_matrix(_qmul(_qconj(qlm), qfm))  # R^lb_fb; R^fb_lb v = mtv3(R_lf, v)
        tau_f = tau_f + gf[0] * T_l + gf[1] * _mtv3(R_lf, e_lw)
        zf_dot = zf_dot + _mv3(Jf_inv, gf[0] * T_l)
    return tau_l, tau_f, zl_dot, qle_dot, zf_dot, qfe_dot, wh_l, wh_f


@njit(cache=True)
def _of_sync_rhs(t, x, gl, gf, ppd, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, leader_of, couple, nl, nf):
    tau_l, tau_f, zl_dot, qle_dot, zf_dot, qfe_dot, wh_l, wh_f = _of_sync_terms(
        t, x, gl, gf, ppd, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, leader_of, couple, nl, nf)
    tdl = _disturbance(t, dl)
    tdf = _disturbance(t, df)
    wd, _ = _reference_rate(t, ref)
    wr, _ = _reference_rate(t, rref)
    dx = np.zeros(42)
    ql, wl, qf, wf = x[0:4], x[4:7], x[7:11], x[11:14]
    dx[0:4] = _kinematics(ql, wl)
    dx[4:7] = _mv3(Jl_inv, tau_l + tdl - np.cross(wl, _mv3(Jl, wl)))
    dx[7:11] = _kinematics(qf, wf)
    dx[11:14] = _mv3(Jf_inv, tau_f + tdf - np.cross(wf, _mv3(Jf, wf)))
    dx[14:18] = _kinematics(x[14:18], wd)
    dx[18:22] = _kinematics(x[18:22], wr)
    dx[22:26] = qle_dot
    dx[26:29] = zl_dot
    dx[29:33] = qfe_dot
    dx[33:36] = zf_dot
    q = _qmul(_qconj(ql), qf)  # (2.86)
    qe = _qmul(_qconj(x[18:22]), q)  # (6.3)
    w_rel = wf - _mtv3(_rotation_matrix(q), wl)  # (2.88)
    e_rw = w_rel - _mtv3(_rotation_matrix(qe), wr)
    dx[36] = qe[1] * qe[1] + qe[2] * qe[2] + qe[3] * qe[3]
    dx[37] = _dot3(tau_f, tau_f)
    dx[38] = _dot3(tau_l, tau_l)
    dx[39] = _dot3(e_rw, e_rw)
    el = wl - wh_l
    ef = wf - wh_f
    dx[40] = _dot3(el, el) if leader_of else 0.0
    dx[41] = _dot3(ef, ef)
    return dx


@njit(cache=True, inline="always")
def _of_model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: :func:`_of_sync_rhs` with the noise of step k held; no output row."""
    nl, nf = held_pair_noise(P[16], k, P[17])
    dx = _of_sync_rhs(t, x, P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11], P[12], P[13],
                      P[14], P[15], nl, nf)
    return dx, P[18]


@njit(cache=True)
def _of_sync_rk4(x0, dt, n, rec, gl, gf, ppd, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, leader_of, couple,
                 noise):
    """Fixed-step RK4 (ODE4), the noise sample of step k held over the step (the shared loop
    :func:`toolbox.sim.integrate.rk4_run`); records every rec-th step and the last."""
    P = (gl, gf, ppd, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, leader_of, couple, noise, np.zeros(7),
         np.empty(0))
    T, X, _ = rk4_run(_of_model_flow, x0, 0.0, dt, n, rec, P, 0)
    return T, X


# ---------------------------------------------------------------------------
# user-facing objects
# ---------------------------------------------------------------------------
def _default_gains():
    # Table 6.1's kp = 1, kd = 2 with the Section 4.4.3 observer gains l_p = 40, l_d = 25
    return OutputFeedbackGains(kp=1.0, kd=2.0, lp=40.0, ld=25.0)


@dataclass(frozen=True)
class OutputFeedbackSyncLoop:
    """Two rigid bodies, attitude measured only: Corollary 3.2 leader + the synchronizing follower (module doc).

    ``leader_gains`` / ``follower_gains``: :class:`toolbox.control.observer.OutputFeedbackGains`
    (kp, kd, lp, ld; default 1, 2, 40, 25).  ``leader_feedback``: ``"output"`` (default; no gyros
    at all) or ``"state"`` (the leader runs PD+ (3.15) on a measured rate with its kp, kd; lp, ld
    unused).  ``follower_mode``: ``"sync"`` (coupling of (6.6) from estimates) or ``"track"``.
    ``reference`` / ``relative_reference``: q_d, omega_d(t) and q'_d, omega'_d(t) as in
    :class:`toolbox.formation.sync.SyncLoop`.  Disturbances are never cancelled (the observer laws
    have no tau_d term).  ``noise``: Section 2.8.1 noise; with output feedback only its attitude
    part reaches the laws (the state-feedback leader also sees the rate part).
    ``leader_sign`` / ``follower_sign``: ``"+"``, ``"-"`` or ``"shortest"``.
    """

    leader: RigidBody = field(default_factory=RigidBody)
    follower: RigidBody = field(default_factory=RigidBody)
    leader_gains: OutputFeedbackGains = field(default_factory=_default_gains)
    follower_gains: OutputFeedbackGains = field(default_factory=_default_gains)
    leader_feedback: LeaderFeedback = LeaderFeedback.OUTPUT
    follower_mode: FollowerMode = FollowerMode.SYNC
    reference: Reference = field(default_factory=Reference)
    relative_reference: Reference = field(default_factory=Reference)
    leader_disturbance: Optional[Disturbance] = None
    follower_disturbance: Optional[Disturbance] = None
    noise: Optional[MeasurementNoise] = None
    leader_sign: object = "shortest"
    follower_sign: object = "shortest"

    def __post_init__(self):
        object.__setattr__(self, "leader_feedback", LeaderFeedback.parse(self.leader_feedback))
        object.__setattr__(self, "follower_mode", FollowerMode.parse(self.follower_mode))
        for name in ("leader", "follower"):
            if not isinstance(getattr(self, name), RigidBody):
                raise ToolboxInputError(name, "must be a RigidBody")
        for name in ("leader_gains", "follower_gains"):
            g = getattr(self, name)
            if not isinstance(g, OutputFeedbackGains):
                raise ToolboxInputError(name, f"must be OutputFeedbackGains (Corollary 3.2), got {type(g).__name__}")
        for name in ("reference", "relative_reference"):
            if not isinstance(getattr(self, name), Reference):
                raise ToolboxInputError(name, "must be a Reference")
        for name in ("leader_disturbance", "follower_disturbance"):
            d = getattr(self, name)
            if d is not None and (not isinstance(d, Disturbance) or d.torque is not None):
                raise ToolboxInputError(name, "must be a parametric Disturbance (constant + sinusoid) or None")
        if self.noise is not None and not isinstance(self.noise, MeasurementNoise):
            raise ToolboxInputError("noise", "must be a MeasurementNoise or None")

    @property
    def equations(self) -> str:
        lead = "(3.30)-(3.32)" if self.leader_feedback is LeaderFeedback.OUTPUT else "(3.15)"
        fol = "(6.6) on (3.30)-(3.32) estimates" if self.follower_mode is FollowerMode.SYNC else "(3.30)-(3.32)"
        return f"leader {lead}, follower {fol}"

    def _args(self, sl, sf):
        g = self.leader_gains
        gl = np.array([g.kp, g.kd, g.lp, g.ld])
        g = self.follower_gains
        gf = np.array([g.kp, g.kd, g.lp, g.ld])
        _, ppd = _pack(PDPlusGains(self.leader_gains.kp, self.leader_gains.kd))
        c = np.array([5, 5, 5], dtype=np.int64)
        z12 = np.zeros(12)
        dl = self.leader_disturbance.packed() if self.leader_disturbance is not None else z12
        df = self.follower_disturbance.packed() if self.follower_disturbance is not None else z12
        Jl = np.ascontiguousarray(self.leader.J_B)
        Jf = np.ascontiguousarray(self.follower.J_B)
        return (gl, gf, ppd, c, float(sl), float(sf), Jl, np.linalg.inv(Jl), Jf, np.linalg.inv(Jf),
                self.reference.packed(), self.relative_reference.packed(), dl, df,
                self.leader_feedback is LeaderFeedback.OUTPUT, self.follower_mode is FollowerMode.SYNC)


def state_feedback_pair(loop: OutputFeedbackSyncLoop, *, rotate_coupling: bool = True) -> SyncLoop:
    """The Theorem 6.1 state-feedback pair with the same bodies, kp, kd, references, disturbances, noise and signs."""
    return SyncLoop(leader=loop.leader, follower=loop.follower, law="pd+",
                    leader_gains=PDPlusGains(loop.leader_gains.kp, loop.leader_gains.kd),
                    follower_gains=PDPlusGains(loop.follower_gains.kp, loop.follower_gains.kd),
                    follower_mode=loop.follower_mode.value, reference=loop.reference,
                    relative_reference=loop.relative_reference, leader_disturbance=loop.leader_disturbance,
                    follower_disturbance=loop.follower_disturbance, disturbance_known=False, noise=loop.noise,
                    leader_sign=loop.leader_sign, follower_sign=loop.follower_sign, rotate_coupling=rotate_coupling)


@dataclass(frozen=True)
class OutputFeedbackSyncTrajectory:
    """Samples of an :class:`OutputFeedbackSyncLoop` run; ``x``: (N, 42), layout in the module doc."""

    loop: OutputFeedbackSyncLoop
    t: np.ndarray
    x: np.ndarray
    sign_l: float
    sign_f: float
    solver: str = "DOP853"

    def sync_error(self) -> tuple[np.ndarray, np.ndarray]:
        """(q'_d^* (x) q_l^* (x) q_f (N,4), omega - R omega'_d (N,3)): the errors of (6.1)-(6.4)."""
        ref = self.loop.relative_reference.packed()
        out = np.empty((len(self.t), 7))
        for k, x in enumerate(self.x):
            q = _qmul(_qconj(x[0:4]), x[7:11])
            qe = _qmul(_qconj(x[18:22]), q)
            w = x[11:14] - _rotation_matrix(q).T @ x[4:7]
            wr, _ = _reference_rate(float(self.t[k]), ref)
            out[k, 0:4] = qe
            out[k, 4:7] = w - _rotation_matrix(qe).T @ wr
        return out[:, 0:4], out[:, 4:7]

    def estimation_errors(self, body: str = "follower") -> tuple[np.ndarray, np.ndarray]:
        """(eta_eb (N,), omega - w^ (N,3)) of one body's observer, evaluated on the true attitude.

        The leader of a ``leader_feedback = "state"`` loop has no observer: ValueError.
        """
        if body == "leader":
            if self.loop.leader_feedback is not LeaderFeedback.OUTPUT:
                raise ValueError("the state-feedback leader has no observer")
            iq, iw, ie, iz, g, J = 0, 4, 22, 26, self.loop.leader_gains, self.loop.leader.J_B
        elif body == "follower":
            iq, iw, ie, iz, g, J = 7, 11, 29, 33, self.loop.follower_gains, self.loop.follower.J_B
        else:
            raise ToolboxInputError("body", f"must be 'leader' or 'follower', got {body!r}")
        J_inv = np.linalg.inv(J)
        eta = np.empty(len(self.t))
        e = np.empty((len(self.t), 3))
        for k, x in enumerate(self.x):
            qeb = _qmul(_qconj(x[ie:ie + 4]), x[iq:iq + 4])
            w_hat = x[iz:iz + 3] + g.ld * (J_inv @ qeb[1:4])  # (3.32): 2 l_d J^-1 (eps_eb / 2)
            eta[k] = qeb[0] / np.linalg.norm(qeb)
            e[k] = x[iw:iw + 3] - w_hat
        return eta, e

    def torques(self) -> tuple[np.ndarray, np.ndarray]:
        """(tau_l, tau_f) along the run (noise-free evaluation)."""
        args = self.loop._args(self.sign_l, self.sign_f)
        z = np.zeros(7)
        tl = np.empty((len(self.t), 3))
        tf = np.empty((len(self.t), 3))
        a = args[:12] + args[14:]
        for k in range(len(self.t)):
            r = _of_sync_terms(float(self.t[k]), self.x[k], *a, z, z)
            tl[k], tf[k] = r[0], r[1]
        return tl, tf

    def functionals(self) -> dict:
        """(6.29)-(6.30) for the follower, the leader's J_p, the relative-rate integral and the observer-error integrals."""
        x = self.x[-1]
        out = {"J_q": float(x[36]), "J_p": float(x[37]), "J_p_leader": float(x[38]), "J_w": float(x[39]),
               "J_eq_follower": float(x[41])}
        if self.loop.leader_feedback is LeaderFeedback.OUTPUT:
            out["J_eq_leader"] = float(x[40])
        return out

    def summary(self) -> dict:
        qe, we = self.sync_error()
        eta_f, ef = self.estimation_errors("follower")
        out = {"equations": self.loop.equations, "feedback": "output",
               "leader_feedback": self.loop.leader_feedback.value, "follower_mode": self.loop.follower_mode.value,
               "t_final": float(self.t[-1]), "solver": self.solver, **self.functionals(),
               "final_sync_attitude_error": float(np.linalg.norm(qe[-1, 1:4])),
               "final_sync_rate_error": float(np.linalg.norm(we[-1])),
               "final_follower_estimation_error": float(np.linalg.norm(ef[-1])),
               "min_eta_eb_follower": float(eta_f.min()),
               "equilibrium_leader": int(self.sign_l), "equilibrium_follower": int(self.sign_f)}
        if self.loop.leader_feedback is LeaderFeedback.OUTPUT:
            eta_l, el = self.estimation_errors("leader")
            out["final_leader_estimation_error"] = float(np.linalg.norm(el[-1]))
            out["min_eta_eb_leader"] = float(eta_l.min())
        return out


def simulate_output_feedback_sync(loop: OutputFeedbackSyncLoop, q_l0, w_l0, q_f0, w_f0, t_final: float, *,
                                  q_le0=None, z_l0=None, q_fe0=None, z_f0=None, solver: str = "auto",
                                  dt: float = 0.01, rtol: float = 1e-9, atol: float = 1e-9, n_samples: int = 2001,
                                  record_every: int = 10,
                                  max_steps: int = DEFAULT_MAX_STEPS) -> OutputFeedbackSyncTrajectory:
    """Simulate an :class:`OutputFeedbackSyncLoop` from the true states and the observers' initial states.

    ``q_le0``/``q_fe0``: initial attitude estimates (default the true q(t0)); ``z_l0``/``z_f0``:
    initial z (default 0, so the initial rate estimates are 0 and the observer errors are -omega(t0)).
    ``solver``: ``"auto"`` (RK4 at ``dt`` with noise, else DOP853), ``"RK45"``, ``"DOP853"``, ``"RK4"``.
    ``max_steps``: the budget of :func:`toolbox.formation.sync.pair_budget`, checked before anything is computed.
    Raises SimulationError on failure or a non-finite state.
    """
    if not isinstance(loop, OutputFeedbackSyncLoop):
        raise ToolboxInputError("loop", "must be an OutputFeedbackSyncLoop")
    T, sl, sf, x0 = pair_start(loop, q_l0, w_l0, q_f0, w_f0, t_final, dt, solver, record_every, NX_OF, max_steps,
                               "output-feedback synchronization run")
    x0[22:26] = x0[0:4] if q_le0 is None else unit_quaternion(q_le0, "leader.q_e0")
    x0[26:29] = 0.0 if z_l0 is None else vector(z_l0, "leader.z0", 3)
    x0[29:33] = x0[7:11] if q_fe0 is None else unit_quaternion(q_fe0, "follower.q_e0")
    x0[33:36] = 0.0 if z_f0 is None else vector(z_f0, "follower.z0", 3)
    t, X, used = integrate_pair(loop, x0, loop._args(sl, sf), T, _of_sync_rk4, _of_sync_rhs, solver=solver, dt=dt,
                                rtol=rtol, atol=atol, n_samples=n_samples, record_every=record_every,
                                who="output-feedback synchronization run")
    return OutputFeedbackSyncTrajectory(loop, t, X, sl, sf, used)
