r"""Attitude references: regulation and the sinusoidal rate profile of (3.34)/(4.41).

The desired attitude q_d = q_ID is integrated by (3.1), ``q_d_dot = T(q_d) omega_d^D``,
as part of the simulated state; the rate

.. math:: \omega^D_{i,d}(t)_k = A_k \sin(f_k t + \phi_k)

and its derivative are exact.  Regulation is ``A = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..validate import finite_float, unit_quaternion, vector
from ..core.laws import reference_rate as _reference_rate

__all__ = ["Reference"]

_IDENTITY = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Reference:
    """Desired attitude q_d(t0) and rate omega_d^D(t) = A sin(f t + phi), per axis."""

    q_d0: np.ndarray = field(default_factory=lambda: np.array(_IDENTITY))
    amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    frequency: np.ndarray = field(default_factory=lambda: np.zeros(3))
    phase: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = "regulation"

    def __post_init__(self):
        object.__setattr__(self, "q_d0", unit_quaternion(self.q_d0, "reference.q_d0"))
        for f in ("amplitude", "frequency", "phase"):
            object.__setattr__(self, f, vector(getattr(self, f), f"reference.{f}", 3))

    @classmethod
    def regulation(cls, q_d=_IDENTITY) -> "Reference":
        """Constant desired attitude q_d, omega_d = 0."""
        return cls(q_d0=np.asarray(q_d, dtype=float), name="regulation")

    @classmethod
    def sinusoid(cls, scale: float = 1e-3, q_d0=_IDENTITY) -> "Reference":
        r"""The smooth profile (3.34)/(4.41):

        ``omega_d^D = [3.2 cos(2e-3 t), 0.12 sin(1e-3 t), -3.2 sin(4e-3 t)] * scale`` rad/s.

        Reading of the OCR: the exponents of the frequencies print as
        ``10^-?``; we read all three as 10^-3 rad/s and the overall factor as
        ``scale = 1e-3`` (rates of the order of the orbit rate, 1.07e-3 rad/s
        at 600 km).  Both are parameters, not hidden constants.
        """
        s = finite_float(scale, "reference.scale")
        return cls(
            q_d0=np.asarray(q_d0, dtype=float),
            amplitude=np.array([3.2, 0.12, 3.2]) * s,
            frequency=np.array([2e-3, 1e-3, 4e-3]),
            # cos(x) = sin(x + pi/2), -sin(x) = sin(x + pi)
            phase=np.array([math.pi / 2, 0.0, math.pi]),
            name="sinusoid",
        )

    def packed(self) -> np.ndarray:
        return np.concatenate((self.amplitude, self.frequency, self.phase))

    def rate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(omega_d^D(t), d/dt omega_d^D(t))."""
        return _reference_rate(float(t), self.packed())
