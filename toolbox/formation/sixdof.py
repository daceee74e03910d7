r"""6DOF (3+3DOF) leader-follower formation: relative rotation and translation stacked
(Section 6.4, end; Kristiansen et al. 2008).

The relative translational model (2.62) is written in the leader orbit frame with the control
force F_a given in that frame, so with ideal force actuation it does not depend on the
follower's attitude; the rotational cascade (Section 6.3.1) does not depend on the relative
position.  The stacked closed loop is therefore block-triangular (here block-diagonal), and the
6DOF result is the pair of the two runs: ``x = [x_rot, x_trans]``.  (Body-fixed thrusters would
couple the blocks through ``F^fb = R^fb_l F^l``; the force is the same vector, so the stability
results are unchanged, only its body-frame components differ - :func:`body_frame_force` gives
them.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.quaternion import qmul as _qmul, rotation_matrix as _rotation_matrix
from .rotational import FormationAttitudeRun
from .translational import TranslationalTrajectory

__all__ = ["SixDofRun", "body_frame_force"]


@dataclass(frozen=True)
class SixDofRun:
    rotation: FormationAttitudeRun
    translation: TranslationalTrajectory

    def summary(self) -> dict:
        rot = {f"rotation.{k}": v for k, v in self.rotation.summary().items()}
        tr = {f"translation.{k}": v for k, v in self.translation.summary().items()}
        return {**rot, **tr}


def body_frame_force(F_L, q_IL_orbit, q_IB) -> np.ndarray:
    """``F^fb = R(q_IB)^T R(q_IL) F^l``: the follower-body components of the commanded force."""
    return _rotation_matrix(np.asarray(q_IB, float)).T @ (_rotation_matrix(np.asarray(q_IL_orbit, float)) @ np.asarray(F_L, float))
