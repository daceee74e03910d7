r"""The exact rollout rule, and ``select_equilibrium``: every Chapter 5 rule behind one interface.

The rollout rule simulates the closed loop toward both equilibria and takes the
cheaper one by P+- = int tau^T tau dt (Table 5.2's criterion).  It is the
ground truth the other rules are scored against.  It is also practical:
a 30 s adaptive rollout costs about 5 ms.

Every rule is registered in :data:`toolbox.control.equilibrium.SELECTORS`
under its scenario-file name, so ``equilibrium = "optimal"`` works in a
scenario file.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..validate import positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..budget import DEFAULT_MAX_STEPS, check_run, step_limit
from ..control.equilibrium import SELECTORS
from ..control.gains import PDPlusGains, SlidingGains
from ..errors import ToolboxInputError
from .energy import energy_rule
from .optimal import optimal_rule
from .result import SelectionResult
from .statistical import statistical_rule

__all__ = ["METHODS", "rollout_rule", "select_equilibrium"]

METHODS = ("shortest", "statistical", "optimal", "energy", "rollout")


def _pd_equivalent(gains) -> tuple[float, float]:
    """(kp, kd) a PD+-derived rule uses for these gains ((kq, kw) for the sliding law)."""
    if isinstance(gains, SlidingGains):
        return gains.kq, gains.kw
    return gains.kp, gains.kd


def rollout_rule(q0, w0, loop=None, *, t_final: float = 30.0, max_steps: int = DEFAULT_MAX_STEPS,
                 **sim_options) -> SelectionResult:
    """Simulate ``loop`` (default: PD+ kp = 1, kd = 2 on the Section 2.8.1 body) toward both equilibria.

    The evidence holds ``P_plus`` and ``P_minus`` (J_p of each rollout); the
    choice is the cheaper one (+1 on a tie).  ``q0`` is the attitude q_IB(0);
    the loop's reference defines the error.  ``sim_options`` go to
    :func:`toolbox.sim.simulate.simulate`; each rollout of more than ``t_final / dt``
    steps (``dt`` of ``sim_options``, default 0.01 s; the adaptive solver is estimated at it)
    past ``max_steps`` is refused before either runs (:func:`toolbox.budget.check_run`).
    """
    from ..control.law import Controller
    from ..sim.simulate import ClosedLoop, simulate

    if loop is None:
        loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(1.0, 2.0)))
    if loop.noise is not None:
        loop = dataclasses.replace(loop, noise=None)  # a rollout is a deterministic prediction
    t_final = positive(t_final, "t_final")
    check_run(t_final, positive(sim_options.get("dt", 0.01), "dt"), max_steps, what="each rollout")
    P = {s: simulate(loop, q0, w0, t_final, sign=s, max_steps=max_steps, **sim_options).J_p for s in (1, -1)}
    choice = 1 if P[1] <= P[-1] else -1
    return SelectionResult(choice, "rollout", {"P_plus": P[1], "P_minus": P[-1], "t_final": t_final})


def select_equilibrium(q0, w0, spacecraft: RigidBody | None = None, gains=None, method: str = "shortest", *,
                       t_final: float = 30.0, max_steps: int = DEFAULT_MAX_STEPS, **options) -> SelectionResult:
    """Choose the equilibrium (+1 or -1) for regulation to the identity from (q0, w0).

    Parameters
    ----------
    q0 : initial attitude (= error quaternion for regulation), unit, scalar first.
    w0 : initial angular velocity [rad/s].
    spacecraft : the body (default: Section 2.8.1).
    gains : PD+ gains (default kp = 1, kd = 2); the model-based rules use
        (kp, kd), or (kq, kw) for sliding gains; the rollout rule simulates the law
        the gains belong to.
    method : ``shortest`` (sgn eta, Section 3.1), ``statistical`` (5.13)-(5.17),
        ``optimal`` (5.20)-(5.34), ``energy`` (Section 9.2.1) or ``rollout``.
    max_steps : the step limit of each rollout (``rollout``: :func:`rollout_rule`); a rollout of
        ``t_final / dt`` steps past it is refused before it runs.
    options : passed to the rule (for example ``error_reading="eps"`` for optimal).
    """
    from ..control.law import Controller

    q0 = unit_quaternion(q0, "q0")
    w0 = vector(w0, "w0", 3)
    body = spacecraft if spacecraft is not None else RigidBody()
    if not isinstance(body, RigidBody):
        raise ToolboxInputError("spacecraft", "must be a RigidBody")
    gains = gains if gains is not None else PDPlusGains(1.0, 2.0)
    if method not in METHODS:
        raise ToolboxInputError("method", f"unknown method {method!r}; expected one of {list(METHODS)}")
    max_steps = step_limit(max_steps, "max_steps")
    kp, kd = _pd_equivalent(gains)
    if method == "shortest":
        if options:
            raise TypeError(f"shortest takes no options, got {sorted(options)}")
        return SelectionResult(1 if q0[0] >= 0 else -1, "shortest", {"eta": float(q0[0])})
    if method == "statistical":
        return statistical_rule(q0, w0, **options)
    if method == "optimal":
        return optimal_rule(q0, w0, body.J_B, kp=kp, kd=kd, t_final=t_final, **options)
    if method == "energy":
        return energy_rule(q0, w0, body.J_B, kp, **options)
    from ..control.gains import Law
    from ..sim.simulate import ClosedLoop

    law = Law.SLIDING if isinstance(gains, SlidingGains) else Law.PD_PLUS
    if not isinstance(gains, (SlidingGains, PDPlusGains)):
        law = {"ExpGains": Law.PD_EXP, "NonlinearGains": Law.PD_NONLINEAR}[type(gains).__name__]
    loop = ClosedLoop(body, Controller(law, gains))
    return rollout_rule(q0, w0, loop, t_final=t_final, max_steps=max_steps, **options)


# -- scenario-file selectors: selector(q_err0, e_w0, context) -> sign -------------------------
def _context_rule(method):
    def selector(q_err0, e_w0, context):
        loop = context.get("loop")
        t_final = context.get("t_final", 30.0)
        max_steps = context.get("max_steps", DEFAULT_MAX_STEPS)  # the run's own step limit
        if method == "rollout" and loop is not None:
            # simulate the scenario's own loop (its reference, law and gains)
            return rollout_rule(context["q0"], context["w0"], loop, t_final=t_final, max_steps=max_steps).choice
        body = loop.body if loop is not None else None
        gains = loop.controller.gains if loop is not None else None
        return select_equilibrium(q_err0, e_w0, body, gains, method, t_final=t_final, max_steps=max_steps).choice

    return selector


for _m in ("statistical", "optimal", "energy", "rollout"):
    SELECTORS[_m] = _context_rule(_m)
