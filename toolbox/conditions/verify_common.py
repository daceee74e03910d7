"""What every simulation check shares: the report, the flow and ball tallies, seeded sampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


__all__ = ["VerifyReport"]


@dataclass(frozen=True)
class VerifyReport:
    """Outcome of :func:`verify`.

    Flow check: ``v_increase_violations`` flow samples outside ``B_delta`` where the Lyapunov
    function increased (in ``runs_with_violation`` runs).  Jump check (Chapter 4): ``jumps`` in
    total, ``jump_violations`` of them decreased V by less than the proven amount (in
    ``runs_with_jump_violation`` runs); ``solution_check_failures`` runs failed
    :func:`~toolbox.sim.hybrid.check_solution`.  ``entered``/``stayed``/``ended_inside``: runs
    that entered ``B_delta``, stayed in ``B_R`` afterwards, ended in ``B_delta``.
    ``assumption_3_1_violations``: runs where the fixed-sign laws saw ``eta <= 0``;
    ``region_exits``: runs that left the region the bounds were derived on (``|e_w| <= Delta``;
    Assumption 3.5 ``eta_eb >= delta_q``; the domain R of Theorem 3.12; breakdown in
    ``details["region"]``) -- reported, not part of :attr:`prediction_holds`.
    """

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
    jumps: int = 0
    jump_violations: int = 0
    runs_with_jump_violation: int = 0
    solution_check_failures: int = 0
    region_exits: int = 0

    @property
    def prediction_holds(self) -> bool:
        return (self.runs_with_violation == 0 and self.entered == self.runs and self.stayed == self.runs
                and self.jump_violations == 0 and self.solution_check_failures == 0)

    def to_dict(self):
        from dataclasses import asdict

        d = asdict(self)
        d["prediction_holds"] = self.prediction_holds
        return d


def _flow_violations(Vdot, tol, outside):
    """(samples, runs (0/1), worst dV/dt) where the proof's V grows by more than ``tol`` outside the ball."""
    bad = outside & (Vdot > tol)
    worst = float(np.max(Vdot[outside])) if np.any(outside) else -np.inf
    return int(bad.sum()), int(bad.any()), worst


def _ball_entry(xn, delta, R):
    """(entered B_delta, stayed within R after entering, ended inside B_delta) of one run, each 0 or 1."""
    inside_idx = np.flatnonzero(xn <= delta)
    entered = int(inside_idx.size > 0)
    stayed = int(entered and bool(np.all(xn[inside_idx[0]:] <= R * (1 + 1e-9))))
    return entered, stayed, int(xn[-1] <= delta)


def _qmul_v(a, b):
    e1, v1 = a[:, :1], a[:, 1:]
    e2, v2 = b[:, :1], b[:, 1:]
    return np.hstack((e1 * e2 - np.sum(v1 * v2, 1, keepdims=True), e1 * v2 + e2 * v1 + np.cross(v1, v2)))


def _rotT(q, v):
    """R(q)^T v for rows."""
    e, x = q[:, :1], q[:, 1:]
    c = np.cross(x, v)
    return v - 2 * e * c + 2 * np.cross(x, c)


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])

# ---------------------------------------------------------------------------
# shared sampling
# ---------------------------------------------------------------------------
def _random_reference_disturbance(rng, b):
    """A reference with |w_d| <= beta_w, |w_d_dot| <= beta_w_dot and a disturbance with |tau_d| <= beta_d."""
    from ..sim.disturbance import Disturbance
    from ..sim.reference import Reference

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
    return ref, dist


def _unit(rng, n=3):
    d = rng.normal(size=n)
    return d / np.linalg.norm(d)


def _qmul1(a, b):
    return _qmul_v(np.asarray(a, float)[None], np.asarray(b, float)[None])[0]
