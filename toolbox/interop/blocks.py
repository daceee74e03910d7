r"""The spacecraft, the reference, the disturbance and every attitude law as python-control blocks.

Each block is a ``control.NonlinearIOSystem`` with named signals, so that
``control.interconnect`` joins them by name:

================  =====================================  ==========================  ==================
block             states                                 inputs                      outputs
================  =====================================  ==========================  ==================
plant             ``q[0..3]``, ``w[0..2]``               ``tau[0..2]``,              ``q[0..3]``,
                                                         ``tau_d[0..2]``             ``w[0..2]``
reference         ``qd[0..3]``                           (none)                      ``qd[0..3]``
disturbance       (none)                                 ``q``, ``w``,               ``tau_d[0..2]``
                                                         ``tau_ext[0..2]``
Chapter 3 law     (none)                                 ``q``, ``w``, ``qd``,       ``tau[0..2]``
                                                         ``tau_d``
output feedback   ``qe[0..3]``, ``z[0..2]``              ``q``, ``qd``               ``tau[0..2]``,
                                                                                     ``w_hat[0..2]``
================  =====================================  ==========================  ==================

* plant: the kinematics (2.82) and Euler's equation (2.83),
  :math:`\dot q = T(q)\omega`, :math:`J\dot\omega = -S(\omega)J\omega + \tau + \tau_d`;
* reference: the desired attitude flows with the reference rate, (3.1);
* the Chapter 3 laws (3.14)-(3.21), evaluated by the compiled kernel
  :func:`toolbox.core.laws.law_torque` the simulator integrates, at a fixed sign s of e_q (3.5);
* the output-feedback controller-observers (3.27)-(3.32) and, per mode, (4.29)-(4.31), evaluated by
  :func:`toolbox.control.observer.output_feedback_law`; the rate is not an input.

The hybrid laws are exported **per mode**: a ``NonlinearIOSystem`` is a flow, so a block holds h
(or the supervisor's region p) constant and has no jumps.  ``hybrid-pd+`` with mode h is the PD+
flow (4.9)/(4.14) with e_q of sign h, ``hybrid-sliding`` the flow (4.15)/(4.19), the supervisor
(4.21)-(4.28) the law and sign of region p, and ``hybrid-output-feedback`` the flow (4.29)-(4.31)
of C (its h switch (4.36)-(4.37) and observer reset (4.38) are not in the block).  The hybrid
simulator :func:`toolbox.sim.hybrid_attitude.simulate_hybrid_attitude` runs the jumps.

Blocks are deterministic: measurement noise has no python-control form and is refused.
"""

from __future__ import annotations

import numpy as np

from ..attitude.dynamics import RigidBody
from ..control.equilibrium import resolve_sign
from ..control.hybrid import HybridLaw, HybridLawSpec
from ..control.law import Controller
from ..control.observer import output_feedback_law
from ..core.laws import LAW_PD, LAW_SLIDING, law_torque, reference_rate
from ..core.quaternion import kinematics
from ..errors import ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.reference import Reference

__all__ = [
    "signals",
    "plant_system",
    "reference_system",
    "disturbance_system",
    "law_system",
    "closed_loop_system",
    "resolve_sign",
    "initial_state",
]


def signals(name: str, n: int) -> list:
    """The python-control signal names ``name[0]`` ... ``name[n-1]``."""
    return [f"{name}[{i}]" for i in range(n)]


def _body(body) -> RigidBody:
    if not isinstance(body, RigidBody):
        raise ToolboxInputError("body", "must be a RigidBody")
    return body


def plant_system(body: RigidBody, name: str = "plant"):
    r"""The rigid spacecraft (2.82)-(2.83) as a ``NonlinearIOSystem``.

    .. math:: \dot q = T(q)\,\omega \quad (2.82), \qquad
              J\dot\omega = -S(\omega)J\omega + \tau + \tau_d \quad (2.83)

    Parameters
    ----------
    body : RigidBody
        Inertia ``J_B`` [kg m^2].
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``q[0..3]``, ``w[0..2]``; inputs ``tau[0..2]`` (actuator) and
        ``tau_d[0..2]`` (disturbance), both body frame [N m].
    """
    import control

    J = np.asarray(_body(body).J_B, dtype=float)
    J_inv = np.linalg.inv(J)

    def updfcn(t, x, u, params):
        q, w = x[0:4], x[4:7]
        tau = u[0:3] + u[3:6]
        return np.concatenate((kinematics(q, w), J_inv @ (tau - np.cross(w, J @ w))))

    def outfcn(t, x, u, params):
        return np.asarray(x, dtype=float)

    st = signals("q", 4) + signals("w", 3)
    return control.nlsys(updfcn, outfcn, states=st, inputs=signals("tau", 3) + signals("tau_d", 3), outputs=st,
                         name=name)


def _reference(reference) -> Reference:
    reference = reference if reference is not None else Reference()
    if not isinstance(reference, Reference):
        raise ToolboxInputError("reference", "must be a Reference")
    return reference


def reference_system(reference: Reference | None = None, name: str = "reference"):
    r"""The desired attitude q_d of the reference (3.1): :math:`\dot q_d = T(q_d)\,\omega_d^D(t)`.

    Parameters
    ----------
    reference : Reference, optional
        Desired rate profile; default regulation to the identity.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``qd[0..3]``; no inputs.  Its initial state is ``reference.q_d0``.
    """
    import control

    ref = _reference(reference).packed()

    def updfcn(t, x, u, params):
        w_d, _ = reference_rate(float(t), ref)
        return kinematics(np.asarray(x, dtype=float), w_d)

    def outfcn(t, x, u, params):
        return np.asarray(x, dtype=float)

    st = signals("qd", 4)
    return control.nlsys(updfcn, outfcn, states=st, inputs=0, outputs=st, name=name)


def disturbance_system(disturbance: Disturbance | None = None, name: str = "disturbance"):
    r"""The disturbance torque :math:`\tau_d = c + B\sin(g t + \psi) + \tau(t, q, \omega) + \tau_{ext}`.

    Parameters
    ----------
    disturbance : Disturbance, optional
        Parametric torque and optional callable ``torque(t, q, w)``; None is zero.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Static; inputs ``q[0..3]``, ``w[0..2]`` (for state-dependent torques) and
        ``tau_ext[0..2]`` (an external torque added to it); outputs ``tau_d[0..2]`` [N m].
    """
    import control

    if disturbance is not None and not isinstance(disturbance, Disturbance):
        raise ToolboxInputError("disturbance", "must be a Disturbance or None")

    def outfcn(t, x, u, params):
        u = np.asarray(u, dtype=float)
        tau = u[7:10].copy()
        if disturbance is not None:
            tau = tau + disturbance(float(t), u[0:4], u[4:7])
        return tau

    return control.nlsys(None, outfcn, inputs=signals("q", 4) + signals("w", 3) + signals("tau_ext", 3),
                         outputs=signals("tau_d", 3), name=name)


def _mode(spec: HybridLawSpec, mode) -> int:
    if spec.law is HybridLaw.SUPERVISOR:
        if isinstance(mode, bool) or mode not in (0, 1, 2, 3):
            raise ToolboxInputError("mode", f"the supervisor's mode is its region p in 0..3, got {mode!r}")
        return int(mode)
    if isinstance(mode, bool) or mode not in (1, -1):
        raise ToolboxInputError("mode", f"law {spec.law.value!r} needs its mode h = +1 or -1, got {mode!r}")
    return int(mode)


def _static_law(law, p, c, s, J, known: float, refp, name: str):
    """The compiled Chapter 3 torque (3.14)-(3.21) at sign s as a static block."""
    import control

    def outfcn(t, x, u, params):
        u = np.asarray(u, dtype=float)
        w_d, wdot_d = reference_rate(float(t), refp)
        return law_torque(law, p, c, float(s), J, u[0:4], u[4:7], u[7:11], w_d, wdot_d, known * u[11:14])

    ins = signals("q", 4) + signals("w", 3) + signals("qd", 4) + signals("tau_d", 3)
    return control.nlsys(None, outfcn, inputs=ins, outputs=signals("tau", 3), name=name)


def _observer_law(gains, s, J, limit: float, refp, name: str):
    """The controller-observer (3.27)-(3.32) / flow (4.29)-(4.31) at sign s as a block with states q_e, z."""
    import control

    kp, kd, lp, ld, k1, k2, k3 = (float(v) for v in gains.packed())
    J_inv = np.linalg.inv(J)

    def evaluate(t, x, u):
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        w_d, wdot_d = reference_rate(float(t), refp)
        tau, zdot, qedot, w_hat = output_feedback_law(u[0:4], u[4:8], w_d, wdot_d, x[0:4], x[4:7], float(s),
                                                      kp, kd, lp, ld, k1, k2, k3, J, J_inv)
        return np.clip(tau, -limit, limit), zdot, qedot, w_hat

    def updfcn(t, x, u, params):
        _, zdot, qedot, _ = evaluate(t, x, u)
        return np.concatenate((qedot, zdot))

    def outfcn(t, x, u, params):
        tau, _, _, w_hat = evaluate(t, x, u)
        return np.concatenate((tau, w_hat))

    return control.nlsys(updfcn, outfcn, states=signals("qe", 4) + signals("z", 3),
                         inputs=signals("q", 4) + signals("qd", 4), outputs=signals("tau", 3) + signals("w_hat", 3),
                         name=name)


def law_system(law, body: RigidBody, reference: Reference | None = None, *, sign=None, mode=None,
               name: str = "controller"):
    r"""One attitude law as a ``NonlinearIOSystem``.

    * :class:`~toolbox.control.law.Controller` (PD+ (3.14)/(3.15), sliding (3.16)/(3.17),
      exponential PD+ (3.18)/(3.20), nonlinear PD+ (3.19)/(3.21)): static,
      ``tau = law(q, w, q_d, t)`` at the sign s of e_q (3.5) (:func:`resolve_sign`); with
      ``disturbance_known`` it subtracts its ``tau_d`` input, as (3.14), (3.16), (3.18), (3.19).
    * ``output-feedback`` (3.30)-(3.32) and ``output-feedback-exp`` (3.27)-(3.29): states
      ``qe[0..3]`` (estimated attitude q_IE) and ``z[0..2]``, inputs ``q`` and ``qd`` only (the rate
      is not measured), outputs ``tau`` and the estimate ``w_hat`` (3.29); ``sign`` is their fixed s.
    * hybrid laws, one block per mode (``mode``): h = +1 or -1 for ``hybrid-pd+`` (the flow of
      (4.9)/(4.14)), ``hybrid-sliding`` ((4.15)/(4.19)) and ``hybrid-output-feedback``
      ((4.29)-(4.31)); the region p = 0..3 for the supervisor (4.21)-(4.28), whose region gives
      the law and h.  The jumps (h switch, observer reset, region change) are not part of a
      flow block.

    Parameters
    ----------
    law : Controller or HybridLawSpec
    body : RigidBody
        The inertia the law uses (J omega_d dot, S(J omega) omega_d, J^-1 in the observer).
    reference : Reference, optional
        The reference rates the law reads at time t (default regulation).
    sign : int, optional
        s = +1 or -1 of a continuous law (see :func:`resolve_sign`).
    mode : int, optional
        The mode of a hybrid law.
    name : str
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
    """
    J = np.ascontiguousarray(_body(body).J_B, dtype=float)
    refp = _reference(reference).packed()
    if isinstance(law, Controller):
        if mode is not None:
            raise ToolboxInputError("mode", f"law {law.law.value!r} is continuous and has no mode")
        s = resolve_sign(law.equilibrium, sign)
        fam, p, c = law.packed()
        return _static_law(fam, p, c, s, J, 1.0 if law.disturbance_known else 0.0, refp, name)
    if not isinstance(law, HybridLawSpec):
        raise ToolboxInputError("law", "must be a Controller or a HybridLawSpec")
    kind = law.law
    if kind in (HybridLaw.OUTPUT_FEEDBACK, HybridLaw.OUTPUT_FEEDBACK_EXP):
        if mode is not None:
            raise ToolboxInputError("mode", f"law {kind.value!r} is continuous and has no mode; pass sign")
        if isinstance(sign, bool) or sign not in (1, -1):
            raise ToolboxInputError("sign", f"law {kind.value!r} needs its fixed sign s = +1 or -1, got {sign!r}")
        return _observer_law(law.gains, sign, J, law.torque_limit, refp, name)
    if sign is not None:
        raise ToolboxInputError("sign", f"law {kind.value!r} is hybrid: pass its mode, not a sign")
    m = _mode(law, mode)
    if kind is HybridLaw.HYBRID_OUTPUT_FEEDBACK:
        return _observer_law(law.gains, m, J, law.torque_limit, refp, name)
    _, pA, pB, c, _ = law.packed()
    known = 1.0 if law.disturbance_known else 0.0
    if kind is HybridLaw.HYBRID_PD:
        return _static_law(LAW_PD, pA, c, m, J, known, refp, name)
    if kind is HybridLaw.HYBRID_SLIDING:
        return _static_law(LAW_SLIDING, pA, c, m, J, known, refp, name)
    if kind is HybridLaw.SUPERVISOR:
        g = law.gains
        sliding = g.laws[m] == "sliding"
        return _static_law(LAW_SLIDING if sliding else LAW_PD, pB if sliding else pA, c, g.signs[m], J, known,
                           refp, name)
    raise ToolboxInputError("law", f"law {kind.value!r} has no python-control block")


def closed_loop_system(body: RigidBody, law, reference: Reference | None = None,
                       disturbance: Disturbance | None = None, *, sign=None, mode=None, name: str = "closed_loop"):
    r"""Plant (2.82)-(2.83), reference (3.1), disturbance and law joined by ``control.interconnect``.

    Parameters
    ----------
    body, law, reference, sign, mode : as :func:`law_system`
    disturbance : Disturbance, optional
    name : str

    Returns
    -------
    control.InterconnectedSystem
        States ``plant.q[0..3]``, ``plant.w[0..2]``, ``reference.qd[0..3]`` and, for an
        output-feedback law, ``controller.qe[0..3]``, ``controller.z[0..2]``; input ``tau_ext[0..2]``
        (a torque added to the disturbance); outputs ``q``, ``w``, the applied ``tau`` and, with an
        observer, its rate estimate ``w_hat``.
        :func:`initial_state` gives the state vector for a (q0, w0).
    """
    import control

    ctrl = law_system(law, body, reference, sign=sign, mode=mode, name="controller")
    blocks = [plant_system(body), reference_system(reference), disturbance_system(disturbance), ctrl]
    outputs = signals("q", 4) + signals("w", 3) + signals("tau", 3)
    if ctrl.nstates:
        outputs += signals("w_hat", 3)
    return control.interconnect(blocks, inplist=signals("tau_ext", 3), inputs=signals("tau_ext", 3),
                                outlist=outputs, outputs=outputs, name=name)


def initial_state(sys, q0, w0, reference: Reference | None = None, q_e0=None, z0=None) -> np.ndarray:
    """The state vector of a :func:`closed_loop_system` at (q0, w0).

    Parameters
    ----------
    sys : control.InterconnectedSystem from :func:`closed_loop_system`
    q0 : unit quaternion, scalar first
    w0 : array (3,) [rad/s]
    reference : Reference, optional (its ``q_d0``)
    q_e0, z0 : observer initial state (output-feedback laws; default q_e0 = q0, z0 = 0)

    Returns
    -------
    ndarray
    """
    from ..validate import unit_quaternion, vector

    q0 = unit_quaternion(q0, "q0")
    x = [q0, vector(w0, "w0", 3), _reference(reference).q_d0]
    if sys.nstates == 18:
        x += [q0 if q_e0 is None else unit_quaternion(q_e0, "q_e0"),
              np.zeros(3) if z0 is None else vector(z0, "z0", 3)]
    elif q_e0 is not None or z0 is not None:
        raise ToolboxInputError("q_e0", "this loop's law has no observer")
    return np.concatenate(x)

