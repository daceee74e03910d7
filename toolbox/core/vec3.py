"""Compiled 3 x 3 matrix-vector and 3-vector dot products, written out: plain float arrays in and out, no validation.

In the single-run loops NumPy's ``A @ v`` on a 3 x 3 matrix is a BLAS call (``dgemv``) plus its
checks, several times the cost of the nine multiplications.  The sums here run left to right
over the columns: (A v)_i = (A_i0 v_0 + A_i1 v_1) + A_i2 v_2.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["mv3", "mtv3", "dot3"]


@njit(cache=True)
def mv3(A, v):
    """A v for a 3 x 3 ``A`` and a 3-vector ``v`` (a new array)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]
    return out


@njit(cache=True)
def mtv3(A, v):
    """A^T v for a 3 x 3 ``A`` and a 3-vector ``v`` (a new array)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = A[0, i] * v[0] + A[1, i] * v[1] + A[2, i] * v[2]
    return out


@njit(cache=True)
def dot3(u, v):
    """u^T v for 3-vectors, (u_0 v_0 + u_1 v_1) + u_2 v_2."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
