"""The sampled solution of a Chapter 7 pointing run and its summary (footprints, errors, functionals).

:func:`toolbox.guidance.pointing.simulate_pointing` returns it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..attitude.quaternion import from_rotation_matrix
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from ..sim.hybrid import HybridSolution, HybridSystem, check_solution
from ..errors import ToolboxInputError
from ..orbit.constants import OMEGA_EARTH
from . import _pointing_kernel as K
from .footprint import footprints
from .target import leader_orbit_frame
from .pointing_case import PointingCase, ReferenceType


__all__ = ["PointingTrajectory"]


@dataclass(frozen=True)
class PointingTrajectory:
    """Sampled closed-loop solution; ``x`` in the layout of :mod:`._pointing_kernel`, ``aux`` forces, torques, references."""

    case: PointingCase
    t: np.ndarray
    x: np.ndarray
    aux: np.ndarray
    solver: dict
    hybrid: Optional[HybridSolution] = None  # the (t, j, x) solution when attitude_law = "hybrid-formation"
    system: Optional[HybridSystem] = None  # a PointingHybridSystem

    # -- hybrid time ---------------------------------------------------------
    @property
    def h(self) -> np.ndarray:
        """(N, 2): h_l, h_f (the fixed signs for the Chapter 3 laws)."""
        return self.x[:, K.IX_HL:K.IX_HF + 1]

    def jumps_of(self, who: str) -> int:
        h = self.h[:, 0 if who == "leader" else 1]
        return int(np.sum(h[1:] != h[:-1]))

    def jump_times_of(self, who: str) -> np.ndarray:
        h = self.h[:, 0 if who == "leader" else 1]
        return self.t[1:][h[1:] != h[:-1]]

    def check(self, jump_tol: float = 1e-12):
        """:func:`toolbox.sim.hybrid.check_solution` of the hybrid run (flows in C, jumps from D, x+ = G(x))."""
        if self.hybrid is None:
            raise ToolboxInputError("controller.attitude_law", "only a hybrid-formation run has a hybrid solution")
        return check_solution(self.system, self.hybrid, jump_tol=jump_tol)

    # -- states --------------------------------------------------------------
    @property
    def r_l(self):
        return self.x[:, 0:3]

    @property
    def p(self):
        return self.x[:, 6:9]

    @property
    def p_dot(self):
        return self.x[:, 9:12]

    @property
    def position_error(self):
        return self.p - self.case.p_d

    @property
    def force(self):
        return self.aux[:, 0:3]

    @property
    def torque_leader(self):
        return self.aux[:, 3:6]

    @property
    def torque_follower(self):
        return self.aux[:, 6:9]

    def R_IL(self) -> np.ndarray:
        mu = self.case.orbit.mu
        out = np.empty((len(self.t), 3, 3))
        for k, x in enumerate(self.x):
            r, v = x[0:3], x[3:6]
            out[k] = leader_orbit_frame(r, v, -mu * r / (r @ r) ** 1.5)[0]
        return out

    def r_f(self) -> np.ndarray:
        R = self.R_IL()
        return self.r_l + np.einsum("kij,kj->ki", R, self.p)

    def _q(self, sl):
        return self.x[:, sl]

    def attitude(self, who: str, desired: bool = False) -> np.ndarray:
        sl = {("leader", False): slice(12, 16), ("follower", False): slice(19, 23),
              ("leader", True): slice(26, 30), ("follower", True): slice(30, 34)}[(who, desired)]
        return self.x[:, sl]

    def rate_error(self, who: str) -> np.ndarray:
        """e_w = omega - R(q~)^T omega_d^D (body frame)."""
        q, qd = self.attitude(who), self.attitude(who, True)
        w = self.x[:, 16:19] if who == "leader" else self.x[:, 23:26]
        wD = self.aux[:, 9:12] if who == "leader" else self.aux[:, 15:18]
        out = np.empty_like(w)
        for k in range(len(self.t)):
            qe = _qmul(_qconj(qd[k]), q[k])
            out[k] = w[k] - _rotation_matrix(qe).T @ wD[k]
        return out

    def attitude_error(self, who: str) -> np.ndarray:
        """Error quaternions q~ = conj(q_d) (x) q (3.2), (N, 4)."""
        q, qd = self.attitude(who), self.attitude(who, True)
        return np.array([_qmul(_qconj(a), b) for a, b in zip(qd, q)])

    def desired_rate(self, who: str) -> tuple[np.ndarray, np.ndarray]:
        """(omega^d_{i,d}, its D-frame derivative) in the desired frame."""
        return (self.aux[:, 9:12], self.aux[:, 12:15]) if who == "leader" else (self.aux[:, 15:18], self.aux[:, 18:21])

    def relative_desired(self) -> np.ndarray:
        """Follower desired attitude relative to F^l, q_l,fd = conj(q_IL) (x) q_IDf, sign-continuous (Fig. 7.2)."""
        R = self.R_IL()
        out = []
        prev = None
        for k in range(len(self.t)):
            q = _qmul(_qconj(from_rotation_matrix(R[k])), self.x[k, 30:34])
            if prev is not None and q @ prev < 0:
                q = -q
            out.append(q)
            prev = q
        return np.array(out)

    def boresight(self, who: str, desired: bool = False) -> np.ndarray:
        q = self.attitude(who, desired)
        return np.array([_rotation_matrix(qk)[:, 2] for qk in q])

    def footprints(self, who: str, desired: bool = False):
        """(lat_deg, lon_deg, points_E, hit) of body z (or the desired z) - :func:`footprint.footprints`."""
        pos = self.r_l if who == "leader" else self.r_f()
        alpha = self.case.target.alpha if self.case.target is not None else 0.0
        omega_e = self.case.target.omega_e if self.case.target is not None else OMEGA_EARTH
        return footprints(self.t, pos, self.boresight(who, desired), self.case.earth, alpha=alpha, omega_e=omega_e)

    def footprint_distance(self) -> np.ndarray:
        """|footprint_leader - footprint_follower| [m] per sample (NaN where either misses)."""
        _, _, a, _ = self.footprints("leader")
        _, _, b, _ = self.footprints("follower")
        return np.linalg.norm(a - b, axis=1)

    def boresight_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Desired rates relative to the frame the reference is generated in, in F^d (leader, follower).

        Target mode: omega^d_{i,d} (7.25); nadir mode: omega^d_{l,d} (7.4), i.e. the inertial
        rate minus the orbit rate R^d_l omega^l_{i,l}.  Their z (boresight) components are zero
        by (7.23)/(7.4).
        """
        wl, _ = self.desired_rate("leader")
        wf, _ = self.desired_rate("follower")
        if self.case.reference is ReferenceType.TARGET:
            return wl, wf
        mu = self.case.orbit.mu
        out = []
        for w, sl in ((wl, slice(26, 30)), (wf, slice(30, 34))):
            o = np.empty_like(w)
            for k, x in enumerate(self.x):
                w_il = np.cross(x[0:3], x[3:6]) / (x[0:3] @ x[0:3])
                o[k] = w[k] - _rotation_matrix(x[sl]).T @ w_il
            out.append(o)
        return out[0], out[1]

    def target_elevation(self, who: str) -> Optional[np.ndarray]:
        """Elevation [deg] of the spacecraft above the target's horizon (target mode; None for nadir).

        The target is in view when it is positive; the thesis keeps tracking it when not
        (Section 7.3.2), and the boresight then meets the Earth before the target.
        """
        if self.case.target is None:
            return None
        pos = self.r_l if who == "leader" else self.r_f()
        out = np.empty(len(self.t))
        for k, t in enumerate(self.t):
            r_t = self.case.target.inertial(float(t))[0]
            d = pos[k] - r_t
            out[k] = math.degrees(math.asin((r_t @ d) / (np.linalg.norm(r_t) * np.linalg.norm(d))))
        return out

    def functionals(self) -> dict:
        xf = self.x[-1]
        return {
            "J_pos": float(xf[34]), "J_vel": float(xf[35]), "J_pow": float(xf[36]),
            "leader": {"J_q": float(xf[37]), "J_w": float(xf[38]), "J_p": float(xf[39])},
            "follower": {"J_q": float(xf[40]), "J_w": float(xf[41]), "J_p": float(xf[42])},
        }

    def summary(self) -> dict:
        d = self.footprint_distance()
        n_tail = max(1, len(self.t) // 10)
        tail = d[-n_tail:]
        lat_l, lon_l, _, hit_l = self.footprints("leader")
        lat_f, lon_f, _, hit_f = self.footprints("follower")
        err_l = self.attitude_error("leader")[-1]
        err_f = self.attitude_error("follower")[-1]
        ang = lambda q: math.degrees(2.0 * math.atan2(float(np.linalg.norm(q[1:])), abs(q[0])))  # noqa: E731
        wDl, wDf = self.boresight_rates()
        fin = lambda v: None if not np.isfinite(v) else float(v)  # noqa: E731
        return {
            "kind": "pointing",
            "reference": self.case.reference.value,
            "t_final": float(self.t[-1]),
            "solver": self.solver,
            "footprint_error_km": fin(d[-1] / 1e3),
            "footprint_error_max_km": fin(np.nanmax(tail) / 1e3) if np.any(np.isfinite(tail)) else None,
            "footprint_leader_deg": [fin(lat_l[-1]), fin(lon_l[-1])],
            "footprint_follower_deg": [fin(lat_f[-1]), fin(lon_f[-1])],
            "follower_first_hit_s": float(self.t[np.argmax(hit_f)]) if hit_f.any() else None,
            "final": {
                "position_error_m": float(np.linalg.norm(self.position_error[-1])),
                "velocity_error_m_s": float(np.linalg.norm(self.p_dot[-1])),
                "leader_attitude_error_deg": ang(err_l),
                "follower_attitude_error_deg": ang(err_f),
                "leader_rate_error_rad_s": float(np.linalg.norm(self.rate_error("leader")[-1])),
                "follower_rate_error_rad_s": float(np.linalg.norm(self.rate_error("follower")[-1])),
            },
            "functionals": self.functionals(),
            "max_force_N": float(np.abs(self.force).max()),
            "max_torque_leader_Nm": float(np.abs(self.torque_leader).max()),
            "max_torque_follower_Nm": float(np.abs(self.torque_follower).max()),
            "target_elevation_final_deg": None if self.case.target is None else [
                float(self.target_elevation("leader")[-1]), float(self.target_elevation("follower")[-1])],
            "boresight_rate_max_rad_s": float(max(np.abs(wDl[:, 2]).max(), np.abs(wDf[:, 2]).max())),
            "attitude_law": self.case.attitude.law.value,
            **self._hybrid_summary(),
        }

    def _hybrid_summary(self) -> dict:
        if self.hybrid is None:
            return {}
        return {"jumps_leader": self.jumps_of("leader"), "jumps_follower": self.jumps_of("follower"),
                "jump_times_leader_s": self.jump_times_of("leader").tolist(),
                "jump_times_follower_s": self.jump_times_of("follower").tolist(),
                "h_leader": int(self.h[-1, 0]), "h_follower": int(self.h[-1, 1]),
                "h0": [int(self.h[0, 0]), int(self.h[0, 1])],
                "sigma": [self.case.attitude.leader.sigma, self.case.attitude.follower.sigma],
                "termination": self.hybrid.termination.value}
