r"""Table 5.2, the ||e_f+-|| rows: which weights Q, R or which reading of (5.33)-(5.34) reproduce them?

The rule's terminal error is ``e_f = H^-1 [e0 + c_w t_f w0]``, ``H = I + c_h t_f^3 J^-1 R^-1 J^-1 Q``.
Candidate readings of (5.33)-(5.34):

* ``re-derived``: ``c_h = 1/12``, ``c_w = 1/2`` (the kinematics' 1/2 kept throughout;
  :mod:`toolbox.selection.optimal`, the default);
* ``OCR``: ``c_h = 1/6``, ``c_w = 1`` (as printed);
* ``mixed-H``: ``c_h = 1/6``, ``c_w = 1/2``; ``mixed-w``: ``c_h = 1/12``, ``c_w = 1``;

each with the initial error read as ``eps`` (``e0+- = +-eps~``) or ``angle``
(``e0+ = theta/2 k``, ``e0- = (theta - 2 pi)/2 k``).  Weights (only ``R^-1 Q`` enters):
``Q = R = I``; ``Q = rho I, R = I`` with the rho that minimises the largest relative error over the
six printed norms (log grid 1e-3..1e3, then golden refinement); a diagonal ``Q = diag(q1, q2, q3)``
fitted by least squares (log-parameters, SciPy) to the six norms.  ``t_f = 30 s``, the table's horizon,
except in one more row per reading where ``rho`` and ``t_f`` are both free (minimax, Nelder-Mead
from 15 starts): the horizon moves the drift term ``c_w t_f w0`` against ``H``.

:func:`search` returns one row per (reading, error reading, weights): the six norms and the
largest relative error.  The re-derived reading with ``Q = R = I`` equals
:func:`toolbox.selection.optimal_rule`'s evidence (checked in the tests).
"""

from __future__ import annotations

import math

import numpy as np

from toolbox.attitude.quaternion import from_euler
from toolbox.selection.optimal import ErrorReading, initial_errors

from .table_5_2 import CASES

__all__ = ["READINGS", "terminal_norms", "search"]

#: (c_h, c_w) of each reading
READINGS = {"re-derived": (1.0 / 12.0, 0.5), "OCR": (1.0 / 6.0, 1.0), "mixed-H": (1.0 / 6.0, 0.5),
            "mixed-w": (1.0 / 12.0, 1.0)}
J = np.diag([4.35, 4.33, 3.664])
TF = 30.0


def _printed():
    return np.array([v for c in CASES.values() for v in c["e_f"]])


def terminal_norms(reading: str, error_reading: str, qdiag, t_final: float = TF) -> np.ndarray:
    """(|e_f+|, |e_f-|) of sims 1-3 (six numbers) with ``Q = diag(qdiag)``, ``R = I``."""
    ch, cw = READINGS[reading]
    Ji = np.linalg.inv(J)
    H = np.eye(3) + ch * t_final ** 3 * Ji @ Ji @ np.diag(np.broadcast_to(np.asarray(qdiag, float), 3))
    out = []
    for c in CASES.values():
        q0 = from_euler(*c["euler"], degrees=True)
        ep, em = initial_errors(q0, c["w0"], ErrorReading(error_reading))
        w0 = np.asarray(c["w0"], float)
        out += [np.linalg.norm(np.linalg.solve(H, e + cw * t_final * w0)) for e in (ep, em)]
    return np.array(out)


def _worst(x):
    return float(np.max(np.abs(x / _printed() - 1.0)))


def _best_rho(reading, er):
    grid = np.geomspace(1e-3, 1e3, 601)
    errs = [_worst(terminal_norms(reading, er, r)) for r in grid]
    i = int(np.argmin(errs))
    lo, hi = math.log(grid[max(i - 1, 0)]), math.log(grid[min(i + 1, len(grid) - 1)])
    g = (math.sqrt(5) - 1) / 2
    for _ in range(80):  # golden section on the bracket
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if _worst(terminal_norms(reading, er, math.exp(a))) < _worst(terminal_norms(reading, er, math.exp(b))):
            hi = b
        else:
            lo = a
    return math.exp(0.5 * (lo + hi))


def _best_diag(reading, er, rho0):
    from scipy.optimize import least_squares

    res = least_squares(lambda z: terminal_norms(reading, er, np.exp(z)) / _printed() - 1.0,
                        np.full(3, math.log(rho0)), method="lm", xtol=1e-12, ftol=1e-12)
    return np.exp(res.x)


def _best_rho_tf(reading, er):
    from scipy.optimize import minimize

    def worst(z):
        return _worst(terminal_norms(reading, er, math.exp(z[0]), t_final=math.exp(z[1])))

    best = None
    for t0 in (10.0, 20.0, 30.0, 40.0, 60.0):
        for r0 in (0.1, 1.0, 10.0):
            r = minimize(worst, [math.log(r0), math.log(t0)], method="Nelder-Mead",
                         options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000})
            if best is None or r.fun < best.fun:
                best = r
    return math.exp(best.x[0]), math.exp(best.x[1])


def search() -> list:
    """All candidate rows (module docstring), ordered as READINGS x (eps, angle) x weights."""
    rows = []
    for reading in READINGS:
        for er in ("eps", "angle"):
            rho = _best_rho(reading, er)
            qd = _best_diag(reading, er, rho)
            rho_t, tf = _best_rho_tf(reading, er)
            for label, q, t_f in (("Q = R = I", 1.0, TF), (f"Q = {rho:.4g} I", rho, TF),
                                  ("Q = diag(" + ", ".join(f"{x:.4g}" for x in qd) + ")", qd, TF),
                                  (f"Q = {rho_t:.4g} I, t_f = {tf:.4g} s", rho_t, tf)):
                n = terminal_norms(reading, er, q, t_final=t_f)
                rows.append({"reading": reading, "error_reading": er, "weights": label,
                             "q": np.broadcast_to(q, 3).tolist(), "t_final": t_f, "norms": n.tolist(),
                             "max_rel_err": _worst(n)})
    return rows


if __name__ == "__main__":  # the table of docs/findings.md
    print("| (5.33)-(5.34) | e0 | weights | s1 + | s1 - | s2 + | s2 - | s3 + | s3 - | max rel. err |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    p = _printed()
    print("| printed | | | " + " | ".join(f"{x * 1e3:.2f}" for x in p) + " | |")
    for r in search():
        print(f"| {r['reading']} | {r['error_reading']} | {r['weights']} | "
              + " | ".join(f"{x * 1e3:.2f}" for x in r["norms"]) + f" | {100 * r['max_rel_err']:.1f} % |")
