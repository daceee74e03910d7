r"""Gain-feasibility conditions of the thesis theorems (Appendix B), two levels each.

* :func:`check` - the closed form, as in the proofs (re-derived where the OCR is unclear;
  readings in each module's docstring).
* :func:`certify` - the tight level: worst case over the compact operating region
  (CasADi/IPOPT multistart + seeded sampling + NumPy recheck; cvxpy LMI where it fits).
* :func:`linearized_certificate` - local decay rate and quadratic Lyapunov function of the
  CasADi linearization (python-control ``lyap``/``lqr``), compared with the proof's V.
* :func:`design` - smallest gains meeting the closed-form conditions.
* :func:`verify` - seeded Monte Carlo simulation of the prediction (Chapters 3, 4, 6 and 8).
* :func:`check_from_scenario` - the CLI entry (``toolbox check FILE [--tight] [--json]``).

Modules: :mod:`.chapter3`, :mod:`.chapter4`, :mod:`.chapter6`, :mod:`.chapter6_hybrid` (Theorem 6.3),
:mod:`.known_disturbance` (Theorems 3.2-3.4, 3.7, 3.8), :mod:`.chapter8` (one function per theorem),
:mod:`.certify_chapter6` (tight level of 6.1-6.5), :mod:`.certificate` (numerical machinery), :mod:`.verdict` (results),
:mod:`.params` (Bounds, the Chapter 6/8 gains, and re-exports of the laws' gains), :mod:`.verify` (simulation check).
"""

from .api import LAW_THEOREM, THEOREMS, check, check_from_scenario, certify, design, verify
from .params import (Bounds, CascadeGains, ExpOutputFeedbackGains, HybridFormationGains, HybridOutputFeedbackGains,
                     HybridPDGains, HybridSlidingGains, NSBGains, OutputFeedbackGains)
from .verdict import Certificate, Condition, Verdict
from .linearized import LinearCertificate, linearized_certificate

__all__ = [
    "check", "certify", "design", "verify", "check_from_scenario", "Verdict", "Condition", "Certificate", "Bounds",
    "OutputFeedbackGains", "ExpOutputFeedbackGains", "HybridPDGains", "HybridSlidingGains", "HybridOutputFeedbackGains", "CascadeGains",
    "HybridFormationGains", "NSBGains", "THEOREMS", "LAW_THEOREM", "LinearCertificate", "linearized_certificate",
]
