"""What a Chapter 7 pointing run needs: reference type, attitude and translational laws, noise, the case.

Validated frozen dataclasses; :mod:`toolbox.guidance.pointing` simulates them.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np

from ..validate import nonnegative, positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..control.law import Controller
from ..formation.rotational import HybridSyncGains
from ..formation.translational_gains import TransLaw, TranslationalGains
from ..errors import ToolboxInputError
from ..orbit.constants import R_EARTH
from ..orbit.kepler import OrbitalElements
from ..sim.noise import uniform_ball
from . import _pointing_kernel as K
from .footprint import Earth
from .target import Target


__all__ = ["ReferenceType", "AttitudeLaw", "HybridFormationLaw", "TranslationalGains", "PointingNoise", "PointingCase"]


class ReferenceType(str, Enum):
    """The Chapter 7 attitude reference: nadir pointing (Section 7.1) or target pointing (Section 7.2)."""

    NADIR = "nadir"  # Section 7.1
    TARGET = "target"  # Section 7.2

    @classmethod
    def parse(cls, v) -> "ReferenceType":
        if isinstance(v, cls):
            return v
        for m in cls:
            if v == m.value:
                return m
        raise ToolboxInputError("reference.type", f"unknown reference {v!r}; expected 'nadir' or 'target'")


class AttitudeLaw(str, Enum):
    """``[controller] attitude_law`` of ``kind = "pointing"``."""

    PD_PLUS = "pd+"  # (3.14)/(3.15), fixed equilibrium
    SLIDING = "sliding"  # (3.16)/(3.17), fixed equilibrium
    HYBRID_FORMATION = "hybrid-formation"  # leader (4.15)-(4.17), follower (6.8)-(6.15)

    @classmethod
    def parse(cls, v) -> "AttitudeLaw":
        if isinstance(v, cls):
            return v
        for m in cls:
            if v == m.value:
                return m
        raise ToolboxInputError("controller.attitude_law",
                                f"unknown attitude law {v!r}; expected one of {[m.value for m in cls]}")


@dataclass(frozen=True)
class HybridFormationLaw:
    """Section 6.3.1 attitude control of the pointing pair (Theorem 6.3).

    Leader: hybrid sliding law (4.15)-(4.17) on its Chapter 7 reference; follower: the relative
    hybrid law (6.13)-(6.15) on the relative reference (7.31), (7.36)-(7.37).  Both evaluated by
    :func:`toolbox.formation.rotational.formation_torques` / ``_dist`` (through the adapter of
    :mod:`._pointing_kernel`).  ``leader``/``follower``: k_q, k_w, gamma > 0 and hysteresis
    sigma in (0, 1) (and sigma < k_q, so a jump is reachable at rest).  ``torque_limit``: per-axis
    saturation of the applied torques.  ``leader_torque_feedforward``: the follower adds
    ``J_f R^fb_lb J_l^-1 tau_l`` (communicated leader torque; not part of (6.13), default off).
    ``equilibrium``: initial h_l, h_f: ``"shortest"`` (sign of eta~(t0), +1 at 0), ``"+"`` or ``"-"``.
    """

    leader: HybridSyncGains = field(default_factory=lambda: HybridSyncGains(5.0, 10.0, 1.0, 0.1))
    follower: HybridSyncGains = field(default_factory=lambda: HybridSyncGains(5.0, 10.0, 1.0, 0.1))
    torque_limit: float = math.inf
    leader_torque_feedforward: bool = False
    equilibrium: str = "shortest"

    def __post_init__(self):
        for who in ("leader", "follower"):
            g = getattr(self, who)
            if not isinstance(g, HybridSyncGains):
                raise ToolboxInputError(f"controller.{who}", "must be HybridSyncGains")
            if not 0.0 < g.sigma < 1.0:
                raise ToolboxInputError("controller.sigma", f"must lie in (0, 1), got {g.sigma}")
            if not g.sigma < g.kq:
                raise ToolboxInputError("controller.sigma", f"must be < kq = {g.kq} (a jump must be reachable), got {g.sigma}")
        if self.torque_limit != math.inf:
            object.__setattr__(self, "torque_limit", positive(self.torque_limit, "controller.torque_limit"))
        if not isinstance(self.leader_torque_feedforward, bool):
            raise ToolboxInputError("controller.leader_torque_feedforward", "must be true or false")
        if self.equilibrium not in ("+", "-", "shortest"):
            raise ToolboxInputError("controller.equilibrium", "must be '+', '-' or 'shortest'")

    law = AttitudeLaw.HYBRID_FORMATION

    @property
    def equation(self) -> str:
        return "leader (4.15)-(4.17), follower (6.8)-(6.15)"


@dataclass(frozen=True)
class PointingNoise:
    """Ball-bounded uniform noise (Section 7.3.2): radii for r_l, v_l, p, p_dot, eps (q) and omega."""

    sigma_r: float = 0.01
    sigma_v: float = 5e-5
    sigma_p: float = 0.01
    sigma_p_dot: float = 5e-2
    sigma_q: float = 0.001
    sigma_w: float = 2e-3
    seed: int = 0

    def __post_init__(self):
        for f in ("sigma_r", "sigma_v", "sigma_p", "sigma_p_dot", "sigma_q", "sigma_w"):
            object.__setattr__(self, f, nonnegative(getattr(self, f), f"noise.{f}"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ToolboxInputError("noise.seed", f"must be a non-negative integer, got {self.seed!r}")

    def samples(self, n: int) -> np.ndarray:
        """(n, 26) in the kernel layout, from :func:`toolbox.sim.noise.uniform_ball`."""
        rng = np.random.default_rng(self.seed)
        out = np.zeros((n, K.NNOISE))
        for sl, sig in (
            (slice(0, 3), self.sigma_r),
            (slice(3, 6), self.sigma_v),
            (slice(6, 9), self.sigma_p),
            (slice(9, 12), self.sigma_p_dot),
            (slice(12, 15), self.sigma_q),
            (slice(15, 18), self.sigma_w),
            (slice(18, 21), self.sigma_q),
            (slice(21, 24), self.sigma_w),
        ):
            out[:, sl] = uniform_ball(rng, n, 3, sig)
        return out


def _default_translation() -> TranslationalGains:
    """Section 7.3.1: the PD+ half of the 3+3DOF controller, K_p = 0.003 I, K_d = 2 I, unsaturated."""
    return TranslationalGains(TransLaw.PD_PLUS, K_p=0.003, K_d=2.0)


#: pointing keys of the translational gains (``[controller]`` table) -> TranslationalGains fields
TRANSLATION_FIELDS = {"kp_translation": "K_p", "kd_translation": "K_d", "gamma_translation": "gamma",
                      "force_limit": "force_limit"}
_POINTING_KEY = {v: k for k, v in TRANSLATION_FIELDS.items()}


def translation_from_dict(trans: dict) -> TranslationalGains:
    """The ``[controller]`` keys ``kp_translation``, ``kd_translation``, ``gamma_translation`` and
    ``force_limit`` (defaults 0.003, 2.0, 0, inf): law 'pd+' when gamma is 0, 'sliding' (6.19)-(6.21)
    otherwise.  Errors name the pointing key."""
    kw = {"K_p": 0.003, "K_d": 2.0, "gamma": 0.0, "force_limit": math.inf}
    kw.update({TRANSLATION_FIELDS[k]: v for k, v in trans.items()})
    gamma = kw["gamma"]
    zero = isinstance(gamma, numbers.Real) and not isinstance(gamma, (bool, np.bool_)) and gamma == 0
    try:
        return TranslationalGains(TransLaw.PD_PLUS if zero else TransLaw.SLIDING, **kw)
    except ToolboxInputError as exc:
        name = exc.field.split(".")[-1]
        raise ToolboxInputError(f"controller.{_POINTING_KEY.get(name, name)}", exc.problem) from None


def _default_attitude_controller():
    from ..control.gains import PDPlusGains

    return Controller("pd+", PDPlusGains(1.0, 2.0), "shortest", False, 0.05)


@dataclass(frozen=True)
class PointingCase:
    """Everything one pointing run needs.

    ``leader_q``/``follower_q`` None: start on the reference (desired attitude and rate).
    ``follower_q_frame``/``follower_w_frame``: "inertial" or "orbit" (relative to F^l).
    """

    reference: ReferenceType
    orbit: OrbitalElements
    target: Optional[Target] = None
    body: RigidBody = field(default_factory=RigidBody)
    p0: np.ndarray = field(default_factory=lambda: np.array([200.0, 100.0, -300.0]))
    p_dot0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p_d: np.ndarray = field(default_factory=lambda: np.array([-200.0, 1000.0, -300.0]))
    leader_q: Optional[np.ndarray] = None
    leader_w: Optional[np.ndarray] = None
    follower_q: Optional[np.ndarray] = None
    follower_q_frame: str = "inertial"
    follower_w: Optional[np.ndarray] = None
    follower_w_frame: str = "inertial"
    attitude: object = field(default_factory=_default_attitude_controller)  # Controller | HybridFormationLaw
    translation: TranslationalGains = field(default_factory=_default_translation)
    noise: Optional[PointingNoise] = None
    earth_radius: float = R_EARTH  # sphere radius of the nadir mode (7.1)

    @property
    def hybrid(self) -> bool:
        return isinstance(self.attitude, HybridFormationLaw)

    def __post_init__(self):
        object.__setattr__(self, "reference", ReferenceType.parse(self.reference))
        if not isinstance(self.orbit, OrbitalElements):
            raise ToolboxInputError("orbit", "must be OrbitalElements")
        if self.reference is ReferenceType.TARGET and not isinstance(self.target, Target):
            raise ToolboxInputError("reference.lon", "a target reference needs a Target (lon, lat)")
        for f in ("p0", "p_dot0", "p_d"):
            object.__setattr__(self, f, vector(getattr(self, f), f"follower.{f}", 3))
        for f, n in (("leader_q", 4), ("follower_q", 4)):
            if getattr(self, f) is not None:
                object.__setattr__(self, f, unit_quaternion(getattr(self, f), f.replace("_", ".")))
        for f in ("leader_w", "follower_w"):
            if getattr(self, f) is not None:
                object.__setattr__(self, f, vector(getattr(self, f), f.replace("_", "."), 3))
        for f in ("follower_q_frame", "follower_w_frame"):
            if getattr(self, f) not in ("inertial", "orbit"):
                raise ToolboxInputError(f.replace("follower_", "follower."), "must be 'inertial' or 'orbit'")
        self._check_translation()
        if isinstance(self.attitude, HybridFormationLaw):
            return
        if not isinstance(self.attitude, Controller):
            raise ToolboxInputError("controller", "must be a Controller or a HybridFormationLaw")
        if self.attitude.law.value not in ("pd+", "sliding"):
            raise ToolboxInputError("controller.law", "pointing supports 'pd+' and 'sliding'")
        if self.attitude.equilibrium not in ("+", "-", "shortest"):
            raise ToolboxInputError("controller.equilibrium", "pointing supports '+', '-' and 'shortest'")

    def _check_translation(self) -> None:
        """The pointing kernel evaluates (6.19)-(6.21) (gamma >= 0) with scalar gains K = k I."""
        g = self.translation
        if not isinstance(g, TranslationalGains):
            raise ToolboxInputError("controller", "translation must be a TranslationalGains")
        if g.law not in (TransLaw.SLIDING, TransLaw.PD_PLUS):
            raise ToolboxInputError("controller.law", f"pointing runs the translational laws 'pd+' and 'sliding' "
                                                      f"(6.19), got {g.law.value!r}")
        for name in ("K_p", "K_d"):
            try:
                g.isotropic(name)
            except ToolboxInputError as exc:
                raise ToolboxInputError(f"controller.{_POINTING_KEY[name]}", exc.problem) from None

    @property
    def earth(self) -> Earth:
        return self.target.earth if self.target is not None else Earth.sphere(self.earth_radius)
