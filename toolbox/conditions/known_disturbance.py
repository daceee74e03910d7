r"""The known-disturbance theorems of Chapter 3 (proofs B.3-B.5, B.8, B.9): their conditions are
positivity of the gains (plus, for Theorem 3.8, the hypotheses on alpha, beta, nu).

In all five the law cancels the disturbance (``- tau_d`` in (3.14), (3.16a), (3.18), (3.19)), so
no residual exists and ``bounds.disturbance`` plays no role; Assumption 3.1 (constant sign of
eta) is an assumption of the theorem, not a condition on the gains.

* Theorem 3.2, PD+ (3.14): (B.12) ``V_dot = -k_w |e_w|^2`` with V of (B.10) positive definite for
  ``k_q > 0``; Matrosov's W (B.13) is non-zero definite on ``e_w = 0`` by Lemma 3.1 (B.16), which
  needs ``k_q > 0``.  UAS in the large.
* Theorem 3.3, PD+ (3.14): (B.17) as (B.12); exponential stability by square integrability
  (Panteley et al. 2001, Lemma 3).  Same conditions.
* Theorem 3.4, sliding surface (3.16): the proof B.5 is Theorem 3.5's without the disturbance,
  ``V_dot = -x^T Q x`` with ``Q = diag{gamma k_q/8 I, k_w I}`` (B.41 with beta_d = 0), positive
  definite iff ``k_q, k_w, gamma > 0``.  UES in the large.
* Theorem 3.7, exponential gains (3.18): (B.57) ``V = 1/2 [k_p/k_1 (e^{k_1 |e_q|^2} - 1) + e_w^T J e_w]``
  (needs ``k_p, k_1 > 0``), (B.62) ``V_dot = -k_d e^{k_2 |e_w|^2} |e_w|^2 <= -k_d |e_w|^2`` (needs
  ``k_d > 0``, ``k_2 >= 0`` for the bound), (B.67) ``W <= -k_p |e_q|^2/8`` on ``e_w = 0``.
* Theorem 3.8, general nonlinear gains (3.19): (B.69) ``V = 1/2 [k_p xi(|e_q|^2) + e_w^T J e_w]``,
  ``xi' = alpha``; (B.75) ``V_dot <= -k_d nu(4) |e_w|^2`` (``|e_q|^2 <= 2`` on eta >= 0; the print
  uses 4, the bound over the whole sphere) needs ``nu(4) > 0``; (B.80) ``W <= -k_p |e_q|^2/8``
  uses ``alpha >= 1``.  The hypotheses of the theorem: alpha, beta strictly increasing with
  ``alpha(0) = beta(0) = 1``, nu strictly decreasing with ``nu(0) = 1``.  A ``"constant"``
  alpha/beta/nu is the static PD+ (3.14): it fails the strict monotonicity (reported as
  information, the proof does not use it) and is covered by Theorem 3.2.
"""

from __future__ import annotations

from ..control.gains import ExpGains, NonlinearGains, PDPlusGains, SlidingGains
from .chapter3 import _check_type, _gd
from .params import Bounds
from .verdict import Condition, Verdict

__all__ = ["theorem_3_2", "theorem_3_3", "theorem_3_4", "theorem_3_7", "theorem_3_8", "KNOWN_NOTE"]

#: the note every known-disturbance verdict carries
KNOWN_NOTE = ("known disturbance: the law cancels tau_d, so the conditions are positivity of the gains "
              "and bounds.disturbance is not used (no residual)")


def _pos(name, eq, value, note=""):
    return Condition(name, eq, value, 0.0, "lower", note=note)


def _verdict(t, title, conds, g, b, notes):
    return Verdict(t, title, tuple(conds), gains=_gd(g), bounds=b.to_dict(), notes=(KNOWN_NOTE,) + tuple(notes))


def theorem_3_2(gains: PDPlusGains, bounds: Bounds) -> Verdict:
    """Theorem 3.2: PD+ (3.14), known tau_d; V (B.10), V_dot = -k_d |e_w|^2 (B.12), W (B.13)-(B.16)."""
    _check_type(gains, PDPlusGains, "3.2")
    g = gains
    conds = [_pos("kp positive (V of B.10 positive definite, W of B.16 via Lemma 3.1)", "B.10", g.kp),
             _pos("kd positive (V_dot = -kd |e_w|^2)", "B.12", g.kd)]
    return _verdict("3.2", "PD+ (3.14), known disturbance: UAS in the large", conds, g, bounds,
                    ("conditions of (B.10), (B.12), (B.16): kp > 0, kd > 0",))


def theorem_3_3(gains: PDPlusGains, bounds: Bounds) -> Verdict:
    """Theorem 3.3: PD+ (3.14), known tau_d, exponential; (B.17) and square integrability."""
    _check_type(gains, PDPlusGains, "3.3")
    g = gains
    conds = [_pos("kp positive (V of B.10 positive definite)", "B.10", g.kp),
             _pos("kd positive (V_dot = -kd |e_w|^2)", "B.17", g.kd)]
    return _verdict("3.3", "PD+ (3.14), known disturbance: UES in the large", conds, g, bounds,
                    ("conditions of (B.10), (B.17): kp > 0, kd > 0",))


def theorem_3_4(gains: SlidingGains, bounds: Bounds) -> Verdict:
    """Theorem 3.4: sliding surface (3.16), known tau_d; Q = diag{gamma kq/8, kw} (B.41, beta_d = 0)."""
    _check_type(gains, SlidingGains, "3.4")
    g = gains
    conds = [_pos("kq positive (V of B.31 positive definite)", "B.31", g.kq),
             _pos("gamma positive (sliding surface 3.16d)", "3.16", g.gamma),
             _pos("Q positive definite", "B.41", min(g.gamma * g.kq / 8.0, g.kw),
                  note="Q = diag{gamma kq/8 I, kw I}, the disturbance term of (B.41) absent")]
    return _verdict("3.4", "sliding surface (3.16), known disturbance: UES in the large", conds, g, bounds,
                    ("conditions of (B.31), (B.41) with beta_d = 0: kq, kw, gamma > 0",))


def theorem_3_7(gains: ExpGains, bounds: Bounds) -> Verdict:
    """Theorem 3.7: exponential gains (3.18), known tau_d; V (B.57), V_dot (B.62), W (B.67)."""
    _check_type(gains, ExpGains, "3.7")
    g = gains
    conds = [_pos("kp positive (V of B.57 positive definite)", "B.57", g.kp),
             _pos("k1 positive (potential (e^{k1 |e_q|^2} - 1)/k1 of B.57)", "B.57", g.k1),
             _pos("kd positive (V_dot = -kd e^{k2 |e_w|^2} |e_w|^2)", "B.62", g.kd),
             _pos("k2 positive (e^{k2 |e_w|^2} >= 1 in B.62)", "B.62", g.k2)]
    return _verdict("3.7", "exponential-gain PD+ (3.18), known disturbance: UAS in the large", conds, g, bounds,
                    ("conditions of (B.57), (B.62), (B.67): kp, kd, k1, k2 > 0",))


def theorem_3_8(gains: NonlinearGains, bounds: Bounds) -> Verdict:
    """Theorem 3.8: general nonlinear gains (3.19), known tau_d; V (B.69), (B.75), W (B.80)."""
    _check_type(gains, NonlinearGains, "3.8")
    g = gains
    a, bt, nu = g.alpha, g.beta, g.nu
    conds = [
        _pos("kp positive (V of B.69 positive definite)", "B.69", g.kp),
        _pos("kd positive", "B.73", g.kd),
        _pos("nu(4) positive (V_dot <= -kd nu(4) |e_w|^2)", "B.75", float(nu(4.0))),
        Condition("alpha(0) = 1 (alpha >= 1 in B.80)", "B.80", abs(float(a(0.0)) - 1.0), 1e-12, "upper", strict=False),
        Condition("beta(0) = 1", "3.19", abs(float(bt(0.0)) - 1.0), 1e-12, "upper", strict=False),
        Condition("nu(0) = 1", "3.19", abs(float(nu(0.0)) - 1.0), 1e-12, "upper", strict=False),
        Condition("alpha strictly increasing (alpha(4) - alpha(0))", "3.19", float(a(4.0)) - float(a(0.0)), 0.0,
                  "lower", required=False, note="a hypothesis of the theorem the proof does not use"),
        Condition("beta strictly increasing (beta(4) - beta(0))", "3.19", float(bt(4.0)) - float(bt(0.0)), 0.0,
                  "lower", required=False, note="a hypothesis of the theorem the proof does not use"),
        Condition("nu strictly decreasing (nu(0) - nu(4))", "3.19", float(nu(0.0)) - float(nu(4.0)), 0.0,
                  "lower", required=False, note="a hypothesis of the theorem the proof does not use"),
    ]
    return _verdict("3.8", "nonlinear-gain PD+ (3.19), known disturbance: UAS in the large", conds, g, bounds,
                    ("conditions of (B.69), (B.75), (B.80): kp, kd > 0, nu(4) > 0, alpha(0) = beta(0) = nu(0) = 1",))
