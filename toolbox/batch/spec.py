r"""Campaign specification: a frozen, validated description of a Monte Carlo study.

A campaign reads the same scenario file as ``toolbox simulate``, ``check`` and ``report``
(:mod:`toolbox.scenario`): ``[spacecraft]``, ``[controller]`` (any law with a batched kernel,
keys from :data:`toolbox.control.schema.LAWS`), ``[initial]``, ``[simulation]``,
``[reference]``, ``[noise]``, ``[disturbance]`` and ``[bounds]`` are validated exactly as
there, plus the ``[campaign]`` section::

    [simulation]
    t_final = 30.0
    solver = "RK4"                     # campaigns always run the batched fixed-step RK4 (ODE4) at dt;
    dt = 0.01                          # "RK4" makes simulate integrate the same way ("auto" is accepted)
    [campaign]
    runs = 100000
    seed = 1
    q = "uniform"                      # uniform (Haar) | uniform-angle | cube | euler | initial
    q_sd_deg = 0.0                     # q = "initial": rotation-vector sd [deg] around [initial]
    w = "normal"                       # normal: N(0, w_sd^2 I) | initial: [initial].w + N(0, w_sd^2 I)
    w_sd = 0.1                         # or [a, b]: sd stepped evenly from a to b over the runs
                                       # (default 0.1 for "normal", 0 for "initial")
    compare = "equilibria"             # optional, see below
    record = [0, 1]                    # optional: runs whose trajectories are kept
    accuracy_sample = 4                # optional: re-run 4 runs with DOP853 at 1e-12

A file with an ``[initial]`` section must say which ``q`` and ``w`` it draws (an error names
the missing choice): a 180 degree slew never turns into random attitudes quietly.  With
``q = "initial"``, ``q_sd_deg = 0``, ``w = "initial"`` and ``w_sd = 0`` every run is the
scenario's own manoeuvre, equal to ``toolbox simulate`` (RK4 at the same dt) to rounding.

Batched laws: ``pd+``, ``sliding``, ``pd+exp``, ``pd+nonlinear``, ``hybrid-pd+`` and
``hybrid-sliding`` (per-run h, jump set checked at every step start, h -> -h; ``h0`` fixes
h(0), default sign eta~(0) as in simulate).  The observer laws and the supervisor have no
batched kernel: a one-line error names ``controller.law``.  ``[noise]`` is drawn in the
kernels from a counter-based stream keyed by ([noise] seed, run index), so a noisy run is
statistically, not sample-for-sample, the single-run simulator's; ``distribution`` is
``"box"`` by default (each component sigma (u - 1/2), u uniform in [0, 1)) or ``"ball"``
(uniform in sigma B^n), as for ``toolbox simulate``.  The ``[perturbations]`` torques (a
Python callable) are an error.
The parametric ``[disturbance]`` and ``torque_limit`` run in the kernels.  Optional
``rho_sd`` and ``rho_dot_sd`` (numbers or [a, b]) draw relative positions/velocities
(Table 6.4) for a ``[translational]`` section.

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
  law-independent keys -- equilibrium, disturbance_known, torque_limit, theorem -- that
  the other law takes are inherited); ``name`` defaults to ``"variant<i>"``.  Use it for
  two laws, two gain sets, or several selectors (``{equilibrium = "statistical"}``).
  The summary adds pairwise win rates (fraction of runs in which a variant's
  functional is strictly smaller).

Errors raise :class:`~toolbox.errors.ToolboxInputError` naming the field
(``campaign.runs``, ``campaign.q``, ``controller.kp``, ...); unknown keys are
rejected.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Optional


from ..validate import positive
from ..attitude.dynamics import RigidBody
from ..budget import DEFAULT_MAX_STEPS, check_steps, step_limit
from ..control.hybrid import HybridLawSpec
from ..control.law import Controller
from ..control.schema import LAWS, batched_laws, controller_from_dict, hybrid_state_from_dict, law_schema
from ..errors import ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.noise import MeasurementNoise
from ..sim.reference import Reference
from ..sim.simulate import ClosedLoop
from .campaign_section import _int, _section, _translational_only, campaign_section
from .distributions import Q_DISTRIBUTIONS, W_DISTRIBUTIONS
from .engine import HybridLoop

__all__ = ["CampaignSpec", "Variant", "DEFAULT_CAMPAIGN", "controller_from_dict", "campaign_section"]

#: embedded default campaign (used by the CLI when no file is given): 100,000 PD+ runs
#: of 30 s at RK4 dt = 0.01 from Haar-uniform attitudes.
DEFAULT_CAMPAIGN = {
    "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
    "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "equilibrium": "shortest"},
    "simulation": {"t_final": 30.0, "solver": "RK4", "dt": 0.01},
    "campaign": {"runs": 100000, "seed": 1, "q": "uniform", "w": "normal", "w_sd": 0.1},
}

def _law_name(c) -> str:
    return c.law.value


@dataclass(frozen=True)
class Variant:
    """One compared quantity: a controller, and optionally a fixed equilibrium sign (h(0) of a hybrid law)."""

    name: str
    controller: object  # Controller or HybridLawSpec
    sign: Optional[int] = None  # +1 / -1 forces the equilibrium; None: the controller's rule


def _batched(c, where: str):
    """``c`` itself if the batched kernels run its law; else a one-line error naming ``<where>.law``."""
    name = _law_name(c)
    if not LAWS[name].batched:
        raise ToolboxInputError(f"{where}.law", f"law {name!r} has no batched kernel; campaigns run {batched_laws()} "
                                               f"(simulate runs every law)")
    return c


@dataclass(frozen=True)
class CampaignSpec:
    """A validated Monte Carlo campaign (see the module docstring for the dict form)."""

    body: RigidBody = field(default_factory=RigidBody)
    reference: Reference = field(default_factory=Reference)
    variants: tuple = ()
    compare: str = "none"  # "none" | "equilibria" | "list"
    base: object = field(default_factory=Controller)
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
    settle_deg: float = 1.0  # threshold of the settling time ([simulation] settle_deg)
    translational: Optional[object] = None  # TranslationalSpec of a [translational] section
    noise: Optional[MeasurementNoise] = None
    disturbance: Optional[Disturbance] = None
    w: str = "normal"
    q_initial: Optional[tuple] = None  # [initial].q for q = "initial"
    q_sd_deg: tuple = (0.0, 0.0)
    w_initial: Optional[tuple] = None  # [initial].w for w = "initial"
    max_steps: int = DEFAULT_MAX_STEPS  # [simulation] max_steps: steps of each run (toolbox.budget)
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
        if self.w not in W_DISTRIBUTIONS:
            raise ToolboxInputError("campaign.w", f"unknown distribution {self.w!r}; expected one of {list(W_DISTRIBUTIONS)}")
        if (self.q == "initial") != (self.q_initial is not None) or (self.w == "initial") != (self.w_initial is not None):
            raise ToolboxInputError("campaign.q", "q / w = 'initial' need the [initial] state (q_initial / w_initial)")
        if self.solver != "rk4":
            raise ToolboxInputError("simulation.solver", f"campaigns run the batched RK4 kernels; got {self.solver!r}")
        # each run's steps within [simulation] max_steps, before the whole-number check rounds them
        check_steps(self.t_final, self.dt, step_limit(self.max_steps, "simulation.max_steps"), what="each run")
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
        """Validate a parsed scenario dict (the same file ``simulate`` and ``check`` read).

        Every section is validated by its owner (the scenario reader for the attitude
        sections, :func:`campaign_section` for ``[campaign]``, the checker for ``[bounds]``);
        ``ignore_sections`` lists further top-level sections owned by a caller.
        """
        if not isinstance(d, dict):
            raise ToolboxInputError("scenario", "must be a table")
        if _translational_only(d):
            return cls._translational_from_dict(d, ignore_sections)
        kind = d.get("kind", "attitude")
        if kind != "attitude":
            raise ToolboxInputError("kind", f"campaigns run attitude scenarios on the batched kernels; kind {kind!r} "
                                            f"has none (a [translational] section runs the Table 6.4 campaign)")
        from ..scenario import scenario_from_dict

        d_sc = {k: v for k, v in d.items() if k not in ignore_sections and k != "translational"}
        sc = scenario_from_dict(d_sc, source="campaign")
        base = _batched(sc.hybrid[0] if sc.hybrid is not None else sc.loop.controller, "controller")
        camp = campaign_section(d)
        if sc.solver not in ("RK4", "auto"):
            raise ToolboxInputError("simulation.solver", f"campaigns run the batched RK4 kernels (ODE4) at [simulation] "
                                                         f"dt; solver = {sc.solver!r} asks for an adaptive solver: use "
                                                         f"\"RK4\" or \"auto\"")
        if "perturbations" in d:
            raise ToolboxInputError("perturbations", "the orbital disturbance torques are a Python callable; the "
                                                     "batched kernels take the parametric [disturbance] only")
        noise = sc.loop.noise  # "box" (default) or "ball": both streams run in the kernels
        ctrl_d = _section(d, "controller")
        compare, variants = _variants(camp["compare"], ctrl_d, base)
        trans = None
        if "translational" in d:
            from .translational import translational_from_dict

            trans = translational_from_dict(d["translational"])
        return cls(translational=trans,
            body=sc.loop.body, reference=sc.loop.reference, variants=variants, compare=compare, base=base,
            t_final=sc.t_final, dt=sc.dt, solver="rk4", runs=camp["runs"], seed=camp["seed"], q=camp["q"],
            w_sd=camp["w_sd"], rho_sd=camp["rho_sd"], rho_dot_sd=camp["rho_dot_sd"], record=camp["record"],
            accuracy_sample=camp["accuracy_sample"], noise=noise, disturbance=sc.loop.disturbance, w=camp["w"],
            q_initial=tuple(sc.q0) if camp["q"] == "initial" else None, q_sd_deg=camp["q_sd_deg"],
            w_initial=tuple(sc.w0) if camp["w"] == "initial" else None, source=d, settle_deg=sc.settle_deg,
            max_steps=sc.max_steps,
        )

    @classmethod
    def _translational_from_dict(cls, d: dict, ignore_sections) -> "CampaignSpec":
        """A [translational] campaign (Table 6.4): [campaign] runs, seed, rho_sd, rho_dot_sd."""
        from .translational import translational_from_dict

        for k in d:
            if k not in ("campaign", "translational", "name", "description") and k not in ignore_sections:
                raise ToolboxInputError(k, "unknown section; a translational campaign takes [campaign] and [translational]")
        camp = campaign_section(d)
        return cls(translational=translational_from_dict(d["translational"]), runs=camp["runs"], seed=camp["seed"],
                   rho_sd=camp["rho_sd"], rho_dot_sd=camp["rho_dot_sd"], source=d)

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
            return HybridLoop(body=self.body, law=variant.controller, reference=self.reference,
                              disturbance=self.disturbance, noise=self.noise)
        return ClosedLoop(body=self.body, controller=variant.controller, reference=self.reference,
                          disturbance=self.disturbance, noise=self.noise)

    def rule_sign_loop(self):
        """The loop whose equilibrium rule is scored (compare = "equilibria")."""
        return self.loop(Variant("rule", self.base))

    @property
    def n_steps(self) -> int:
        return int(round(self.t_final / self.dt))

    def initial_states(self, start: int = 0, stop: Optional[int] = None) -> dict:
        """The drawn initial states of runs start..stop-1 (``q0``, ``w0``, ...): what the runner integrates."""
        from .distributions import initial_states

        stop = self.runs if stop is None else stop
        return initial_states(self.seed, start, stop, self.runs, self.q, self.w_sd, self.rho_sd, self.rho_dot_sd,
                              w_kind=self.w, q_initial=self.q_initial, q_sd_deg=self.q_sd_deg,
                              w_initial=self.w_initial)

    def describe(self) -> dict:
        """Plain-dict provenance of the spec (law, gains, equilibrium, solver, initial states, ...)."""

        def ctrl(c):
            g = c.gains
            gd = {k: (v.__dict__ if hasattr(v, "__dict__") else v) for k, v in g.__dict__.items()}
            if isinstance(c, HybridLawSpec):
                return {"law": c.law.value, "equation": LAWS[c.law.value].equation, "gains": gd,
                        "equilibrium": "h(0) = sign eta~(0)", "disturbance_known": c.disturbance_known,
                        "torque_limit": c.torque_limit}
            return {"law": c.law.value, "equation": c.equation, "gains": gd, "equilibrium": c.equilibrium,
                    "disturbance_known": c.disturbance_known, "torque_limit": c.torque_limit}

        return {
            "inertia": self.body.J_B.tolist(),
            "reference": self.reference.name,
            "t_final": self.t_final, "dt": self.dt, "solver": "RK4 (batched, compiled)", "settle_deg": self.settle_deg,
            "runs": self.runs, "seed": self.seed, "q": self.q, "w": self.w, "w_sd": list(self.w_sd),
            "q_initial": None if self.q_initial is None else list(self.q_initial),
            "q_sd_deg": list(self.q_sd_deg) if self.q == "initial" else None,
            "w_initial": None if self.w_initial is None else list(self.w_initial),
            "rho_sd": None if self.rho_sd is None else list(self.rho_sd),
            "rho_dot_sd": None if self.rho_dot_sd is None else list(self.rho_dot_sd),
            "compare": self.compare,
            "noise": None if self.noise is None else {"sigma_q": self.noise.sigma_q, "sigma_w": self.noise.sigma_w,
                                                      "seed": self.noise.seed, "distribution": self.noise.distribution,
                                                      "stream": "toolbox.batch.noise_stream." + (
                                                          "noise_stream_box" if self.noise.distribution == "box"
                                                          else "noise_stream")},
            "disturbance": None if self.disturbance is None else self.disturbance.packed().tolist(),
            "translational": None if self.translational is None else self.translational.describe(),
            "variants": {v.name: {**ctrl(v.controller), "sign": v.sign} for v in self.variants},
        }


def _h0(d: dict, c):
    """A hybrid law's fixed h(0) (``h0 = +1`` / ``-1``), else None (sign of eta~(0), as simulate)."""
    if isinstance(c, HybridLawSpec):
        return hybrid_state_from_dict(d).get("h0")
    return None


def _variants(compare, ctrl_d: dict, base):
    if compare is None or compare == "none":
        return "none", (Variant("base", base, _h0(ctrl_d, base)),)
    if compare == "equilibria":
        return "equilibria", (Variant("+", base, +1), Variant("-", base, -1))
    if isinstance(compare, (list, tuple)):
        if not compare:
            raise ToolboxInputError("campaign.compare", "must list at least one variant")
        out = []
        common = ("law", "disturbance_known", "torque_limit", "equilibrium", "theorem")
        for i, over in enumerate(compare):
            where = f"campaign.compare[{i}]"
            if not isinstance(over, dict):
                raise ToolboxInputError(where, "must be a table of controller keys")
            name = over.get("name", f"variant{i}")
            if not isinstance(name, str) or not name:
                raise ToolboxInputError(f"{where}.name", "must be a non-empty string")
            law = over.get("law", ctrl_d.get("law", "pd+"))
            law_schema(law, where)
            if law != ctrl_d.get("law", "pd+"):  # another law: inherit only the law-independent keys it takes
                keys = LAWS[law].keys
                merged = {k: ctrl_d[k] for k in common if k in ctrl_d and k in keys}
            else:
                merged = dict(ctrl_d)
            merged.update({k: v for k, v in over.items() if k != "name"})
            c = _batched(controller_from_dict(merged, where), where)
            out.append(Variant(name, c, _h0(merged, c)))
        return "list", tuple(out)
    raise ToolboxInputError("campaign.compare", f"must be 'equilibria' or a list of controller tables, got {compare!r}")
