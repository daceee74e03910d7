r"""Scenario kinds ``synchronization`` (Section 6.2) and ``formation`` (Sections 6.3-6.4).

Each function takes the parsed TOML dict, validates every key (an unknown key or a bad value
raises :class:`toolbox.errors.ToolboxInputError` naming it, e.g. ``follower.kp``), simulates and
returns the JSON-able summary that ``toolbox simulate --json`` prints.

``kind = "synchronization"`` (two rigid bodies, Theorems 6.1/6.2)::

    kind = "synchronization"
    [controller]
    law = "pd+"                  # "pd+": leader (3.14)/(3.15) + follower (6.6); "sliding": (3.16)/(3.17) + (6.7)
    disturbance_known = false    # true: both laws cancel their body's disturbance
    [leader]
    inertia = [4.35, 4.33, 3.664]   # kg m^2 (3 moments or 3x3), mass = 100.0 (kg, > 0)
    q = [-0.3772, -0.4329, 0.6645, 0.4783]
    normalize = true             # divide q by |q| (4-decimal thesis values)
    w = [0.1, -0.3, 0.2]
    kp = 1.0                     # pd+: kp, kd;  sliding: kq, kw, gamma
    kd = 2.0
    equilibrium = "shortest"     # "+", "-", "shortest"
    [follower]
    q = [0.5, 0.5, 0.5, 0.5]     # same keys as [leader], plus:
    mode = "sync"                # "sync" (6.6)/(6.7) or "track" (the leader's law, Section 6.5.1)
    rotate_coupling = true       # false: k_fd e_lw unrotated (reproduces Table 6.1)
    feedback = "state"           # "output": no rate gyros (future work 9.2.2, toolbox.formation.output_feedback):
                                 #   both bodies run (3.30)-(3.32), the follower with the (6.6) coupling from
                                 #   estimates; law must be "pd+"; extra keys lp = 40, ld = 25 per body;
                                 #   [leader] feedback = "output" (default) or "state" (gyro on the leader only)
    [reference]
    type = "regulation"          # or "chapter6": the Section 6.5.1 profile; c0_power = 1, orbit_period = 5928
    q_d = [1.0, 0.0, 0.0, 0.0]
    [relative_reference]         # optional q'_d of (6.3)-(6.4) (constant)
    q_d = [1.0, 0.0, 0.0, 0.0]
    [disturbance.leader]         # tau = constant + amplitude sin(frequency t + phase), N m
    amplitude = [0.02, -0.04, 0.025]
    frequency = [0.005, 0.005, 0.01]
    phase = [0.0, 1.5707963, 0.0]
    [noise]                      # Section 2.8.1 noise on both bodies (RK4 solver)
    sigma_q = 0.05
    sigma_w = 0.01
    seed = 0
    [simulation]
    t_final = 100.0
    solver = "auto"              # "auto", "DOP853", "RK45", "RK4"
    dt = 0.01

Summary: ``J_q`` (6.29), ``J_p`` (6.30) of the follower, the leader's ``J_p_leader``, the final
synchronization errors and the equilibria used; with output feedback also ``J_eq_leader`` /
``J_eq_follower`` (integrated |omega - omega^|^2), the final estimation errors and min eta_eb.

``kind = "formation"`` with ``mode = "translation"`` (6.19)/(6.23)/(6.31) on (2.62)::

    kind = "formation"
    mode = "translation"
    [orbit]                      # the leader's orbit (toolbox.orbit.scenario format; Section 2.8.1 defaults)
    perigee_altitude = 600e3     # m
    apogee_altitude = 750e3
    inclination = 71.0           # deg; raan, arg_perigee, true_anomaly (deg)
    [leader]
    mass = 100.0
    [follower]
    mass = 100.0
    rho = [0.0, -100.0, 0.0]     # m, leader orbit frame
    rho_dot = [0.0, 0.0, 0.0]    # m/s
    rho_d = [0.0, -1000.0, 500.0]
    [controller]
    law = "sliding"              # "sliding" (6.19), "i2-exp" (6.23), "scalar-exp" (6.31)
    K_p = 0.1                    # scalar, 3 diagonal entries or 3x3, symmetric positive definite
    K_d = 2.0
    gamma = 0.01
    k1 = 0.0                     # exponential rates (i2-exp, scalar-exp)
    k2 = 0.0
    k_i = 0.0                    # I^2 gains (i2-exp; both zero or both > 0)
    k_xi = 0.0
    [disturbance]                # composite force F_d in F^l [N]: constant + amplitude sin(frequency t + phase)
    constant = [0.0, 0.0, 0.0]
    [perturbations]              # follower orbital perturbations (toolbox.orbit.scenario switches)
    j2 = false
    [noise]
    enabled = false              # Section 6.5.2 measurement noise (RK4)
    seed = 0
    [simulation]
    t_final = 3000.0
    solver = "auto"
    dt = 0.1

``mode = "rotation"`` (Section 6.3.1, Theorem 6.3): ``[leader]`` inertia, mass, q, w, normalize,
kq, kw, gamma, sigma, h0; ``[follower]`` the same with q, w *relative* to the leader
(``q_l^* (x) q_f``, ``omega_f - R^fb_lb omega_l``) and ``torque_feedforward`` (bool);
``[reference]`` (type/q_d/c0_power/orbit_period as above) and ``[relative_reference]``.
``[noise]`` (enabled, seed) adds the Section 2.8.1 attitude/rate noise to both bodies and runs
the compiled fixed-step (t, j) path (RK4 at ``simulation.dt``, default 0.01 s; the summary adds the
follower's jump times).  ``mode = "6dof"`` takes both sets of keys.  The summary adds jump counts and final h of leader
and follower (rotation), J_pos, J_vel, J_pow (2.125), the final errors and the Theorem 6.4
ultimate bound (translation with the sliding law).
"""

from __future__ import annotations

import math

import numpy as np

from ..validate import finite_float, positive, unit_quaternion, vector
from ..attitude.dynamics import RigidBody
from ..control.gains import PDPlusGains, SlidingGains
from ..errors import ToolboxInputError
from ..sim.disturbance import Disturbance
from ..sim.noise import DEFAULT_NOISE_DISTRIBUTION, MeasurementNoise
from ..sim.reference import Reference

__all__ = ["simulate_synchronization", "simulate_formation", "synchronization_run", "formation_run"]

_TOP = {"kind", "name", "description"}


def _check(section: str, table, allowed: set) -> dict:
    if table is None:
        return {}
    if not isinstance(table, dict):
        raise ToolboxInputError(section, "must be a table")
    for k in table:
        if k not in allowed:
            raise ToolboxInputError(f"{section}.{k}", f"unknown key; expected one of {sorted(allowed)}")
    return table


def _relabel(section, fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except ToolboxInputError as exc:
        f = exc.field if exc.field.startswith(section + ".") else f"{section}.{exc.field.split('.')[-1]}"
        raise ToolboxInputError(f, exc.problem) from None


def _num(section, t, key, default, check=positive):
    try:
        return check(t.get(key, default), f"{section}.{key}")
    except ToolboxInputError as exc:
        raise ToolboxInputError(f"{section}.{key}", exc.problem) from None


def _bool(section, t, key, default):
    v = t.get(key, default)
    if not isinstance(v, bool):
        raise ToolboxInputError(f"{section}.{key}", f"must be true or false, got {v!r}")
    return v


def _body(section, t) -> RigidBody:
    return _relabel(section, lambda: RigidBody(t.get("inertia", (4.35, 4.33, 3.664)), t.get("mass", 100.0)))


def _quat(section, t, key="q", default=(1.0, 0.0, 0.0, 0.0)):
    q = _relabel(section, vector, t.get(key, default), f"{section}.{key}", 4)
    if _bool(section, t, "normalize", False):
        if not np.linalg.norm(q) > 0.5:
            raise ToolboxInputError(f"{section}.{key}", "is too far from unit length to normalise")
        q = q / np.linalg.norm(q)
    return _relabel(section, unit_quaternion, q, f"{section}.{key}")


def _reference(section, t, allow_type=True) -> Reference:
    from .sync import chapter6_reference

    t = _check(section, t, {"type", "q_d", "c0_power", "orbit_period"} if allow_type else {"q_d"})
    q_d = _relabel(section, unit_quaternion, t.get("q_d", (1.0, 0.0, 0.0, 0.0)), f"{section}.q_d")
    typ = t.get("type", "regulation")
    if typ == "regulation":
        for k in ("c0_power", "orbit_period"):
            if k in t:
                raise ToolboxInputError(f"{section}.{k}", "only applies to type = 'chapter6'")
        return Reference.regulation(q_d)
    if typ == "chapter6":
        power = _num(section, t, "c0_power", 1.0, finite_float)
        period = _num(section, t, "orbit_period", 5928.0)
        r = chapter6_reference(power, period)
        return Reference(q_d0=q_d, amplitude=r.amplitude, frequency=r.frequency, phase=r.phase, name=r.name)
    raise ToolboxInputError(f"{section}.type", f"unknown reference {typ!r}; expected 'regulation' or 'chapter6'")


_DIST_KEYS = {"constant", "amplitude", "frequency", "phase"}


def _disturbance(section, t):
    if t is None:
        return None
    _check(section, t, _DIST_KEYS)
    return _relabel(section, lambda: Disturbance(**{k: t[k] for k in t}))


def _sim(t, default_T, default_dt):
    t = _check("simulation", t, {"t_final", "solver", "dt", "rtol", "atol", "max_steps", "settle_m", "settle_deg"})
    solver = t.get("solver", "auto")
    if solver not in ("auto", "DOP853", "RK45", "RK4"):
        raise ToolboxInputError("simulation.solver", f"unknown solver {solver!r}; expected auto, DOP853, RK45, RK4")
    return (_num("simulation", t, "t_final", default_T), solver, _num("simulation", t, "dt", default_dt),
            _num("simulation", t, "rtol", 1e-9), _num("simulation", t, "atol", 1e-9))


def _max_steps(raw) -> int:
    """``[simulation] max_steps``: the step limit the simulators are given (:mod:`toolbox.budget`)."""
    from ..budget import max_steps

    return max_steps(raw.get("simulation"))


def _top(raw, allowed_sections, kind):
    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a TOML table")
    for k in raw:
        if k not in allowed_sections and k not in _TOP:
            raise ToolboxInputError(k, f"unknown section or key for kind = {kind!r}; expected one of "
                                    f"{sorted(set(allowed_sections) | _TOP)}")


# ---------------------------------------------------------------------------
def _sampling(T, dt, samples):
    """``record_every`` of a fixed-step run recording about ``samples`` samples ({} for the default)."""
    return {} if samples is None else {"record_every": max(1, int(round(T / dt)) // int(samples))}


def _equilibrium(section, t):
    v = t.get("equilibrium", "shortest")
    if v not in ("+", "-", "shortest"):
        raise ToolboxInputError(f"{section}.equilibrium", f"must be '+', '-' or 'shortest', got {v!r}")
    return v


def _pair_common(raw, F):
    """Follower mode, disturbance tables, noise and simulation settings shared by both pair kinds."""
    mode = F.get("mode", "sync")
    if mode not in ("sync", "track"):
        raise ToolboxInputError("follower.mode", f"must be 'sync' or 'track', got {mode!r}")
    dist = _check("disturbance", raw.get("disturbance", {}), {"leader", "follower"})
    noise = None
    if "noise" in raw:
        n = _check("noise", raw["noise"], {"sigma_q", "sigma_w", "seed", "distribution"})
        noise = _relabel("noise", lambda: MeasurementNoise(n.get("sigma_q", 0.05), n.get("sigma_w", 0.01), n.get("seed", 0),
                                                           n.get("distribution", DEFAULT_NOISE_DISTRIBUTION)))
    return mode, dist, noise, _sim(raw.get("simulation", {}), 100.0, 0.01)


#: sections other commands read: [bounds] (toolbox check) is validated by the checker
_OTHER_SECTIONS = {"bounds", "tune"}


def check_pair_sections(raw: dict) -> dict:
    """Validate the sections and keys of a ``synchronization`` or ``formation`` scenario (what
    ``simulate`` reads plus ``[bounds]``) without simulating; returns the [controller] table."""
    from ..scenario import validate_other_sections

    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a TOML table")
    kind = raw.get("kind")
    if kind == "synchronization":
        _top(raw, {"controller", "leader", "follower", "reference", "relative_reference", "disturbance", "noise",
                   "simulation"} | _OTHER_SECTIONS, "synchronization")
        c = _check("controller", raw.get("controller", {}), {"law", "disturbance_known", "theorem"})
        law = c.get("law", "pd+")
        if law not in ("pd+", "sliding"):
            raise ToolboxInputError("controller.law", f"unknown law {law!r}; expected 'pd+' or 'sliding'")
        gain_keys = {"kp", "kd"} if law == "pd+" else {"kq", "kw", "gamma"}
        common = {"inertia", "mass", "q", "w", "normalize", "equilibrium", "feedback"}
        F0 = raw.get("follower", {}) if isinstance(raw.get("follower", {}), dict) else {}
        if F0.get("feedback", "state") == "output":
            gain_keys = gain_keys | {"lp", "ld"}
        _check("leader", raw.get("leader", {}), common | gain_keys)
        _check("follower", raw.get("follower", {}), common | gain_keys | {"mode", "rotate_coupling"})
    elif kind == "formation":
        mode = raw.get("mode", "translation")
        if mode not in ("rotation", "translation", "6dof"):
            raise ToolboxInputError("mode", f"unknown mode {mode!r}; expected 'rotation', 'translation' or '6dof'")
        rot_keys = {"inertia", "mass", "q", "w", "normalize", "kq", "kw", "gamma", "sigma", "h0"}
        sections = {"mode", "leader", "follower", "simulation"} | _OTHER_SECTIONS
        lk, fk = set(), set()
        if mode in ("translation", "6dof"):
            sections |= {"orbit", "controller", "disturbance", "perturbations", "noise"}
            lk |= {"mass"}
            fk |= {"mass", "rho", "rho_dot", "rho_d"}
        if mode in ("rotation", "6dof"):
            sections |= {"reference", "relative_reference", "disturbance_torque", "noise"}
            lk |= rot_keys
            fk |= rot_keys | {"torque_feedforward"}
        _top(raw, sections, "formation")
        _check("leader", raw.get("leader", {}), lk)
        _check("follower", raw.get("follower", {}), fk)
        c = _check("controller", raw.get("controller", {}), {"law", "K_p", "K_d", "gamma", "k1", "k2", "k_i", "k_xi",
                                                             "theorem"})
    else:
        raise ToolboxInputError("kind", f"expected 'synchronization' or 'formation', got {kind!r}")
    validate_other_sections(raw)
    return c


def simulate_synchronization(raw: dict) -> dict:
    """``kind = "synchronization"``: Section 6.2 (format in the module docstring)."""
    return synchronization_run(raw)[1]


def synchronization_run(raw: dict, samples: int | None = None):
    """Validate and simulate a ``kind = "synchronization"`` scenario.

    Parameters
    ----------
    raw : dict
        The parsed scenario (format in the module docstring).
    samples : int, optional
        Fixed-step solver only: record about this many samples (every step at most; default
        every 10th step).  The integration does not depend on it; the summary's statistics over
        the samples (``min_eta_eb_*`` with output feedback) do.

    Returns
    -------
    tuple
        ``(trajectory, summary)``: a :class:`~toolbox.formation.sync.SyncTrajectory` (or an
        :class:`~toolbox.formation.output_feedback.OutputFeedbackSyncTrajectory` with
        ``feedback = "output"``) and the summary ``toolbox simulate --json`` prints.
    """
    from .sync import SyncLoop, simulate_sync

    c = check_pair_sections({**raw, "kind": "synchronization"} if isinstance(raw, dict) else raw)
    law = c.get("law", "pd+")
    L, F = raw.get("leader", {}) or {}, raw.get("follower", {}) or {}
    output = F.get("feedback", "state") == "output"
    if output:
        return _output_feedback_sync(raw, c, law, L, F, samples)
    for sec, t in (("leader", L), ("follower", F)):
        if t.get("feedback", "state") != "state":
            v = t["feedback"]
            raise ToolboxInputError(f"{sec}.feedback", f"must be 'state' or 'output', got {v!r}" if v not in ("state", "output")
                                    else "output feedback of the leader needs [follower] feedback = 'output'")

    def gains(section, t):
        if law == "pd+":
            return PDPlusGains(_num(section, t, "kp", 1.0), _num(section, t, "kd", 2.0))
        return SlidingGains(_num(section, t, "kq", 1.0), _num(section, t, "kw", 2.0), _num(section, t, "gamma", 1.0))

    mode, dist, noise, (T, solver, dt, rtol, atol) = _pair_common(raw, F)
    sampling = _sampling(T, dt, samples)
    loop = SyncLoop(
        leader=_body("leader", L), follower=_body("follower", F), law=law,
        leader_gains=gains("leader", L), follower_gains=gains("follower", F), follower_mode=mode,
        reference=_reference("reference", raw.get("reference", {})),
        relative_reference=_reference("relative_reference", raw.get("relative_reference", {}), allow_type=False),
        leader_disturbance=_disturbance("disturbance.leader", dist.get("leader")),
        follower_disturbance=_disturbance("disturbance.follower", dist.get("follower")),
        disturbance_known=_bool("controller", c, "disturbance_known", False), noise=noise,
        leader_sign=_equilibrium("leader", L), follower_sign=_equilibrium("follower", F),
        rotate_coupling=_bool("follower", F, "rotate_coupling", True))
    if noise is not None and solver not in ("auto", "RK4"):
        raise ToolboxInputError("simulation.solver", f"measurement noise needs the fixed-step RK4 solver, got {solver}")
    tr = simulate_sync(loop, _quat("leader", L), _relabel("leader", vector, L.get("w", (0.0, 0.0, 0.0)), "leader.w", 3),
                       _quat("follower", F), _relabel("follower", vector, F.get("w", (0.0, 0.0, 0.0)), "follower.w", 3),
                       T, solver=solver, dt=dt, rtol=rtol, atol=atol, max_steps=_max_steps(raw), **sampling)
    out = {"kind": "synchronization", "law": law, **tr.summary(), **tr.metrics(_settle_deg(raw))}
    return tr, out


def _output_feedback_sync(raw, c, law, L, F, samples):
    """``[follower] feedback = "output"``: future work 9.2.2 (:mod:`toolbox.formation.output_feedback`)."""
    from ..control.observer import OutputFeedbackGains
    from .output_feedback import OutputFeedbackSyncLoop, simulate_output_feedback_sync

    if law != "pd+":
        raise ToolboxInputError("controller.law", "output feedback uses the Corollary 3.2 law (3.30)-(3.32): law = 'pd+'")
    if "disturbance_known" in c:
        raise ToolboxInputError("controller.disturbance_known", "the output-feedback laws never cancel the disturbance")
    if "rotate_coupling" in F:
        raise ToolboxInputError("follower.rotate_coupling", "the output-feedback follower uses (6.6) as printed")
    lf = L.get("feedback", "output")
    if lf not in ("output", "state"):
        raise ToolboxInputError("leader.feedback", f"must be 'output' or 'state', got {lf!r}")

    def gains(section, t):
        return _relabel(section, lambda: OutputFeedbackGains(_num(section, t, "kp", 1.0), _num(section, t, "kd", 2.0),
                                                             _num(section, t, "lp", 40.0), _num(section, t, "ld", 25.0)))

    mode, dist, noise, (T, solver, dt, rtol, atol) = _pair_common(raw, F)
    sampling = _sampling(T, dt, samples)
    if noise is not None and solver not in ("auto", "RK4"):
        raise ToolboxInputError("simulation.solver", f"measurement noise needs the fixed-step RK4 solver, got {solver}")
    loop = OutputFeedbackSyncLoop(
        leader=_body("leader", L), follower=_body("follower", F), leader_gains=gains("leader", L),
        follower_gains=gains("follower", F), leader_feedback=lf, follower_mode=mode,
        reference=_reference("reference", raw.get("reference", {})),
        relative_reference=_reference("relative_reference", raw.get("relative_reference", {}), allow_type=False),
        leader_disturbance=_disturbance("disturbance.leader", dist.get("leader")),
        follower_disturbance=_disturbance("disturbance.follower", dist.get("follower")), noise=noise,
        leader_sign=_equilibrium("leader", L), follower_sign=_equilibrium("follower", F))
    tr = simulate_output_feedback_sync(
        loop, _quat("leader", L), _relabel("leader", vector, L.get("w", (0.0, 0.0, 0.0)), "leader.w", 3),
        _quat("follower", F), _relabel("follower", vector, F.get("w", (0.0, 0.0, 0.0)), "follower.w", 3),
        T, solver=solver, dt=dt, rtol=rtol, atol=atol, max_steps=_max_steps(raw), **sampling)
    return tr, {"kind": "synchronization", "law": law, **tr.summary()}


# ---------------------------------------------------------------------------
def _translation(raw, samples=None):
    from ..orbit.scenario import orbit_from_dict, perturbations_from_dict
    from .translational import (
        TranslationalCase,
        TranslationalGains,
        simulate_translational,
        theorem_6_4_bound,
    )

    orbit = orbit_from_dict(raw.get("orbit"))
    pert, _ = perturbations_from_dict(raw.get("perturbations"))
    L = raw.get("leader", {})
    F = raw.get("follower", {})
    c = raw.get("controller", {}) or {}  # keys checked by check_pair_sections
    kw = {k: c[k] for k in ("K_p", "K_d", "gamma", "k1", "k2", "k_i", "k_xi") if k in c}
    gains = _relabel("controller", lambda: TranslationalGains(c.get("law", "sliding"), **kw))
    d = _check("disturbance", raw.get("disturbance", {}), _DIST_KEYS)
    dist = np.concatenate([_relabel("disturbance", vector, d.get(k, (0.0, 0.0, 0.0)), f"disturbance.{k}", 3)
                           for k in ("constant", "amplitude", "frequency", "phase")])
    nz = _check("noise", raw.get("noise", {}), {"enabled", "seed"})
    seed = nz.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ToolboxInputError("noise.seed", f"must be a non-negative integer, got {seed!r}")
    case = _relabel("follower", lambda: TranslationalCase(
        orbit=orbit, rho0=F.get("rho", (0.0, -100.0, 0.0)), rho_dot0=F.get("rho_dot", (0.0, 0.0, 0.0)),
        rho_d=F.get("rho_d", (0.0, -1000.0, 500.0)), m_f=_num("follower", F, "mass", 100.0),
        m_l=_num("leader", L, "mass", 100.0), disturbance=dist, perturbations=pert,
        noise=_bool("noise", nz, "enabled", False), seed=seed))
    T, solver, dt, rtol, atol = _sim(raw.get("simulation", {}), 3000.0, 0.1)
    tr = simulate_translational(case, gains, T, solver=solver, dt=dt, rtol=min(rtol, 1e-10), atol=min(atol, 1e-10),
                                max_steps=_max_steps(raw),
                                **_sampling(T, dt, samples))
    out = {"law": gains.law.value, **tr.summary()}
    from ..sim.metrics import DEFAULT_SETTLE_M, settle_m_value

    out.update(tr.metrics(settle_m_value((raw.get("simulation") or {}).get("settle_m", DEFAULT_SETTLE_M))))
    if gains.law.value == "sliding" and pert.is_empty:
        alpha = float(np.linalg.norm(np.abs(dist[0:3]) + np.abs(dist[3:6])))
        b = theorem_6_4_bound(case.m_f, gains.K_p, gains.K_d, gains.gamma, alpha)
        out["theorem_6_4_delta"] = b["delta"]
        out["theorem_6_4_radius"] = b["radius"]
    return out, tr


def _rotation(raw, samples=None):
    from .rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude

    keys = {"inertia", "mass", "q", "w", "normalize", "kq", "kw", "gamma", "sigma", "h0"}
    L = raw.get("leader", {})
    F = raw.get("follower", {})

    def g(section, t):
        return HybridSyncGains(_num(section, t, "kq", 1.0), _num(section, t, "kw", 2.0),
                               _num(section, t, "gamma", 1.0), _num(section, t, "sigma", 0.1))

    def h0(section, t):
        v = t.get("h0")
        if v is not None and (isinstance(v, bool) or v not in (1, -1)):
            raise ToolboxInputError(f"{section}.h0", f"must be +1 or -1, got {v!r}")
        return v

    d = _check("disturbance", raw.get("disturbance_torque", {}), {"leader", "follower"})
    sysm = FormationAttitudeSystem(
        _body("leader", L), _body("follower", F), g("leader", L), g("follower", F),
        _reference("reference", raw.get("reference", {})),
        _reference("relative_reference", raw.get("relative_reference", {})),
        _disturbance("disturbance_torque.leader", d.get("leader")),
        _disturbance("disturbance_torque.follower", d.get("follower")),
        leader_torque_feedforward=_bool("follower", F, "torque_feedforward", False))
    T, solver, dt, rtol, atol = _sim(raw.get("simulation", {}), 60.0, 0.01)
    nz = _check("noise", raw.get("noise", {}), {"enabled", "seed"})
    noise = None
    if _bool("noise", nz, "enabled", False):
        noise = _relabel("noise", lambda: MeasurementNoise(seed=nz.get("seed", 0)))
    if solver == "DOP853":
        raise ToolboxInputError("simulation.solver", "the hybrid formation loop uses RK45 (event-located) or RK4")
    if noise is not None and solver not in ("auto", "RK4"):
        raise ToolboxInputError("simulation.solver", f"measurement noise needs the fixed-step RK4 solver, got {solver}")
    run = simulate_formation_attitude(
        sysm, _quat("leader", L, default=(0.5, 0.5, 0.5, 0.5)),
        _relabel("leader", vector, L.get("w", (0.0, 0.0, 0.0)), "leader.w", 3),
        _quat("follower", F), _relabel("follower", vector, F.get("w", (0.0, 0.0, 0.0)), "follower.w", 3), T,
        h_l0=h0("leader", L), h_f0=h0("follower", F), rtol=rtol, atol=atol, noise=noise, solver=solver, dt=dt,
        max_steps=_max_steps(raw), **(_sampling(T, dt, samples) or {"record_every": 10 if noise is not None or solver == "RK4" else 1}))
    return {**run.summary(), **run.metrics(_settle_deg(raw))}, run


def _settle_deg(raw) -> float:
    """``[simulation] settle_deg`` (default 1 degree): the attitude settling threshold of the metrics."""
    from ..sim.metrics import DEFAULT_SETTLE_DEG, settle_deg_value

    return settle_deg_value((raw.get("simulation") or {}).get("settle_deg", DEFAULT_SETTLE_DEG))


def simulate_formation(raw: dict) -> dict:
    """``kind = "formation"``: Sections 6.3-6.4 (format in the module docstring)."""
    return formation_run(raw)[1]


def formation_run(raw: dict, samples: int | None = None):
    """Validate and simulate a ``kind = "formation"`` scenario.

    Parameters
    ----------
    raw : dict
        The parsed scenario (format in the module docstring).
    samples : int, optional
        Fixed-step solver only: record about this many samples (every step at most; default
        every 10th step; jumps are always recorded); the integration and the summary do not
        depend on it.

    Returns
    -------
    tuple
        ``(runs, summary)``: ``runs`` maps ``"rotation"`` to the
        :class:`~toolbox.formation.rotational.FormationAttitudeRun` and ``"translation"`` to the
        :class:`~toolbox.formation.translational.TranslationalTrajectory` the mode simulates; the
        summary is what ``toolbox simulate --json`` prints.
    """
    if not isinstance(raw, dict):
        raise ToolboxInputError("scenario", "must be a TOML table")
    check_pair_sections({**raw, "kind": "formation"})
    mode = raw.get("mode", "translation")
    out = {"kind": "formation", "mode": mode}
    runs = {}
    if mode == "translation":
        summary, runs["translation"] = _translation(raw, samples)
        out.update(summary)
    elif mode == "rotation":
        summary, runs["rotation"] = _rotation(raw, samples)
        out.update(summary)
    else:
        rot, runs["rotation"] = _rotation(raw, samples)
        out.update({f"rotation.{k}": v for k, v in rot.items()})
        summary, runs["translation"] = _translation(raw, samples)
        out.update({f"translation.{k}": v for k, v in summary.items()})
    return runs, out
