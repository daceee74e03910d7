r"""Hybrid attitude laws of Chapter 4: flow/jump sets and jump maps next to their laws.

Hybrid error variable (4.1)-(4.3): ``e_hq = [1 - h eta~, eps~]``, h in {-1, +1},
``T_h^T e_hq = h eps~/2``.  Every law below is the Chapter 3 kernel
:func:`toolbox.core.laws._law_torque_s` with the fixed sign s replaced by h
(or the output-feedback kernel of :mod:`toolbox.control.observer`).

Laws (scenario-file names in :class:`HybridLaw`)
------------------------------------------------
``hybrid-pd+`` (4.9) known / (4.14) unknown disturbance:

.. math:: \tau = J\dot\omega_d - S(J\omega)\omega_d - \tau_d - k_p T_h^T e_{hq} - k_d e_w

with C = {h eta~ >= -sigma} (4.10a), D = {h eta~ <= -sigma} (4.10b), G: h -> -h (4.11).

``hybrid-sliding`` (4.15) known / (4.19) unknown disturbance: omega_r = omega_d - gamma T_h^T e_hq,
s_h = e_w + gamma T_h^T e_hq,

.. math:: \tau = J\dot\omega_r - S(J\omega)\omega_r - \tau_d - k_q T_h^T e_{hq} - k_w s_h

with C/D of (4.17): ``h [k_q eta~ - gamma/2 eps~^T J e_w] >= -sigma`` / ``<= -sigma`` and
G: h -> -h (4.16).  Reading: the criterion is the quantity (4.40), c = h(k_q eta~ - 1/2 gamma
eps~^T J e_w); (B.199) confirms it, V(G(x)) - V(x) = 2 h [k_q eta~ - 1/2 gamma eps~^T J e_w].

``supervisor`` (4.21)-(4.28): the eta~ line [-1, 1] is partitioned at Lambda (4.22) into
regions p = 0..3; region p uses law theta_p and sign h_p (Figure 4.1: sliding for
p = 0, 3, PD+ for p = 1, 2; h = -1 for p = 0, 1 and +1 for p = 2, 3).  Mode p flows while
``chi(Lambda_p) <= eta~ <= Lambda_{p+1}`` and jumps up (p -> p+1) when eta~ >= Lambda_{p+1},
down (p -> p-1) when eta~ <= chi(Lambda_p) (4.25)-(4.27); chi is the hysteresis (4.23), so
the hysteresis set (4.28) is N = U [chi(Lambda_{p+1}), Lambda_{p+1}).  Reading of the OCR:
the target region of (4.27) is the neighbour, which is the only region a continuous eta~
can enter; the initial mode (4.24) is the region containing eta~(t0).

``output-feedback`` / ``output-feedback-exp`` / ``hybrid-output-feedback``: see
:mod:`toolbox.control.observer`.  Hybrid sets (4.32)-(4.35): D1 = {h(eta~ - lam/(2 k_p)
eps~^T J e_w_hat) <= -sigma} with G1: h -> -h (4.37); D2 = {eta_eb <= delta} with G2:
q_IE := q_IB (4.38).  (The OCR prints ``> 0`` in (4.32); with the hysteresis text beneath it
and (B.231) the set is ``>= -sigma``.)

Lyapunov functions (checked by the tests at every sample and every jump)
------------------------------------------------------------------------
(B.173) V = 1/2(k_p e_hq^T e_hq + e_w^T J e_w); (B.177) V(G) - V = 2 k_p h eta~ <= -2 sigma k_p on D.
(B.191) V = 1/2(s_h^T J s_h + k_q e_hq^T e_hq); (B.199) V(G) - V = 2 c <= -2 sigma on D
(= -2 sigma k_q when k_q = 1, as in Section 4.4; the thesis's sigma is a threshold on c).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..validate import finite_float, positive
from ..core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from ..errors import ToolboxInputError
from ..core.laws import P_SIZE, reference_rate as _reference_rate
from .hybrid_kernels import IX_H, KIND_HPD, KIND_HSL, KIND_SUP, KIND_OF, KIND_HOF, KIND_CONT, H_SIZE
from .hybrid_kernels import jump_distance_s, sliding_criterion_s  # noqa: F401  (the scalar jump sets, re-exported)
from .gains import PDPlusGains, SlidingGains
from .observer import ExpOutputFeedbackGains, HybridOutputFeedbackGains, OutputFeedbackGains

__all__ = [
    "HybridLaw",
    "HybridPDGains",
    "HybridSlidingGains",
    "SupervisorGains",
    "HybridLawSpec",
    "law_spec",
    "hybrid_pd_lyapunov",
    "hybrid_sliding_lyapunov",
    "sliding_switching_criterion",
]

class HybridLaw(str, Enum):
    """Hybrid and output-feedback laws, by scenario-file name."""

    HYBRID_PD = "hybrid-pd+"  # (4.9)/(4.14), sets (4.10), jump (4.11)
    HYBRID_SLIDING = "hybrid-sliding"  # (4.15)/(4.19), sets (4.17), jump (4.16)
    SUPERVISOR = "supervisor"  # (4.21)-(4.28)
    OUTPUT_FEEDBACK = "output-feedback"  # Corollary 3.2, (3.30)-(3.32)
    OUTPUT_FEEDBACK_EXP = "output-feedback-exp"  # Theorem 3.11, (3.27)-(3.29)
    HYBRID_OUTPUT_FEEDBACK = "hybrid-output-feedback"  # (4.29)-(4.38)
    CONTINUOUS = "continuous"  # Chapter 3 PD+/sliding with fixed sign (comparison runs)

    @classmethod
    def parse(cls, name) -> "HybridLaw":
        if isinstance(name, cls):
            return name
        try:
            return cls(name)
        except ValueError:
            raise ToolboxInputError(
                "law", f"unknown hybrid law {name!r}; expected one of {[m.value for m in cls]}"
            ) from None


def _sigma(value, field_name="sigma", allow_zero=False, upper=1.0):
    v = finite_float(value, field_name)
    lo_ok = v >= 0.0 if allow_zero else v > 0.0
    if not (lo_ok and (upper is None or v < upper)):
        lo = "[0" if allow_zero else "(0"
        hi = f"{upper})" if upper is not None else "inf)"
        raise ToolboxInputError(field_name, f"must lie in {lo}, {hi}, got {v}")
    return v


def _flag(value, field_name):
    if not isinstance(value, bool):
        raise ToolboxInputError(field_name, f"must be true or false, got {value!r}")


@dataclass(frozen=True)
class HybridPDGains:
    """Hybrid PD+ (4.9)/(4.14): kp, kd > 0 and hysteresis sigma in (0, 1) (4.10).

    ``sign_feedback=True`` admits sigma = 0, the discontinuous sign feedback the
    thesis warns about below (4.10) (used to demonstrate chattering under noise).
    """

    kp: float = 1.0
    kd: float = 2.0
    sigma: float = 0.1
    sign_feedback: bool = False

    def __post_init__(self):
        object.__setattr__(self, "kp", positive(self.kp, "kp"))
        object.__setattr__(self, "kd", positive(self.kd, "kd"))
        _flag(self.sign_feedback, "sign_feedback")
        object.__setattr__(self, "sigma", _sigma(self.sigma, allow_zero=self.sign_feedback))


@dataclass(frozen=True)
class HybridSlidingGains:
    """Hybrid sliding surface (4.15)/(4.19): kq, kw, gamma > 0 and hysteresis sigma (4.17).

    sigma is a threshold on c = h(k_q eta~ - gamma/2 eps~^T J e_w); it must be > 0 (and
    < k_q so that a jump is possible at rest); sigma = 0 needs ``sign_feedback=True``.
    """

    kq: float = 1.0
    kw: float = 2.0
    gamma: float = 1.0
    sigma: float = 0.1
    sign_feedback: bool = False

    def __post_init__(self):
        for name in ("kq", "kw", "gamma"):
            object.__setattr__(self, name, positive(getattr(self, name), name))
        _flag(self.sign_feedback, "sign_feedback")
        object.__setattr__(self, "sigma", _sigma(self.sigma, allow_zero=self.sign_feedback, upper=self.kq))


_DEFAULT_PARTITION = (-0.8, 0.05, 0.85)  # (4.22): Lambda_1..Lambda_3 (Lambda_0 = -1, Lambda_4 = 1)
_DEFAULT_HYSTERESIS = (-0.85, -0.05, 0.80)  # (4.23): chi(Lambda_1..Lambda_3)


@dataclass(frozen=True)
class SupervisorGains:
    """Hysteresis supervisor (4.21)-(4.28) over hybrid PD+ and sliding laws.

    ``pd`` and ``sliding`` are the gains of the two laws (Section 4.4.2: kp = 4, kd = 5;
    kq = 0.5, kw = 1, gamma = 1); ``partition`` Lambda_1 < Lambda_2 < Lambda_3 in (-1, 1)
    (4.22); ``hysteresis`` chi(Lambda_p) with Lambda_{p-1} < chi_p < Lambda_p (4.23);
    ``laws`` the law per region (Figure 4.1) and ``signs`` its h.
    """

    pd: PDPlusGains = field(default_factory=lambda: PDPlusGains(kp=4.0, kd=5.0))
    sliding: SlidingGains = field(default_factory=lambda: SlidingGains(kq=0.5, kw=1.0, gamma=1.0))
    partition: tuple = _DEFAULT_PARTITION
    hysteresis: tuple = _DEFAULT_HYSTERESIS
    laws: tuple = ("sliding", "pd+", "pd+", "sliding")
    signs: tuple = (-1, -1, 1, 1)

    def __post_init__(self):
        if not isinstance(self.pd, PDPlusGains):
            raise ToolboxInputError("pd", "must be PDPlusGains")
        if not isinstance(self.sliding, SlidingGains):
            raise ToolboxInputError("sliding", "must be SlidingGains")
        for name in ("partition", "hysteresis", "laws", "signs"):  # lists, never a scalar or a string
            v = getattr(self, name)
            if not isinstance(v, (list, tuple)):
                raise ToolboxInputError(name, f"must be a list ({'3' if name in ('partition', 'hysteresis') else '4'} "
                                              f"entries), got {v!r}")
        lam = tuple(finite_float(v, "partition") for v in self.partition)
        chi = tuple(finite_float(v, "hysteresis") for v in self.hysteresis)
        if len(lam) != 3 or len(chi) != 3:
            raise ToolboxInputError("partition", "needs Lambda_1..Lambda_3 and chi(Lambda_1..Lambda_3) (3 values each)")
        edges = (-1.0,) + lam + (1.0,)
        if not all(a < b for a, b in zip(edges, edges[1:])):
            raise ToolboxInputError("partition", f"must satisfy -1 < L1 < L2 < L3 < 1, got {lam}")
        for p in range(3):
            if not edges[p] < chi[p] < edges[p + 1]:
                raise ToolboxInputError(
                    "hysteresis", f"chi(Lambda_{p + 1}) = {chi[p]} must lie in ({edges[p]}, {edges[p + 1]})"
                )
        if len(self.laws) != 4 or any(not isinstance(v, str) or v not in ("pd+", "sliding")
                                           for v in self.laws):
            raise ToolboxInputError("laws", "must be 4 entries, each 'pd+' or 'sliding'")
        if len(self.signs) != 4 or any(isinstance(v, bool) or v not in (1, -1) for v in self.signs):
            raise ToolboxInputError("signs", "must be 4 entries, each +1 or -1")
        object.__setattr__(self, "partition", lam)
        object.__setattr__(self, "hysteresis", chi)
        object.__setattr__(self, "laws", tuple(self.laws))
        object.__setattr__(self, "signs", tuple(int(s) for s in self.signs))

    def initial_mode(self, eta0: float) -> int:
        """(4.24): the region p with eta~(t0) in [Lambda_p, Lambda_{p+1})."""
        p = 0
        for k, L in enumerate(self.partition):
            if eta0 >= L:
                p = k + 1
        return p


_GAINS = {
    HybridLaw.HYBRID_PD: HybridPDGains,
    HybridLaw.HYBRID_SLIDING: HybridSlidingGains,
    HybridLaw.SUPERVISOR: SupervisorGains,
    HybridLaw.OUTPUT_FEEDBACK: OutputFeedbackGains,
    HybridLaw.OUTPUT_FEEDBACK_EXP: ExpOutputFeedbackGains,
    HybridLaw.HYBRID_OUTPUT_FEEDBACK: HybridOutputFeedbackGains,
    HybridLaw.CONTINUOUS: (PDPlusGains, SlidingGains),
}


@dataclass(frozen=True)
class HybridLawSpec:
    """A hybrid (or output-feedback) law ready to simulate: law, gains and options.

    ``disturbance_known`` selects (4.9)/(4.15) (cancel tau_d) over (4.14)/(4.19);
    the output-feedback laws never cancel it.  ``torque_limit``: per-axis saturation.
    """

    law: HybridLaw = HybridLaw.HYBRID_SLIDING
    gains: object = field(default_factory=HybridSlidingGains)
    disturbance_known: bool = False
    torque_limit: float = math.inf

    def __post_init__(self):
        law = HybridLaw.parse(self.law)
        object.__setattr__(self, "law", law)
        expected = _GAINS[law]
        if not isinstance(self.gains, expected):
            names = expected.__name__ if isinstance(expected, type) else " or ".join(e.__name__ for e in expected)
            raise ToolboxInputError("gains", f"law {law.value!r} takes {names}, got {type(self.gains).__name__}")
        if self.torque_limit != math.inf:
            object.__setattr__(self, "torque_limit", positive(self.torque_limit, "torque_limit"))
        if not isinstance(self.disturbance_known, bool):
            raise ToolboxInputError("disturbance_known", "must be true or false")
        if law is HybridLaw.HYBRID_OUTPUT_FEEDBACK and self.gains.lam is None:
            raise ToolboxInputError("lam", "is None ('let check choose'); the flow set (4.32) of a simulated law "
                                           "needs a number >= 0")

    @property
    def is_output_feedback(self) -> bool:
        return self.law in (HybridLaw.OUTPUT_FEEDBACK, HybridLaw.OUTPUT_FEEDBACK_EXP, HybridLaw.HYBRID_OUTPUT_FEEDBACK)

    @property
    def sigma(self) -> float:
        return float(getattr(self.gains, "sigma", 0.0))

    # ------------------------------------------------------------------ packing
    def packed(self):
        """(kind, pA, pB, c, H) for the compiled kernels."""
        pA = np.zeros(P_SIZE)
        pB = np.zeros(P_SIZE)
        pA[9] = pB[9] = self.torque_limit
        c = np.array([5, 5, 5], dtype=np.int64)
        H = np.zeros(H_SIZE)
        g = self.gains
        H[19] = self.torque_limit
        law = self.law
        if law is HybridLaw.HYBRID_PD:
            kind = KIND_HPD
            pA[0], pA[1] = g.kp, g.kd
            H[0] = g.sigma
        elif law is HybridLaw.HYBRID_SLIDING:
            kind = KIND_HSL
            pA[0], pA[1], pA[8] = g.kq, g.kw, g.gamma
            H[0] = g.sigma
        elif law is HybridLaw.SUPERVISOR:
            kind = KIND_SUP
            pA[0], pA[1] = g.pd.kp, g.pd.kd
            pB[0], pB[1], pB[8] = g.sliding.kq, g.sliding.kw, g.sliding.gamma
            H[10:13] = g.partition
            H[13:16] = g.hysteresis
            for p in range(4):
                H[4 + p] = 1.0 if g.laws[p] == "sliding" else 0.0  # H[4..7]: law of region p
            pB[2:6] = g.signs  # h of region p (pB[2:8] are unused by the sliding law)
        elif law in (HybridLaw.OUTPUT_FEEDBACK, HybridLaw.OUTPUT_FEEDBACK_EXP, HybridLaw.HYBRID_OUTPUT_FEEDBACK):
            kind = KIND_HOF if law is HybridLaw.HYBRID_OUTPUT_FEEDBACK else KIND_OF
            H[8], H[9], H[3], H[4], H[5], H[6], H[7] = g.packed()
            if law is HybridLaw.HYBRID_OUTPUT_FEEDBACK:
                H[0], H[2], H[1] = g.sigma, g.delta, g.lam
        else:  # continuous comparison law
            kind = KIND_CONT
            if isinstance(g, SlidingGains):
                pA[0], pA[1], pA[8] = g.kq, g.kw, g.gamma
                H[16] = 1.0
            else:
                pA[0], pA[1] = g.kp, g.kd
                H[16] = 0.0
        return kind, pA, pB, c, H


def law_spec(name, gains: dict | None = None, **options) -> HybridLawSpec:
    """Build a :class:`HybridLawSpec` from a scenario-file name and a plain gains dict.

    ``gains`` keys: ``hybrid-pd+``: kp, kd, sigma; ``hybrid-sliding``: kq, kw, gamma, sigma;
    ``supervisor``: pd = {kp, kd}, sliding = {kq, kw, gamma}, partition, hysteresis, laws,
    signs; ``output-feedback``: kp, kd, lp, ld; ``output-feedback-exp``: kp, kd, lp, ld, k1,
    k2, k3; ``hybrid-output-feedback``: kp, kd, lp, ld, sigma, delta, lam.  Unknown keys
    raise :class:`ToolboxInputError` naming them.  ``options``: disturbance_known, torque_limit.
    """
    law = HybridLaw.parse(name)
    gains = dict(gains or {})
    cls = _GAINS[law]
    if law is HybridLaw.SUPERVISOR:
        if "pd" in gains:
            gains["pd"] = PDPlusGains(**_known_keys(gains["pd"], PDPlusGains, "gains.pd"))
        if "sliding" in gains:
            gains["sliding"] = SlidingGains(**_known_keys(gains["sliding"], SlidingGains, "gains.sliding"))
    if law is HybridLaw.CONTINUOUS:
        cls = SlidingGains if "kq" in gains else PDPlusGains
    return HybridLawSpec(law=law, gains=cls(**_known_keys(gains, cls, "gains")), **options)


def _known_keys(d, cls, where):
    import dataclasses

    names = {f.name for f in dataclasses.fields(cls)}
    bad = sorted(set(d) - names)
    if bad:
        raise ToolboxInputError(where, f"unknown gain(s) {bad}; {cls.__name__} takes {sorted(names)}")
    return dict(d)


# ===========================================================================
# Lyapunov functions of the proofs (true state, hybrid layout)
# ===========================================================================
def _errors(x, t, ref_packed):
    q, w, q_d = x[0:4], x[4:7], x[7:11]
    wdD, _ = _reference_rate(float(t), ref_packed)
    qt = _qmul(_qconj(q_d), q)
    e_w = w - _rotation_matrix(qt).T @ wdD
    return qt, e_w


def hybrid_pd_lyapunov(x, t, kp, J, ref_packed) -> float:
    """V of (B.173): 1/2(k_p e_hq^T e_hq + e_w^T J e_w), with e_hq^T e_hq = 2(1 - h eta~)."""
    qt, e_w = _errors(x, t, ref_packed)
    return float(kp * (1.0 - x[IX_H] * qt[0]) + 0.5 * e_w @ np.asarray(J) @ e_w)


def hybrid_sliding_lyapunov(x, t, kq, gamma, J, ref_packed) -> float:
    """V of (B.191): 1/2(s_h^T J s_h + k_q e_hq^T e_hq), s_h = e_w + gamma h eps~/2 (4.15c)."""
    qt, e_w = _errors(x, t, ref_packed)
    s = e_w + gamma * 0.5 * x[IX_H] * qt[1:4]
    return float(0.5 * s @ np.asarray(J) @ s + kq * (1.0 - x[IX_H] * qt[0]))


def sliding_switching_criterion(x, t, kq, gamma, J, ref_packed) -> float:
    """c of (4.40): h (k_q eta~ - 1/2 gamma eps~^T J e_w); the run jumps when c <= -sigma."""
    qt, e_w = _errors(x, t, ref_packed)
    return float(x[IX_H] * (kq * qt[0] - 0.5 * gamma * qt[1:4] @ np.asarray(J) @ e_w))
