"""Scenario files of ``kind = "reconfiguration"`` (Chapter 8): parsing and the ``simulate`` summary.

:func:`case_from_dict` validates a parsed TOML table into a
:class:`~toolbox.guidance.reconfiguration.ReconfigurationCase`; every unknown key is an
error that names it.  The models, the closed loop and the bounds are in
:mod:`toolbox.guidance.reconfiguration`.
"""

from __future__ import annotations

import math

from ..budget import max_steps
from ..errors import ToolboxInputError
from ..validate import nonnegative, positive, vector
from .nsb import AvoidanceMode, RigidMode, parse_enum
from .nsb_escape import safe_k_o
from .reconfiguration import (
    SECTION_8_5_ORBIT,
    Member,
    ReconfigurationCase,
    ReconfigurationGains,
    Saturation,
    simulate_reconfiguration,
)

__all__ = ["case_from_dict", "simulate_scenario", "reconfiguration_run", "auto_k_o"]


_TOP = {"kind", "name", "description", "orbit", "avoidance", "formation", "controller", "followers",
        "obstacles", "noise", "perturbations", "simulation", "supervisor", "tune"}
_AVOID = {"task", "d", "k_o", "lambda_o", "delta"}
_FORM = {"task", "Lambda_r"}
_CTRL = {"K_p", "K_d", "gamma", "saturation", "f_max", "anti_windup"}
_FOLLOWER = {"rho", "rho_desired", "rho_dot", "mass", "malfunction_time"}
_NOISE = {"sigma_p", "sigma_v", "seed"}
_SIM = {"t_final", "dt", "max_steps", "settle_m"}
_SUP = {"priority", "schedule"}


def _table(name, t, allowed):
    if t is None:
        return {}
    if not isinstance(t, dict):
        raise ToolboxInputError(name, "must be a table")
    for k in t:
        if k not in allowed:
            raise ToolboxInputError(f"{name}.{k}", f"unknown key; expected one of {sorted(allowed)}")
    return t


def _relabel(prefix, fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ToolboxInputError as exc:
        f = exc.field
        if not f.startswith(prefix.split(".")[0].split("[")[0]):
            f = f"{prefix}.{f.split('.')[-1]}"
        raise ToolboxInputError(f, exc.problem) from None


def auto_k_o(members, d: float, f_max: float, Lambda_r: float, dt: float, n_obstacles: int = 0) -> dict:
    """``[avoidance] k_o = "auto"``: the largest :func:`toolbox.guidance.nsb_escape.safe_k_o` over all pairs.

    Computed before the run from the scenario alone.  Closing-speed bound per follower: its
    initial speed plus the rigid-formation reference speed (8.30) at the start,
    ``|rho_dot_0| + Lambda_r |rho_desired - rho_0|``; a pair of followers closes at most at
    the sum.  Braking: ``f_max / m`` of the follower for a pair with the leader or a fixed
    obstacle; for two followers the smaller of their two (each picks one threat (8.27), so
    only one of them can be counted on to brake; a drifting member never brakes).  ``dt``:
    the task sees the entry up to one step late.  Returns k_o [s/m], the pair that sets it,
    its closing-speed bound and worst speed [m/s], the braking ``margin`` [m] above d and the
    reachable-set ``any_law_margin`` [m] (what a law that also steps aside could keep on top).
    """
    v = [math.hypot(*m.rho_dot0) + Lambda_r * math.dist(m.rho_desired, m.rho0) for m in members]
    a = [f_max / m.mass for m in members]
    names = ["leader"] + [f"follower {i + 1}" for i in range(len(members))]
    pairs = []
    for i, m in enumerate(members):
        if m.healthy:
            pairs.append((("leader", names[i + 1]), a[i], v[i]))
            pairs += [((names[i + 1], f"obstacle {k + 1}"), a[i], v[i]) for k in range(n_obstacles)]
        for j in range(i + 1, len(members)):
            brakes = [a[q] for q in (i, j) if members[q].healthy]
            if brakes:
                pairs.append(((names[i + 1], names[j + 1]), min(brakes), v[i] + v[j]))
    best = None
    for pair, a_b, v_max in pairs:
        if v_max <= 0.0:
            continue
        s = safe_k_o(d, a_b, v_max, dt)
        if best is None or (s.k_o, s.v_max) > (best[1].k_o, best[1].v_max):  # ties: the fastest-closing pair
            best = (pair, s)
    if best is None:
        return {"k_o": 0.0, "pair": [], "v_max": 0.0, "v_worst": 0.0, "a_brake": 0.0, "margin": math.inf,
                "any_law_margin": math.inf}
    pair, s = best
    return {"k_o": s.k_o, "pair": list(pair), "v_max": s.v_max, "v_worst": s.v_worst, "a_brake": s.a_brake,
            "margin": s.margin, "any_law_margin": s.any_law_margin}


def case_from_dict(raw: dict) -> ReconfigurationCase:
    """Validate a ``kind = "reconfiguration"`` scenario dict into a :class:`ReconfigurationCase`.

    Keys (all optional unless marked)::

        [orbit]       perigee_altitude, apogee_altitude [m], inclination, raan, arg_perigee,
                      true_anomaly [deg]  (default: Section 8.5, 600 km circular, i = 0)
        [avoidance]   task = "static" | "static-variable" | "dynamic" (required), d [m] (10),
                      k_o [s/m] (0.15) or "auto" (:func:`auto_k_o`; dynamic spheres with a
                      force limit), lambda_o (0.5), delta (1.0)
        [formation]   task = "leader" | "barycenter" ("leader"), Lambda_r (0.1)
        [controller]  K_p (0.8), K_d (1.0), gamma (1.0), saturation = "none" | "norm" | "axis",
                      f_max [N] (27; setting it alone implies saturation = "axis", the thesis's reading),
                      anti_windup = false (true: CLIK reference follows the vehicle while saturated)
        [[followers]] rho (required), rho_desired (required), rho_dot, mass (100),
                      malfunction_time [s] (drifting member from then on)
        [[obstacles]] position = [x, y, z]   (fixed in F^l)
        [noise]       sigma_p [m] (0.1), sigma_v [m/s] (0.02), seed (0)   (Section 8.5; omit: none)
        [perturbations] j2, drag, ... = true/false  (on the followers; leader compensated)
        [supervisor]  priority = ["avoidance", "formation"], schedule = [{t = 50.0, priority = [...]}]
        [simulation]  t_final [s] (200), dt [s] (0.01)
    """
    from ..orbit.scenario import orbit_from_dict, perturbations_from_dict

    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a table")
    for k in raw:
        if k not in _TOP:
            raise ToolboxInputError(k, f"unknown section or key for kind = 'reconfiguration'; expected one of {sorted(_TOP)}")
    if raw.get("kind", "reconfiguration") != "reconfiguration":
        raise ToolboxInputError("kind", f"must be 'reconfiguration', got {raw.get('kind')!r}")
    from ..scenario import validate_other_sections

    validate_other_sections({**raw, "kind": "reconfiguration"})  # [tune]: every command rejects the same mistakes
    orbit_t = raw.get("orbit") or {}
    if not isinstance(orbit_t, dict):
        raise ToolboxInputError("orbit", "must be a table")
    orbit = orbit_from_dict({**SECTION_8_5_ORBIT, **{"raan": 0.0, "arg_perigee": 0.0, "true_anomaly": 0.0}, **orbit_t})

    av = _table("avoidance", raw.get("avoidance"), _AVOID)
    if "task" not in av:
        raise ToolboxInputError("avoidance.task", "is required ('static', 'static-variable' or 'dynamic')")
    mode = parse_enum(AvoidanceMode, av["task"], "avoidance.task")
    d = positive(av.get("d", 10.0), "avoidance.d")
    k_o_raw = av.get("k_o", 0.15)
    k_o = 0.15 if k_o_raw == "auto" else nonnegative(k_o_raw, "avoidance.k_o")
    fm = _table("formation", raw.get("formation"), _FORM)
    rigid = parse_enum(RigidMode, fm.get("task", "leader"), "formation.task")
    ct = _table("controller", raw.get("controller"), _CTRL)
    gains = ReconfigurationGains(
        K_p=positive(ct.get("K_p", 0.8), "controller.K_p"), K_d=positive(ct.get("K_d", 1.0), "controller.K_d"),
        gamma=positive(ct.get("gamma", 1.0), "controller.gamma"),
        Lambda_r=positive(fm.get("Lambda_r", 0.1), "formation.Lambda_r"),
        lambda_o=positive(av.get("lambda_o", 0.5), "avoidance.lambda_o"),
        delta=positive(av.get("delta", 1.0), "avoidance.delta"))
    sat = parse_enum(Saturation, ct.get("saturation", "axis" if "f_max" in ct else "none"), "controller.saturation")
    f_max = positive(ct.get("f_max", 27.0), "controller.f_max")

    fl = raw.get("followers")
    if not isinstance(fl, list) or not fl:
        raise ToolboxInputError("followers", "at least one [[followers]] entry is required")
    members = []
    for i, f in enumerate(fl):
        name = f"followers[{i}]"
        f = _table(name, f, _FOLLOWER)
        for req in ("rho", "rho_desired"):
            if req not in f:
                raise ToolboxInputError(f"{name}.{req}", "is required")
        members.append(_relabel(name, Member, f["rho"], f["rho_desired"], f.get("rho_dot", (0.0, 0.0, 0.0)),
                                f.get("mass", 100.0), f.get("malfunction_time", math.inf)))
    obs_l = raw.get("obstacles", [])
    if not isinstance(obs_l, list):
        raise ToolboxInputError("obstacles", "must be an array of tables [[obstacles]]")
    obstacles = []
    for k, o in enumerate(obs_l):
        o = _table(f"obstacles[{k}]", o, {"position"})
        if "position" not in o:
            raise ToolboxInputError(f"obstacles[{k}].position", "is required")
        obstacles.append(vector(o["position"], f"obstacles[{k}].position", 3))
    noise, seed = None, 0
    if "noise" in raw:
        nz = _table("noise", raw["noise"], _NOISE)
        noise = (nonnegative(nz.get("sigma_p", 0.1), "noise.sigma_p"), nonnegative(nz.get("sigma_v", 0.02), "noise.sigma_v"))
        seed = nz.get("seed", 0)
    pert, _ = perturbations_from_dict(raw.get("perturbations"))
    sim = _table("simulation", raw.get("simulation"), _SIM)
    sup = _table("supervisor", raw.get("supervisor"), _SUP)
    priority = tuple(sup.get("priority", ("avoidance", "formation")))
    schedule = []
    for k, e in enumerate(sup.get("schedule", [])):
        e = _table(f"supervisor.schedule[{k}]", e, {"t", "priority"})
        if "t" not in e or "priority" not in e:
            raise ToolboxInputError(f"supervisor.schedule[{k}]", "needs t and priority")
        schedule.append((e["t"], tuple(e["priority"])))
    if k_o_raw == "auto":
        if mode is not AvoidanceMode.DYNAMIC:
            raise ToolboxInputError("avoidance.k_o", f"'auto' sizes the dynamic spheres (8.25); task is {mode.value!r}")
        if sat is Saturation.NONE:
            raise ToolboxInputError("avoidance.k_o", "'auto' needs a force limit (controller.saturation = "
                                                     "'axis' or 'norm'); without one any k_o brakes in time")
        k_o = auto_k_o(members, d, f_max, gains.Lambda_r, positive(sim.get("dt", 0.01), "simulation.dt"),
                       len(obstacles))["k_o"]
    return ReconfigurationCase(
        members=tuple(members), avoidance=mode, d=d, k_o=k_o, rigid=rigid, gains=gains, orbit=orbit,
        t_final=sim.get("t_final", 200.0), dt=sim.get("dt", 0.01), saturation=sat, f_max=f_max,
        noise=noise, seed=seed, obstacles=tuple(obstacles), perturbations=pert,
        priority=priority, priority_schedule=tuple(schedule), anti_windup=ct.get("anti_windup", False),
        max_steps=max_steps(sim))


def simulate_scenario(raw: dict) -> dict:
    """``kind = "reconfiguration"``: validate (unknown keys raise ToolboxInputError naming the
    field), simulate, and return the JSON-able summary (``J_pow`` per follower [N^2 s],
    ``min_distance`` [m] over all pairs with the leader and obstacles, ``min_distance_pair``,
    the design metrics of :meth:`~toolbox.guidance.reconfiguration.ReconfigurationResult.metrics`).
    With ``k_o = "auto"`` the summary has ``k_o_auto`` (:func:`auto_k_o`) and ``keeps_d``: whether
    (8.7) kept d in this run (the bound is about braking; the simulation is the check)."""
    return reconfiguration_run(raw)[2]


def reconfiguration_run(raw: dict):
    """``(case, result, summary)`` of a reconfiguration scenario: what ``simulate`` prints
    (:func:`simulate_scenario`) and ``report`` draws, from one run."""
    from ..sim.metrics import DEFAULT_SETTLE_M, settle_m_value

    case = case_from_dict(raw)
    settle_m = settle_m_value((raw.get("simulation") or {}).get("settle_m", DEFAULT_SETTLE_M), "simulation.settle_m")
    res = simulate_reconfiguration(case)
    out = res.summary()
    out.update(res.metrics(settle_m))
    if (raw.get("avoidance") or {}).get("k_o") == "auto":
        out["k_o_auto"] = auto_k_o(case.members, case.d, case.f_max, case.gains.Lambda_r, case.dt, len(case.obstacles))
        out["keeps_d"] = bool(out["min_distance"] >= case.d)
    return case, res, out
