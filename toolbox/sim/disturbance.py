r"""External disturbance torque tau_d (body frame), known or unknown to the law.

A :class:`Disturbance` is ``tau_d(t)_k = c_k + B_k sin(g_k t + psi_k)`` (this covers
constant torques and the Chapter 6 leader disturbance), plus an optional Python
callable ``torque(t, q_IB, omega_IB_B) -> (3,)`` for anything else (the orbital
disturbance torques of Section 2.7.2, for example).  Whether the law cancels it is
the controller's ``disturbance_known`` flag ((3.14) versus (3.15)).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..validate import vector
from ..core.laws import disturbance as _disturbance
from ..errors import ToolboxInputError

__all__ = ["Disturbance"]


@dataclass(frozen=True)
class Disturbance:
    constant: np.ndarray = field(default_factory=lambda: np.zeros(3))
    amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    frequency: np.ndarray = field(default_factory=lambda: np.zeros(3))
    phase: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: Optional[Callable] = None

    def __post_init__(self):
        for f in ("constant", "amplitude", "frequency", "phase"):
            object.__setattr__(self, f, vector(getattr(self, f), f"disturbance.{f}", 3))
        if self.torque is not None and not callable(self.torque):
            raise ToolboxInputError("disturbance.torque", "must be callable(t, q, w) -> (3,)")

    def packed(self) -> np.ndarray:
        return np.concatenate((self.constant, self.amplitude, self.frequency, self.phase))

    def __call__(self, t: float, q=None, w=None) -> np.ndarray:
        tau = _disturbance(float(t), self.packed())
        if self.torque is not None:
            tau = tau + np.asarray(self.torque(t, q, w), dtype=float)
        return tau
