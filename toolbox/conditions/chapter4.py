r"""Gain conditions of the Chapter 4 hybrid theorems (proofs B.16-B.18).

* Theorem 4.1, (4.9)-(4.11): ``V(G(x)) - V(x) = 2 h k_p eta`` ((B.176)-(B.177)), so on the jump
  set ``h eta <= -sigma`` the decrease is at least ``2 sigma k_p``.  With an unknown disturbance
  (Corollary 4.2, (4.14)) the flow conditions are those of Theorem 3.9 with ``k1 = k2 = 0``.
* Theorem 4.2, (4.15)-(4.17): ``V(G(x)) - V(x) = 2 h (k_q eta - gamma eps^T J e_w / 2)`` (B.199; the OCR
  fraction is unreadable, re-derived from (B.197)-(B.198): 1/2, so the flow set (4.17) should use 1/2),
  ``<= -2 sigma`` on D (4.17b); Corollary 4.3 adds the Theorem 3.5 residual.
* Theorem 4.3, (4.29)-(4.38): P > 0 (B.207) ``lambda < 2 sqrt(min{l_p, k_p}/j_M)`` (the square
  root covers the ratio: Schur complement with ``T^T T = I/4``); phi, psi (B.215) re-derived as
  ``phi = k_d - beta_J (4 beta_w + Delta)/2`` and ``psi = l_d delta_q/2 - k_d - beta_J (4 beta_w + Delta)/2``
  (the print has ``2 beta_w`` in psi; the |e_ew|^2 terms of (B.210)-(B.213) sum to 4);
  thresholds (B.223)-(B.224) re-derived from (B.221) (see chapter3._output_feedback_closed),
  ``delta = 2 beta_d / q_m`` (B.226); attitude jump (B.231)
  ``V(G1(x)) - V(x) = 2 h k_p (eta - lambda eps^T J e_w/(2 k_p)) <= -2 sigma k_p`` on D1;
  observer reset (B.232)-(B.235), re-derived: with ``u = w - z``, ``|u| <= A + A_z`` and
  ``|eps_e|^2 = 1 - delta_q^2`` the reset decreases V iff
  ``l_p > lp*** = [(l_d + lambda j_M/2)(A + A_z)|eps_e| + (lambda l_d/2 - l_d^2/(2 j_M))|eps_e|^2] / (1 - delta_q)``.

``delta_q`` of Theorem 4.3 is the gains' ``delta``, the observer reset level of (4.33): the flow
set C2 keeps ``eta_eb >= delta``.  ``lam`` is the lambda of the flow set (4.32) and of the proof;
``lam=None`` asks the check to choose the best admissible value.

Lemma 4.1 caveat (tests/proofs): ``e^T T_h T_h^T e >= e^T e/8`` needs ``h eta >= 0``; the exact
ratio is ``(1 + h eta)/8``.  On the flow sets ``h eta`` can be slightly negative (down to ``-sigma``);
the thesis's 1/8 is kept in the closed form, and the tight level uses the hemisphere ``h eta >= 0``.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..control.gains import PDPlusGains, SlidingGains
from . import certificate as cert
from .chapter3 import (
    _blocks_output_feedback,
    _check_type,
    _gd,
    _output_feedback_closed,
    _residual_target,
    certify_3_5,
    certify_3_9,
    certify_output_feedback,
    theorem_3_5,
    theorem_3_9,
)
from .params import Bounds, HybridOutputFeedbackGains, HybridPDGains, HybridSlidingGains
from .verdict import Condition, Verdict

__all__ = ["theorem_4_1", "theorem_4_2", "theorem_4_3", "certify_4_1", "certify_4_2", "certify_4_3", "lp_triple_star",
           "lp_triple_star_tight"]


def _hysteresis(sigma, eq, upper=1.0, what="1"):
    return Condition("hysteresis below switching limit", eq, sigma, upper, "upper",
                     note=f"sigma < {what}: otherwise h never switches")


def theorem_4_1(gains: HybridPDGains, bounds: Bounds) -> Verdict:
    """Theorem 4.1 (known disturbance) / Corollary 4.2 (unknown): jump decrease (B.177)."""
    _check_type(gains, HybridPDGains, "4.1")
    g, b = gains, bounds
    conds = [
        Condition("jump decrease", "B.177", -2 * g.sigma * g.kp, 0.0, "upper",
                  note="sup over D of V(G(x)) - V(x) = -2 sigma kp"),
        _hysteresis(g.sigma, "4.10"),
    ]
    delta, lam, sandwich = None, None, None
    notes = ["flow: V_dot = -kd |e_w|^2 (B.174)-(B.175)"]
    if b.disturbance > 0:
        v = theorem_3_9(PDPlusGains(g.kp, g.kd), b)
        conds += [c for c in v.conditions if c.name != "ultimate bound keeps eta sign"]
        delta, lam, sandwich = v.delta, v.lam, v.sandwich
        notes.append("unknown disturbance: Corollary 4.2, flow conditions of Theorem 3.9 with k1 = k2 = 0")
    return Verdict("4.1", "hybrid PD+ (4.9)-(4.11)", tuple(conds), delta=delta, delta_equation="B.92" if delta else "",
                   lam=lam, gains=_gd(g), bounds=b.to_dict(), notes=tuple(notes), sandwich=sandwich)


def theorem_4_2(gains: HybridSlidingGains, bounds: Bounds) -> Verdict:
    """Theorem 4.2 / Corollary 4.3: jump decrease (B.199) and the flow decrease (B.194)."""
    _check_type(gains, HybridSlidingGains, "4.2")
    g, b = gains, bounds
    conds = [
        Condition("jump decrease", "B.199", -2 * g.sigma, 0.0, "upper",
                  note="V(G(x)) - V(x) = 2h(kq eta - gamma eps^T J e_w/2) <= -2 sigma on D (4.17b)"),
        _hysteresis(g.sigma, "4.17", upper=g.kq, what="kq (at e_w = 0, D needs h eta < -sigma/kq)"),
        Condition("flow decrease matrix positive", "B.194", min(g.gamma * g.kq / 8, g.kw), 0.0, "lower"),
    ]
    delta = sandwich = None
    if b.disturbance > 0:
        v = theorem_3_5(SlidingGains(g.kq, g.kw, g.gamma), b)
        delta, sandwich = v.delta, v.sandwich
        conds += _residual_target(delta, b, "B.41")
    return Verdict("4.2", "hybrid sliding surface (4.15)-(4.17)", tuple(conds), delta=delta,
                   delta_equation="B.41" if delta else "", gains=_gd(g), bounds=b.to_dict(), sandwich=sandwich)


def certify_4_1(gains: HybridPDGains, bounds: Bounds, *, lam=None, seed=0, n_samples=3000, n_starts=6):
    """Tight level of Theorem 4.1 / Corollary 4.2.

    Flow: P(x; lambda) of (B.87) with k1 = k2 = 0 at the actual state (:func:`chapter3.certify_3_9`),
    on ``h eta >= 0`` (Lemma 4.1 needs it, module docstring).  Jump: (B.176)-(B.177) is an
    identity, ``V(G(x)) - V(x) = 2 h k_p eta <= -2 sigma k_p`` on D, so its closed form is already tight.
    Returns (cert_lambda, cert_pm, lam_tight, p_m_tight).
    """
    _check_type(gains, HybridPDGains, "4.1")
    g = PDPlusGains(gains.kp, gains.kd)
    if lam is None:
        lam = theorem_3_9(g, bounds).lam
    return certify_3_9(g, bounds, lam=lam, seed=seed, n_samples=n_samples, n_starts=n_starts)


def certify_4_2(gains: HybridSlidingGains, bounds: Bounds, *, seed=0, n_samples=3000, n_starts=6):
    r"""Tight level of Theorem 4.2 / Corollary 4.3.

    Flow (B.194) at the actual state: ``V_dot = -k_w |s|^2 - gamma k_q |T_h^T e_hq|^2`` with
    ``|T_h^T e_hq|^2 = (1 + h eta)/8 |e_hq|^2`` exactly, so the flow matrix is
    ``Q(x) = diag{gamma k_q (1 + h eta)/8 I_4, k_w I_3}``; its minimum eigenvalue over ``h eta >= 0``
    is certified by the NLP machinery (it equals ``min{gamma k_q/8, k_w}`` of the closed form: the
    1/8 of Lemma 4.1 is attained at ``h eta = 0``).  The jump (B.199) is an identity (tight).  With a
    disturbance the residual is the tight one of Theorem 3.5 (:func:`chapter3.certify_3_5`).
    Returns (certificates, delta_tight or None).
    """
    _check_type(gains, HybridSlidingGains, "4.2")
    g, b = gains, bounds
    region = [("quat", "q", 0.0)]

    def build_Q(s):
        eta = s["q"][0]
        return ca.diag(ca.vertcat(g.gamma * g.kq * (1 + eta) / 8.0 * ca.DM.ones(4), g.kw * ca.DM.ones(3)))

    c1 = cert.min_eig_over_region("flow decrease matrix Q(x) (B.194)", build_Q, region, n_samples=min(n_samples, 1000),
                                  n_starts=n_starts, seed=seed)
    certs = [c1]
    delta_t = None
    if b.disturbance > 0:
        c2, delta_t = certify_3_5(SlidingGains(g.kq, g.kw, g.gamma), b, seed=seed, n_starts=n_starts)
        certs.append(c2)
    return certs, delta_t


def lp_triple_star(kp, ld, lam, delta_q, b: Bounds) -> float:
    """lp*** of (B.235), re-derived (module docstring), closed form with norm bounds."""
    e = math.sqrt(1 - delta_q ** 2)
    u = b.A_bar + b.A_z
    return ((ld + lam * b.j_M / 2) * u * e + (lam * ld / 2 - ld * ld / (2 * b.j_M)) * e * e) / (1 - delta_q)


def lp_triple_star_tight(ld, lam, delta_q, b: Bounds, n=4000, seed=0) -> float:
    """lp*** maximised over the direction of eps_e with the actual J (exact in |u|)."""
    J = np.asarray(b.inertia)
    Ji = np.linalg.inv(J)
    e = math.sqrt(1 - delta_q ** 2)
    u = b.A_bar + b.A_z
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = np.vstack((d, np.linalg.eigh(J)[1].T))
    eps = d * e
    lin = np.linalg.norm(eps @ (ld * np.eye(3) - lam * J / 2).T, axis=1) * u
    quad = -0.5 * ld * ld * np.einsum("ij,jk,ik->i", eps, Ji, eps) + lam * ld / 2 * e * e
    return float(np.max(lin + quad) / (1 - delta_q))


def theorem_4_3(gains: HybridOutputFeedbackGains, bounds: Bounds) -> Verdict:
    """Theorem 4.3: P (B.207), phi/psi (B.215), thresholds (B.223)-(B.224), delta (B.226), jumps (B.231), (B.235)."""
    _check_type(gains, HybridOutputFeedbackGains, "4.3")
    g, b = gains, bounds
    eqs = {"phi": "B.223", "psi": "B.223", "kp": "B.223", "lp": "B.224", "P": "B.207", "lam": "B.224"}
    conds, delta, lam, R, parts = _output_feedback_closed(
        g.kp, g.kd, g.lp, g.ld / 2, g.delta, b, kd_lo=g.kd, kp_hi=g.kp, lp_hi=g.lp, c_phi=4.0, eqs=eqs,
        lam_fixed=g.lam)
    # psi is stated in terms of ld (not ld/2)
    conds[1] = Condition("psi positive (ld above ld*)", "B.223", g.ld, 2 * parts["ld_star"], "lower",
                         note="psi = ld delta_q/2 - kd - j_M (4 beta_w + Delta)/2 > 0")
    lam_j = lam if (lam is not None and math.isfinite(lam)) else 0.0
    lp3 = lp_triple_star(g.kp, g.ld, lam_j, g.delta, b)
    conds += [
        Condition("ultimate bound inside operating region", "B.227", R, b.delta_w, "upper",
                  note="R = sqrt(p_M/p_m) delta (B.227)-(B.228)"),
        Condition("attitude jump decrease", "B.231", -2 * g.sigma * g.kp, 0.0, "upper"),
        _hysteresis(g.sigma, "4.32"),
        Condition("observer reset decrease (lp above lp***)", "B.235", g.lp, lp3, "lower"),
    ]
    conds += _residual_target(delta, b, "B.226")
    notes = [f"q_m = {parts['q_m']:.6g} at lambda = {lam_j:.6g}" + (" (chosen by the check: use this lambda in (4.32))"
                                                                      if g.lam is None else " (the law's lambda)"),
             "Lemma 4.1 needs h eta >= 0; exact ratio (1 + h eta)/8 (see tests/proofs)"]
    if g.lam is not None and not parts["q_m"] > 0:
        best = _output_feedback_closed(g.kp, g.kd, g.lp, g.ld / 2, g.delta, b, kd_lo=g.kd, kp_hi=g.kp, lp_hi=g.lp,
                                       c_phi=4.0, eqs=eqs, lam_fixed=None)[2]
        notes.append(f"the proof needs lambda > 0 with q_m > 0; lam = {g.lam:.6g} gives q_m = {parts['q_m']:.6g}; "
                     f"lam = None lets the check choose (it picks {best:.6g})")
    return Verdict("4.3", "hybrid controller-observer (4.29)-(4.38)", tuple(conds), delta=delta,
                   delta_equation="B.226", lam=lam_j, gains=_gd(g), bounds=b.to_dict(), notes=tuple(notes),
                   sandwich=parts["sandwich"])


def certify_4_3(gains: HybridOutputFeedbackGains, bounds: Bounds, *, lam=None, seed=0, n_samples=3000, n_starts=6):
    """Tight level of Theorem 4.3: Q(x) of (B.219) at the actual state (h = +1, h eta >= 0,
    eta_e >= delta_q, |e_w| <= Delta, |w_d| <= beta_w, actual J).  Returns
    (cert_lambda, cert_qm, lam_tight, q_m_tight)."""
    g, b = gains, bounds
    J = ca.DM(b.inertia)
    jM = float(np.linalg.eigvalsh(b.inertia)[-1])
    region = [("quat", "q", 0.0), ("ball", "e_w", b.delta_w, 3), ("quat", "q_e", g.delta),
              ("ball", "w_d", b.w_d, 3)]
    if lam is None:
        lam = g.lam if g.lam is not None else theorem_4_3(g, b).lam
    if not (lam and lam > 0 and math.isfinite(lam)):
        lam = 1e-3

    def fn(s):
        return _blocks_output_feedback(J, jM, s, kp=g.kp, kd=g.kd, lp=g.lp, ld_eff=g.ld / 2, k1=0.0, k2=0.0, k3=0.0,
                                       c_phi=4.0)

    c1, c2 = certify_output_feedback(fn, region, lam, seed=seed, n_samples=n_samples, n_starts=n_starts,
                                     names=("lambda_max of Q(x) (B.224)", "q_m of Q(x; lambda) (B.226)"))
    lam_t = min(1.0 / c1.margin if c1.feasible and c1.margin > 0 else (0.0 if not c1.feasible else math.inf),
                2 * math.sqrt(min(g.kp, g.lp) / jM), 1.0)
    return c1, c2, lam_t, c2.margin


def lmi_P_4_3(kp, lp, bounds: Bounds, eps=1e-9):
    """cvxpy/Clarabel: largest lambda with P of (B.207) >= eps I at the 8 vertices of the diagonal
    inertia box [j_m, j_M]^3 (P is affine in J, so the vertices certify the whole box).  T_e is
    taken at the identity; the eigenvalues of P do not depend on it (T^T T = I/4)."""
    import itertools

    T = 0.5 * np.vstack((np.zeros((1, 3)), np.eye(3)))
    P0s, P1s = [], []
    for js in itertools.product((bounds.j_m, bounds.j_M), repeat=3):
        J = np.diag(js)
        for k in (kp, lp):
            P0 = 0.5 * np.block([[k * np.eye(4), np.zeros((4, 3))], [np.zeros((3, 4)), J]])
            P1 = 0.5 * np.block([[np.zeros((4, 4)), T @ J], [J @ T.T, np.zeros((3, 3))]])
            P0s.append(P0)
            P1s.append(P1)
    return cert.lmi_max_lambda("lambda_max of P (B.207), LMI at inertia vertices", P0s, P1s, eps=eps)
