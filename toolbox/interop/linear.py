r"""Linear models of the Chapter 3 loops at their equilibrium, as python-control ``StateSpace``.

Near the equilibrium ``q~ = [s, 0]``, ``w = 0`` of a regulation loop the state on the sphere is
``z = [eps~ (3), w (3)]`` (the chart of :mod:`toolbox.symbolic.closed_loop`; the eta row of the full
Jacobian vanishes, (5.22)).  Every matrix here is a CasADi Jacobian of the symbolic models of
:mod:`toolbox.symbolic` (no finite differences):

* the plant (5.22)-(5.24), ``A_p = [[0, s/2 I], [0, 0]]``, ``B_p = [0; J^-1]`` (input tau);
* the law's gain ``K = -d tau / d z`` (for PD+ (3.15): ``K = [s kp/2 I, kd I]``);
* the closed loop ``A = d f_z / d z`` of the law in closed loop with (2.82)-(2.83), which equals
  ``A_p - B_p K`` (tested).

:func:`linearize` is the closed loop with the disturbance tau_d as input; :func:`open_loop` the loop
broken at tau, controller times plant, ``L(s) = K (sI - A_p)^{-1} B_p``, closed by
``tau = -L tau``; :func:`loop_transfer` one channel of it with the other two closed, the loop-at-a-time
SISO transfer that :func:`stability_margins` and :func:`root_locus` read.
"""

from __future__ import annotations

import numpy as np

from ..attitude.dynamics import RigidBody
from ..control.hybrid import HybridLaw, HybridLawSpec
from ..control.law import Controller
from ..core.laws import LAW_PD, LAW_SLIDING
from ..errors import ToolboxInputError
from ..sim.reference import Reference
from ..symbolic.linearization import closed_loop_linearization, rigid_body_linearization
from .blocks import resolve_sign, signals

__all__ = ["linearize", "open_loop", "loop_transfer", "stability_margins", "root_locus"]

_STATES = signals("eps", 3) + signals("w", 3)


def _law_at(law, sign, mode):
    """(family, codes, p, s, known) of a law at its equilibrium."""
    if isinstance(law, Controller):
        if mode is not None:
            raise ToolboxInputError("mode", f"law {law.law.value!r} is continuous and has no mode")
        fam, p, c = law.packed()
        return fam, c, p, resolve_sign(law.equilibrium, sign), law.disturbance_known
    if isinstance(law, HybridLawSpec) and law.law in (HybridLaw.HYBRID_PD, HybridLaw.HYBRID_SLIDING):
        if sign is not None:
            raise ToolboxInputError("sign", f"law {law.law.value!r} is hybrid: pass its mode h, not a sign")
        if isinstance(mode, bool) or mode not in (1, -1):
            raise ToolboxInputError("mode", f"law {law.law.value!r} needs its mode h = +1 or -1, got {mode!r}")
        _, pA, _, c, _ = law.packed()
        fam = LAW_PD if law.law is HybridLaw.HYBRID_PD else LAW_SLIDING
        return fam, c, pA, int(mode), law.disturbance_known
    raise ToolboxInputError("law", "a linear model needs a Chapter 3 Controller, or hybrid-pd+ / hybrid-sliding "
                                   "in one mode (the output-feedback laws have observer states)")


def _check(body, reference):
    if not isinstance(body, RigidBody):
        raise ToolboxInputError("body", "must be a RigidBody")
    if reference is not None:
        if not isinstance(reference, Reference):
            raise ToolboxInputError("reference", "must be a Reference")
        if np.any(reference.amplitude != 0.0):
            raise ToolboxInputError("reference", "a time-varying reference has no fixed equilibrium; "
                                                 "linear models are for regulation")


def _matrices(body, law, sign, mode, reference):
    _check(body, reference)
    fam, codes, p, s, known = _law_at(law, sign, mode)
    J = np.asarray(body.J_B, dtype=float)
    lin, K = closed_loop_linearization(fam, codes, p, J, s, reduced=True)
    plant = rigid_body_linearization(J, s, reduced=True)
    return lin.A, plant.A, plant.B, K, s, known


def linearize(body: RigidBody, law, reference: Reference | None = None, *, sign=None, mode=None):
    r"""The closed loop linearized at its equilibrium, a minimal ``StateSpace`` with 6 states.

    .. math:: \dot z = A z + B \tau_d,\qquad z = [\tilde\epsilon, \omega],\qquad
              A = \partial f_z/\partial z,\quad B = \partial f_z/\partial\tau_d = [0;\ J^{-1}]

    at ``q~ = [s, 0]``, ``w = 0`` ((5.22)-(5.24) with the law closed; for PD+ (3.15)
    ``A = [[0, s/2 I], [-s kp/2 J^-1, -kd J^-1]]``).  With ``disturbance_known`` the law cancels
    tau_d ((3.14), (3.16)) and ``B = 0``.  Saturation is inactive near the equilibrium (tau = 0).

    Parameters
    ----------
    body : RigidBody
    law : Controller, or HybridLawSpec of ``hybrid-pd+`` / ``hybrid-sliding`` (one mode)
    reference : Reference, optional
        Must be a regulation reference (constant q_d).
    sign : int, optional
        s of a continuous law (:func:`toolbox.interop.blocks.resolve_sign`).
    mode : int, optional
        h of a hybrid law.

    Returns
    -------
    control.StateSpace
        States and outputs ``eps[0..2]``, ``w[0..2]`` (``C = I``, ``D = 0``), inputs ``tau_d[0..2]``.
    """
    import control

    A, _, B_p, _, _, known = _matrices(body, law, sign, mode, reference)
    B = np.zeros_like(B_p) if known else B_p
    return control.ss(A, B, np.eye(6), np.zeros((6, 3)), states=_STATES, inputs=signals("tau_d", 3),
                      outputs=_STATES, name="linearized_loop")


def open_loop(body: RigidBody, law, reference: Reference | None = None, *, sign=None, mode=None):
    r"""The loop broken at the actuator torque: controller times linearized plant.

    .. math:: L(s) = K (sI - A_p)^{-1} B_p,\qquad \tau = -L(s)\,\tau \text{ closes it}

    with ``A_p``, ``B_p`` the plant (5.22)-(5.24) at the equilibrium and ``K = -d tau / d z`` of the law.

    Parameters
    ----------
    body, law, reference, sign, mode : as :func:`linearize`

    Returns
    -------
    control.StateSpace
        3 inputs ``tau[0..2]``, 3 outputs ``tau_fb[0..2]`` (``K z``), 6 states ``eps``, ``w``.
    """
    import control

    _, A_p, B_p, K, _, _ = _matrices(body, law, sign, mode, reference)
    return control.ss(A_p, B_p, K, np.zeros((3, 3)), states=_STATES, inputs=signals("tau", 3),
                      outputs=signals("tau_fb", 3), name="open_loop")


def loop_transfer(body: RigidBody, law, axis: int = 0, reference: Reference | None = None, *, sign=None,
                  mode=None):
    r"""The SISO loop broken at ``tau[axis]`` with the other two channels closed.

    .. math:: L_i(s) = K_i (sI - A_p + B_{p,\bar i} K_{\bar i})^{-1} B_{p,i}

    Closing it with unit negative feedback gives the full closed loop ``A_p - B_p K``.  For a
    diagonal inertia and PD+ (3.15) it is ``(kd s + kp/4) / (J_i s^2)``.

    Parameters
    ----------
    body, law, reference, sign, mode : as :func:`linearize`
    axis : int
        0, 1 or 2.

    Returns
    -------
    control.StateSpace
        SISO, input ``tau[axis]``, output ``tau_fb[axis]``.
    """
    import control

    if isinstance(axis, bool) or axis not in (0, 1, 2):
        raise ToolboxInputError("axis", f"must be 0, 1 or 2, got {axis!r}")
    _, A_p, B_p, K, _, _ = _matrices(body, law, sign, mode, reference)
    others = [j for j in range(3) if j != axis]
    A = A_p - B_p[:, others] @ K[others, :]
    return control.ss(A, B_p[:, [axis]], K[[axis], :], np.zeros((1, 1)), states=_STATES,
                      inputs=[f"tau[{axis}]"], outputs=[f"tau_fb[{axis}]"], name=f"loop_{axis}")


def stability_margins(body: RigidBody, law, axis: int = 0, reference: Reference | None = None, *, sign=None,
                      mode=None) -> dict:
    """Gain and phase margins of :func:`loop_transfer` (``control.stability_margins``).

    Parameters
    ----------
    body, law, axis, reference, sign, mode : as :func:`loop_transfer`

    Returns
    -------
    dict
        ``gain_margin`` (ratio; inf when the phase never reaches -180 deg), ``phase_margin`` [deg],
        and the frequencies [rad/s] where they are read: ``gain_crossover`` (|L| = 1, the phase
        margin) and ``phase_crossover`` (phase -180 deg, the gain margin; nan where there is none).
        python-control's stability margin (least |1 + L|) is left out: for these loops, with a
        double pole at s = 0, it returns inf.
    """
    import control

    gm, pm, _, wpc, wgc, _ = control.stability_margins(
        loop_transfer(body, law, axis, reference, sign=sign, mode=mode))
    return {"gain_margin": float(gm), "phase_margin": float(pm), "phase_crossover": float(wpc),
            "gain_crossover": float(wgc)}


def root_locus(body: RigidBody, law, axis: int = 0, reference: Reference | None = None, *, gains=None,
               sign=None, mode=None):
    """Root locus of :func:`loop_transfer` over a loop-gain factor (``control.root_locus_map``).

    Gain 1 is the designed loop: its roots are the eigenvalues of :func:`linearize`.

    Parameters
    ----------
    body, law, axis, reference, sign, mode : as :func:`loop_transfer`
    gains : array, optional
        Loop-gain factors (default python-control's choice).

    Returns
    -------
    control.PoleZeroData
        ``loci`` (closed-loop roots per gain), ``gains``, ``poles``, ``zeros``; ``.plot()`` draws it.
    """
    import control

    return control.root_locus_map(loop_transfer(body, law, axis, reference, sign=sign, mode=mode), gains)
