r"""Output-feedback controller-observers: Section 3.4 (continuous) and Section 4.3 (hybrid).

"Output feedback" means the angular velocity is *not* measured: the law sees the
(measured) attitude q_IB only and reconstructs the rate with an observer whose
states are the estimated attitude q_IE (frame *e*) and the auxiliary vector z.

Notation (all vectors in the body frame *b* unless marked)
-----------------------------------------------------------
* q~ = conj(q_d) (x) q (3.2), e_q = [1 - s eta~, eps~] (3.5) with the fixed sign s
  (continuous laws, Assumption 3.1) or the hybrid variable h (4.1); T^T e_q = s eps~/2.
* q_eb = conj(q_IE) (x) q_IB, e_eq = [1 - eta_eb, eps_eb] with T_e^T e_eq = eps_eb/2
  (Section 3.4: the observer lives on the positive half, Assumption 3.5).
* omega_d^b = R(q~)^T omega_d^D (3.22); the *modified acceleration* (3.25)-(3.26)
  replaces omega_IB_B by omega_d^b in (3.24), so the cross term vanishes and
  ``a_d = R(q~)^T d/dt omega_d^D`` (= R^b_i omegadot^i_id, since
  d/dt(R_ID omega_d^D) = R_ID omegadot_d^D).

Equations implemented (:func:`output_feedback_law`)
---------------------------------------------------
Control law, (3.27) (exponential gains), (3.30) (constant, Corollary 3.2), (4.29) (hybrid):

.. math:: \tau = J a_d - S(J\hat\omega)\omega_d - k_p e^{k_1|e_q|^2} T^T e_q
          - k_d e^{-k_2|e_q|^2} (\hat\omega - \omega_d)

Observer, (3.28)/(3.31)/(4.30) and (3.29)/(3.32)/(4.31):

.. math:: \dot z = a_d + J^{-1}[l_p e^{k_3|e_{eq}|^2} T_e^T e_{eq} - k_p e^{k_1|e_q|^2} T^T e_q],
          \qquad \hat\omega = z + 2 J^{-1} l_d T_e^T e_{eq}

and the estimated attitude flows with the estimated rate,
``q_IE_dot = T(q_IE) R(q_eb) omega_hat`` (so that q_eb_dot = T(q_eb)(omega - omega_hat)).
The constant-gain laws are k1 = k2 = k3 = 0.

Reading of the OCR, checked against the proofs
----------------------------------------------
* (3.29)/(4.31) print as ``w = z + 2J^-1 ... T_e^T e_eq``; the factor is 2 l_d: with it
  the observer error obeys J d/dt e_ew = ... - l_d/2 [eta_eb I + S(eps_eb)] e_ew
  - l_p T_e^T e_eq, which is (B.203) and gives the -(l_d eta_eb - k_d) term of (B.133);
  (B.233) writes the same ``w - z - 2 J^-1 l_d T^T e_eq``.
* The k_p terms of the law and of (3.28) cancel exactly in the observer error dynamics,
  also with the exponential gains (k_p e^{k1 |e_q|^2} appears in both).
* The damping of (3.27) is ``k_d exp(-k2 |e_q|^2)``: small far from the equilibrium,
  growing towards it (Remark 3.12).
* Hybrid flow/jump sets (4.32)-(4.35), jump maps (4.37)-(4.38): see
  :mod:`toolbox.control.hybrid` (``HybridOutputFeedbackGains``).  With
  V of (B.204), V(G1) - V = 2 h k_p (eta~ - lambda/(2 k_p) eps~^T J e_w) (B.231), so the
  switching criterion is ``h (eta~ - lambda/(2 k_p) eps~^T J e_w) >= -sigma`` in C1.
  Because omega is not measured, the toolbox evaluates e_w in it with the estimate
  omega_hat - omega_d (and lambda = 0 by default, which makes the criterion h eta~ alone).
  G2 resets the estimate q_IE := q_IB (measured) and keeps z, so e_eq+ = 0, eta_eb+ = 1,
  omega_hat+ = z (the reading (B.232)-(B.233) uses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit

from ..validate import finite_float, nonnegative, positive
from ..core.quaternion import (
    kinematics as _kinematics,
    qconj as _qconj,
    qmul as _qmul,
    rotation_matrix as _rotation_matrix,
)
from ..core.vec3 import mtv3 as _mtv3, mv3 as _mv3
from ..errors import ToolboxInputError

__all__ = [
    "OutputFeedbackGains",
    "ExpOutputFeedbackGains",
    "HybridOutputFeedbackGains",
    "observer_reset_lp_bound",
    "observer_lyapunov",
]


@njit(cache=True)
def output_feedback_law(qm, q_d, wdD, wddD, q_e, z, s, kp, kd, lp, ld, k1, k2, k3, J, J_inv):
    """Output-feedback law and observer: returns (tau, z_dot, q_e_dot, omega_hat).

    (3.27)-(3.29) with exponential gains, (3.30)-(3.32) with k1 = k2 = k3 = 0,
    (4.29)-(4.31) with s = h.  ``qm`` is the measured attitude; omega is not used.
    """
    qt = _qmul(_qconj(q_d), qm)  # q~ (3.2)
    R = _rotation_matrix(qt)
    w_d = _mtv3(R, wdD)  # (3.22)
    a_d = _mtv3(R, wddD)  # modified acceleration (3.25)-(3.26)
    qeb = _qmul(_qconj(q_e), qm)
    r_q = 2.0 * (1.0 - s * qt[0])  # |e_q|^2
    r_e = 2.0 * (1.0 - qeb[0])  # |e_eq|^2
    Tq = 0.5 * s * qt[1:4]  # T^T e_q
    Te = 0.5 * qeb[1:4]  # T_e^T e_eq
    w_hat = z + 2.0 * ld * _mv3(J_inv, Te)  # (3.29)/(3.32)/(4.31)
    w_ed = w_hat - w_d
    gp = kp * math.exp(k1 * r_q)
    gd = kd * math.exp(-k2 * r_q)
    gl = lp * math.exp(k3 * r_e)
    Jwh = _mv3(J, w_hat)
    cr = np.empty(3)
    cr[0] = Jwh[1] * w_d[2] - Jwh[2] * w_d[1]
    cr[1] = Jwh[2] * w_d[0] - Jwh[0] * w_d[2]
    cr[2] = Jwh[0] * w_d[1] - Jwh[1] * w_d[0]
    tau = _mv3(J, a_d) - cr - gp * Tq - gd * w_ed  # (3.27)/(3.30)/(4.29)
    zdot = a_d + _mv3(J_inv, gl * Te - gp * Tq)  # (3.28)/(3.31)/(4.30)
    qedot = _kinematics(q_e, _mv3(_rotation_matrix(qeb), w_hat))
    return tau, zdot, qedot, w_hat


def _check_gains(obj, names):
    for name in names:
        object.__setattr__(obj, name, positive(getattr(obj, name), name))


@dataclass(frozen=True)
class OutputFeedbackGains:
    """Constant-gain controller-observer, Corollary 3.2, (3.30)-(3.32): kp, kd, lp, ld > 0.

    Defaults are the Section 3.5.3 values (k = 49, k_w = 11, l = 240, l_w = 150).
    """

    kp: float = 49.0
    kd: float = 11.0
    lp: float = 240.0
    ld: float = 150.0

    def __post_init__(self):
        _check_gains(self, ("kp", "kd", "lp", "ld"))

    # the exponential rates of (3.27)-(3.29) are zero for the constant-gain law (3.30)-(3.32);
    # the Theorem 3.11 checks read them, so both gain classes answer the same attributes
    k1 = property(lambda self: 0.0)
    k2 = property(lambda self: 0.0)
    k3 = property(lambda self: 0.0)

    def packed(self) -> tuple:
        """(kp, kd, lp, ld, k1, k2, k3)."""
        return (self.kp, self.kd, self.lp, self.ld, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ExpOutputFeedbackGains:
    """Exponential-gain controller-observer, Theorem 3.11, (3.27)-(3.29): kp, kd, lp, ld > 0 and
    exponential rates k1, k2, k3 >= 0 (k = 0 is a constant gain; all zero is the law (3.30)-(3.32)).

    Defaults are the Section 3.5.3 values (kp = 10, kd = 7, lp = 100, ld = 75, k1 = k2 = k3 = 1).
    """

    kp: float = 10.0
    kd: float = 7.0
    lp: float = 100.0
    ld: float = 75.0
    k1: float = 1.0
    k2: float = 1.0
    k3: float = 1.0

    def __post_init__(self):
        _check_gains(self, ("kp", "kd", "lp", "ld"))
        for name in ("k1", "k2", "k3"):
            object.__setattr__(self, name, nonnegative(getattr(self, name), name))

    def packed(self) -> tuple:
        return (self.kp, self.kd, self.lp, self.ld, self.k1, self.k2, self.k3)


@dataclass(frozen=True)
class HybridOutputFeedbackGains:
    r"""Hybrid controller-observer (4.29)-(4.38), the gains of the law and of Theorem 4.3.

    kp, kd, lp, ld > 0 (constant gains); ``sigma`` in (0, 1) is the hysteresis of
    the h switch (4.32)/(4.34) (the thesis's delta_eta = 0.1 in Section 4.4.3);
    ``delta`` in (0, 1) the observer reset threshold: reset when eta_eb <= delta
    (4.33)/(4.35) (0.9 in Section 4.4.3).  The flow set C2 keeps eta_eb >= delta, so
    ``delta`` is also the delta_q that Theorem 4.3's psi of (B.223) and the reset
    bound (B.235) use.  ``lam`` >= 0 is the lambda of the flow set (4.32), the weight of
    the cross term W of (B.204) (0: criterion h eta~); it is also the proof's lambda.
    ``lam=None`` is the explicit request "let :func:`toolbox.conditions.check` choose the
    best admissible lambda and report it"; a law with ``lam=None`` cannot be simulated
    (:class:`toolbox.control.hybrid.HybridLawSpec` refuses it).
    Defaults are Section 4.4.3: kp = 1, kd = 3, lp = 40, ld = 25, sigma = 0.1, delta = 0.9.
    """

    kp: float = 1.0
    kd: float = 3.0
    lp: float = 40.0
    ld: float = 25.0
    sigma: float = 0.1
    delta: float = 0.9
    lam: Optional[float] = 0.0

    def __post_init__(self):
        _check_gains(self, ("kp", "kd", "lp", "ld"))
        for name in ("sigma", "delta"):
            v = finite_float(getattr(self, name), name)
            if not 0.0 < v < 1.0:
                raise ToolboxInputError(name, f"must lie in (0, 1), got {v}")
            object.__setattr__(self, name, v)
        if self.lam is not None:
            object.__setattr__(self, "lam", nonnegative(self.lam, "lam"))

    def packed(self) -> tuple:
        return (self.kp, self.kd, self.lp, self.ld, 0.0, 0.0, 0.0)


def observer_reset_lp_bound(ld: float, delta: float, rate_bound: float, j_min: float) -> float:
    r"""Smallest l_p making every observer reset (4.38) decrease V of (B.204) (lambda = 0), (B.235).

    At a reset (eta_eb <= delta) the function V = k_p(1 - h eta~) + 1/2 e_w^T J e_w
    + l_p (1 - eta_eb) + 1/2 e_ew^T J e_ew changes by (derived from (B.232)-(B.233))

    .. math:: \Delta V = -l_p (1 - \eta_{eb}) + l_d (\omega - z)^T\epsilon_{eb}
              - \tfrac{l_d^2}{2}\epsilon_{eb}^T J^{-1}\epsilon_{eb},

    so with |omega - z| <= rate_bound (the thesis's bound A + A_z on |omega| and |z|) and
    |eps_eb| <= sqrt(1 - delta^2) on the jump set, Delta V < 0 whenever

    .. math:: l_p > \frac{l_d\, \mathrm{rate\_bound}\,\sqrt{1-\delta^2}}{1 - \delta}.

    This is our reading of (B.235) (the OCR of its right-hand side is not legible);
    the dropped -l_d^2 term only helps.  Returns that bound.
    """
    ld = positive(ld, "ld")
    delta = finite_float(delta, "delta")
    if not 0.0 < delta < 1.0:
        raise ToolboxInputError("delta", f"must lie in (0, 1), got {delta}")
    rate_bound = positive(rate_bound, "rate_bound")
    positive(j_min, "j_min")
    return ld * rate_bound * math.sqrt(1.0 - delta * delta) / (1.0 - delta)


def observer_lyapunov(x, t, gains, J, ref_packed) -> float:
    r"""V of (B.204) for the output-feedback state x (hybrid layout of :mod:`toolbox.sim.hybrid`).

    V = 1/2 [k_p e_hq^T e_hq + e_w^T J e_w + l_p e_eq^T e_eq + e_ew^T J e_ew]
    + lambda [e_hq^T T_h J e_w + e_eq^T T_e J e_ew] with the true states.
    """
    from ..core.laws import reference_rate as _reference_rate

    q, w, q_d, h, q_e, z = x[0:4], x[4:7], x[7:11], x[14], x[16:20], x[20:23]
    J = np.asarray(J, float)
    J_inv = np.linalg.inv(J)
    wdD, wddD = _reference_rate(float(t), ref_packed)
    qt = _qmul(_qconj(q_d), q)
    e_w = w - _rotation_matrix(qt).T @ wdD
    qeb = _qmul(_qconj(q_e), q)
    w_hat = z + gains.ld * (J_inv @ qeb[1:4])
    e_ew = w - w_hat
    lam = getattr(gains, "lam", 0.0)
    V = (
        gains.kp * (1.0 - h * qt[0])
        + 0.5 * e_w @ J @ e_w
        + gains.lp * (1.0 - qeb[0])
        + 0.5 * e_ew @ J @ e_ew
    )
    W = 0.5 * h * qt[1:4] @ J @ e_w + 0.5 * qeb[1:4] @ J @ e_ew
    return float(V + lam * W)
