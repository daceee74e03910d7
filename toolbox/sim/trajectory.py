"""Simulation result: time series, functionals (2.124) and provenance."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.quaternion import qconj as _qconj, qmul as _qmul

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """A simulated closed loop.

    ``x`` has the layout of :mod:`toolbox.sim.engine` (q, omega, q_d, J_q, J_w,
    J_p); ``tau`` is the applied torque at each recorded time; ``sign`` the
    equilibrium (+1 or -1); ``solver`` the integrator and its settings.
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    sign: int
    solver: dict = field(default_factory=dict)
    reference: object = None  # toolbox.sim.reference.Reference, for e_w

    @property
    def q(self) -> np.ndarray:
        return self.x[:, 0:4]

    @property
    def w(self) -> np.ndarray:
        return self.x[:, 4:7]

    @property
    def q_d(self) -> np.ndarray:
        return self.x[:, 7:11]

    @property
    def q_err(self) -> np.ndarray:
        """Error quaternion q~ = conj(q_d) (x) q (3.2) at each sample."""
        return np.array([_qmul(_qconj(qd), q) for qd, q in zip(self.q_d, self.q)])

    @property
    def e_q(self) -> np.ndarray:
        """Error function e_q+- (3.5) for the chosen equilibrium."""
        qe = self.q_err
        return np.column_stack((1.0 - self.sign * qe[:, 0], qe[:, 1:4]))

    @property
    def e_w(self) -> np.ndarray:
        """Angular-velocity error e_w = omega - R(q~)^T omega_d^D(t) (Section 3.1), body frame."""
        from ..core.laws import reference_rate as _reference_rate, tracking_errors as _tracking_errors

        if self.reference is None:
            raise AttributeError("this trajectory has no reference attached")
        ref = self.reference.packed()
        out = np.empty((len(self.t), 3))
        for i, (t, x) in enumerate(zip(self.t, self.x)):
            wd, wdd = _reference_rate(float(t), ref)
            out[i] = _tracking_errors(x[0:4], x[4:7], x[7:11], wd, wdd)[2]
        return out

    @property
    def J_q(self) -> float:
        return float(self.x[-1, 11])

    @property
    def J_w(self) -> float:
        return float(self.x[-1, 12])

    @property
    def J_p(self) -> float:
        return float(self.x[-1, 13])

    @property
    def functionals(self) -> dict:
        """J_q, J_w, J_p of (2.124) at t_final."""
        return {"J_q": self.J_q, "J_w": self.J_w, "J_p": self.J_p}

    @property
    def t_final(self) -> float:
        return float(self.t[-1])

    def metrics(self, settle_deg: float = 1.0) -> dict:
        """peak_torque, peak_torque_axis, settling_time (:mod:`toolbox.sim.metrics`) on the recorded samples."""
        from .metrics import attitude_metrics

        return attitude_metrics(self.t, self.q_err[:, 0], self.tau, settle_deg)

    def summary(self) -> dict:
        return {
            **self.functionals,
            "equilibrium": int(self.sign),
            "final_q": self.q[-1].tolist(),
            "final_w": self.w[-1].tolist(),
            "t_final": self.t_final,
            "solver": dict(self.solver),
        }
