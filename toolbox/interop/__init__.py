r"""python-control interoperability: the Chapter 2-4 models as I/O blocks and linear models.

* :mod:`.blocks` -- the spacecraft (2.82)-(2.83), the reference (3.1), the disturbance and every
  attitude law as ``control.NonlinearIOSystem`` blocks with named signals (``tau``, ``q[0..3]``,
  ``w[0..2]``, ``tau_d``), joined by ``control.interconnect`` in :func:`closed_loop_system`;
  hybrid laws per mode;
* :mod:`.linear` -- the loop at its equilibrium from the CasADi Jacobians of
  :mod:`toolbox.symbolic` (5.22)-(5.24): :func:`linearize`, the loop broken at tau
  (:func:`open_loop`, :func:`loop_transfer`), :func:`stability_margins`, :func:`root_locus`.

python-control is imported when a block is built, not at ``import toolbox.interop``.
"""

from .blocks import (
    closed_loop_system,
    disturbance_system,
    initial_state,
    law_system,
    plant_system,
    reference_system,
    resolve_sign,
    signals,
)
from .linear import linearize, loop_transfer, open_loop, root_locus, stability_margins

__all__ = [
    "signals", "plant_system", "reference_system", "disturbance_system", "law_system", "closed_loop_system",
    "initial_state", "resolve_sign", "linearize", "open_loop", "loop_transfer", "stability_margins", "root_locus",
]
