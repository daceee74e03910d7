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


def _no_text(value, field: str, expected: str) -> None:
    """Reject strings, bools and tables anywhere in a nested list: ``np.array("1", float)`` would read
    text as a number, and a string where a list belongs would be taken apart letter by letter."""
    if isinstance(value, (str, bytes)):
        raise ToolboxInputError(field, f"must be {expected}, got the string {value!r}")
    if isinstance(value, (bool, np.bool_)):
        raise ToolboxInputError(field, f"must be {expected}, got {value!r}")
    if isinstance(value, dict):
        raise ToolboxInputError(field, f"must be {expected}, got a table")
    if isinstance(value, (list, tuple)):
        for x in value:
            _no_text(x, field, expected)


def numeric_array(value, field: str, expected: str) -> np.ndarray:
    """``np.array(value, dtype=float)`` for numbers and (nested) lists of numbers only."""
    _no_text(value, field, expected)
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ToolboxInputError(field, f"must be {expected}, got {value!r}") from None


def vector(value, field: str, n: int) -> np.ndarray:
    _no_text(value, field, f"a list of {n} numbers")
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
    """Principal moments (3,) or a full 3x3 matrix: symmetric positive definite, and a rigid body's
    principal moments J1, J2, J3 satisfy the triangle inequality J_i <= J_j + J_k (J = sum m (|r|^2 I - r r^T)
    gives J_j + J_k - J_i = 2 sum m r_i^2 >= 0)."""
    a = spd3(value, field)
    lam = np.linalg.eigvalsh(a)
    if lam[2] > (lam[0] + lam[1]) * (1.0 + 1e-12):
        raise ToolboxInputError(field, f"principal moments {lam[0]:.6g}, {lam[1]:.6g}, {lam[2]:.6g} violate the "
                                       f"triangle inequality J_max <= J_j + J_k of a rigid body")
    return a


def spd3(value, field: str) -> np.ndarray:
    """3 diagonal entries or a full 3x3 matrix, symmetric positive definite (a weight, not a body)."""
    _no_text(value, field, "3 principal moments or a 3x3 matrix")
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
    if not isinstance(value, str):
        raise ToolboxInputError(field, f"must be a string, one of {sorted(options)}; got {value!r}")
    if value not in options:
        raise ToolboxInputError(field, f"unknown value {value!r}; expected one of {sorted(options)}")
    return value
