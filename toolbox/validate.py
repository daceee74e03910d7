"""Input validation shared by the dataclasses, the scenario reader and the CLI.

Each helper returns a clean float array (or float) or raises
:class:`toolbox.errors.ToolboxInputError` naming the field.  Nothing is
normalised silently: a quaternion off the unit sphere by more than the
tolerance is rejected, never rescaled.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ToolboxInputError

UNIT_TOL = 1e-6


def finite_float(value, field: str) -> float:
    """A finite float; a bool or a string is never a number (no ``float("1.0")`` coercion)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ToolboxInputError(field, f"must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ToolboxInputError(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ToolboxInputError(field, f"must be finite, got {x}")
    return x


def positive(value, field: str) -> float:
    x = finite_float(value, field)
    if not x > 0.0:
        raise ToolboxInputError(field, f"must be > 0, got {x}")
    return x


def nonnegative(value, field: str) -> float:
    x = finite_float(value, field)
    if x < 0.0:
        raise ToolboxInputError(field, f"must be >= 0, got {x}")
    return x


def vector(value, field: str, n: int) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ToolboxInputError(field, f"must be a list of {n} numbers, got {value!r}") from None
    if a.shape != (n,):
        raise ToolboxInputError(field, f"must have shape ({n},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ToolboxInputError(field, "must be finite (NaN/inf found)")
    return a


def unit_quaternion(value, field: str, tol: float = UNIT_TOL) -> np.ndarray:
    q = vector(value, field, 4)
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > tol:
        raise ToolboxInputError(
            field, f"must be a unit quaternion (|q| = 1 to {tol:g}), got |q| = {norm:.9g}"
        )
    return q


def inertia(value, field: str = "inertia") -> np.ndarray:
    """Principal moments (3,) or a full 3x3 matrix; symmetric positive definite."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ToolboxInputError(field, f"must be 3 principal moments or a 3x3 matrix, got {value!r}") from None
    if a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3):
        raise ToolboxInputError(field, f"must be 3 principal moments or a 3x3 matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ToolboxInputError(field, "must be finite (NaN/inf found)")
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(a).max())):
        raise ToolboxInputError(field, "must be symmetric (J = J^T)")
    lam = np.linalg.eigvalsh(a)
    if lam[0] <= 0.0:
        raise ToolboxInputError(field, f"must be positive definite, smallest eigenvalue {lam[0]:.6g} <= 0")
    return a


def choice(value, field: str, options) -> str:
    if value not in options:
        raise ToolboxInputError(field, f"unknown value {value!r}; expected one of {sorted(options)}")
    return value
