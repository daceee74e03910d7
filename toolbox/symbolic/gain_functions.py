r"""Table 3.1 gain functions as CasADi expressions.

The function codes are those of :mod:`toolbox.control.gains` and the compiled
kernels (:mod:`toolbox.core.laws`): 0 ``exp``, 1 ``power``, 2 ``cosh`` /
``cos-tanh``, 3 ``1+sinh`` / ``1-tanh``, 4 ``log`` / ``1-atan``, 5 ``constant``.
``k`` and ``a`` are the function parameters (``a`` is used by ``power`` only);
they may be numbers or CasADi symbols.  A code is a Python ``int``: it selects
the formula when the expression is built.
"""

from __future__ import annotations

import math

import casadi as ca

__all__ = ["alpha", "xi", "nu"]


def _one(r):
    return 1.0 + 0.0 * r  # keeps the expression type (and its dependence on r) of the argument


def alpha(code: int, k, a, r):
    r"""Increasing gain :math:`\alpha(r)` of Table 3.1, :math:`\alpha(0) = 1` (used in (3.19)/(3.21)).

    Parameters
    ----------
    code : int
        0 :math:`e^{kr}`, 1 :math:`a^{kr}`, 2 :math:`\cosh kr`, 3 :math:`1 + \sinh kr`,
        4 :math:`\ln(e + kr)`, 5 (any other) :math:`1`.
    k, a : function parameters
    r : argument, :math:`|e_q|^2` for :math:`\alpha` and :math:`|e_\omega|^2` for :math:`\beta`

    Returns
    -------
    casadi expression
    """
    if code == 0:
        return ca.exp(k * r)
    if code == 1:
        return a ** (k * r)
    if code == 2:
        return ca.cosh(k * r)
    if code == 3:
        return 1.0 + ca.sinh(k * r)
    if code == 4:
        return ca.log(math.e + k * r)
    return _one(r)


def xi(code: int, k, a, r):
    r"""Primitive :math:`\xi(r) = \int_0^r \alpha(s)\,ds` of Table 3.1, the potential of (B.69).

    Parameters
    ----------
    code : int
        The code of :func:`alpha` whose primitive is wanted; 5 gives :math:`\xi(r) = r` of (B.10).
    k, a : function parameters
    r : argument :math:`|e_q|^2`

    Returns
    -------
    casadi expression
        :math:`\xi(0) = 0` and :math:`\xi'(r) = \alpha(r)`.
    """
    if code == 0:
        return ca.expm1(k * r) / k
    if code == 1:
        la = ca.log(a)
        return ca.expm1(k * r * la) / (k * la)
    if code == 2:
        return ca.sinh(k * r) / k
    if code == 3:
        return (ca.cosh(k * r) - 1.0) / k + r
    if code == 4:
        u = math.e + k * r
        return (u * ca.log(u) - u) / k
    return r


def nu(code: int, k, a, r):
    r"""Decreasing gain :math:`\nu(r)` of Table 3.1, :math:`\nu(0) = 1` (used in (3.19)/(3.21)).

    Parameters
    ----------
    code : int
        0 :math:`e^{-kr}`, 1 :math:`a^{-kr}`, 2 :math:`\cos(\frac{\pi}{2}\tanh kr)`,
        3 :math:`1 - \tanh kr`, 4 :math:`1 - \frac{2}{\pi}\arctan kr`, 5 (any other) :math:`1`.
    k, a : function parameters
    r : argument :math:`|e_q|^2`

    Returns
    -------
    casadi expression
    """
    if code == 0:
        return ca.exp(-k * r)
    if code == 1:
        return a ** (-k * r)
    if code == 2:
        return ca.cos(0.5 * math.pi * ca.tanh(k * r))
    if code == 3:
        return 1.0 - ca.tanh(k * r)
    if code == 4:
        return 1.0 - (2.0 / math.pi) * ca.atan(k * r)
    return _one(r)
