r"""Campaign specification: a frozen, validated description of a Monte Carlo study.

Built from a plain dict that mirrors the scenario TOML (the scenario reader
passes the parsed dict)::

    [spacecraft]
    inertia = [4.35, 4.33, 3.664]      # principal moments or a 3x3 matrix [kg m^2]
    [controller]
    law = "pd+"                        # pd+ | pd+exp | pd+nonlinear | sliding | hybrid-pd+ | hybrid-sliding
    kp = 1.0                           # gains of that law (see below)
    kd = 2.0
    equilibrium = "shortest"           # "+", "-", "shortest", or a registered selector
    [simulation]
    t_final = 30.0
    solver = "rk4"                     # the batched kernels are fixed-step RK4 (ODE4)
    dt = 0.01
    [campaign]
    runs = 100000
    seed = 1
    q = "uniform"                      # uniform | uniform-angle | cube | euler
    w_sd = 0.1                         # or [a, b]: sd stepped evenly from a to b over the runs
    compare = "equilibria"             # optional, see below
    record = [0, 1]                    # optional: runs whose trajectories are kept
    noise = {sigma_q = 0.05, sigma_w = 0.01}   # optional: Section 2.8.1 measurement noise (batched
                                       # stream keyed by (noise seed, run index); seed defaults to the campaign's)
    accuracy_sample = 4                # optional: re-run 4 runs with DOP853 at 1e-12

Gains by law: ``pd+``: kp, kd; ``pd+exp``: kp, kd, k1, k2; ``pd+nonlinear``:
kp, kd and ``alpha``, ``beta``, ``nu`` tables ``{kind, k, a}`` (Table 3.1);
``sliding``: kq, kw, gamma; ``hybrid-pd+`` (4.9)-(4.11): kp, kd, sigma;
``hybrid-sliding`` (4.15)-(4.17): kq, kw, gamma, sigma (the batched hybrid kernels:
per-run h, jump set checked at every step start, h -> -h; ``equilibrium`` then sets
h(0): "shortest" (sign of eta~(0)), "+" or "-").  All laws also take ``disturbance_known`` and
``torque_limit``.  An optional ``[reference]`` section (``kind = "regulation"``
with ``q_d``, or ``kind = "sinusoid"`` with ``scale``) selects the reference;
default regulation to the identity.  Optional ``rho_sd`` and ``rho_dot_sd``
(numbers or [a, b]) draw relative positions/velocities (Table 6.4) for the
translational models that will register with :mod:`toolbox.batch.models`.

The ``compare`` key
-------------------
* absent: one variant, ``"base"`` (the [controller] section).
* ``"equilibria"``: every initial state is run to **both** equilibria,
  variants ``"+"`` and ``"-"`` (P+ and P- of Chapter 5); the summary adds the
  hit rate of the [controller] equilibrium rule against the exact rollouts
  (the cheaper of J_p+ / J_p-).
* a list of tables, e.g.
  ``compare = [{name = "static", law = "pd+", kp = 2, kd = 1},
  {name = "exp", law = "pd+exp", kp = 2, kd = 1, k1 = 1, k2 = 1}]``: each table
  overrides the [controller] section (if it names another law, only the
  law-independent keys -- equilibrium, disturbance_known, torque_limit -- are
  inherited); ``name`` defaults to ``"variant<i>"``.  Use it for two laws, two
  gain sets, or several selectors (``{equilibrium = "statistical"}``).
  The summary adds pairwise win rates (fraction of runs in which a variant's
  functional is strictly smaller).

Errors raise :class:`~toolbox.errors.ToolboxInputError` naming the field
(``campaign.runs``, ``campaign.q``, ``controller.kp``, ...); unknown keys are
rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from ..validate import finite_float, positive
from ..attitude.dynamics import RigidBody
from ..control.gains import (
    DecayFunction,
    ExpGains,
    GainFunction,
    Law,
    NonlinearGains,
    PDPlusGains,
    SlidingGains,
)
from ..control.hybrid import HybridLaw, HybridLawSpec, law_spec
from ..control.law import Controller
from ..errors import ToolboxInputError
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference
from ..sim.simulate import ClosedLoop
from .distributions import Q_DISTRIBUTIONS
from .engine import HybridLoop

__all__ = ["CampaignSpec", "Variant", "DEFAULT_CAMPAIGN", "controller_from_dict"]

#: embedded default campaign (used by the CLI when no file is given): the
#: benchmark's 100,000-run PD+ campaign of 30 s at RK4 dt = 0.01.
DEFAULT_CAMPAIGN = {
    "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
    "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "equilibrium": "shortest"},
    "simulation": {"t_final": 30.0, "solver": "rk4", "dt": 0.01},
    "campaign": {"runs": 100000, "seed": 1, "q": "uniform", "w_sd": 0.1},
}

SECTIONS = ("spacecraft", "controller", "simulation", "campaign", "reference", "translational")
_COMMON_CTRL = ("law", "equilibrium", "disturbance_known", "torque_limit")
_GAIN_KEYS = {
    Law.PD_PLUS: ("kp", "kd"),
    Law.PD_EXP: ("kp", "kd", "k1", "k2"),
    Law.PD_NONLINEAR: ("kp", "kd", "alpha", "beta", "nu"),
    Law.SLIDING: ("kq", "kw", "gamma"),
}
#: hybrid laws the batched kernels run, with their gain keys
_HYBRID_KEYS = {
    HybridLaw.HYBRID_PD: ("kp", "kd", "sigma"),
    HybridLaw.HYBRID_SLIDING: ("kq", "kw", "gamma", "sigma"),
}
_CAMPAIGN_KEYS = ("runs", "seed", "q", "w_sd", "rho_sd", "rho_dot_sd", "compare", "record", "accuracy_sample", "noise")


def _section(d, name) -> dict:
    s = d.get(name, {})
    if not isinstance(s, dict):
        raise ToolboxInputError(name, "must be a table")
    return s


def _unknown(sec: dict, allowed, where: str):
    extra = sorted(set(sec) - set(allowed))
    if extra:
        raise ToolboxInputError(f"{where}.{extra[0]}", f"unknown key; expected one of {sorted(allowed)}")


def _int(value, field_name, minimum=None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ToolboxInputError(field_name, f"must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ToolboxInputError(field_name, f"must be >= {minimum}, got {value}")
    return value


def _sd(value, field_name) -> tuple:
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ToolboxInputError(field_name, f"must be a number or [a, b], got {value!r}")
        a, b = (finite_float(v, field_name) for v in value)
    else:
        a = b = finite_float(value, field_name)
    if a < 0 or b < 0:
        raise ToolboxInputError(field_name, f"standard deviations must be >= 0, got {value!r}")
    return (a, b)


def _fn(d, cls, field_name):
    if isinstance(d, (GainFunction, DecayFunction)):
        return d
    if not isinstance(d, dict):
        raise ToolboxInputError(field_name, "must be a table {kind, k, a}")
    _unknown(d, ("kind", "k", "a"), field_name)
    try:
        return cls(**d)
    except ToolboxInputError as e:
        raise ToolboxInputError(f"{field_name}.{e.field.split('.')[-1]}", e.problem) from None


def _law_key(name):
    """Normalised law name (Chapter 3 Law or batched hybrid law), for comparisons."""
    for h in _HYBRID_KEYS:
        if name == h.value or name is h:
            return h.value
    return Law.parse(name).value


def _hybrid_from_dict(d: dict, where: str) -> HybridLawSpec:
    law = HybridLaw.parse(d["law"])
    _unknown(d, _COMMON_CTRL + _HYBRID_KEYS[law] + ("name",), where)
    eq = d.get("equilibrium", "shortest")
    if eq not in ("shortest", "+", "-"):
        raise ToolboxInputError(f"{where}.equilibrium", f"a hybrid law's h(0) rule is 'shortest', '+' or '-', got {eq!r}")
    try:
        return law_spec(law, {k: d[k] for k in _HYBRID_KEYS[law] if k in d},
                        disturbance_known=d.get("disturbance_known", False),
                        torque_limit=d.get("torque_limit", math.inf))
    except ToolboxInputError as e:
        f = e.field.split(".")[-1]
        raise ToolboxInputError(f"{where}.{f}", e.problem) from None


def controller_from_dict(d: dict, where: str = "controller"):
    """A :class:`Controller` (or a batched hybrid :class:`HybridLawSpec`) from a [controller]-style table."""
    if not isinstance(d, dict):
        raise ToolboxInputError(where, "must be a table")
    if d.get("law") in [h.value for h in _HYBRID_KEYS]:
        return _hybrid_from_dict(d, where)
    try:
        law = Law.parse(d.get("law", "pd+"))
    except ToolboxInputError as e:
        raise ToolboxInputError(f"{where}.law", e.problem) from None
    _unknown(d, _COMMON_CTRL + _GAIN_KEYS[law] + ("name",), where)
    g = {k: d[k] for k in _GAIN_KEYS[law] if k in d}
    try:
        if law is Law.PD_PLUS:
            gains = PDPlusGains(**g)
        elif law is Law.PD_EXP:
            gains = ExpGains(**g)
        elif law is Law.SLIDING:
            gains = SlidingGains(**g)
        else:
            for k, cls in (("alpha", GainFunction), ("beta", GainFunction), ("nu", DecayFunction)):
                if k in g:
                    g[k] = _fn(g[k], cls, f"{where}.{k}")
            gains = NonlinearGains(**g)
        return Controller(
            law=law,
            gains=gains,
            equilibrium=d.get("equilibrium", "shortest"),
            disturbance_known=d.get("disturbance_known", False),
            torque_limit=d.get("torque_limit", math.inf),
        )
    except ToolboxInputError as e:
        if e.field.startswith(where):
            raise
        raise ToolboxInputError(f"{where}.{e.field}", e.problem) from None


@dataclass(frozen=True)
class Variant:
    """One compared quantity: a controller, and optionally a fixed equilibrium sign."""

    name: str
    controller: Controller
    sign: Optional[int] = None  # +1 / -1 forces the equilibrium; None: the controller's rule


def _reference(d: dict) -> Reference:
    if not d:
        return Reference()
    _unknown(d, ("kind", "q_d", "scale"), "reference")
    kind = d.get("kind", "regulation")
    if kind == "regulation":
        return Reference.regulation(d.get("q_d", (1.0, 0.0, 0.0, 0.0)))
    if kind == "sinusoid":
        return Reference.sinusoid(scale=d.get("scale", 1e-3), q_d0=d.get("q_d", (1.0, 0.0, 0.0, 0.0)))
    raise ToolboxInputError("reference.kind", f"unknown reference {kind!r}; expected 'regulation' or 'sinusoid'")


@dataclass(frozen=True)
class CampaignSpec:
    """A validated Monte Carlo campaign (see the module docstring for the dict form)."""

    body: RigidBody = field(default_factory=RigidBody)
    reference: Reference = field(default_factory=Reference)
    variants: tuple = ()
    compare: str = "none"  # "none" | "equilibria" | "list"
    base: Controller = field(default_factory=Controller)
    t_final: float = 30.0
    dt: float = 0.01
    solver: str = "rk4"
    runs: int = 1000
    seed: int = 0
    q: str = "uniform"
    w_sd: tuple = (0.1, 0.1)
    rho_sd: Optional[tuple] = None
    rho_dot_sd: Optional[tuple] = None
    record: tuple = ()
    accuracy_sample: int = 0
    translational: Optional[object] = None  # TranslationalSpec of a [translational] section
    noise: Optional[MeasurementNoise] = None
    source: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        if not self.variants:
            object.__setattr__(self, "variants", (Variant("base", self.base),))
        _int(self.runs, "campaign.runs", 1)
        _int(self.seed, "campaign.seed", 0)
        positive(self.t_final, "simulation.t_final")
        positive(self.dt, "simulation.dt")
        if self.q not in Q_DISTRIBUTIONS:
            raise ToolboxInputError("campaign.q", f"unknown distribution {self.q!r}; expected one of {list(Q_DISTRIBUTIONS)}")
        if self.solver != "rk4":
            raise ToolboxInputError("simulation.solver", f"campaigns run the batched RK4 kernels; got {self.solver!r}")
        n = int(round(self.t_final / self.dt))
        if abs(n * self.dt - self.t_final) > 1e-9 * max(1.0, self.t_final):
            raise ToolboxInputError("simulation.dt", f"t_final = {self.t_final} is not a whole number of steps dt = {self.dt}")
        names = [v.name for v in self.variants]
        if len(set(names)) != len(names):
            raise ToolboxInputError("campaign.compare", f"variant names must be unique, got {names}")
        for r in self.record:
            if not 0 <= r < self.runs:
                raise ToolboxInputError("campaign.record", f"run index {r} outside [0, {self.runs})")

    # ------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, *, ignore_sections=()) -> "CampaignSpec":
        """Validate the parsed scenario dict; ``ignore_sections`` lists sections owned by others."""
        if not isinstance(d, dict):
            raise ToolboxInputError("scenario", "must be a table")
        for k in d:
            if k not in SECTIONS and k not in ignore_sections:
                raise ToolboxInputError(k, f"unknown section; expected one of {list(SECTIONS)}")
        sc = _section(d, "spacecraft")
        _unknown(sc, ("inertia", "mass"), "spacecraft")
        try:
            body = RigidBody(J_B=sc.get("inertia", (4.35, 4.33, 3.664)), mass=sc.get("mass", 100.0))
        except ToolboxInputError as e:
            raise ToolboxInputError(f"spacecraft.{e.field}", e.problem) from None
        ctrl_d = _section(d, "controller")
        base = controller_from_dict(ctrl_d, "controller")
        sim = _section(d, "simulation")
        _unknown(sim, ("t_final", "solver", "dt"), "simulation")
        solver = str(sim.get("solver", "rk4")).lower()
        t_final = positive(sim.get("t_final", 30.0), "simulation.t_final")
        dt = positive(sim.get("dt", 0.01), "simulation.dt")
        camp = _section(d, "campaign")
        _unknown(camp, _CAMPAIGN_KEYS, "campaign")
        runs = _int(camp.get("runs", 1000), "campaign.runs", 1)
        seed = _int(camp.get("seed", 0), "campaign.seed", 0)
        q = camp.get("q", "uniform")
        w_sd = _sd(camp.get("w_sd", 0.1), "campaign.w_sd")
        rho_sd = _sd(camp["rho_sd"], "campaign.rho_sd") if "rho_sd" in camp else None
        rho_dot_sd = _sd(camp["rho_dot_sd"], "campaign.rho_dot_sd") if "rho_dot_sd" in camp else None
        record = camp.get("record", [])
        if not isinstance(record, (list, tuple)):
            raise ToolboxInputError("campaign.record", "must be a list of run indices")
        record = tuple(sorted({_int(r, "campaign.record", 0) for r in record}))
        acc = _int(camp.get("accuracy_sample", 0), "campaign.accuracy_sample", 0)
        compare, variants = _variants(camp.get("compare"), ctrl_d, base)
        noise = None
        if "noise" in camp and camp["noise"] not in (False, None):
            nd = {} if camp["noise"] is True else camp["noise"]
            if not isinstance(nd, dict):
                raise ToolboxInputError("campaign.noise", "must be true or a table {sigma_q, sigma_w, seed}")
            _unknown(nd, ("sigma_q", "sigma_w", "seed"), "campaign.noise")
            try:
                noise = MeasurementNoise(sigma_q=nd.get("sigma_q", 0.05), sigma_w=nd.get("sigma_w", 0.01),
                                         seed=nd.get("seed", seed))
            except ToolboxInputError as e:
                raise ToolboxInputError(f"campaign.noise.{e.field.split('.')[-1]}", e.problem) from None
        trans = None
        if "translational" in d:
            from .translational import translational_from_dict

            trans = translational_from_dict(d["translational"])
        return cls(translational=trans, noise=noise, 
            body=body, reference=_reference(_section(d, "reference")), variants=variants, compare=compare,
            base=base, t_final=t_final, dt=dt, solver=solver, runs=runs, seed=seed, q=q, w_sd=w_sd,
            rho_sd=rho_sd, rho_dot_sd=rho_dot_sd, record=record, accuracy_sample=acc, source=d,
        )

    def with_overrides(self, *, runs=None, seed=None) -> "CampaignSpec":
        kw = {}
        if runs is not None:
            kw["runs"] = _int(runs, "campaign.runs", 1)
        if seed is not None:
            kw["seed"] = _int(seed, "campaign.seed", 0)
        return replace(self, **kw) if kw else self

    def loop(self, variant: Variant):
        """The variant's closed loop: a ClosedLoop, or a batched HybridLoop for the hybrid laws."""
        if isinstance(variant.controller, HybridLawSpec):
            return HybridLoop(body=self.body, law=variant.controller, reference=self.reference, noise=self.noise)
        return ClosedLoop(body=self.body, controller=variant.controller, reference=self.reference, noise=self.noise)

    def rule_sign_loop(self):
        """The loop whose equilibrium rule is scored (compare = "equilibria")."""
        return self.loop(Variant("rule", self.base))

    @property
    def n_steps(self) -> int:
        return int(round(self.t_final / self.dt))

    def describe(self) -> dict:
        """Plain-dict provenance of the spec (law, gains, equilibrium, solver, ...)."""

        def ctrl(c):
            g = c.gains
            gd = {k: (v.__dict__ if hasattr(v, "__dict__") else v) for k, v in g.__dict__.items()}
            if isinstance(c, HybridLawSpec):
                eq = "(4.9)-(4.11)" if c.law is HybridLaw.HYBRID_PD else "(4.15)-(4.17)"
                return {"law": c.law.value, "equation": eq, "gains": gd, "equilibrium": "h(0) = sign eta~(0)",
                        "disturbance_known": c.disturbance_known, "torque_limit": c.torque_limit}
            return {"law": c.law.value, "equation": c.equation, "gains": gd, "equilibrium": c.equilibrium,
                    "disturbance_known": c.disturbance_known, "torque_limit": c.torque_limit}

        return {
            "inertia": self.body.J_B.tolist(),
            "reference": self.reference.name,
            "t_final": self.t_final, "dt": self.dt, "solver": "RK4 (batched, compiled)",
            "runs": self.runs, "seed": self.seed, "q": self.q, "w_sd": list(self.w_sd),
            "rho_sd": None if self.rho_sd is None else list(self.rho_sd),
            "rho_dot_sd": None if self.rho_dot_sd is None else list(self.rho_dot_sd),
            "compare": self.compare,
            "noise": None if self.noise is None else {"sigma_q": self.noise.sigma_q, "sigma_w": self.noise.sigma_w,
                                                      "seed": self.noise.seed, "stream": "toolbox.batch._kernels.noise_stream"},
            "translational": None if self.translational is None else self.translational.describe(),
            "variants": {v.name: {**ctrl(v.controller), "sign": v.sign} for v in self.variants},
        }


def _h0(d: dict, c):
    """A hybrid law's fixed h(0) ("+" / "-"), else None (the rule decides)."""
    if isinstance(c, HybridLawSpec):
        return {"+": 1, "-": -1}.get(d.get("equilibrium", "shortest"))
    return None


def _variants(compare, ctrl_d: dict, base: Controller):
    if compare is None or compare == "none":
        return "none", (Variant("base", base, _h0(ctrl_d, base)),)
    if compare == "equilibria":
        return "equilibria", (Variant("+", base, +1), Variant("-", base, -1))
    if isinstance(compare, (list, tuple)):
        if not compare:
            raise ToolboxInputError("campaign.compare", "must list at least one variant")
        out = []
        for i, over in enumerate(compare):
            where = f"campaign.compare[{i}]"
            if not isinstance(over, dict):
                raise ToolboxInputError(where, "must be a table of controller keys")
            name = over.get("name", f"variant{i}")
            if not isinstance(name, str) or not name:
                raise ToolboxInputError(f"{where}.name", "must be a non-empty string")
            if "law" in over and _law_key(over["law"]) != _law_key(ctrl_d.get("law", "pd+")):
                merged = {k: ctrl_d[k] for k in _COMMON_CTRL if k in ctrl_d}
            else:
                merged = dict(ctrl_d)
            merged.update({k: v for k, v in over.items() if k != "name"})
            c = controller_from_dict(merged, where)
            out.append(Variant(name, c, _h0(merged, c)))
        return "list", tuple(out)
    raise ToolboxInputError("campaign.compare", f"must be 'equilibria' or a list of controller tables, got {compare!r}")
