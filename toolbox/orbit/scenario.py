r"""Scenario-file support for the Chapter 2 orbit models.

Two uses:

1. ``kind = "relative-orbit"``: an uncontrolled or PD-controlled follower
   relative to a leader, on one of the relative models (2.52), (2.62) or (2.73)::

       kind = "relative-orbit"
       [orbit]                      # the leader's orbit at t0 (Section 2.8.1 defaults)
       perigee_altitude = 250e3     # m
       apogee_altitude = 250e3      # m
       inclination = 22.5           # deg
       raan = 0.0                   # deg
       arg_perigee = 0.0            # deg
       true_anomaly = 0.0           # deg
       [follower]
       rho = [0.0, -100.0, 0.0]     # m, leader orbit frame (e_r, e_theta, e_h)
       rho_dot = [0.0, 0.0, 0.0]    # m/s, as seen in the rotating leader orbit frame
       mass = 100.0                 # kg (also [leader] mass)
       drag_coefficient = 1.0       # C_d; drag_area = S [m^2]
       [perturbations]
       j2 = false                   # any of j2, j3, drag, srp, sun, moon
       drag = false
       leader = false               # true: the leader feels them too (default: compensated, Section 2.8.1)
       [controller]                 # optional: F = -kp (rho - rho_d) - kd rho_dot, leader frame [N]
       law = "pd"
       kp = 0.1
       kd = 1.0
       rho_desired = [0.0, -50.0, 0.0]
       [simulation]
       t_final = 21000.0
       model = "leader-orbit"       # "true-anomaly", "leader-orbit" or "follower-body"

   ``toolbox simulate --json`` prints ``final_rho`` and ``final_rho_dot`` (leader
   orbit frame) and, with a controller, ``J_pos``, ``J_vel`` and ``J_pow`` (2.125).

2. Attitude scenarios with ``[orbit]`` and ``[perturbations]``: the Section 2.8.1
   disturbance torques (2.121)-(2.123), i.e. gravity gradient plus the torque of
   the drag force acting at the centre-of-mass offset r_c = [0.1, 0, 0] m, along
   the orbit (perturbed by J2 when selected), see :func:`attitude_disturbance`.
"""

from __future__ import annotations

import numpy as np

from ..budget import DEFAULT_MAX_STEPS
from ..validate import positive, vector
from ..errors import ToolboxInputError
from .kepler import elements_from_altitudes, elements_to_state, propagate_kepler
from .perturbations import Perturbation, PerturbationModel, Spacecraft

__all__ = ["orbit_from_dict", "perturbations_from_dict", "attitude_disturbance", "simulate_scenario",
           "relative_orbit_run", "SECTION_2_8_1_ORBIT"]

#: Section 2.8.1: perigee 600 km, apogee 750 km, i = 71 deg, RAAN = argp = 0.
SECTION_2_8_1_ORBIT = {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 71.0,
                       "raan": 0.0, "arg_perigee": 0.0, "true_anomaly": 0.0}
_ORBIT_KEYS = set(SECTION_2_8_1_ORBIT)
_PERTURBATION_KEYS = {p.value for p in Perturbation}
_CRAFT_KEYS = {"mass", "drag_coefficient", "drag_area", "srp_area", "reflectivity"}


def _check(section: str, table, allowed: set) -> dict:
    if not isinstance(table, dict):
        raise ToolboxInputError(section, "must be a table")
    for k in table:
        if k not in allowed:
            raise ToolboxInputError(f"{section}.{k}", f"unknown key; expected one of {sorted(allowed)}")
    return table


def _relabel(section: str, fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ToolboxInputError as exc:
        raise ToolboxInputError(f"{section}.{exc.field.split('.')[-1]}", exc.problem) from None


def orbit_from_dict(table: dict | None):
    """OrbitalElements of an ``[orbit]`` table (altitudes in m, angles in deg; Section 2.8.1 defaults)."""
    t = {**SECTION_2_8_1_ORBIT, **_check("orbit", table or {}, _ORBIT_KEYS)}
    return _relabel("orbit", elements_from_altitudes, t["perigee_altitude"], t["apogee_altitude"], t["inclination"],
                    t["raan"], t["arg_perigee"], t["true_anomaly"])


def perturbations_from_dict(table: dict | None, extra_keys=frozenset()) -> tuple[PerturbationModel, dict]:
    """(PerturbationModel, the other keys) of a ``[perturbations]`` table of on/off switches."""
    t = _check("perturbations", table or {}, _PERTURBATION_KEYS | set(extra_keys))
    on = []
    for name in _PERTURBATION_KEYS & set(t):
        if not isinstance(t[name], bool):
            raise ToolboxInputError(f"perturbations.{name}", f"must be true or false, got {t[name]!r}")
        if t[name]:
            on.append(name)
    return PerturbationModel(include=on), {k: t[k] for k in set(t) & set(extra_keys)}


def _craft(section: str, table: dict | None) -> Spacecraft:
    t = _check(section, table or {}, _CRAFT_KEYS)
    return _relabel(section, Spacecraft, t.get("mass", 100.0), t.get("drag_coefficient", 1.0),
                    t.get("drag_area", 1.0), t.get("srp_area", 1.0), t.get("reflectivity", 0.5))


# --------------------------------------------------------------------------
# attitude runs: the Section 2.8.1 disturbance torques along the orbit
# --------------------------------------------------------------------------
_SURFACE = (Perturbation.DRAG, Perturbation.SRP)


def attitude_disturbance(orbit, perturbations: PerturbationModel, J_B, spacecraft: Spacecraft,
                         r_c_B=(0.1, 0.0, 0.0), t_final: float = 6000.0, max_steps: int = DEFAULT_MAX_STEPS):
    """A callable ``tau_d(t, q_IB, omega_IB_B)`` of (2.121)-(2.123) for the attitude simulator.

    * The centre of mass flies ``orbit``, propagated once over [0, t_final] with
      the selected perturbations (2.120) (two-body plus J2, drag, ...), or in
      closed form (Kepler) when none is selected.
    * Gravity gradient (2.121) of the Earth's central field.
    * The offset torque (2.122) ``S(r_c) f`` of the *surface* forces only (drag,
      SRP).  Reading of Section 2.8.1, which lists "drag, J2 and gravity gradient
      with a displacement in centre of gravity": a gravitational force (J2, J3,
      Sun, Moon) acts at the centre of gravity and has no moment arm, so J2 enters
      through the orbit it perturbs, not through r_c.  Applying the J2 force
      (about 1 N on 100 kg at 600 km) at r_c = 0.1 m would give a 0.1 N m
      torque, which is incompatible with the thesis's Table 3.3 (its J_q grows
      by only 0.29 over a whole orbit).

    The perturbed propagation is an adaptive orbit run: estimated at one step per
    :data:`toolbox.budget.ADAPTIVE_S_PER_STEP` (10 s), more than ``max_steps`` is refused
    before it starts (:func:`toolbox.budget.check_run`).
    """
    from ..budget import ADAPTIVE_S_PER_STEP, check_run
    from ..sim.guard import solve_finite

    from .constants import MU_EARTH

    J_B = np.asarray(J_B, dtype=float)
    r_c_B = np.asarray(r_c_B, dtype=float)
    r0, v0 = elements_to_state(orbit)
    if perturbations.is_empty:
        def state(t):
            if np.ndim(t):
                rv = [elements_to_state(propagate_kepler(orbit, float(tk))) for tk in t]
                return np.array([r for r, _ in rv]).T, np.array([v for _, v in rv]).T
            return elements_to_state(propagate_kepler(orbit, float(t)))
    else:
        T = positive(t_final, "t_final")
        check_run(T, ADAPTIVE_S_PER_STEP, max_steps, what=f"the perturbed orbit propagation (estimated at one step "
                  f"per {ADAPTIVE_S_PER_STEP:g} s)", hint="reduce t_final or raise max_steps")

        def f(t, x):
            r, v = x[:3], x[3:]
            a = -MU_EARTH * r / np.linalg.norm(r) ** 3 + perturbations.acceleration(t, r, v, spacecraft)
            return np.concatenate((v, a))

        sol = solve_finite("orbit propagation", f, (0.0, T), np.concatenate((r0, v0)), method="DOP853", rtol=1e-10, atol=1e-6,
                        dense_output=True)
        if not sol.success:  # pragma: no cover
            from ..errors import SimulationError

            raise SimulationError(f"orbit propagation failed: {sol.message}")

        def state(t):
            x = sol.sol(t)  # vectorised over an array of times
            return x[:3], x[3:]

    return OrbitalTorque(state, perturbations, spacecraft, J_B, r_c_B)


class OrbitalTorque:
    """tau_d(t, q_IB, omega_IB_B) = gravity gradient (2.121) + S(r_c) f_surface (2.122), body frame.

    The orbit and the surface force do not depend on the attitude, so
    :meth:`tabulate` lists them on a time grid once; the simulator's compiled
    RK4 then evaluates the attitude-dependent rotation at every stage
    (:func:`toolbox.core.torques.orbit_torque`, the same equations as ``__call__``).
    """

    def __init__(self, state, perturbations, spacecraft, J_B, r_c_B):
        from .constants import MU_EARTH

        self.state = state
        self.perturbations = perturbations
        self.spacecraft = spacecraft
        self.J_B = J_B
        self.r_c_B = r_c_B
        self.mu = MU_EARTH
        self.surface = [p for p in _SURFACE if p in perturbations.include]

    def surface_force_I(self, t, r_I, v_I) -> np.ndarray:
        if not self.surface:
            return np.zeros(3)
        comps = self.perturbations.components(t, r_I, v_I, self.spacecraft)
        return self.spacecraft.mass * sum(comps[p] for p in self.surface)

    def __call__(self, t, q_IB, omega_IB_B):
        from ..core.torques import orbit_torque as _orbit_torque

        r_I, v_I = self.state(float(t))
        return _orbit_torque(np.asarray(q_IB, dtype=float), np.asarray(r_I, float),
                             self.surface_force_I(t, r_I, v_I), self.J_B, self.mu, self.r_c_B)

    #: grid of the tabulated surface force [s]; drag varies over the orbit period
    #: (~6000 s), so linear interpolation over 1 s is exact to ~1e-7 relative.
    FORCE_DT = 1.0

    def tabulate(self, dt: float, n: int) -> np.ndarray:
        """(2 n + 1, 6): [r_I, f_surface_I] at t = j dt / 2."""
        t = 0.5 * dt * np.arange(2 * n + 1)
        r_I, _ = self.state(t)
        out = np.zeros((2 * n + 1, 6))
        out[:, 0:3] = r_I.T
        if self.surface:
            tc = np.append(np.arange(0.0, t[-1], self.FORCE_DT), t[-1])
            rc, vc = self.state(tc)
            f = np.array([self.surface_force_I(tk, rc[:, j], vc[:, j]) for j, tk in enumerate(tc)])
            for i in range(3):
                out[:, 3 + i] = np.interp(t, tc, f[:, i])
        return out


def attitude_disturbance_from_dict(raw: dict, J_B, mass: float, t_final: float):
    """The disturbance callable for an attitude scenario with ``[perturbations]``.

    ``[perturbations]`` keys: the force switches (``drag``, ``j2`` ...) and
    ``cm_offset`` (default the Section 2.8.1 r_c = [0.1, 0, 0] m).  Gravity
    gradient is always on in orbit.
    """
    model, extra = perturbations_from_dict(raw["perturbations"], {"cm_offset"})
    r_c = _relabel("perturbations", vector, extra.get("cm_offset", [0.1, 0.0, 0.0]), "cm_offset", 3)
    craft = _craft("spacecraft", {"mass": mass})  # C_d = S = 1, as Section 2.8.2
    from ..budget import max_steps

    return attitude_disturbance(orbit_from_dict(raw.get("orbit")), model, J_B, craft, r_c, t_final,
                                max_steps(raw.get("simulation")))


# --------------------------------------------------------------------------
# kind = "relative-orbit"
# --------------------------------------------------------------------------
_TOP = {"kind", "name", "description", "orbit", "follower", "leader", "perturbations", "controller", "simulation"}
_MODELS = {"true-anomaly", "leader-orbit", "follower-body"}


def simulate_scenario(raw: dict) -> dict:
    """Validate and simulate a ``kind = "relative-orbit"`` scenario; returns the CLI summary."""
    return relative_orbit_run(raw)[1]


def relative_orbit_run(raw: dict, n_samples: int = 201):
    """Validate and simulate a ``kind = "relative-orbit"`` scenario.

    Parameters
    ----------
    raw : dict
        The parsed scenario (format in the module docstring).
    n_samples : int
        Output samples of the trajectory; the integration and the summary do not depend on it.

    Returns
    -------
    tuple
        ``(RelativeTrajectory, summary)``, the summary being what ``toolbox simulate --json`` prints.
    """
    from ..budget import max_steps
    from .relative import RelativeOrbitCase, simulate_relative

    for k in raw:
        if k not in _TOP:
            raise ToolboxInputError(k, f"unknown section or key for a relative-orbit scenario; expected one of "
                                       f"{sorted(_TOP)}")
    orbit = orbit_from_dict(raw.get("orbit"))
    fol = _check("follower", raw.get("follower", {}), {"rho", "rho_dot"} | _CRAFT_KEYS)
    rho0 = _relabel("follower", vector, fol.get("rho", [0.0, -100.0, 0.0]), "rho", 3)
    rho_dot0 = _relabel("follower", vector, fol.get("rho_dot", [0.0, 0.0, 0.0]), "rho_dot", 3)
    r0 = np.linalg.norm(elements_to_state(orbit)[0])
    if np.linalg.norm(rho0 + np.array([r0, 0.0, 0.0])) < 6.0e6:
        raise ToolboxInputError("follower.rho", "puts the follower inside the Earth")
    follower = _craft("follower", {k: v for k, v in fol.items() if k in _CRAFT_KEYS})
    leader = _craft("leader", raw.get("leader", {}))
    pert, extra = perturbations_from_dict(raw.get("perturbations"), {"leader"})
    perturb_leader = extra.get("leader", False)
    if not isinstance(perturb_leader, bool):
        raise ToolboxInputError("perturbations.leader", f"must be true or false, got {perturb_leader!r}")

    sim = _check("simulation", raw.get("simulation", {}), {"t_final", "model", "rtol", "max_steps"})
    t_final = _relabel("simulation", positive, sim.get("t_final", 4 * orbit.period), "t_final")
    model = sim.get("model", "leader-orbit")
    if not isinstance(model, str) or model not in _MODELS:
        raise ToolboxInputError("simulation.model", f"unknown model {model!r}; expected one of {sorted(_MODELS)}")
    rtol = _relabel("simulation", positive, sim.get("rtol", 1e-11), "rtol")

    control = reference = None
    law = None
    if "controller" in raw:
        c = _check("controller", raw["controller"], {"law", "kp", "kd", "rho_desired"})
        law = c.get("law", "pd")
        if law != "pd":
            raise ToolboxInputError("controller.law", f"unknown relative-orbit law {law!r}; expected 'pd'")
        kp = _relabel("controller", positive, c.get("kp", 0.1), "kp")
        kd = _relabel("controller", positive, c.get("kd", 1.0), "kd")
        rho_d = _relabel("controller", vector, c.get("rho_desired", rho0), "rho_desired", 3)

        def control(t, rho, rho_dot):
            return -kp * (rho - rho_d) - kd * rho_dot

        def reference(t):
            return rho_d, np.zeros(3)

    case = RelativeOrbitCase(orbit, tuple(rho0), tuple(rho_dot0), leader, follower,
                             pert if perturb_leader else PerturbationModel(), pert)
    traj = simulate_relative(case, t_final, model=model, control=control, reference=reference, n_samples=n_samples,
                             rtol=rtol, max_steps=max_steps(sim))
    out = {
        "kind": "relative-orbit",
        "model": model,
        "t_final": float(traj.t[-1]),
        "final_rho": traj.rho_L[-1].tolist(),
        "final_rho_dot": traj.rho_dot_L[-1].tolist(),
        "perturbations": sorted(p.value for p in pert.include),
        "leader_perturbed": perturb_leader,
    }
    if law is not None:
        out.update({"law": law, "J_pos": float(traj.J_pos[-1]), "J_vel": float(traj.J_vel[-1]),
                    "J_pow": float(traj.J_pow[-1])})
    return traj, out

