r"""Linearized near-equilibrium certificate of the Chapter 3 closed loops.

Near the equilibrium ``(q~, e_w) = ([s, 0], 0)`` (regulation, ``q_d = 1``, ``w_d = 0``,
``s = +-1`` the chosen equilibrium) the closed loop of (2.82)-(2.83) with PD+ (3.15), the
sliding surface (3.17), PD+ with exponential gains (3.20) or with nonlinear gains (3.21)
is linearized by ``casadi.jacobian`` on the symbolic closed loop
:func:`toolbox.symbolic.closed_loop_model` (re-exported here as :func:`closed_loop_model`).

Coordinates
-----------
The full state is ``x = [q (4), w (3)]``.  The certificate works in the reduced coordinates
``z = [eps~ (3), e_w (3)]`` of the sphere chart ``eta = s sqrt(1 - |eps|^2)``: the eta row of
the full Jacobian vanishes ("a loss of eta", (5.22)) and ``d eta/d eps = 0`` at the
equilibrium, so ``A_cl = A_full[1:, 1:]`` there; the chart is what makes the Hessians of the
proofs' Lyapunov functions correct (``|e_q|^2 = 2 (1 - s eta) = |eps|^2 + O(|eps|^4)``).

What is reported (:class:`LinearCertificate`)
---------------------------------------------
* ``decay_rate = -max Re eig(A_cl)``: the local exponential rate of ``|z|``.
* ``P`` from ``control.lyap(A_cl^T, Q)`` (``A_cl^T P + P A_cl = -Q``, Q = I by default) and the
  rate it certifies, ``lambda_min(Q, P)/2``.
* The proof's Lyapunov function, as a quadratic form at the equilibrium:

  - sliding (B.31): ``V = 1/2 s^T J s + k_q/2 e_q^T e_q``, ``s = e_w + gamma T_e^T e_q``;
  - PD family, (B.83)/(B.101): ``Y = V + lambda W`` with ``V = 1/2 e_w^T J e_w + k_p/2 xi(|e_q|^2)``
    ((B.10) for ``xi(r) = r``) and ``W = e_q^T T_e J e_w``; lambda the proof's (the one
    :func:`toolbox.conditions.check` reports).  ``V`` alone (lambda = 0) has
    ``V_dot = -k_d |e_w|^2``, only semidefinite: it certifies no exponential rate.

  ``proof_V_hessian`` ``H`` and ``proof_Vdot_hessian`` ``H_dot`` are CasADi Hessians of the
  proof function and of ``grad V . f`` at the equilibrium (so ``V ~ 1/2 z^T H z``,
  ``V_dot ~ 1/2 z^T H_dot z``, and the recheck requires ``H_dot = A^T H + H A``).  The rate the
  proof certifies is ``proof_decay_rate = lambda_min(-H_dot, H)/2`` (``V_dot <= -2 mu V`` gives
  ``|z| <= c e^{-mu t}``); it can never exceed ``decay_rate``.
* LQR: ``control.lqr`` on the open-loop linearization of the rigid body with torque input
  (:func:`toolbox.symbolic.rigid_body_linearization`, reduced the same way) with
  weights (Q_lqr, R), against the law's own linear gain ``K_law = -d tau/dz``.

The certificate is local (the linearization), unsaturated (``torque_limit`` is ignored) and
disturbance-free; it complements, and does not replace, the practical-stability conditions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..control.gains import ExpGains, NonlinearGains, PDPlusGains, SlidingGains
from ..control.law import Controller
from ..errors import ToolboxInputError
from ..symbolic import closed_loop_model, rigid_body_linearization
from .certificate import mapped
from .params import Bounds, HybridPDGains, HybridSlidingGains
from .verdict import _f

__all__ = ["LinearCertificate", "closed_loop_model", "linearized_certificate", "LAW_OF_THEOREM", "law_setup"]

#: theorem -> the law whose closed loop is linearized (hybrid laws flow like their continuous ones near 0)
LAW_OF_THEOREM = {"3.5": "sliding", "C3.1": "pd+", "3.9": "pd+exp", "3.10": "pd+nonlinear", "4.1": "pd+",
                  "4.2": "sliding"}
_THEOREM_OF_LAW = {"sliding": "3.5", "pd+": "C3.1", "pd+exp": "3.9", "pd+nonlinear": "3.10"}

LYAP_RTOL = 1e-9
HESS_RTOL = 1e-8


# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearCertificate:
    """Linearized certificate (module docstring); ``certified`` as for :class:`Certificate`.

    Rates are exponential rates of ``|z|`` [1/s].  ``eigenvalues``: of ``A`` (= A_cl, 6x6).
    """

    name: str
    law: str
    sign: int
    feasible: bool
    decay_rate: float
    eigenvalues: np.ndarray
    A: np.ndarray
    P: Optional[np.ndarray]
    Q: np.ndarray
    P_decay_rate: float
    proof_V_hessian: np.ndarray
    proof_Vdot_hessian: np.ndarray
    proof_decay_rate: float
    proof_lambda: Optional[float]
    proof_function: str
    law_gain: np.ndarray
    lqr_gain: np.ndarray
    lqr_decay_rate: float
    lqr_Q: np.ndarray
    lqr_R: np.ndarray
    solver: str
    solver_version: str
    status: str
    tolerances: dict
    recheck_ok: bool = False
    info: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        return self.status == "optimal" and bool(self.recheck_ok)

    @property
    def margin(self) -> float:
        return self.decay_rate

    def to_dict(self) -> dict:
        m = lambda a: None if a is None else np.asarray(a).round(12).tolist()
        return {
            "name": self.name, "law": self.law, "sign": self.sign, "feasible": bool(self.feasible),
            "certified": self.certified, "decay_rate": _f(self.decay_rate),
            "eigenvalues": [[_f(e.real), _f(e.imag)] for e in np.asarray(self.eigenvalues)],
            "P_decay_rate": _f(self.P_decay_rate), "proof_decay_rate": _f(self.proof_decay_rate),
            "proof_lambda": _f(self.proof_lambda), "proof_function": self.proof_function,
            "lqr_decay_rate": _f(self.lqr_decay_rate),
            "A": m(self.A), "P": m(self.P), "Q": m(self.Q), "proof_V_hessian": m(self.proof_V_hessian),
            "proof_Vdot_hessian": m(self.proof_Vdot_hessian), "law_gain": m(self.law_gain),
            "lqr_gain": m(self.lqr_gain), "lqr_Q": m(self.lqr_Q), "lqr_R": m(self.lqr_R),
            "solver": self.solver, "solver_version": self.solver_version, "status": self.status,
            "tolerances": dict(self.tolerances), "recheck_ok": bool(self.recheck_ok),
            "info": {k: (_f(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in self.info.items()},
        }


def _law_name(theorem_or_law, gains):
    key = str(theorem_or_law).strip()
    if key.lower().startswith("corollary"):
        key = "C" + key.split()[-1]
    if key in LAW_OF_THEOREM:
        return LAW_OF_THEOREM[key], key
    if key in _THEOREM_OF_LAW:
        return key, _THEOREM_OF_LAW[key]
    raise ToolboxInputError("theorem", f"no linearized certificate for {theorem_or_law!r}; expected one of "
                                       f"{list(LAW_OF_THEOREM) + list(_THEOREM_OF_LAW)}")


def law_setup(theorem_or_law, gains):
    """(law name, theorem, Controller) of the continuous law whose closed loop is linearized."""
    law, theorem = _law_name(theorem_or_law, gains)
    g = gains
    if isinstance(g, HybridPDGains):
        g = PDPlusGains(g.kp, g.kd)
    elif isinstance(g, HybridSlidingGains):
        g = SlidingGains(g.kq, g.kw, g.gamma)
    if law == "pd+exp" and isinstance(g, PDPlusGains):
        law = "pd+"
    if law == "pd+" and isinstance(g, ExpGains):
        law = "pd+exp"
    if law == "pd+" and isinstance(g, NonlinearGains):
        law = "pd+nonlinear"
    try:
        ctrl = Controller(law=law, gains=g, equilibrium="+")
    except ToolboxInputError as e:
        raise ToolboxInputError("gains", f"Theorem {theorem} ({law}): {e.problem}") from None
    return law, theorem, ctrl


def _gen_rate(Hdot, H):
    """0.5 lambda_min(-Hdot, H): the rate of |z| a quadratic form 1/2 z^T H z certifies (nan if H is not > 0)."""
    if np.linalg.eigvalsh(H)[0] <= 0:
        return math.nan
    return 0.5 * float(sla.eigh(-0.5 * (Hdot + Hdot.T), 0.5 * (H + H.T), eigvals_only=True)[0])


def linearized_certificate(theorem_or_law, gains, bounds: Optional[Bounds] = None, Q=None, *, R=None, lqr_Q=None,
                           sign: int = 1, lam: Optional[float] = None) -> LinearCertificate:
    """Linearized near-equilibrium certificate (module docstring).

    ``theorem_or_law``: "3.5", "C3.1", "3.9", "3.10" (also "4.1"/"4.2": their flows near the
    equilibrium) or a law name ("sliding", "pd+", "pd+exp", "pd+nonlinear").  ``bounds`` gives the
    inertia (default Section 2.8.1) and, for the PD family, the proof's lambda (that of
    :func:`toolbox.conditions.check`); ``lam`` overrides it.  ``Q`` (6x6 or 6 weights, SPD)
    is the right-hand side of the Lyapunov equation; ``lqr_Q`` (6x6, default I) and ``R``
    (3x3, default I) the LQR weights.  ``sign``: the equilibrium (+1 or -1).
    """
    import control

    if sign not in (1, -1) or isinstance(sign, bool):
        raise ToolboxInputError("sign", f"must be +1 or -1, got {sign!r}")
    b = Bounds() if bounds is None else bounds
    if not isinstance(b, Bounds):
        raise ToolboxInputError("bounds", "must be a toolbox.conditions.Bounds")
    law, theorem, ctrl = law_setup(theorem_or_law, gains)
    Qm = _spd(Q, 6, "Q")
    Ql = _spd(lqr_Q, 6, "lqr_Q")
    Rm = _spd(R, 3, "R")
    law_code, p, c = ctrl.packed()
    m = closed_loop_model(int(law_code), tuple(int(k) for k in c))
    J = np.asarray(b.inertia, float)
    s = float(sign)
    z0 = np.zeros(6)
    A = np.array(m["A_z"](z0, p, s, J))
    K_law = np.array(m["K_z"](z0, p, s, J))
    x0 = np.array([s, 0, 0, 0, 0, 0, 0])
    A_full = np.array(m["A"](x0, p, s, J))
    eig = np.linalg.eigvals(A)
    decay = float(-np.max(eig.real))
    hurwitz = decay > 0

    # python-control: poles of the StateSpace and the Lyapunov equation A^T P + P A = -Q
    sys = control.ss(A, np.zeros((6, 1)), np.eye(6), np.zeros((6, 1)))
    poles = np.asarray(control.poles(sys))
    poles_ok = _same_spectrum(poles, eig)
    P = None
    lyap_res = math.inf
    P_rate = math.nan
    if hurwitz:
        P = np.asarray(control.lyap(A.T, Qm))
        P = 0.5 * (P + P.T)
        lyap_res = float(np.linalg.norm(A.T @ P + P @ A + Qm) / max(1.0, np.linalg.norm(Qm)))
        P_rate = _gen_rate(-Qm, P)

    # the proof's Lyapunov function at the equilibrium
    if law == "sliding":
        lam_p, fname = None, "V = 1/2 s^T J s + kq/2 e_q^T e_q (B.31)"
        lam_eval = 0.0
    else:
        if lam is None:
            from .theorems import check

            lam = check(theorem if theorem in ("C3.1", "3.9", "3.10") else "C3.1",
                        gains if theorem in ("C3.1", "3.9", "3.10") else PDPlusGains(gains.kp, gains.kd), b).lam
        lam_p = float(lam) if lam is not None and math.isfinite(lam) else 0.0
        lam_eval = lam_p
        fname = "Y = V + lambda e_q^T T_e J e_w, V = 1/2 e_w^T J e_w + kp/2 xi(|e_q|^2) (B.83)/(B.101)"
    H = np.array(m["H_V"](z0, p, s, J, lam_eval))
    Hd = np.array(m["H_Vdot"](z0, p, s, J, lam_eval))
    hess_res = float(np.linalg.norm(Hd - (A.T @ H + H @ A)) / max(1.0, np.linalg.norm(Hd)))
    proof_rate = _gen_rate(Hd, H)
    info = {"lyap_residual": lyap_res, "hessian_consistency": hess_res, "poles_match": bool(poles_ok),
            "A_full_eta_row_zero": bool(np.allclose(A_full[0], 0.0, atol=1e-14)),
            "theorem": theorem}
    if law != "sliding":
        H0 = np.array(m["H_V"](z0, p, s, J, 0.0))
        Hd0 = np.array(m["H_Vdot"](z0, p, s, J, 0.0))
        info["V_decay_rate"] = _gen_rate(Hd0, H0)  # 0: V_dot = -kd |e_w|^2 is only semidefinite
        # the proofs admit lambda in (0, min{2 sqrt(kp/j_M), 1}) (Y > 0, chapter3._pd_practical)
        lam_top = min(2.0 * math.sqrt(float(p[0]) / float(np.linalg.eigvalsh(J)[-1])), 1.0)
        grid = lam_top * np.linspace(1e-3, 0.999, 200)
        # the proof's Hessians at every lambda of the grid, in one mapped call each
        Hl, Hdl = (mapped(m[key], len(grid), z0, p, s, J, grid.reshape(1, -1)) for key in ("H_V", "H_Vdot"))
        rates = np.nan_to_num(np.array([_gen_rate(Hd_k, H_k) for H_k, Hd_k in zip(Hl, Hdl)]), nan=-math.inf)
        k = int(np.argmax(rates))
        info["proof_decay_rate_best_lambda"] = float(rates[k])
        info["best_lambda"] = float(grid[k])

    # LQR on the open-loop linearization (rigid body with torque input, (5.22)-(5.24))
    ol = rigid_body_linearization(J, int(sign), reduced=True)
    A_ol, B_ol = ol.A, ol.B
    K_lqr, _, E_lqr = control.lqr(A_ol, B_ol, Ql, Rm)
    K_lqr = np.asarray(K_lqr)
    split_res = float(np.linalg.norm(A - (A_ol - B_ol @ K_law)))
    info.update(open_loop_split_residual=split_res,
                lqr_law_gain_rel_diff=float(np.linalg.norm(K_lqr - K_law) / np.linalg.norm(K_law)),
                lqr_gain_attitude_block=float(np.linalg.norm(K_lqr[:, :3], 2)),
                lqr_gain_rate_block=float(np.linalg.norm(K_lqr[:, 3:], 2)),
                law_gain_attitude_block=float(np.linalg.norm(K_law[:, :3], 2)),
                law_gain_rate_block=float(np.linalg.norm(K_law[:, 3:], 2)))
    lqr_rate = float(-np.max(np.asarray(E_lqr).real))

    recheck = (poles_ok and hess_res <= HESS_RTOL and split_res <= 1e-10
               and (not hurwitz or (lyap_res <= LYAP_RTOL and np.linalg.eigvalsh(P)[0] > 0)))
    if not hurwitz:
        status = "infeasible"
    else:
        status = "optimal" if recheck else "recheck_failed"
    tol = {"lyap_rtol": LYAP_RTOL, "hessian_rtol": HESS_RTOL, "poles": "control.poles vs numpy.linalg.eigvals"}
    return LinearCertificate(
        f"linearized closed loop ({law}, equilibrium {'+' if sign > 0 else '-'})", law, int(sign), bool(hurwitz),
        decay, eig, A, P, Qm, P_rate, H, Hd, proof_rate, lam_p, fname, K_law, K_lqr, lqr_rate, Ql, Rm,
        "python-control lyap/lqr + casadi.jacobian", f"control {control.__version__}, casadi {ca.__version__}",
        status, tol, recheck_ok=bool(recheck), info=info)


def _same_spectrum(a, b, rtol=1e-8):
    a = np.sort_complex(np.asarray(a, complex))
    b = np.sort_complex(np.asarray(b, complex))
    if a.shape != b.shape:
        return False
    # match greedily (sorting complex pairs can interleave on ties)
    used = np.zeros(len(b), bool)
    for z in a:
        d = np.abs(b - z) + used * 1e300
        k = int(np.argmin(d))
        if d[k] > rtol * max(1.0, abs(z)):
            return False
        used[k] = True
    return True


def _spd(M, n, name):
    if M is None:
        return np.eye(n)
    A = np.asarray(M, float)
    if A.shape == (n,):
        A = np.diag(A)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise ToolboxInputError(name, f"must be {n} weights or an {n}x{n} finite matrix, got shape {A.shape}")
    if not np.allclose(A, A.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(A).max())):
        raise ToolboxInputError(name, "must be symmetric")
    if np.linalg.eigvalsh(A)[0] <= 0:
        raise ToolboxInputError(name, "must be positive definite")
    return 0.5 * (A + A.T)
