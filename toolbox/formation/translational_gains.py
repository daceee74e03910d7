r"""The translational gains of Chapters 6 and 7, defined and validated once.

One dataclass, :class:`TranslationalGains`, serves the Chapter 6 leader-orbit simulator
(:mod:`toolbox.formation.translational`, its batched campaign and the Theorem 6.4/6.5 checks)
and the Chapter 7 pointing runs (:mod:`toolbox.guidance.pointing`).  Laws, with
``p~ = p - p_d``, ``p_d`` constant, ``p_r_dot = -gamma p~`` and ``s = p~_dot + gamma p~``:

* ``sliding`` (6.19)-(6.21), Theorem 6.4: ``F_a = m_f p_r_ddot + C_t p_r_dot + D_t p + n_t
  - K_p p~ - K_d s`` with ``gamma > 0`` (6.20).
* ``pd+``: the same expression with ``gamma = 0`` (so ``s = p~_dot``), the translational half
  of the 3+3DOF PD+ controller of Section 7.3.1: ``F_a = D_t p + n_t - K_p p~ - K_d p~_dot``.
* ``i2-exp`` (6.23)-(6.28), Theorem 6.5, and ``scalar-exp`` (6.31): exponential gains on the
  base matrices ``K_p``, ``K_d`` (see :mod:`toolbox.formation.translational`).

``force_limit`` is the per-axis actuator saturation ``|F_i| <= force_limit`` [N] in F^l
(Section 7.3.1: 0.2 N); ``inf`` means none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Optional

import numpy as np

from ..errors import ToolboxInputError
from ..validate import nonnegative, positive
from .translational_kernels import LAW_I2, LAW_SCALAR_EXP, LAW_SLIDING_T

__all__ = ["TransLaw", "TranslationalGains", "spd_matrix", "DEFAULT_GAMMA"]

#: gamma of the sliding-type laws when none is given [1/s]
DEFAULT_GAMMA = 0.01


class TransLaw(str, Enum):
    """The translational law: sliding (6.19)-(6.21), its PD+ form (gamma = 0), I^2 exponential (6.23)-(6.28), (6.31)."""

    SLIDING = "sliding"  # (6.19)-(6.21), Theorem 6.4
    PD_PLUS = "pd+"  # (6.19) with gamma = 0, the PD+ of Section 7.3.1
    I2_EXP = "i2-exp"  # (6.23)-(6.28), Theorem 6.5
    SCALAR_EXP = "scalar-exp"  # (6.31)

    @classmethod
    def parse(cls, v, field_name="controller.law") -> "TransLaw":
        if isinstance(v, cls):
            return v
        for m in cls:
            if isinstance(v, str) and v == m.value:
                return m
        raise ToolboxInputError(field_name, f"unknown law {v!r}; expected one of {[m.value for m in cls]}")


def _is_number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def spd_matrix(value, field_name: str) -> np.ndarray:
    """A gain given as a scalar (times I), 3 diagonal entries or a 3x3 matrix; must be symmetric positive definite.

    A string or a bool is never a number (no ``float("0.1")`` coercion), in any entry.
    """
    entries = np.asarray(value, dtype=object).ravel() if not isinstance(value, (str, bytes)) else [value]
    if not all(_is_number(x) for x in entries):
        raise ToolboxInputError(field_name, f"must be a number, 3 numbers or a 3x3 matrix, got {value!r}")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ToolboxInputError(field_name, f"must be a number, 3 numbers or a 3x3 matrix, got {value!r}") from None
    if a.ndim == 0:
        a = a * np.eye(3)
    elif a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3):
        raise ToolboxInputError(field_name, f"must be a number, 3 numbers or a 3x3 matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ToolboxInputError(field_name, "must be finite")
    if not np.allclose(a, a.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise ToolboxInputError(field_name, "must be symmetric (K = K^T)")
    lam = np.linalg.eigvalsh(a)
    if not lam[0] > 0.0:
        raise ToolboxInputError(field_name, f"must be positive definite, smallest eigenvalue {lam[0]:.6g} <= 0")
    return a


@dataclass(frozen=True)
class TranslationalGains:
    """Gains of (6.19) (``sliding``, ``pd+``), (6.23) or (6.31).

    ``K_p``, ``K_d``: symmetric positive-definite matrices (scalar -> times I); for the
    exponential laws they are the base matrices ``k_p I``, ``k_d I`` multiplying the
    exponentials.  ``gamma``: > 0 for the sliding-type laws (6.20) (None: 0.01), and 0 for
    ``pd+`` (None: 0).  ``k1, k2 >= 0`` the exponential rates (0: static); ``k_i, k_xi >= 0``
    the I^2 gains of (6.23), both zero or both positive (then gamma = k_i/k_xi and the given
    gamma is not used).  ``force_limit`` > 0: per-axis saturation [N] (``inf``: none).
    """

    law: TransLaw = TransLaw.SLIDING
    K_p: np.ndarray = field(default_factory=lambda: 0.1 * np.eye(3))
    K_d: np.ndarray = field(default_factory=lambda: 2.0 * np.eye(3))
    gamma: Optional[float] = None
    k1: float = 0.0
    k2: float = 0.0
    k_i: float = 0.0
    k_xi: float = 0.0
    force_limit: float = math.inf

    def __post_init__(self):
        object.__setattr__(self, "law", TransLaw.parse(self.law))
        object.__setattr__(self, "K_p", spd_matrix(self.K_p, "controller.K_p"))
        object.__setattr__(self, "K_d", spd_matrix(self.K_d, "controller.K_d"))
        if self.law is TransLaw.PD_PLUS:
            gamma = 0.0 if self.gamma is None else nonnegative(self.gamma, "controller.gamma")
            if gamma != 0.0:
                raise ToolboxInputError("controller.gamma", f"law 'pd+' has gamma = 0 (s = p~_dot), got {gamma}; "
                                                            "gamma > 0 is law 'sliding' (6.20)")
        elif self.gamma is None:
            gamma = DEFAULT_GAMMA
        else:
            gamma = nonnegative(self.gamma, "controller.gamma")
            if not gamma > 0.0:
                raise ToolboxInputError("controller.gamma", f"must be > 0 for law {self.law.value!r} (6.20), got "
                                                            f"{gamma}; gamma = 0 is law 'pd+'")
        object.__setattr__(self, "gamma", gamma)
        for f in ("k1", "k2", "k_i", "k_xi"):
            object.__setattr__(self, f, nonnegative(getattr(self, f), f"controller.{f}"))
        fl = self.force_limit
        fl = math.inf if _is_number(fl) and fl == math.inf else positive(fl, "controller.force_limit")
        object.__setattr__(self, "force_limit", fl)
        if (self.k_i > 0) != (self.k_xi > 0):
            raise ToolboxInputError("controller.k_i", "k_i and k_xi must both be zero or both be > 0 (gamma = k_i/k_xi)")
        if self.law is not TransLaw.I2_EXP and (self.k_i > 0 or self.k_xi > 0):
            raise ToolboxInputError("controller.k_i", f"integral action belongs to law 'i2-exp', not {self.law.value!r}")
        if self.law in (TransLaw.SLIDING, TransLaw.PD_PLUS) and (self.k1 > 0 or self.k2 > 0):
            raise ToolboxInputError("controller.k1", "exponential gains belong to 'i2-exp' or 'scalar-exp'")
        self.K_p.setflags(write=False)
        self.K_d.setflags(write=False)

    @property
    def gamma_eff(self) -> float:
        return self.k_i / self.k_xi if self.k_xi > 0 else self.gamma

    @property
    def equation(self) -> str:
        return {TransLaw.SLIDING: "(6.19)", TransLaw.PD_PLUS: "(6.19) with gamma = 0", TransLaw.I2_EXP: "(6.23)",
                TransLaw.SCALAR_EXP: "(6.31)"}[self.law]

    @property
    def saturated(self) -> bool:
        return self.force_limit != math.inf

    def isotropic(self, name: str) -> float:
        """k of ``K = k I`` for ``name`` in ("K_p", "K_d"); ToolboxInputError naming the field if K is not k I."""
        K = getattr(self, name)
        k = float(K[0, 0])
        if not np.allclose(K, k * np.eye(3), rtol=1e-12, atol=0.0):
            raise ToolboxInputError(f"controller.{name}", f"must be a scalar gain (K = k I) here, got {K.tolist()}")
        return k

    def packed(self) -> np.ndarray:
        """[code, gamma_eff, k1, k2, k_i, k_xi, Kp (9), Kd (9)] (``pd+`` is the sliding code with gamma = 0)."""
        code = {TransLaw.SLIDING: LAW_SLIDING_T, TransLaw.PD_PLUS: LAW_SLIDING_T, TransLaw.I2_EXP: LAW_I2,
                TransLaw.SCALAR_EXP: LAW_SCALAR_EXP}[self.law]
        return np.concatenate(([code, self.gamma_eff, self.k1, self.k2, self.k_i, self.k_xi],
                               self.K_p.ravel(), self.K_d.ravel()))
