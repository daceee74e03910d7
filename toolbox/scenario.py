r"""Scenario files: TOML, read with :mod:`tomllib` and validated.

An attitude scenario (the default ``kind = "attitude"``)::

    [spacecraft]
    inertia = [4.35, 4.33, 3.664]   # principal moments, or a 3x3 list [kg m^2]
    mass = 100.0                    # kg (optional)
    [controller]
    law = "pd+"                     # also "sliding", "pd+exp", "pd+nonlinear", and the hybrid
    kp = 1.0                        # laws below
    kd = 2.0                        # sliding: kq, kw, gamma; exponential: k1, k2
    equilibrium = "+"               # "+", "-", "shortest"
    disturbance_known = false       # true: the law cancels tau_d ((3.14) vs (3.15))
    torque_limit = 1.0              # optional per-axis saturation [N m]
    [initial]
    q = [0.0, 1.0, 0.0, 0.0]        # scalar first; must be unit to 1e-6
    normalize = false               # true: divide q by |q| first (for 4-decimal thesis values)
    w = [0.01, 0.0, 0.0]            # rad/s
    [simulation]
    t_final = 30.0
    solver = "auto"                 # DOP853 without noise, RK4 with; or "RK45"
    dt = 0.01                       # RK4 step
    rtol = 1e-9
    atol = 1e-9
    [reference]
    type = "regulation"             # or "sinusoid" (3.34)
    q_d = [1.0, 0.0, 0.0, 0.0]
    [noise]                         # Section 2.8.1 noise; omit the section for none
    sigma_q = 0.05
    sigma_w = 0.01
    seed = 0
    distribution = "box"            # per component in [-sigma/2, sigma/2] (default); "ball": uniform in sigma B^n
    [disturbance]                   # tau_d = constant + amplitude sin(frequency t + phase)
    constant = [0.0, 0.0, 0.0]

``pd+nonlinear`` takes ``alpha``, ``beta`` and ``nu`` as tables
``{kind = "cosh", k = 1.0}`` (Table 3.1 names, see :mod:`toolbox.control.gains`).
``[initial] euler = [roll, pitch, yaw]`` (degrees, z-y-x) may replace ``q``.

The ``[controller]`` keys of every law come from one table,
:data:`toolbox.control.schema.LAWS`: the fields of the law's gains class, the law's extra
keys, and ``law``, ``disturbance_known``, ``torque_limit``, ``theorem`` (the checked
theorem's override).  The hybrid and output-feedback laws (Chapter 4, Sections 3.4 and 4.3)
are simulated on the HyEQ-semantics engine :mod:`toolbox.sim.hybrid`:

==========================  =============================================
``law``                     gain keys
==========================  =============================================
``hybrid-pd+``              kp, kd, sigma (hysteresis, in (0, 1)), sign_feedback
``hybrid-sliding``          kq, kw, gamma, sigma, sign_feedback
``supervisor``              pd = {kp, kd}, sliding = {kq, kw, gamma},
                            partition, hysteresis, laws, signs
``output-feedback``         kp, kd, lp, ld (Corollary 3.2)
``output-feedback-exp``     kp, kd, lp, ld, k1, k2, k3 ((3.27)-(3.29))
``hybrid-output-feedback``  kp, kd, lp, ld, sigma, delta, lam ((4.29)-(4.38))
==========================  =============================================

plus ``h0`` (initial h, default sgn eta~(t0), +1 at 0; not the supervisor, whose region sets
h) and, for the observer laws, ``q_e0`` (initial attitude estimate, unit) and ``z0``
(observer state).  ``toolbox simulate --json`` then also reports ``jumps``,
``jump_times`` and the final ``h``.

``[orbit]`` with ``[perturbations]`` adds the Section 2.8.1 disturbance torques
(gravity gradient and the drag/J2 forces at the centre-of-mass offset), see
:mod:`toolbox.orbit.scenario`::

    [orbit]                         # Section 2.8.1 defaults: 600 x 750 km, i = 71 deg
    perigee_altitude = 600e3
    [perturbations]
    drag = true
    j2 = true                       # perturbs the orbit; gravity gradient is always on
    cm_offset = [0.1, 0.0, 0.0]     # m, Section 2.8.1

Other kinds (``relative-orbit``, ``synchronization``, ``formation``,
``reconfiguration``, ``pointing``) are simulated by their own modules
(:data:`KIND_HANDLERS`).  Sections used by other commands (``[campaign]``,
``[bounds]``) are kept in :attr:`Scenario.raw` and validated here too, by their owners'
functions (:func:`validate_other_sections`), so every command rejects the same file.
Any other key is an error that names it: nothing is ignored quietly.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .validate import positive, unit_quaternion, vector
from .errors import ToolboxInputError

__all__ = ["Scenario", "load_scenario", "scenario_from_dict", "simulate_any", "parse_toml", "DEFAULT_SCENARIO", "KIND_HANDLERS",
           "controller_from_dict", "validate_other_sections"]

# Top-level sections and the keys each accepts.  None: validated elsewhere.
_SECTIONS: dict[str, set[str] | None] = {
    "spacecraft": {"inertia", "mass"},
    "controller": None,  # law-dependent: toolbox.control.schema.LAWS
    "initial": {"q", "w", "euler", "normalize"},
    "simulation": {"t_final", "solver", "dt", "rtol", "atol", "model", "settle_deg", "max_steps"},
    "reference": {"type", "q_d", "scale"},
    "noise": {"sigma_q", "sigma_w", "seed", "distribution"},
    "disturbance": {"constant", "amplitude", "frequency", "phase"},
    # owned by other modules:
    "campaign": None,
    "bounds": None,
    "orbit": None,
    "perturbations": None,
    "tune": None,  # toolbox.tune.section (validated here for attitude scenarios)
}
_TOP_KEYS = {"kind", "name", "description"}

#: Scenario kinds beyond ``attitude``: kind -> "module:function".  The function
#: takes the parsed TOML dict and returns the JSON-able summary that
#: ``toolbox simulate --json`` prints; it validates its own sections and raises
#: ToolboxInputError naming the field.
KIND_HANDLERS = {
    "relative-orbit": "toolbox.orbit.scenario:simulate_scenario",
    "synchronization": "toolbox.formation.scenario:simulate_synchronization",
    "formation": "toolbox.formation.scenario:simulate_formation",
    "reconfiguration": "toolbox.guidance.reconfiguration_scenario:simulate_scenario",
    "pointing": "toolbox.guidance.pointing:simulate_scenario",
}
KINDS = {"attitude", *KIND_HANDLERS}


def kind_handler(kind: str):
    """The summary function of a non-attitude scenario kind."""
    import importlib

    if kind not in KIND_HANDLERS:
        raise ToolboxInputError("kind", f"unknown scenario kind {kind!r}; expected one of {sorted(KINDS)}")
    module, func = KIND_HANDLERS[kind].split(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError:
        raise ToolboxInputError("kind", f"scenario kind {kind!r} is not available in this version") from None
    return getattr(mod, func)

#: The Section 2.8.1 spacecraft with the Table 3.2 initial state under PD+ (3.15).
DEFAULT_SCENARIO: dict[str, Any] = {
    "name": "Section 2.8.1 spacecraft, Table 3.2 manoeuvre",
    "spacecraft": {"inertia": [4.35, 4.33, 3.664], "mass": 100.0},
    "controller": {"law": "pd+", "kp": 2.0, "kd": 2.0, "equilibrium": "shortest"},
    # Table 3.2 initial state; printed to 4 decimals, so |q| = 1 + 6.7e-6: normalised on request.
    "initial": {"q": [-0.3772, -0.4329, 0.6645, 0.4783], "w": [0.1, -0.3, 0.2], "normalize": True},
    "simulation": {"t_final": 30.0},
}


def _check_keys(section: str, table: dict, allowed: set[str]) -> None:
    if not isinstance(table, dict):
        raise ToolboxInputError(section, "must be a table")
    for key in table:
        if key not in allowed:
            raise ToolboxInputError(f"{section}.{key}", f"unknown key; expected one of {sorted(allowed)}")


@dataclass(frozen=True)
class Scenario:
    """A validated attitude scenario: the objects ``simulate`` needs, plus the raw dict."""

    raw: dict
    loop: Any  # toolbox.sim.simulate.ClosedLoop (for a hybrid law: plant, reference, noise, disturbance)
    q0: np.ndarray
    w0: np.ndarray
    t_final: float
    solver: str
    dt: float
    rtol: float
    atol: float
    source: str = "<dict>"
    hybrid: Any = None  # (HybridLawSpec, {"h0", "q_e0", "z0"}) for the Chapter 4 / output-feedback laws
    settle_deg: float = 1.0  # settling threshold of the design metrics (toolbox.sim.metrics)
    max_steps: int = 10_000_000  # [simulation] max_steps (toolbox.budget)

    def simulate(self, **overrides):
        """Trajectory of the scenario (a HybridTrajectory for the hybrid and output-feedback laws)."""
        opts = dict(solver=self.solver, dt=self.dt, rtol=self.rtol, atol=self.atol, max_steps=self.max_steps)
        opts.update(overrides)
        if self.hybrid is not None:
            from .sim.hybrid_attitude import simulate_hybrid_attitude

            spec, state = self.hybrid
            opts.pop("sign", None)
            return simulate_hybrid_attitude(self.loop.body, spec, self.q0, self.w0, self.t_final,
                                            reference=self.loop.reference, noise=self.loop.noise,
                                            disturbance=self.loop.disturbance, **state, **opts)
        from .sim.simulate import simulate

        return simulate(self.loop, self.q0, self.w0, self.t_final, **opts)

    @property
    def law(self) -> str:
        return self.hybrid[0].law.value if self.hybrid is not None else self.loop.controller.law.value

    @property
    def name(self) -> str:
        return str(self.raw.get("name", self.source))


def controller_from_dict(c: dict, where: str = "controller"):
    """The law object of a ``[controller]`` table (see :func:`toolbox.control.schema.controller_from_dict`)."""
    from .control.schema import controller_from_dict as _from_dict

    return _from_dict(c, where)


def validate_other_sections(d: dict) -> None:
    """Validate the sections other commands read, so every command rejects the same mistakes:
    ``[campaign]`` (:func:`toolbox.batch.campaign_section.campaign_section`), ``[bounds]``
    (:func:`toolbox.conditions.params.bounds_from_dict`) and ``[tune]``
    (:func:`toolbox.tune.section.tune_spec_of`)."""
    if "campaign" in d:
        from .batch.campaign_section import campaign_section

        campaign_section(d)
    if "bounds" in d:
        from .conditions.params import bounds_from_dict

        sc = d.get("spacecraft", {})
        bounds_from_dict(d["bounds"], sc.get("inertia") if isinstance(sc, dict) else None)
    if "tune" in d:
        from .tune.section import tune_spec_of

        tune_spec_of(d)


def _prefixed(section: str, fn, *args):
    """Call a validator, re-labelling its field with the scenario section."""
    try:
        return fn(*args)
    except ToolboxInputError as exc:
        field = exc.field if exc.field.startswith(section + ".") else f"{section}.{exc.field.split('.')[-1]}"
        raise ToolboxInputError(field, exc.problem) from None


def scenario_from_dict(d: dict, source: str = "<dict>") -> Scenario:
    """Validate a parsed scenario and build its closed loop."""
    from .attitude.dynamics import RigidBody
    from .attitude.quaternion import from_euler
    from .sim.disturbance import Disturbance
    from .sim.noise import DEFAULT_NOISE_DISTRIBUTION, MeasurementNoise
    from .sim.reference import Reference
    from .control.hybrid import HybridLawSpec
    from .control.law import Controller
    from .sim.simulate import ClosedLoop, Solver

    from .sections import check_structure

    kind = check_structure(d, source, allow_empty=True)
    if kind != "attitude":
        if kind in KIND_HANDLERS:
            raise ToolboxInputError("kind", f"a {kind!r} scenario is not an attitude loop; toolbox simulate and "
                                           "toolbox report take it as it is")
        raise ToolboxInputError("kind", f"unknown scenario kind {kind!r}; expected one of {sorted(KINDS)}")
    for key in d:
        if key not in _SECTIONS and key not in _TOP_KEYS:
            raise ToolboxInputError(key, f"unknown section or key; expected one of {sorted(set(_SECTIONS) | _TOP_KEYS)}")
    for section, allowed in _SECTIONS.items():
        if allowed is not None and section in d:
            _check_keys(section, d[section], allowed)

    sc = d.get("spacecraft", {})
    body = _prefixed("spacecraft", lambda: RigidBody(sc.get("inertia", (4.35, 4.33, 3.664)), sc.get("mass", 100.0)))
    ctrl_d = d.get("controller", {})
    hybrid = None
    law = controller_from_dict(ctrl_d)
    if isinstance(law, HybridLawSpec):
        from .control.schema import hybrid_state_from_dict

        hybrid = (law, hybrid_state_from_dict(ctrl_d))
        controller = Controller()  # placeholder: the hybrid law replaces it
    else:
        controller = law
    validate_other_sections(d)

    init = d.get("initial", {})
    if "q" in init and "euler" in init:
        raise ToolboxInputError("initial", "give either q or euler, not both")
    if "euler" in init:
        rpy = _prefixed("initial", vector, init["euler"], "initial.euler", 3)
        q0 = from_euler(*rpy, degrees=True)
    else:
        q_raw = _prefixed("initial", vector, init.get("q", [1.0, 0.0, 0.0, 0.0]), "initial.q", 4)
        normalize = init.get("normalize", False)
        if not isinstance(normalize, bool):
            raise ToolboxInputError("initial.normalize", f"must be true or false, got {normalize!r}")
        if normalize:  # asked for explicitly: q printed to 4 decimals is not unit to 1e-6
            if not np.linalg.norm(q_raw) > 0.5:
                raise ToolboxInputError("initial.q", "is too far from unit length to normalise")
            q_raw = q_raw / np.linalg.norm(q_raw)
        q0 = _prefixed("initial", unit_quaternion, q_raw, "initial.q")
    w0 = _prefixed("initial", vector, init.get("w", [0.0, 0.0, 0.0]), "initial.w", 3)

    ref_d = d.get("reference", {})
    ref_type = ref_d.get("type", "regulation")
    q_d = _prefixed("reference", unit_quaternion, ref_d.get("q_d", [1.0, 0.0, 0.0, 0.0]), "reference.q_d")
    if ref_type == "regulation":
        if "scale" in ref_d:
            raise ToolboxInputError("reference.scale", "only applies to type = 'sinusoid'")
        reference = Reference.regulation(q_d)
    elif ref_type == "sinusoid":
        reference = Reference.sinusoid(ref_d.get("scale", 1e-3), q_d)
    else:
        raise ToolboxInputError("reference.type", f"unknown reference {ref_type!r}; expected 'regulation' or 'sinusoid'")

    noise = None
    if "noise" in d:
        n = d["noise"]
        noise = _prefixed("noise", lambda: MeasurementNoise(n.get("sigma_q", 0.05), n.get("sigma_w", 0.01), n.get("seed", 0),
                                                            n.get("distribution", DEFAULT_NOISE_DISTRIBUTION)))
    disturbance = None
    if "disturbance" in d:
        disturbance = _prefixed("disturbance", lambda: Disturbance(**d["disturbance"]))
    if "orbit" in d and "perturbations" not in d:
        raise ToolboxInputError("orbit", "an attitude scenario uses [orbit] only for its [perturbations]; add them")

    sim = d.get("simulation", {})
    t_final = _prefixed("simulation", positive, sim.get("t_final", 30.0), "simulation.t_final")
    solver = _prefixed("simulation", Solver.parse, sim.get("solver", "auto")).value
    dt = _prefixed("simulation", positive, sim.get("dt", 0.01), "simulation.dt")
    rtol = _prefixed("simulation", positive, sim.get("rtol", 1e-9), "simulation.rtol")
    atol = _prefixed("simulation", positive, sim.get("atol", 1e-9), "simulation.atol")
    if "model" in sim:
        raise ToolboxInputError("simulation.model", "only applies to kind = 'relative-orbit'")
    from .sim.metrics import DEFAULT_SETTLE_DEG, settle_deg_value

    settle_deg = settle_deg_value(sim.get("settle_deg", DEFAULT_SETTLE_DEG))
    if noise is not None and solver not in ("auto", "RK4"):
        raise ToolboxInputError("simulation.solver", f"measurement noise needs the fixed-step RK4 solver, got {solver}")
    if solver == "RK4" or (solver == "auto" and noise is not None):
        n_steps = round(t_final / dt)
        if abs(n_steps * dt - t_final) > 1e-9 * max(1.0, t_final):
            raise ToolboxInputError("simulation.dt", f"t_final = {t_final} is not a whole number of steps dt = {dt}")

    if "perturbations" in d:  # Section 2.8.1 disturbance torques along the orbit (2.121)-(2.123)
        from .orbit.scenario import attitude_disturbance_from_dict

        torque = attitude_disturbance_from_dict(d, body.J_B, body.mass, t_final)
        base = disturbance if disturbance is not None else Disturbance()
        disturbance = dataclasses.replace(base, torque=torque)
    if "tune" in d:  # validated even by the commands that do not read it
        from .control.schema import law_schema
        from .tune.section import tune_section

        tune_section(d, law_schema((d.get("controller") or {}).get("law", "pd+")).gain_keys)
    loop = ClosedLoop(body, controller, reference, disturbance, noise)
    from .budget import max_steps

    return Scenario(d, loop, q0, w0, t_final, solver, dt, rtol, atol, source, hybrid, settle_deg, max_steps(sim))


def parse_toml(path) -> dict:
    """Read a TOML file and check its top level (:func:`toolbox.sections.check_structure`).

    A missing, unreadable, empty or binary file, a syntax error, or a bad top level
    raises ToolboxInputError naming the file or the key.
    """
    from .sections import check_structure

    p = Path(path)
    try:
        with p.open("rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise ToolboxInputError(str(path), "no such scenario file") from None
    except IsADirectoryError:
        raise ToolboxInputError(str(path), "is a directory, not a scenario file") from None
    except OSError as exc:
        raise ToolboxInputError(str(path), f"cannot be read: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ToolboxInputError(str(path), f"is not a UTF-8 text file (byte {exc.start}); a scenario is TOML") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ToolboxInputError(str(path), f"invalid TOML: {exc}") from None
    check_structure(raw, str(path))
    return raw


def simulate_any(d: dict, source: str = "<dict>") -> dict:
    """Simulate a scenario of any kind and return its ``toolbox simulate --json`` summary."""
    from .sections import check_structure

    kind = check_structure(d, source)
    if kind == "attitude":
        sc = scenario_from_dict(d, source)
        traj = sc.simulate()
        summary = traj.summary()
        summary.update(traj.metrics(sc.settle_deg))
        if sc.hybrid is None:
            summary["law"] = sc.loop.controller.law.value
            summary["equation"] = sc.loop.controller.equation
        else:
            summary["law"] = sc.law
            summary["equilibrium"] = int(summary["h"])  # the final h is the equilibrium the run settled at
        return _finite_summary(summary)
    return _finite_summary(kind_handler(kind)(d))


def _finite_summary(summary: dict) -> dict:
    """The summary, or SimulationError if the run produced a non-finite number (an overflow that ended
    inside the horizon): a wrong answer is never returned quietly.  ``settling_time = inf`` (the run
    never settles) is an answer, not an overflow."""
    from .errors import SimulationError

    def walk(v, key):
        if isinstance(v, float) and v == np.inf and str(key).endswith("settling_time"):
            return  # a run that never settles: +inf is the answer (toolbox.sim.metrics)
        if isinstance(v, float) and not np.isfinite(v):
            raise SimulationError(f"the run produced {key} = {v}; reduce the gains, the initial rates or the "
                                  f"disturbance (or [simulation] dt)")
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, k)
        elif isinstance(v, (list, tuple)):
            for x in v:
                walk(x, key)

    walk(summary, "summary")
    return summary


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file."""
    return scenario_from_dict(parse_toml(path), source=str(path))

