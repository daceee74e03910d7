r"""A configured Chapter 3 control law: law, gains, equilibrium choice and options.

:class:`Controller` packs itself for the compiled kernels in
:mod:`toolbox.core.laws`; the equations live there, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..validate import positive
from ..errors import ToolboxInputError
from ..core.laws import LAW_PD, LAW_SLIDING, P_SIZE
from .equilibrium import EquilibriumSpec, parse_equilibrium
from .gains import ExpGains, Law, NonlinearGains, PDPlusGains, SlidingGains, gains_for_law

__all__ = ["Controller"]


@dataclass(frozen=True)
class Controller:
    """A Chapter 3 state-feedback law ready to simulate.

    Parameters
    ----------
    law : Law or str
        ``"pd+"`` (3.14)/(3.15), ``"sliding"`` (3.16)/(3.17), ``"pd+exp"``
        (3.18)/(3.20) or ``"pd+nonlinear"`` (3.19)/(3.21).
    gains : the dataclass for that law (:func:`toolbox.control.gains.gains_for_law`).
    equilibrium : ``"+"``, ``"-"``, ``"shortest"`` (sign of eta~(t0); +1 at 0) or
        another registered selector; see :mod:`toolbox.control.equilibrium`.
    disturbance_known : bool
        True gives the known-disturbance laws (3.14), (3.16), (3.18), (3.19) that
        cancel tau_d; False (default) the unknown-disturbance variants (3.15),
        (3.17), (3.20), (3.21).
    torque_limit : float
        Per-axis actuator saturation |tau_i| <= torque_limit [N m]; inf for none.
    """

    law: Law = Law.PD_PLUS
    gains: object = field(default_factory=PDPlusGains)
    equilibrium: EquilibriumSpec = "shortest"
    disturbance_known: bool = False
    torque_limit: float = math.inf

    def __post_init__(self):
        law = Law.parse(self.law.value if isinstance(self.law, Law) else self.law)
        object.__setattr__(self, "law", law)
        expected = gains_for_law(law)
        if not isinstance(self.gains, expected):
            raise ToolboxInputError(
                "gains", f"law {law.value!r} takes {expected.__name__}, got {type(self.gains).__name__}"
            )
        object.__setattr__(self, "equilibrium", parse_equilibrium(self.equilibrium))
        if self.torque_limit != math.inf:
            object.__setattr__(self, "torque_limit", positive(self.torque_limit, "torque_limit"))
        if not isinstance(self.disturbance_known, bool):
            raise ToolboxInputError("disturbance_known", "must be true or false")

    @property
    def equation(self) -> str:
        """The thesis equation the configured law implements."""
        known = {Law.PD_PLUS: "3.14", Law.SLIDING: "3.16", Law.PD_EXP: "3.18", Law.PD_NONLINEAR: "3.19"}
        unknown = {Law.PD_PLUS: "3.15", Law.SLIDING: "3.17", Law.PD_EXP: "3.20", Law.PD_NONLINEAR: "3.21"}
        return f"({(known if self.disturbance_known else unknown)[self.law]})"

    def packed(self) -> tuple[int, np.ndarray, np.ndarray]:
        """(law family code, float params p, function codes c) for the kernels."""
        p = np.zeros(P_SIZE)
        p[9] = self.torque_limit
        c = np.array([5, 5, 5], dtype=np.int64)
        g = self.gains
        if isinstance(g, SlidingGains):
            p[0], p[1], p[8] = g.kq, g.kw, g.gamma
            return LAW_SLIDING, p, c
        assert isinstance(g, (PDPlusGains, ExpGains, NonlinearGains))
        alpha, beta, nu = g.functions()
        p[0], p[1] = g.kp, g.kd
        p[2], p[3], p[4], p[5], p[6], p[7] = alpha.k, alpha.a, beta.k, beta.a, nu.k, nu.a
        c[:] = (alpha.code, beta.code, nu.code)
        return LAW_PD, p, c
