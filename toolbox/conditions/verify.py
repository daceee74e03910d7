r"""Simulation check of a theorem's prediction (Chapter 3 laws simulable by toolbox.sim.simulate).

For ``runs`` seeded random initial states in the theorem's region, each with a random reference
(``|w_d| <= beta_w``, ``|w_d_dot| <= beta_w_dot``) and disturbance (constant plus sinusoid,
``|tau_d| <= beta_d``), simulate (compiled RK4) and check along the trajectory:

* the proof's Lyapunov function (sliding: V of (B.31) with x = [e_q; s]; PD family:
  ``Y = V + lambda W`` of (B.83)/(B.101) with the lambda chosen by :func:`check`) is
  nonincreasing wherever ``|x| > delta`` (its derivative is taken along the exact closed-loop
  vector field by a central difference, including the disturbance);
* the trajectory enters ``B_delta`` and stays in the ultimate ball ``B_R`` afterwards; and it
  ends inside ``B_delta``.

Hybrid (4.x), output-feedback (3.11/3.12/C3.2) and Chapter 6/8 laws are not simulable with the
single-run simulator yet: ``verify`` raises for them (left for the hybrid/observer engines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ToolboxInputError

__all__ = ["verify", "VerifyReport"]


@dataclass(frozen=True)
class VerifyReport:
    theorem: str
    feasible: bool
    failed_conditions: tuple
    runs: int
    seed: int
    delta: float
    R: float
    v_increase_violations: int
    runs_with_violation: int
    entered: int
    stayed: int
    ended_inside: int
    max_final_norm: float
    assumption_3_1_violations: int
    details: dict = field(default_factory=dict)

    @property
    def prediction_holds(self) -> bool:
        return self.runs_with_violation == 0 and self.entered == self.runs and self.stayed == self.runs

    def to_dict(self):
        from dataclasses import asdict

        d = asdict(self)
        d["prediction_holds"] = self.prediction_holds
        return d


def _qmul_v(a, b):
    e1, v1 = a[:, :1], a[:, 1:]
    e2, v2 = b[:, :1], b[:, 1:]
    return np.hstack((e1 * e2 - np.sum(v1 * v2, 1, keepdims=True), e1 * v2 + e2 * v1 + np.cross(v1, v2)))


def _rotT(q, v):
    """R(q)^T v for rows."""
    e, x = q[:, :1], q[:, 1:]
    c = np.cross(x, v)
    return v - 2 * e * c + 2 * np.cross(x, c)


def verify(theorem, gains, bounds, *, runs: int = 200, seed: int = 0, t_final: float = 60.0, dt: float = 0.02,
           record_every: int = 5, eta_min: float = 0.2) -> VerifyReport:
    """Monte Carlo check of Theorem 3.5 / 3.9 / C3.1 / 3.10 (see module docstring)."""
    from ..attitude.dynamics import RigidBody
    from ..control._kernels import _reference_rate
    from ..control.gains import ExpGains, Law, NonlinearGains, PDPlusGains, SlidingGains
    from ..control.law import Controller
    from ..sim._engine import _rhs
    from ..sim.disturbance import Disturbance
    from ..sim.reference import Reference
    from ..sim.simulate import ClosedLoop, simulate
    from .api import _theorem, check
    from .chapter3 import pd_lyapunov_bounds

    t = _theorem(theorem)
    laws = {"3.5": Law.SLIDING, "3.9": Law.PD_EXP, "C3.1": Law.PD_PLUS, "3.10": Law.PD_NONLINEAR}
    if t not in laws:
        raise ToolboxInputError("theorem", f"verify simulates 3.5, 3.9, C3.1, 3.10 (Chapter 3 laws); got {t}")
    v = check(t, gains, bounds)
    b = bounds
    body = RigidBody(b.inertia)
    J = body.J_B
    ctrl = Controller(law=laws[t], gains=gains, equilibrium="+")
    lam = v.lam if v.lam is not None and math.isfinite(v.lam) else 0.0
    delta = v.delta if v.delta is not None else 0.0
    if t == "3.5":
        c6 = 0.5 * min(gains.kq, b.j_m)
        c7 = 0.5 * max(gains.kq, b.j_M)
        R = math.sqrt(c7 / c6) * delta
    else:
        alpha_hi = 1.0
        if isinstance(gains, ExpGains):
            alpha_hi = math.exp(2 * gains.k1)
        elif isinstance(gains, NonlinearGains):
            alpha_hi = float(gains.alpha(2.0))
        cm, cM = pd_lyapunov_bounds(gains.kp, gains.kp * alpha_hi, lam, b)
        R = math.sqrt(cM / cm) * delta
    _, xi_fn = None, None
    if not isinstance(gains, SlidingGains):
        alpha, _, _ = gains.functions()
        xi_fn = alpha.xi

    rng = np.random.default_rng(seed)
    n_viol = n_runs_viol = entered = stayed = ended = a31 = 0
    max_final = 0.0
    worst = -math.inf
    for k in range(runs):
        A = rng.normal(size=3)
        A *= b.w_d * rng.random() / max(np.linalg.norm(A), 1e-300)
        nA = np.linalg.norm(A)
        f = (b.w_d_dot / nA) * rng.random() * np.ones(3) if nA > 0 else np.zeros(3)
        ref = Reference(amplitude=A, frequency=f, phase=rng.uniform(0, 2 * np.pi, 3))
        c = rng.normal(size=3)
        c *= 0.5 * b.disturbance / np.linalg.norm(c)
        B = rng.normal(size=3)
        B *= 0.5 * b.disturbance / np.linalg.norm(B)
        dist = Disturbance(constant=c, amplitude=B, frequency=rng.uniform(0.01, 0.5, 3), phase=rng.uniform(0, 6.3, 3))
        loop = ClosedLoop(body=body, controller=ctrl, reference=ref, disturbance=dist)
        eta0 = rng.uniform(eta_min, 1.0)
        d = rng.normal(size=3)
        d *= math.sqrt(1 - eta0 ** 2) / np.linalg.norm(d)
        q0 = np.concatenate(([eta0], d))
        wdir = rng.normal(size=3)
        wd0 = ref.rate(0.0)[0]
        e_w0 = wdir / np.linalg.norm(wdir) * rng.random() * 0.5 * b.delta_w * math.sqrt(b.j_m / b.j_M)
        w0 = e_w0 + _rotT(q0[None], wd0[None])[0]
        traj = simulate(loop, q0, w0, t_final, solver="RK4", dt=dt, record_every=record_every, sign=1)
        args = loop.kernel_args(1)
        Jm, Ji, law, p, cc, sf, refp, distp, known = args
        z3, z4 = np.zeros(3), np.zeros(4)
        T, X = traj.t, traj.x
        F = np.array([_rhs(tt, xx, Jm, Ji, law, p, cc, sf, refp, distp, z3, known, z4, z3) for tt, xx in zip(T, X)])

        def lyap(tt, XX):
            WD = np.array([_reference_rate(s, refp)[0] for s in tt])
            qd = XX[:, 7:11] / np.linalg.norm(XX[:, 7:11], axis=1, keepdims=True)
            qq = XX[:, 0:4] / np.linalg.norm(XX[:, 0:4], axis=1, keepdims=True)
            qe = _qmul_v(qd * np.array([1, -1, -1, -1]), qq)
            ew = XX[:, 4:7] - _rotT(qe, WD)
            eq = np.column_stack((1 - qe[:, 0], qe[:, 1:]))
            r = np.sum(eq * eq, 1)
            if t == "3.5":
                s = ew + gains.gamma * qe[:, 1:] / 2
                Vv = 0.5 * np.einsum("ij,jk,ik->i", s, J, s) + 0.5 * gains.kq * r
                xn = np.sqrt(r + np.sum(s * s, 1))
            else:
                Vv = (0.5 * np.einsum("ij,jk,ik->i", ew, J, ew) + 0.5 * gains.kp * xi_fn(r)
                      + lam * 0.5 * np.einsum("ij,jk,ik->i", qe[:, 1:], J, ew))
                xn = np.sqrt(r + np.sum(ew * ew, 1))
            return Vv, xn, qe[:, 0]

        h = 1e-5
        Vp, _, _ = lyap(T + h, X + h * F)
        Vm, _, _ = lyap(T - h, X - h * F)
        Vdot = (Vp - Vm) / (2 * h)
        V0, xn, eta = lyap(T, X)
        outside = xn > delta * (1 + 1e-9)
        tol = 1e-7 * (1.0 + np.abs(V0))
        bad = outside & (Vdot > tol)
        n_viol += int(bad.sum())
        n_runs_viol += int(bad.any())
        if np.any(outside):
            worst = max(worst, float(np.max(Vdot[outside])))
        inside_idx = np.flatnonzero(xn <= delta)
        if inside_idx.size:
            entered += 1
            if np.all(xn[inside_idx[0]:] <= R * (1 + 1e-9)):
                stayed += 1
        ended += int(xn[-1] <= delta)
        max_final = max(max_final, float(xn[-1]))
        a31 += int(np.any(eta <= 0))
    return VerifyReport(t, v.feasible, tuple(v.failed), runs, seed, float(delta), float(R), n_viol, n_runs_viol,
                        entered, stayed, ended, max_final, a31, {"max_Vdot_outside": worst, "lambda": lam,
                                                                  "t_final": t_final, "dt": dt})
