r"""Linearization of the symbolic models at an equilibrium, (5.22)-(5.24).

:func:`linearize` differentiates any ``ca.Function`` of this package by its named state and
input with ``casadi.jacobian`` (the Jacobian function is built once per model and kept) and
evaluates it at a point.  :func:`rigid_body_linearization` and :func:`closed_loop_linearization`
are the two linearizations the toolbox uses: the rigid body with torque input at ``q = [s, 0]``,
``w = 0`` (the Chapter 5 optimal rule, the LQR comparison of the certificates) and a Chapter 3
closed loop there (the near-equilibrium certificate, the Chapter 5 PD+ prediction).

``reduced=True`` returns the model on ``z = [eps, w]``: the eta row of the full Jacobian vanishes
("a loss of eta", (5.22)) and, on the sphere, ``d eta / d eps = 0`` at the equilibrium, so the
chart linearization is the full one with the eta row and column dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from .closed_loop import closed_loop_model
from .rigid_body import rigid_body_model

__all__ = ["Linearization", "jacobian_model", "linearize", "rigid_body_linearization", "closed_loop_linearization"]


@dataclass(frozen=True)
class Linearization:
    r"""Linear model ``dx = A dx + B du`` of a symbolic model at one point.

    Attributes
    ----------
    A : ndarray (n, n), ``d f / d state``
    B : ndarray (n, m), ``d f / d input`` (``m = 0`` without an input)
    point : dict, the values the model was evaluated at, by input name
    name : str, the model's ``ca.Function`` name
    ss : python-control ``StateSpace`` with ``C = I``, ``D = 0`` (one all-zero input column when
        ``m = 0``, since python-control needs one), or None when not asked for
    """

    A: np.ndarray
    B: np.ndarray
    point: dict
    name: str
    ss: Optional[object] = None


_JACOBIANS: dict = {}


def jacobian_model(f: ca.Function, state: str = "x", input: Optional[str] = None, output: int | str = 0) -> ca.Function:
    r"""``ca.Function`` with the inputs of ``f`` returning ``(A, B)`` = Jacobians of one output, built once.

    Parameters
    ----------
    f : casadi.Function (SX based, as every model of this package)
    state, input : names of the inputs to differentiate by (``input`` None: ``B`` has no columns)
    output : index or name of the output

    Returns
    -------
    casadi.Function
        Named ``<f>_jac``; inputs those of ``f``, outputs ``A`` and ``B``.
    """
    key = (id(f), state, input, output)
    hit = _JACOBIANS.get(key)
    if hit is not None and hit[0] is f:
        return hit[1]
    names = f.name_in()
    syms = [ca.SX.sym(n, f.size_in(i)) for i, n in enumerate(names)]
    y = f.call(dict(zip(names, syms)))
    y = y[output if isinstance(output, str) else f.name_out(output)]
    xs = syms[names.index(state)]
    A = ca.jacobian(y, xs)
    B = ca.jacobian(y, syms[names.index(input)]) if input is not None else ca.SX(y.shape[0], 0)
    jac = ca.Function(f"{f.name()}_jac", syms, [A, B], names, ["A", "B"])
    _JACOBIANS[key] = (f, jac)
    return jac


def linearize(f: ca.Function, *, state: str = "x", input: Optional[str] = None, output: int | str = 0,
              state_space: bool = False, **point) -> Linearization:
    r"""Jacobians of a symbolic model at a point: the linearization (5.22)-(5.24) when the point is an equilibrium.

    Parameters
    ----------
    f : casadi.Function
    state, input : names of the state and input arguments of ``f``
    output : index or name of the differentiated output
    state_space : also build the python-control ``StateSpace``
    **point : the value of every input of ``f``, by name

    Returns
    -------
    Linearization
    """
    jac = jacobian_model(f, state, input, output)
    res = jac.call(point)
    A = np.array(res["A"], dtype=float)
    B = np.array(res["B"], dtype=float).reshape(A.shape[0], -1)
    return Linearization(A, B, dict(point), f.name(), _state_space(A, B) if state_space else None)


def _state_space(A, B):
    import control

    n = A.shape[0]
    Bs = B if B.shape[1] else np.zeros((n, 1))
    return control.ss(A, Bs, np.eye(n), np.zeros((n, Bs.shape[1])))


def _reduce(lin: Linearization, state_space: bool) -> Linearization:
    """The model on z = [eps, w]: the eta row and column dropped."""
    A = lin.A[1:, 1:]
    B = lin.B[1:, :]
    return Linearization(A, B, lin.point, lin.name, _state_space(A, B) if state_space else None)


def _equilibrium(sign) -> np.ndarray:
    if sign not in (1, -1) or isinstance(sign, bool):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    return np.array([float(sign), 0, 0, 0, 0, 0, 0])


def rigid_body_linearization(J, sign: int = 1, *, reduced: bool = False, state_space: bool = False) -> Linearization:
    r"""The rigid body (2.82)-(2.83) with torque input, linearized at ``q = [sign, 0]``, ``w = 0``, ``tau = 0``.

    .. math:: A_\pm = \begin{bmatrix} 0_{4\times4} & \tfrac12\begin{bmatrix}0_{1\times3}\\ \pm I\end{bmatrix}\\
                      0_{3\times4} & 0_{3\times3}\end{bmatrix},\qquad
              B = \begin{bmatrix}0_{4\times3}\\ J^{-1}\end{bmatrix}   \qquad (5.22)\text{-}(5.24).

    Parameters
    ----------
    J : array (3, 3), inertia
    sign : +1 or -1, the equilibrium
    reduced : drop the eta row and column (``z = [eps, w]``, 6 states)
    state_space : also build the python-control ``StateSpace``

    Returns
    -------
    Linearization
        ``A`` 7x7 (6x6 reduced), ``B`` 7x3 (6x3).
    """
    x0 = _equilibrium(sign)
    lin = linearize(rigid_body_model()["f"], state="x", input="tau", state_space=state_space and not reduced,
                    x=x0, tau=np.zeros(3), J=np.asarray(J, dtype=float))
    return _reduce(lin, state_space) if reduced else lin


def closed_loop_linearization(law: int, codes, p, J, sign: int = 1, *, reduced: bool = True,
                              state_space: bool = False) -> tuple[Linearization, np.ndarray]:
    r"""A Chapter 3 regulation closed loop linearized at ``q = [sign, 0]``, ``w = 0``, and the law's linear gain.

    For PD+ (3.15) in the reduced coordinates: ``A = [[0, s/2 I], [-s kp/2 J^-1, -kd J^-1]]`` and
    ``K = -d tau/dz = [s kp/2 I, kd I]``.

    Parameters
    ----------
    law : int, law family code
    codes : 3 Table 3.1 codes
    p : array (10,), packed parameters (:meth:`toolbox.control.law.Controller.packed`)
    J : array (3, 3)
    sign : +1 or -1
    reduced : the chart ``z = [eps, w]`` (default) or the full state ``x``
    state_space : also build the python-control ``StateSpace`` (no input)

    Returns
    -------
    (Linearization, ndarray)
        The closed loop (``B`` with no columns) and ``K = -d tau / d(state)``.
    """
    m = closed_loop_model(int(law), tuple(int(c) for c in codes))
    x0 = _equilibrium(sign)
    J = np.asarray(J, dtype=float)
    p = np.asarray(p, dtype=float)
    lin = linearize(m["f"], state="x", state_space=state_space and not reduced, x=x0, p=p, s=float(sign), J=J)
    K = -linearize(m["tau"], state="x", x=x0, p=p, s=float(sign), J=J).A
    if reduced:
        lin = _reduce(lin, state_space)
        K = K[:, 1:]
    return lin, K
