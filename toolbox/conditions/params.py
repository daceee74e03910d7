r"""Frozen, validated inputs of the gain-condition checks: :class:`Bounds` and the gains of the
Chapter 6 cascade and Chapter 8 NSB conditions.

The attitude laws' gains are the simulator's own classes, defined once next to their laws
and re-exported here: :class:`OutputFeedbackGains` and :class:`ExpOutputFeedbackGains`
(:mod:`toolbox.control.observer`, (3.27)-(3.32)), :class:`HybridPDGains`,
:class:`HybridSlidingGains` (:mod:`toolbox.control.hybrid`, (4.9)-(4.17)) and
:class:`HybridOutputFeedbackGains` ((4.29)-(4.38)).

Symbols (thesis Assumptions 3.2-3.5): ``beta_w = sup |w_d|`` (``w_d``),
``beta_w_dot = sup |w_d_dot|`` (``w_d_dot``), ``beta_d = sup |tau_d|`` (``disturbance``),
``Delta`` (``delta_w``, the operating region ``|e_w| <= Delta``), ``beta_J`` / ``j_m, j_M``
(the extreme eigenvalues of the inertia, (3.9)), ``delta_q`` (Assumption 3.5,
``eta_e >= delta_q``; ``eta_e_min``), ``A_z`` (``z_max``, the observer-state bound of (B.235)).
"""

from __future__ import annotations

import dataclasses

from dataclasses import dataclass, field, fields
from typing import Optional

import numpy as np

from ..validate import finite_float, inertia as _inertia, nonnegative, positive
from ..control.hybrid import HybridPDGains, HybridSlidingGains
from ..control.observer import ExpOutputFeedbackGains, HybridOutputFeedbackGains, OutputFeedbackGains
from ..errors import ToolboxInputError

__all__ = [
    "Bounds",
    "OutputFeedbackGains",
    "ExpOutputFeedbackGains",
    "HybridPDGains",
    "HybridSlidingGains",
    "HybridOutputFeedbackGains",
    "CascadeGains",
    "HybridFormationGains",
    "NSBGains",
]

_DEFAULT_J = (4.35, 4.33, 3.664)


@dataclass(frozen=True)
class Bounds:
    """Assumed bounds of a theorem (Assumptions 3.2-3.5) and its operating region.

    ``inertia``: the spacecraft inertia (3 principal moments or 3x3, SPD).  ``j_bounds``
    optionally widens it to an uncertainty interval ``j_m I <= J <= j_M I`` (Assumption 3.3);
    by default ``(j_m, j_M)`` are the extreme eigenvalues of ``inertia``.
    ``residual``: optional required residual radius delta* (the theorems' "for any delta").
    """

    w_d: float = 0.0
    w_d_dot: float = 0.0
    disturbance: float = 0.0
    delta_w: float = 1.0
    inertia: np.ndarray = field(default_factory=lambda: np.diag(_DEFAULT_J))
    j_bounds: Optional[tuple] = None
    eta_e_min: float = 0.5
    z_max: Optional[float] = None
    residual: Optional[float] = None
    force: float = 0.0
    pos_err: float = 1.0
    vel_err: float = 0.1
    task_err: float = 1.0

    def __post_init__(self):
        for n in ("force", "pos_err", "vel_err", "task_err"):
            object.__setattr__(self, n, nonnegative(getattr(self, n), f"bounds.{n}"))
        object.__setattr__(self, "w_d", nonnegative(self.w_d, "bounds.w_d"))
        object.__setattr__(self, "w_d_dot", nonnegative(self.w_d_dot, "bounds.w_d_dot"))
        object.__setattr__(self, "disturbance", nonnegative(self.disturbance, "bounds.disturbance"))
        d = finite_float(self.delta_w, "bounds.delta_w")
        if not d > 0.0:
            raise ToolboxInputError("bounds.delta_w", f"the operating region |e_w| <= Delta needs Delta > 0, got {d}")
        object.__setattr__(self, "delta_w", d)
        J = _inertia(self.inertia, "spacecraft.inertia")
        J.setflags(write=False)
        object.__setattr__(self, "inertia", J)
        lam = np.linalg.eigvalsh(J)
        object.__setattr__(self, "_eig", (float(lam[0]), float(lam[-1])))
        if self.j_bounds is not None:
            try:
                jm, jM = (float(x) for x in self.j_bounds)
            except (TypeError, ValueError):
                raise ToolboxInputError("bounds.j_bounds", "must be a pair (j_m, j_M)") from None
            jm = positive(jm, "bounds.j_bounds[0]")
            if not (jm <= lam[0] and jM >= lam[-1]):
                raise ToolboxInputError(
                    "bounds.j_bounds", f"must bracket the inertia eigenvalues [{lam[0]:.6g}, {lam[-1]:.6g}], got ({jm}, {jM})"
                )
            object.__setattr__(self, "j_bounds", (jm, jM))
        e = finite_float(self.eta_e_min, "bounds.eta_e_min")
        if not 0.0 < e < 1.0:
            raise ToolboxInputError("bounds.eta_e_min", f"Assumption 3.5 needs 0 < delta_q < 1, got {e}")
        object.__setattr__(self, "eta_e_min", e)
        if self.z_max is not None:
            object.__setattr__(self, "z_max", nonnegative(self.z_max, "bounds.z_max"))
        if self.residual is not None:
            object.__setattr__(self, "residual", positive(self.residual, "bounds.residual"))

    @property
    def j_m(self) -> float:
        return self.j_bounds[0] if self.j_bounds else self._eig[0]

    @property
    def j_M(self) -> float:
        """beta_J of (3.9) and (B.134): ||S(J a) b|| <= j_M |a||b|."""
        return self.j_bounds[1] if self.j_bounds else self._eig[1]

    @property
    def A_bar(self) -> float:
        """Bound on |w| = |e_w + w_d|: Delta + beta_w (text after (B.87))."""
        return self.delta_w + self.w_d

    @property
    def A_z(self) -> float:
        """Observer-state bound A_z of (B.235); default Delta + beta_w (z tracks w)."""
        return self.A_bar if self.z_max is None else self.z_max

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "inertia"}
        d["inertia"] = np.asarray(self.inertia).tolist()
        d["j_m"], d["j_M"] = self.j_m, self.j_M
        return d


def _pos(obj, names):
    for n in names:
        object.__setattr__(obj, n, positive(getattr(obj, n), n))


@dataclass(frozen=True)
class CascadeGains:
    """Leader-follower gains (Chapter 6).

    Attitude (Theorems 6.1/6.2): leader ``kp, kd`` ((3.14); read as ``kq, kw`` of (3.17) in 6.2,
    with ``gamma``), follower ``kfp, kfd`` ((6.6); ``kfq, kfw`` of (6.7) in 6.2, with ``gamma_f``);
    ``None`` uses the leader's.  Translational (Theorems 6.4/6.5): ``kpt, kdt, gamma_t`` of
    (6.19)-(6.21) (in 6.5 ``gamma_t`` is ``gamma = k_i/k_2`` of (6.23)); ``m_f`` follower mass [kg].
    """

    kp: float = 1.0
    kd: float = 2.0
    kpt: float = 1.0
    kdt: float = 10.0
    gamma_t: float = 1.0
    m_f: float = 100.0
    kfp: Optional[float] = None
    kfd: Optional[float] = None
    gamma: float = 1.0
    gamma_f: Optional[float] = None

    def __post_init__(self):
        _pos(self, ("kp", "kd", "kpt", "kdt", "gamma_t", "m_f", "gamma"))
        for n, d in (("kfp", self.kp), ("kfd", self.kd), ("gamma_f", self.gamma)):
            object.__setattr__(self, n, d if getattr(self, n) is None else positive(getattr(self, n), n))


@dataclass(frozen=True)
class HybridFormationGains:
    """Theorem 6.3 (Section 6.3.1): leader hybrid sliding law (4.15)-(4.17) and follower (6.13)-(6.15).

    Leader ``kq, kw, gamma > 0`` and hysteresis ``sigma > 0``; follower ``kfq, kfw, gamma_f, sigma_f``
    (``None``: the leader's).  ``leader_inertia``: the leader's J (3 moments or 3x3), which the
    interconnection bound (B.264)-(B.269) needs; ``None``: the bounds' inertia (identical bodies).
    ``leader_torque_feedforward``: the follower adds ``J_f R^fb_lb J_l^-1 tau_l`` (the simulator's
    option), so only the leader's disturbance remains in the interconnection.
    """

    kq: float = 1.0
    kw: float = 2.0
    gamma: float = 1.0
    sigma: float = 0.1
    kfq: Optional[float] = None
    kfw: Optional[float] = None
    gamma_f: Optional[float] = None
    sigma_f: Optional[float] = None
    leader_inertia: Optional[object] = None
    leader_torque_feedforward: bool = False

    def __post_init__(self):
        _pos(self, ("kq", "kw", "gamma", "sigma"))
        for n, d in (("kfq", self.kq), ("kfw", self.kw), ("gamma_f", self.gamma), ("sigma_f", self.sigma)):
            object.__setattr__(self, n, d if getattr(self, n) is None else positive(getattr(self, n), n))
        if self.leader_inertia is not None:
            J = _inertia(self.leader_inertia, "leader.inertia")
            J.setflags(write=False)
            object.__setattr__(self, "leader_inertia", J)
        if not isinstance(self.leader_torque_feedforward, bool):
            raise ToolboxInputError("leader_torque_feedforward",
                                    f"must be true or false, got {self.leader_torque_feedforward!r}")


@dataclass(frozen=True)
class NSBGains:
    """Null-space-based formation control (Chapter 8, (8.50)-(8.60)).

    ``kp, kd``: lower bounds ``k_pm, k_dm`` of K_p, K_d; ``kp_max, kd_max`` their upper bounds
    ``k_pM, k_dM`` (``None``: constant gains, equal to the lower ones); ``gamma``: sliding
    gain, ``lam1, lam2``: task gains of (8.51), ``lam_o``: collision-avoidance task gain.
    """

    kp: float = 1.0
    kd: float = 10.0
    gamma: float = 0.1
    lam1: float = 1.0
    lam2: float = 0.2
    lam_o: float = 0.5
    kp_max: Optional[float] = None
    kd_max: Optional[float] = None

    def __post_init__(self):
        _pos(self, ("kp", "kd", "gamma", "lam1", "lam2", "lam_o"))
        for n, lo in (("kp_max", self.kp), ("kd_max", self.kd)):
            v = getattr(self, n)
            v = lo if v is None else positive(v, n)
            if v < lo:
                raise ToolboxInputError(n, f"the upper gain bound must be >= the lower one ({lo}), got {v}")
            object.__setattr__(self, n, v)


BOUND_KEYS = tuple(f.name for f in dataclasses.fields(Bounds) if f.name != "inertia")


def bounds_from_dict(bd: dict, inertia) -> Bounds:
    """The [bounds] table (keys: the :class:`Bounds` fields but ``inertia``, which is [spacecraft])."""
    if not isinstance(bd, dict):
        raise ToolboxInputError("bounds", "must be a table")
    for k in bd:
        if k not in BOUND_KEYS:
            raise ToolboxInputError(f"bounds.{k}", f"unknown bound; expected one of {list(BOUND_KEYS)}")
    args = dict(bd)
    if inertia is not None:
        args["inertia"] = inertia
    if "j_bounds" in args:
        if not isinstance(args["j_bounds"], (list, tuple)):
            raise ToolboxInputError("bounds.j_bounds", "must be a pair [j_m, j_M]")
        args["j_bounds"] = tuple(args["j_bounds"])
    return Bounds(**args)
