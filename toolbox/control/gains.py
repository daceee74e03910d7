r"""Gains of the Chapter 3 state-feedback laws, as frozen, validated dataclasses.

Every gain must be finite and strictly positive (the theorems all assume
``k > 0``).  The nonlinear gain functions of Table 3.1 are available by name
through :class:`GainFunction` (increasing, for alpha and beta) and
:class:`DecayFunction` (decreasing, for nu); each increasing function carries
the primitive ``xi(r) = int_0^r alpha(s) ds`` that its Lyapunov function uses
(proofs B.8-B.11: ``V = 1/2 e_w^T J e_w + kp/2 xi(|e_q|^2)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..validate import finite_float, positive
from ..errors import ToolboxInputError
from ..core.laws import alpha as _alpha, nu as _nu, xi as _xi

__all__ = [
    "Law",
    "GainFunction",
    "DecayFunction",
    "PDPlusGains",
    "SlidingGains",
    "ExpGains",
    "NonlinearGains",
    "gains_for_law",
]


class Law(str, Enum):
    """The Chapter 3 continuous state-feedback laws, by scenario-file name."""

    PD_PLUS = "pd+"  # (3.14) known disturbance / (3.15) unknown
    SLIDING = "sliding"  # (3.16) known / (3.17) unknown
    PD_EXP = "pd+exp"  # (3.18) known / (3.20) unknown
    PD_NONLINEAR = "pd+nonlinear"  # (3.19) known / (3.21) unknown

    @classmethod
    def parse(cls, name) -> "Law":
        try:
            return cls(name)
        except ValueError:
            raise ToolboxInputError(
                "law", f"unknown law {name!r}; expected one of {[m.value for m in cls]}"
            ) from None


# Table 3.1, increasing functions alpha / beta, and their primitives xi.
# code: (name, alpha(r; k, a), xi(r; k, a))
_INCREASING = {
    "exp": 0,  # alpha = exp(k r),            xi = (exp(k r) - 1)/k
    "power": 1,  # alpha = a^(k r), a > 1,     xi = (a^(k r) - 1)/(k ln a)
    "cosh": 2,  # alpha = cosh(k r),           xi = sinh(k r)/k
    "1+sinh": 3,  # alpha = 1 + sinh(k r),     xi = (cosh(k r) - 1)/k + r
    "log": 4,  # alpha = ln(e + k r),          xi = [(e + k r) ln(e + k r) - (e + k r)]/k
    "constant": 5,  # alpha = 1 (static gain), xi = r
}
# Table 3.1, decreasing functions nu.
_DECREASING = {
    "exp": 0,  # nu = exp(-k r)
    "power": 1,  # nu = a^(-k r), a > 1
    "cos-tanh": 2,  # nu = cos(pi/2 tanh(k r))
    "1-tanh": 3,  # nu = 1 - tanh(k r)
    "1-atan": 4,  # nu = 1 - (2/pi) atan(k r)
    "constant": 5,  # nu = 1
}


def _check_fn(kind, k, a, table, field_name):
    if kind not in table:
        raise ToolboxInputError(f"{field_name}.kind", f"unknown function {kind!r}; expected one of {sorted(table)}")
    k = positive(k, f"{field_name}.k")
    a = finite_float(a, f"{field_name}.a")
    if kind == "power" and not a > 1.0:
        raise ToolboxInputError(f"{field_name}.a", f"must be > 1 for a strictly monotone a^(k r), got {a}")
    return k, a


@dataclass(frozen=True)
class GainFunction:
    """Increasing gain function alpha or beta of Table 3.1, alpha(0) = 1.

    Evaluated at ``r = |x|^2``.  ``kind`` is one of ``exp``, ``power``, ``cosh``,
    ``1+sinh``, ``log``, ``constant``; ``k`` is the rate and ``a`` the base of
    ``power``.
    """

    kind: str = "exp"
    k: float = 1.0
    a: float = math.e

    def __post_init__(self):
        k, a = _check_fn(self.kind, self.k, self.a, _INCREASING, "alpha")
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "a", a)

    @property
    def code(self) -> int:
        return _INCREASING[self.kind]

    def __call__(self, r):
        return _alpha_np(self.code, self.k, self.a, np.asarray(r, dtype=float))

    def xi(self, r):
        """Primitive xi(r) = int_0^r alpha(s) ds (Table 3.1, third column)."""
        return _xi_np(self.code, self.k, self.a, np.asarray(r, dtype=float))


@dataclass(frozen=True)
class DecayFunction:
    """Decreasing function nu of Table 3.1, nu(0) = 1, nu -> 0 (evaluated at |e_q|^2)."""

    kind: str = "exp"
    k: float = 1.0
    a: float = math.e

    def __post_init__(self):
        k, a = _check_fn(self.kind, self.k, self.a, _DECREASING, "nu")
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "a", a)

    @property
    def code(self) -> int:
        return _DECREASING[self.kind]

    def __call__(self, r):
        return _nu_np(self.code, self.k, self.a, np.asarray(r, dtype=float))


_alpha_vec = np.vectorize(_alpha, otypes=[float])
_xi_vec = np.vectorize(_xi, otypes=[float])
_nu_vec = np.vectorize(_nu, otypes=[float])


def _alpha_np(code, k, a, r):
    return _alpha_vec(code, k, a, r)


def _xi_np(code, k, a, r):
    return _xi_vec(code, k, a, r)


def _nu_np(code, k, a, r):
    return _nu_vec(code, k, a, r)


_CONST_A = GainFunction("constant")
_CONST_NU = DecayFunction("constant")


@dataclass(frozen=True)
class PDPlusGains:
    """PD+ gains of (3.14)/(3.15): kp > 0, kd > 0."""

    kp: float = 1.0
    kd: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "kp", positive(self.kp, "kp"))
        object.__setattr__(self, "kd", positive(self.kd, "kd"))

    def functions(self):
        return _CONST_A, _CONST_A, _CONST_NU


@dataclass(frozen=True)
class ExpGains:
    """Exponential-gain PD+ of (3.18)/(3.20): kp, kd, k1, k2 > 0."""

    kp: float = 1.0
    kd: float = 1.6
    k1: float = 1.0
    k2: float = 1.0

    def __post_init__(self):
        for name in ("kp", "kd", "k1", "k2"):
            object.__setattr__(self, name, positive(getattr(self, name), name))

    def functions(self):
        return GainFunction("exp", self.k1), GainFunction("exp", self.k2), _CONST_NU


@dataclass(frozen=True)
class NonlinearGains:
    """General nonlinear-gain PD+ of (3.19)/(3.21): kp, kd > 0 and alpha, beta, nu of Table 3.1."""

    kp: float = 0.7
    kd: float = 2.3
    alpha: GainFunction = field(default_factory=lambda: GainFunction("cosh", 1.0))
    beta: GainFunction = field(default_factory=lambda: GainFunction("cosh", 1.0))
    nu: DecayFunction = field(default_factory=lambda: DecayFunction("1-tanh", 1.0))

    def __post_init__(self):
        object.__setattr__(self, "kp", positive(self.kp, "kp"))
        object.__setattr__(self, "kd", positive(self.kd, "kd"))
        for name, cls in (("alpha", GainFunction), ("beta", GainFunction), ("nu", DecayFunction)):
            if not isinstance(getattr(self, name), cls):
                raise ToolboxInputError(name, f"must be a {cls.__name__}")

    def functions(self):
        return self.alpha, self.beta, self.nu


@dataclass(frozen=True)
class SlidingGains:
    """Sliding-surface gains of (3.16)/(3.17): kq, kw, gamma > 0."""

    kq: float = 1.0
    kw: float = 2.0
    gamma: float = 1.0

    def __post_init__(self):
        for name in ("kq", "kw", "gamma"):
            object.__setattr__(self, name, positive(getattr(self, name), name))


GainsType = PDPlusGains | ExpGains | NonlinearGains | SlidingGains

_GAINS_FOR_LAW = {
    Law.PD_PLUS: PDPlusGains,
    Law.SLIDING: SlidingGains,
    Law.PD_EXP: ExpGains,
    Law.PD_NONLINEAR: NonlinearGains,
}


def gains_for_law(law: Law):
    """The gains dataclass a law takes."""
    return _GAINS_FOR_LAW[Law(law)]
