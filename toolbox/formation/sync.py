r"""Section 6.2: attitude synchronization of two rigid bodies (Theorems 6.1 and 6.2).

Problem (6.1)-(6.2): the leader tracks q_d(t), omega_d(t) (Section 3.1) while the follower
synchronizes with it, ``q_l^* (x) q_f -> [+-1, 0]`` and ``omega_f - R^fb_lb omega_l -> 0``;
or, with the alternative relative reference (6.3)-(6.4), ``q'_d(t)^* (x) q -> [+-1, 0]`` and
``omega - omega'_d(t) -> 0`` with ``q = q_l^* (x) q_f`` (2.86) and ``omega = omega_f - R^fb_lb omega_l``
(2.88).

Error variables (Section 6.2): ``q~_s = q_sd^* (x) q_s`` and ``e_sq+- = [1 -+ eta~_s, eps~_s]`` for
s = l, f, so ``T_se^T e_sq = +-eps~_s/2`` (3.6), and ``e_sw = omega_s - R(q~_s)^T omega_sd`` (6.5).
The leader's reference is ``q_ld = q_d``.  The follower's reference is
``q_fd = q_d (x) q'_d`` (identity q'_d: the leader's own reference, the case of (6.1)-(6.2)), with

.. math:: \omega^{fd}_{fd} = R(q'_d)^T\omega_d + \omega'_d,\qquad
          \dot\omega^{fd}_{fd} = R(q'_d)^T\dot\omega_d - S(\omega'_d)R(q'_d)^T\omega_d + \dot\omega'_d .

Laws (every feed-forward and feedback term of a body's own errors is the Chapter 3 kernel
:func:`toolbox.core.laws.law_torque`; only the coupling is added here):

* Theorem 6.1, leader PD+ (3.14) (or (3.15) when the disturbance is unknown), follower (6.6):

  .. math:: \tau_f = J_f\dot\omega_{fd} - S(J_f\omega_f)\omega_{fd}
            - k_{fp}(T_{fe}^T e_{fq} - T_{le}^T e_{lq}) - k_{fd}(e_{fw} - R^{fb}_{lb} e_{lw}) - \tau_{fd}

  Note ``e_fw - R^fb_lb e_lw = omega_f - R^fb_lb omega_l - R^fb_fd omega'_d``: the damping acts on
  the synchronization rate error (6.2)/(6.4) exactly.
* Theorem 6.2, leader sliding (3.17), follower (6.7):

  .. math:: \tau_f = J_f\dot\omega_{fr} - S(J_f\omega_f)\omega_{fr}
            - k_{fq}(T_{fe}^T e_{fq} - T_{le}^T e_{lq}) - k_{fw}(s_f - R^{fb}_{lb} s_l)

  Reading: the OCR prints ``s_f - s_l``; s_l lives in the leader body frame, so we rotate it
  into the follower body frame with R^fb_lb, as (6.6) does with e_lw.  The cascade proof
  (B.252) only needs the interconnection to vanish with the leader state, which holds
  for both readings.
* Tracking follower (Section 6.5.1 comparison): the follower runs the leader's law on its own
  tracking error, with no coupling.

Lyapunov functions.  (B.254): ``V = 1/2 (s_l^T J_l s_l + k_lq e_lq^T e_lq + s_f^T J_f s_f + k_fq
e_fq^T e_fq)``.  Along the disturbance-free Theorem 6.2 loop, with Young's inequality on the
coupling, ``dV/dt <= -(k_fw/2)|s_f|^2 - gamma_f k_fq |T_f e_f|^2 - (c k_lw - k_fw)|s_l|^2
- (c gamma_l k_lq - k_fq^2/k_fw)|T_l e_l|^2`` for ``V_f + c V_l``: the weighted sum never increases
if ``c >= max{k_fw/k_lw, k_fq^2/(k_fw gamma_l k_lq)}`` (:func:`b254_weight`).  For the thesis gains
(k_q = 1, k_w = 2, gamma = 1 for both) c = 1 suffices, i.e. (B.254) itself is nonincreasing.
For Theorem 6.1 the leader's PD+ function has only ``-k_ld |e_lw|^2`` (no attitude term), so no
weighted sum of the two PD+ functions is nonincreasing in general; convergence there rests on
the cascade argument (B.236)-(B.248), which the tests check by simulation.

Functionals (6.29)-(6.30): ``J_q = int eps^T eps dt`` of the synchronization error
``q'_d^* (x) q_l^* (x) q_f`` and ``J_p = int tau_f^T tau_f dt`` (follower torque).
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np
from numba import njit

from ..budget import DEFAULT_MAX_STEPS, check_run
from ..validate import positive, unit_quaternion, vector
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
    LAW_PD,
    LAW_SLIDING,
    P_SIZE,
    disturbance as _disturbance,
    law_torque as _law_torque,
    reference_rate as _reference_rate,
)
from ..control.gains import PDPlusGains, SlidingGains
from ..errors import SimulationError, ToolboxInputError
from ..sim.guard import solve_finite
from ..sim.disturbance import Disturbance
from ..sim.integrate import rk4_run
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference

__all__ = [
    "SyncLaw",
    "FollowerMode",
    "SyncLoop",
    "SyncTrajectory",
    "simulate_sync",
    "chapter6_reference",
    "b254_weight",
    "NX_SYNC",
]

NX_SYNC = 26
# state layout
# 0:4 q_l (q_I,lb)   4:7 omega_l (omega^lb_i,lb)   7:11 q_f   11:14 omega_f
# 14:18 q_d (leader reference, (3.1))   18:22 q'_d (relative reference, (6.3))
# 22 J_q (6.29)  23 J_p follower (6.30)  24 J_p leader  25 int |omega - omega'_d|^2


class SyncLaw(str, Enum):
    """The Section 6.2 law pair: PD+ with (6.6) (Theorem 6.1) or sliding with (6.7) (Theorem 6.2)."""

    PD_PLUS = "pd+"  # leader (3.14)/(3.15), follower (6.6): Theorem 6.1
    SLIDING = "sliding"  # leader (3.16)/(3.17), follower (6.7): Theorem 6.2

    @classmethod
    def parse(cls, v) -> "SyncLaw":
        if isinstance(v, cls):
            return v
        try:
            return cls(v)
        except ValueError:
            raise ToolboxInputError("law", f"unknown law {v!r}; expected 'pd+' or 'sliding'") from None


class FollowerMode(str, Enum):
    """The follower synchronizes ((6.6)/(6.7)) or only tracks its own reference (Section 6.5.1)."""

    SYNC = "sync"  # (6.6)/(6.7)
    TRACK = "track"  # same law as the leader, own tracking error only (Section 6.5.1)

    @classmethod
    def parse(cls, v) -> "FollowerMode":
        if isinstance(v, cls):
            return v
        try:
            return cls(v)
        except ValueError:
            raise ToolboxInputError("follower.mode", f"unknown mode {v!r}; expected 'sync' or 'track'") from None


def chapter6_reference(power: float = 1.0, orbit_period: float = 5928.0, scale: float = 0.1) -> Reference:
    r"""The Section 6.5.1/6.5.2 rate profile, ``c0 = pi / t_o``:

    ``omega_d = 0.1 [-10 c0^p cos(8 c0 t), 48 c0^p sin(16 c0 t), -8 c0^p cos(4 c0 t)]``.

    Reading: the OCR prints the power of c0 as "c3"/"c5"/"cf" (a garbled superscript).  As
    printed (p = 3) the rates are ~1e-10 rad/s, i.e. regulation; p = 1 (default) gives rates
    of the order of the orbit rate.  ``orbit_period`` defaults to the 600 x 750 km orbit of
    Section 2.8.1 (5928 s).
    """
    c0 = math.pi / positive(orbit_period, "orbit_period")
    A = scale * np.array([-10.0, 48.0, -8.0]) * c0**power
    return Reference(amplitude=A, frequency=np.array([8.0, 16.0, 4.0]) * c0,
                     phase=np.array([math.pi / 2, 0.0, math.pi / 2]), name=f"chapter-6 (c0^{power:g})")


def b254_weight(leader: SlidingGains, follower: SlidingGains) -> float:
    """Smallest c with d/dt(V_f + c V_l) <= 0 along the disturbance-free Theorem 6.2 loop (see module doc)."""
    return max(follower.kw / leader.kw, follower.kq**2 / (follower.kw * leader.gamma * leader.kq))


# ---------------------------------------------------------------------------
# compiled closed loop
# ---------------------------------------------------------------------------
@njit(cache=True)
def _meas(q, w, n):
    """Section 2.8.1 measurement of one spacecraft (q itself without noise)."""
    return _measured_q(q, n[0:4]), w + n[4:7]


@njit(cache=True)
def _follower_reference(q_d, qr, wd, wdd, wr, wrd):
    """q_fd = q_d (x) q'_d and its rate/acceleration in F^fd (module doc)."""
    q_fd = _qmul(q_d, qr)
    Rr = _rotation_matrix(qr)
    a = _mtv3(Rr, wd)
    w_fd = a + wr
    wd_fd = _mtv3(Rr, wdd) - np.cross(wr, a) + wrd
    return q_fd, w_fd, wd_fd


@njit(cache=True)
def _sync_torques(t, x, law, pl, pf, c, sl, sf, Jl, Jf, ref, rref, tkl, tkf, mode, nl, nf):
    """(tau_l, tau_f) from the measured states (noise nl, nf added)."""
    ql, wl = _meas(x[0:4], x[4:7], nl)
    qf, wf = _meas(x[7:11], x[11:14], nf)
    q_d = x[14:18]
    qr = x[18:22]
    wd, wdd = _reference_rate(t, ref)
    wr, wrd = _reference_rate(t, rref)
    # law_torque (not the inlined scalar law_torque_s) at both calls: one compiled copy of the law
    tau_l = _law_torque(law, pl, c, sl, Jl, ql, wl, q_d, wd, wdd, tkl)
    q_fd, w_fd, wd_fd = _follower_reference(q_d, qr, wd, wdd, wr, wrd)
    tau_f = _law_torque(law, pf, c, sf, Jf, qf, wf, q_fd, w_fd, wd_fd, tkf)
    if mode != 1:  # synchronizing follower: coupling of (6.6)/(6.7); mode 2: without R^fb_lb
        qtl = _qmul(_qconj(q_d), ql)
        T_l = 0.5 * sl * qtl[1:4]  # T_le^T e_lq (3.6)
        e_lw = wl - _mtv3(_rotation_matrix(qtl), wd)
        u = e_lw + pl[8] * T_l if law == LAW_SLIDING else e_lw  # s_l (sliding) or e_lw (PD+)
        if mode == 0:  # R^fb_lb u; mode 2 leaves u in the leader's frame
            u = _mtv3(_rotation_matrix(_qmul(_qconj(ql), qf)), u)
        tau_f = tau_f + pf[0] * T_l + pf[1] * u
        lim = pf[9]
        for i in range(3):
            tau_f[i] = min(max(tau_f[i], -lim), lim)
    return tau_l, tau_f


@njit(cache=True)
def sync_rhs_tau(t, x, law, pl, pf, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, mode, nl, nf):
    tdl = _disturbance(t, dl)
    tdf = _disturbance(t, df)
    tau_l, tau_f = _sync_torques(t, x, law, pl, pf, c, sl, sf, Jl, Jf, ref, rref, tdl * known, tdf * known, mode, nl, nf)
    wd, wdd = _reference_rate(t, ref)
    wr, wrd = _reference_rate(t, rref)
    dx = np.zeros(26)
    ql = x[0:4]
    wl = x[4:7]
    qf = x[7:11]
    wf = x[11:14]
    dx[0:4] = _kinematics(ql, wl)
    dx[4:7] = _mv3(Jl_inv, tau_l + tdl - np.cross(wl, _mv3(Jl, wl)))
    dx[7:11] = _kinematics(qf, wf)
    dx[11:14] = _mv3(Jf_inv, tau_f + tdf - np.cross(wf, _mv3(Jf, wf)))
    dx[14:18] = _kinematics(x[14:18], wd)
    dx[18:22] = _kinematics(x[18:22], wr)
    q = _qmul(_qconj(ql), qf)  # (2.86)
    qe = _qmul(_qconj(x[18:22]), q)  # (6.3)
    w_rel = wf - _mtv3(_rotation_matrix(q), wl)  # (2.88)
    e_rw = w_rel - _mtv3(_rotation_matrix(qe), wr)
    dx[22] = qe[1] * qe[1] + qe[2] * qe[2] + qe[3] * qe[3]
    dx[23] = _dot3(tau_f, tau_f)
    dx[24] = _dot3(tau_l, tau_l)
    dx[25] = _dot3(e_rw, e_rw)
    return dx, tau_l, tau_f


@njit(cache=True)
def sync_rhs(t, x, law, pl, pf, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, mode, nl, nf):
    return sync_rhs_tau(t, x, law, pl, pf, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, mode, nl, nf)[0]


@njit(cache=True, inline="always")
def held_pair_noise(noise, k, zero):
    """(leader, follower) measurement noise of fixed step ``k``: rows of ``noise`` [q (4), w (3)] each,
    the last row past the end, ``zero`` for both when there is no noise."""
    if noise.shape[0] == 0:
        return zero, zero
    kk = min(k, noise.shape[0] - 1)
    return noise[kk, 0:7], noise[kk, 7:14]


@njit(cache=True, inline="always")
def _sync_model_flow(t, x, k, stage, P):
    """``flow`` of :mod:`toolbox.sim.integrate`: :func:`sync_rhs` with the noise of step k held; no output row."""
    nl, nf = held_pair_noise(P[16], k, P[17])
    dx = sync_rhs(t, x, P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11], P[12], P[13],
                   P[14], P[15], nl, nf)
    return dx, P[18]


@njit(cache=True)
def _sync_rk4(x0, dt, n, rec, law, pl, pf, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, mode, noise):
    """Fixed-step RK4 (ODE4) with noise held over each step (the shared loop
    :func:`toolbox.sim.integrate.rk4_run`); records every rec-th step and the last."""
    P = (law, pl, pf, c, sl, sf, Jl, Jl_inv, Jf, Jf_inv, ref, rref, dl, df, known, mode, noise, np.zeros(7), np.empty(0))
    T, X, _ = rk4_run(_sync_model_flow, x0, 0.0, dt, n, rec, P, 0)
    return T, X


# ---------------------------------------------------------------------------
# user-facing objects
# ---------------------------------------------------------------------------
def _pack(gains, torque_limit=math.inf):
    p = np.zeros(P_SIZE)
    p[9] = torque_limit
    if isinstance(gains, SlidingGains):
        p[0], p[1], p[8] = gains.kq, gains.kw, gains.gamma
        return LAW_SLIDING, p
    if isinstance(gains, PDPlusGains):
        p[0], p[1] = gains.kp, gains.kd
        return LAW_PD, p
    raise ToolboxInputError("gains", f"must be PDPlusGains or SlidingGains, got {type(gains).__name__}")


def _sign(value, field_name, eta0):
    if value in ("shortest", None):
        return 1.0 if eta0 >= 0 else -1.0
    if value in ("+", 1, 1.0):
        return 1.0
    if value in ("-", -1, -1.0):
        return -1.0
    raise ToolboxInputError(field_name, f"must be '+', '-' or 'shortest', got {value!r}")


@dataclass(frozen=True)
class SyncLoop:
    """Two rigid bodies with the Section 6.2 laws.

    ``law``: ``"pd+"`` (Theorem 6.1) or ``"sliding"`` (Theorem 6.2); ``leader_gains`` and
    ``follower_gains`` are :class:`PDPlusGains` (k_p, k_d) or :class:`SlidingGains`
    (k_q, k_w, gamma) accordingly.  ``follower_mode``: ``"sync"`` ((6.6)/(6.7)) or ``"track"``.
    ``reference``: the leader's q_d(t0), omega_d(t); ``relative_reference``: q'_d(t0), omega'_d(t)
    of (6.3)-(6.4) (default identity, i.e. (6.1)-(6.2)).  ``disturbance_known``: the laws cancel
    their body's disturbance ((3.14)/(3.16)) or not ((3.15)/(3.17)).  ``leader_sign`` /
    ``follower_sign``: the equilibrium, ``"+"``, ``"-"`` or ``"shortest"`` (sign of eta~(t0)).
    ``rotate_coupling``: True (default) is (6.6)/(6.7) as printed and as proved (B.239), with
    ``R^fb_lb e_lw`` (``R^fb_lb s_l``); False adds the leader's rate error unrotated, ``k_fd e_lw``.
    The thesis's Table 6.1 numbers are reproduced to 4 digits by the unrotated variant (see
    :mod:`analysis.section_6_5_1`); both satisfy the cascade argument (the interconnection
    vanishes with the leader's errors).
    """

    leader: RigidBody = field(default_factory=RigidBody)
    follower: RigidBody = field(default_factory=RigidBody)
    law: SyncLaw = SyncLaw.PD_PLUS
    leader_gains: object = field(default_factory=lambda: PDPlusGains(1.0, 2.0))
    follower_gains: object = field(default_factory=lambda: PDPlusGains(1.0, 2.0))
    follower_mode: FollowerMode = FollowerMode.SYNC
    reference: Reference = field(default_factory=Reference)
    relative_reference: Reference = field(default_factory=Reference)
    leader_disturbance: Optional[Disturbance] = None
    follower_disturbance: Optional[Disturbance] = None
    disturbance_known: bool = False
    noise: Optional[MeasurementNoise] = None
    leader_sign: object = "shortest"
    follower_sign: object = "shortest"
    torque_limit: float = math.inf
    rotate_coupling: bool = True

    def __post_init__(self):
        object.__setattr__(self, "law", SyncLaw.parse(self.law))
        object.__setattr__(self, "follower_mode", FollowerMode.parse(self.follower_mode))
        for name in ("leader", "follower"):
            if not isinstance(getattr(self, name), RigidBody):
                raise ToolboxInputError(name, "must be a RigidBody")
        want = SlidingGains if self.law is SyncLaw.SLIDING else PDPlusGains
        for name in ("leader_gains", "follower_gains"):
            if not isinstance(getattr(self, name), want):
                raise ToolboxInputError(name, f"law {self.law.value!r} takes {want.__name__}, got {type(getattr(self, name)).__name__}")
        for name in ("reference", "relative_reference"):
            if not isinstance(getattr(self, name), Reference):
                raise ToolboxInputError(name, "must be a Reference")
        for name in ("leader_disturbance", "follower_disturbance"):
            d = getattr(self, name)
            if d is not None and (not isinstance(d, Disturbance) or d.torque is not None):
                raise ToolboxInputError(name, "must be a parametric Disturbance (constant + sinusoid) or None")
        if self.noise is not None and not isinstance(self.noise, MeasurementNoise):
            raise ToolboxInputError("noise", "must be a MeasurementNoise or None")
        if not isinstance(self.disturbance_known, bool):
            raise ToolboxInputError("disturbance_known", "must be true or false")
        if not isinstance(self.rotate_coupling, bool):
            raise ToolboxInputError("follower.rotate_coupling", "must be true or false")
        if self.torque_limit != math.inf:
            object.__setattr__(self, "torque_limit", positive(self.torque_limit, "torque_limit"))

    @property
    def equations(self) -> str:
        if self.law is SyncLaw.PD_PLUS:
            lead = "(3.14)" if self.disturbance_known else "(3.15)"
            fol = "(6.6)" if self.follower_mode is FollowerMode.SYNC else lead
        else:
            lead = "(3.16)" if self.disturbance_known else "(3.17)"
            fol = "(6.7)" if self.follower_mode is FollowerMode.SYNC else lead
        return f"leader {lead}, follower {fol}"

    def _args(self, sl, sf):
        law, pl = _pack(self.leader_gains, self.torque_limit)
        _, pf = _pack(self.follower_gains, self.torque_limit)
        c = np.array([5, 5, 5], dtype=np.int64)
        z12 = np.zeros(12)
        dl = self.leader_disturbance.packed() if self.leader_disturbance is not None else z12
        df = self.follower_disturbance.packed() if self.follower_disturbance is not None else z12
        mode = (0 if self.rotate_coupling else 2) if self.follower_mode is FollowerMode.SYNC else 1
        Jl = np.ascontiguousarray(self.leader.J_B)
        Jf = np.ascontiguousarray(self.follower.J_B)
        return (law, pl, pf, c, float(sl), float(sf), Jl, np.linalg.inv(Jl), Jf, np.linalg.inv(Jf),
                self.reference.packed(), self.relative_reference.packed(), dl, df,
                1.0 if self.disturbance_known else 0.0, mode)


@dataclass(frozen=True)
class SyncTrajectory:
    """Samples of a Section 6.2 run.  ``x``: (N, 26) state (layout in the module source)."""

    loop: SyncLoop
    t: np.ndarray
    x: np.ndarray
    sign_l: float
    sign_f: float

    @property
    def q_l(self):
        return self.x[:, 0:4]

    @property
    def q_f(self):
        return self.x[:, 7:11]

    def _each(self, fn):
        return np.array([fn(k) for k in range(len(self.t))])

    def sync_error(self) -> tuple[np.ndarray, np.ndarray]:
        """(q'_d^* (x) q_l^* (x) q_f (N,4), omega - R omega'_d (N,3)): the errors of (6.1)-(6.4)."""
        ref = self.loop.relative_reference.packed()

        def one(k):
            x = self.x[k]
            q = _qmul(_qconj(x[0:4]), x[7:11])
            qe = _qmul(_qconj(x[18:22]), q)
            w = x[11:14] - _rotation_matrix(q).T @ x[4:7]
            wr, _ = _reference_rate(self.t[k], ref)
            return np.concatenate((qe, w - _rotation_matrix(qe).T @ wr))

        a = self._each(one)
        return a[:, 0:4], a[:, 4:7]

    def tracking_errors(self, body: str = "leader") -> tuple[np.ndarray, np.ndarray]:
        """(q~ (N,4), e_w (N,3)) of the leader (w.r.t. q_d) or the follower (w.r.t. q_fd)."""
        ref = self.loop.reference.packed()
        rref = self.loop.relative_reference.packed()

        def one(k):
            x = self.x[k]
            wd, wdd = _reference_rate(self.t[k], ref)
            if body == "leader":
                qd, w_d = x[14:18], wd
                q, w = x[0:4], x[4:7]
            else:
                wr, wrd = _reference_rate(self.t[k], rref)
                qd, w_d, _ = _follower_reference(x[14:18], x[18:22], wd, wdd, wr, wrd)
                q, w = x[7:11], x[11:14]
            qt = _qmul(_qconj(qd), q)
            return np.concatenate((qt, w - _rotation_matrix(qt).T @ w_d))

        a = self._each(one)
        return a[:, 0:4], a[:, 4:7]

    def torques(self) -> tuple[np.ndarray, np.ndarray]:
        """(tau_l, tau_f) along the run (noise-free evaluation)."""
        args = self.loop._args(self.sign_l, self.sign_f)
        z = np.zeros(7)
        tl = np.empty((len(self.t), 3))
        tf = np.empty((len(self.t), 3))
        for k in range(len(self.t)):
            _, a, b = sync_rhs_tau(float(self.t[k]), self.x[k], *args, z, z)
            tl[k], tf[k] = a, b
        return tl, tf

    def lyapunov_b254(self, c: float = 1.0) -> np.ndarray:
        """V_f + c V_l of (B.254) (sliding loops) or of (B.10) per body (PD+ loops), per sample."""
        ql, el = self.tracking_errors("leader")
        qf, ef = self.tracking_errors("follower")
        Jl, Jf = self.loop.leader.J_B, self.loop.follower.J_B
        gl, gf = self.loop.leader_gains, self.loop.follower_gains
        sl, sf = self.sign_l, self.sign_f
        Tl = 0.5 * sl * ql[:, 1:4]
        Tf = 0.5 * sf * qf[:, 1:4]
        eql = 2.0 * (1.0 - sl * ql[:, 0])
        eqf = 2.0 * (1.0 - sf * qf[:, 0])
        if isinstance(gl, SlidingGains):
            s_l = el + gl.gamma * Tl
            s_f = ef + gf.gamma * Tf
            Vl = 0.5 * (np.einsum("ni,ij,nj->n", s_l, Jl, s_l) + gl.kq * eql)
            Vf = 0.5 * (np.einsum("ni,ij,nj->n", s_f, Jf, s_f) + gf.kq * eqf)
        else:
            Vl = 0.5 * (np.einsum("ni,ij,nj->n", el, Jl, el) + gl.kp * eql)
            Vf = 0.5 * (np.einsum("ni,ij,nj->n", ef, Jf, ef) + gf.kp * eqf)
        return Vf + c * Vl

    def functionals(self) -> dict:
        """(6.29)-(6.30) for the follower, plus the leader's J_p and the relative-rate integral."""
        x = self.x[-1]
        return {"J_q": float(x[22]), "J_p": float(x[23]), "J_p_leader": float(x[24]), "J_w": float(x[25])}

    def metrics(self, settle_deg: float = 1.0) -> dict:
        """The design metrics (:mod:`toolbox.sim.metrics`) on the recorded samples: ``peak_torque``,
        ``peak_torque_axis`` of the follower's torque, ``settling_time`` of the synchronization error
        q_e of (6.1) to ``settle_deg`` (what Theorems 6.1-6.2 drive to zero), and the leader's
        ``peak_torque_leader``."""
        from ..sim.metrics import attitude_metrics

        tl, tf = self.torques()
        qe, _ = self.sync_error()
        out = attitude_metrics(self.t, qe[:, 0], tf, settle_deg)
        out["peak_torque_leader"] = float(np.max(np.linalg.norm(tl, axis=1)))
        return out

    def summary(self) -> dict:
        qe, we = self.sync_error()
        out = {"equations": self.loop.equations, "follower_mode": self.loop.follower_mode.value,
               "t_final": float(self.t[-1]), **self.functionals(),
               "final_sync_attitude_error": float(np.linalg.norm(qe[-1, 1:4])),
               "final_sync_rate_error": float(np.linalg.norm(we[-1])),
               "equilibrium_leader": int(self.sign_l), "equilibrium_follower": int(self.sign_f)}
        return out


def simulate_sync(loop: SyncLoop, q_l0, w_l0, q_f0, w_f0, t_final: float, *, solver: str = "auto",
                  dt: float = 0.01, rtol: float = 1e-9, atol: float = 1e-9, n_samples: int = 2001,
                  record_every: int = 10, max_steps: int = DEFAULT_MAX_STEPS) -> SyncTrajectory:
    """Simulate a :class:`SyncLoop` from the leader and follower states.

    ``solver``: ``"auto"`` (RK4 at ``dt`` with noise, else DOP853), ``"RK45"``, ``"DOP853"`` or
    ``"RK4"`` (compiled, ``record_every`` steps per sample).  ``max_steps``: the budget of
    :func:`pair_budget`, checked before anything is computed.  Raises SimulationError on failure.
    """
    if not isinstance(loop, SyncLoop):
        raise ToolboxInputError("loop", "must be a SyncLoop")
    T, sl, sf, x0 = pair_start(loop, q_l0, w_l0, q_f0, w_f0, t_final, dt, solver, record_every, NX_SYNC, max_steps,
                               "synchronization run")
    t, X, _ = integrate_pair(loop, x0, loop._args(sl, sf), T, _sync_rk4, sync_rhs, solver=solver, dt=dt,
                             rtol=rtol, atol=atol, n_samples=n_samples, record_every=record_every, who="synchronization run")
    return SyncTrajectory(loop, t, X, sl, sf)


def pair_start(loop, q_l0, w_l0, q_f0, w_f0, t_final, dt, solver, record_every, nx, max_steps, who):
    """The validated start of a leader-follower run: ``(T, s_l, s_f, x0)``.

    The states are checked (unit quaternions, 3-vectors, ``t_final > 0``), then the budget
    (:func:`pair_budget`), before anything is computed.  ``x0`` (``nx``) holds q_l, w_l, q_f, w_f,
    q_d(0) and q_fd(0) (the relative reference) in rows 0:22 and zeros after; s_l and s_f are the
    equilibria of the leader and follower errors at t = 0 (``"shortest"``: the sign of eta~(0)).
    """
    ql0 = unit_quaternion(q_l0, "leader.q")
    qf0 = unit_quaternion(q_f0, "follower.q")
    wl0 = vector(w_l0, "leader.w", 3)
    wf0 = vector(w_f0, "follower.w", 3)
    T = positive(t_final, "t_final")
    pair_budget(loop, T, dt, solver, record_every, nx, max_steps, who)
    q_d0 = loop.reference.q_d0
    qr0 = loop.relative_reference.q_d0
    sl = _sign(loop.leader_sign, "leader.equilibrium", _qmul(_qconj(q_d0), ql0)[0])
    sf = _sign(loop.follower_sign, "follower.equilibrium", _qmul(_qconj(_qmul(q_d0, qr0)), qf0)[0])
    x0 = np.zeros(nx)
    x0[0:4], x0[4:7], x0[7:11], x0[11:14], x0[14:18], x0[18:22] = ql0, wl0, qf0, wf0, q_d0, qr0
    return T, sl, sf, x0


def pair_budget(loop, T, dt, solver, record_every, nx, max_steps, who) -> None:
    """The budget of a leader-follower run, before anything is computed (:func:`toolbox.budget.check_run`):
    ``T / dt`` steps past ``max_steps`` (the adaptive solvers estimated at ``dt``, as in a scenario file)
    or, on the RK4 path, its record (``nx`` states every ``record_every`` steps) and both bodies' noise
    past the memory cap are refused."""
    dt = positive(dt, "dt")
    if solver == "RK4" or (solver == "auto" and loop.noise is not None):
        rec = max(1, int(record_every))
        check_run(T, dt, max_steps, what=who, step_bytes=8.0 * (nx + 1) / rec + (112.0 if loop.noise else 0.0),
                  memory_hint="reduce t_final, raise dt or raise record_every")
    else:
        check_run(T, dt, max_steps, what=who, adaptive=True)


def integrate_pair(loop, x0, args, T, rk4, rhs, *, solver, dt, rtol, atol, n_samples, record_every, who):
    """Solver dispatch shared by the leader-follower simulators: (t, X, solver name).

    ``solver="auto"`` is RK4 at ``dt`` with noise, else DOP853.  With noise, the
    leader's samples come from ``loop.noise`` and the follower's from the same
    model seeded ``seed + 1``, each held over a step.  ``rk4(x0, dt, n, rec, *args,
    noise)`` and ``rhs(t, x, *args, n_l, n_f)`` are the compiled kernels.  The callers
    check the run's budget first (:func:`pair_budget`).
    """
    if solver == "auto":
        solver = "RK4" if loop.noise is not None else "DOP853"
    if loop.noise is not None and solver != "RK4":
        raise ToolboxInputError("simulation.solver", "measurement noise needs the fixed-step RK4 solver")
    if solver == "RK4":
        dt = positive(dt, "dt")
        n = int(round(T / dt))
        if n < 1:
            raise ToolboxInputError("simulation.dt", "must be smaller than t_final")
        if loop.noise is not None:
            a = loop.noise.samples(n)
            b = dataclasses.replace(loop.noise, seed=loop.noise.seed + 1).samples(n)
            noise = np.ascontiguousarray(np.hstack((a, b)))
        else:
            noise = np.zeros((0, 14))
        t, X = rk4(x0, dt, n, max(1, int(record_every)), *args, noise)
        if not np.all(np.isfinite(X)):
            raise SimulationError(f"{who}: non-finite state; reduce dt")
        return t, X, "RK4"
    if solver not in ("RK45", "DOP853"):
        raise ToolboxInputError("simulation.solver", f"unknown solver {solver!r}; expected auto, RK45, DOP853, RK4")
    z = np.zeros(7)
    sol = solve_finite(who, lambda t, x: rhs(t, x, *args, z, z), (0.0, T), x0, method=solver, rtol=rtol, atol=atol,
                    t_eval=np.linspace(0.0, T, int(n_samples)))
    if not sol.success:
        raise SimulationError(f"{who}: integrator failed: {sol.message}")
    if not np.all(np.isfinite(sol.y)):
        raise SimulationError(f"{who}: non-finite state")
    return sol.t, sol.y.T.copy(), solver
