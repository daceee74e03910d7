"""The Python entry points that integrate a given horizon refuse an over-budget run before they allocate.

Each entry point takes ``max_steps`` (default :data:`toolbox.budget.DEFAULT_MAX_STEPS`) and refuses, through
:func:`toolbox.budget.check_run`, a run of more than t_final / dt steps (adaptive solvers estimated at dt, an
adaptive orbit at one step per 10 s) with a ToolboxInputError naming ``max_steps`` and the estimate, and an
allocation past the 4 GiB cap naming the horizon.  ``t_final = 1e9`` and ``dt = 1e-12`` are refused within a
second; the limit is inclusive (exactly t_final / dt steps run); a normal call is the same with any limit at or
above its steps; the scenario and campaign paths hand their ``[simulation] max_steps`` to the simulators.
"""

from __future__ import annotations

import copy
import functools
import importlib
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

# imported here, so that a refusal's wall time is the check's, not a first import's
from toolbox.attitude.dynamics import RigidBody
from toolbox.batch import campaign as C
from toolbox.batch import run_campaign, simulate_batch
from toolbox.budget import ADAPTIVE_S_PER_STEP, DEFAULT_MAX_STEPS, MEMORY_CAP_BYTES
from toolbox.control.hybrid import law_spec
from toolbox.errors import ToolboxInputError
from toolbox.formation.output_feedback import OutputFeedbackSyncLoop, simulate_output_feedback_sync
from toolbox.formation.rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude
from toolbox.formation.sync import SyncLoop, simulate_sync
from toolbox.formation.translational import (TranslationalCase, TranslationalGains, batch_translational,
                                             default_orbit, simulate_translational)
from toolbox.guidance import nsb
from toolbox.guidance.pointing import case_from_dict as pointing_case, simulate_pointing
from toolbox.guidance.reconfiguration import random_case, simulate_reconfiguration
from toolbox.guidance.reconfiguration_scenario import case_from_dict as reconfiguration_case
from toolbox.orbit.perturbations import PerturbationModel, Spacecraft
from toolbox.orbit.relative import RelativeOrbitCase, simulate_relative
from toolbox.orbit.scenario import attitude_disturbance, orbit_from_dict
from toolbox.scenario import simulate_any
from toolbox.selection import rollout_rule, select_equilibrium
from toolbox.selection.batched import rollout_choices
from toolbox.sim.hybrid import HybridSystem, simulate_hybrid
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
Q = np.array([0.5, 0.5, 0.5, 0.5])
W = np.array([0.1, -0.2, 0.05])
QL = np.array([-0.3772, -0.4329, 0.6645, 0.4783]) / np.linalg.norm([-0.3772, -0.4329, 0.6645, 0.4783])


def _example(name: str) -> dict:
    with open(EXAMPLES / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


# -- one short call per entry point: f(T, dt, max_steps) -> a number of its result --------------------------
def _simulate(solver):
    def run(T, dt, m):
        return simulate(ClosedLoop(), Q, W, T, solver=solver, dt=dt, max_steps=m).J_p
    return run


def _batch(T, dt, m):
    return simulate_batch(ClosedLoop(), np.stack([Q, QL]), np.stack([W, -W]), T, dt=dt, max_steps=m).J_p


def _select(T, dt, m):
    r = select_equilibrium(Q, W, method="rollout", t_final=T, dt=dt, max_steps=m)
    return (r.choice, r.evidence["P_plus"], r.evidence["P_minus"])


def _rollout(T, dt, m):
    r = rollout_rule(Q, W, t_final=T, dt=dt, solver="RK4", max_steps=m)
    return (r.evidence["P_plus"], r.evidence["P_minus"])


def _rollout_choices(T, dt, m):
    return rollout_choices(np.stack([Q, QL]), np.stack([W, -W]), t_final=T, dt=dt, max_steps=m)[1]


def _hybrid_attitude(solver):
    def run(T, dt, m):
        tr = simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-pd+", dict(kp=1.0, kd=2.0, sigma=0.1)), Q, W, T,
                                      solver=solver, dt=dt, max_steps=m)
        return tr.solution.x[-1]
    return run


class _Ball(HybridSystem):
    """A bouncing ball: x = [height, velocity], C = {x1 >= 0}, D = {x1 <= 0, x2 <= 0}, G: x2 -> -0.8 x2."""

    def flow_map(self, t, x):
        return np.array([x[1], -9.81])

    def jump_map(self, t, x):
        return np.array([x[0], -0.8 * x[1]])

    def flow_distance(self, t, x):
        return np.array([x[0]])

    def jump_distance(self, t, x):
        return np.array([max(x[0], x[1])])


def _hybrid_engine(solver):
    def run(T, dt, m):
        return simulate_hybrid(_Ball(), [1.0, 0.0], (0.0, T), solver=solver, dt=dt, max_steps=m).x[-1]
    return run


def _sync(solver):
    def run(T, dt, m):
        return simulate_sync(SyncLoop(), QL, W, Q, -W, T, solver=solver, dt=dt, n_samples=11, record_every=1,
                             max_steps=m).x[-1]
    return run


def _of_sync(T, dt, m):
    return simulate_output_feedback_sync(OutputFeedbackSyncLoop(), QL, W, Q, -W, T, solver="RK4", dt=dt,
                                         record_every=1, max_steps=m).x[-1]


def _formation_attitude(solver):
    def run(T, dt, m):
        b = RigidBody()
        sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), Reference(), Reference())
        return simulate_formation_attitude(sysm, Q, W, QL, -W, T, solver=solver, dt=dt, n_samples=11,
                                           max_steps=m).solution.x[-1]
    return run


def _translational(solver):
    def run(T, dt, m):
        g = TranslationalGains(K_p=0.1, K_d=2.0, gamma=0.01)
        return simulate_translational(TranslationalCase(), g, T, solver=solver, dt=dt, n_samples=11, record_every=1,
                                      max_steps=m).x[-1]
    return run


def _batch_translational(T, dt, m):
    g = TranslationalGains(K_p=0.1, K_d=2.0, gamma=0.01)
    return batch_translational(g, [[0.0, -100.0, 0.0]], [[0.0, 0.0, 0.0]], t_final=T, dt=dt, max_steps=m)["J_pos"]


@functools.cache
def _nadir_case():
    return pointing_case(_example("pointing_nadir"))[0]


def _pointing(solver):
    def run(T, dt, m):
        return simulate_pointing(_nadir_case(), T, solver=solver, dt=dt, sample=T / 5, max_steps=m).x[-1]
    return run


def _reconfiguration(T, dt, m):
    return simulate_reconfiguration(random_case(0, n=2, t_final=T, dt=dt, max_steps=m)).J_pow


def _kinematic(T, dt, m):
    task = nsb.LeaderFormationTask(np.array([[10.0, 0.0, 0.0]]), gain=0.3)
    return nsb.simulate_kinematic({"formation": task}, np.array([[0.0, -30.0, 0.0]]), T, dt=dt, max_steps=m).P[-1]


def _relative(T, dt, m):
    return simulate_relative(RelativeOrbitCase(default_orbit()), T, n_samples=11, max_steps=m).rho_L[-1]


def _orbit_torque(T, dt, m):
    tau = attitude_disturbance(orbit_from_dict(None), PerturbationModel(include=["drag", "j2"]),
                               np.diag([4.35, 4.33, 3.664]), Spacecraft(100.0), t_final=T, max_steps=m)
    return tau(0.5 * T, Q, W)


#: name -> (call, has a dt argument)
ENTRIES = {
    "simulate RK4": (_simulate("RK4"), True),
    "simulate DOP853": (_simulate("DOP853"), True),
    "simulate_batch": (_batch, True),
    "select_equilibrium rollout": (_select, True),
    "rollout_rule": (_rollout, True),
    "rollout_choices": (_rollout_choices, True),
    "simulate_hybrid_attitude RK4": (_hybrid_attitude("RK4"), True),
    "simulate_hybrid_attitude RK45": (_hybrid_attitude("RK45"), True),
    "simulate_hybrid RK4": (_hybrid_engine("RK4"), True),
    "simulate_hybrid RK45": (_hybrid_engine("RK45"), True),
    "simulate_sync RK4": (_sync("RK4"), True),
    "simulate_sync DOP853": (_sync("DOP853"), True),
    "simulate_output_feedback_sync": (_of_sync, True),
    "simulate_formation_attitude RK4": (_formation_attitude("RK4"), True),
    "simulate_formation_attitude RK45": (_formation_attitude("RK45"), True),
    "simulate_translational RK4": (_translational("RK4"), True),
    "simulate_translational DOP853": (_translational("DOP853"), True),
    "batch_translational": (_batch_translational, True),
    "simulate_pointing RK4": (_pointing("RK4"), True),
    "simulate_pointing DOP853": (_pointing("DOP853"), True),
    "simulate_reconfiguration": (_reconfiguration, True),
    "simulate_kinematic": (_kinematic, True),
    "simulate_relative": (_relative, False),
    "attitude_disturbance": (_orbit_torque, False),
}
NAMES = list(ENTRIES)


def _refused(fn, *args):
    _nadir_case()  # the inputs are built before the clock starts
    t = time.perf_counter()
    with pytest.raises(ToolboxInputError) as exc:
        fn(*args)
    return exc.value, time.perf_counter() - t


@pytest.mark.parametrize("name", NAMES)
def test_a_horizon_of_1e9_s_is_refused_within_a_second(name):
    fn, has_dt = ENTRIES[name]
    err, wall = _refused(fn, 1e9, 0.01, DEFAULT_MAX_STEPS)
    assert wall < 1.0, f"{name}: refused after {wall:.2f} s"
    assert err.field == "max_steps", err
    step = 0.01 if has_dt else ADAPTIVE_S_PER_STEP
    assert f"{1e9 / step:.3g} steps" in err.problem and f"limit of {DEFAULT_MAX_STEPS}" in err.problem, err


@pytest.mark.parametrize("name", [n for n in NAMES if ENTRIES[n][1]])
def test_a_step_of_1e_12_s_is_refused_within_a_second(name):
    fn, _ = ENTRIES[name]
    err, wall = _refused(fn, 30.0, 1e-12, DEFAULT_MAX_STEPS)
    assert wall < 1.0, f"{name}: refused after {wall:.2f} s"
    assert err.field == "max_steps" and f"{30.0 / 1e-12:.3g} steps" in err.problem, err


@pytest.mark.parametrize("name", NAMES)
def test_the_estimate_is_exact(name):
    """t_final / dt steps against a limit one step short: refused, with the exact step count."""
    fn, has_dt = ENTRIES[name]
    dt = 0.01 if has_dt else ADAPTIVE_S_PER_STEP
    steps = 40
    err, wall = _refused(fn, steps * dt, dt, steps - 1)
    assert wall < 1.0, f"{name}: refused after {wall:.2f} s"
    assert err.field == "max_steps" and f"= {steps} steps" in err.problem and f"limit of {steps - 1}" in err.problem


#: entry points run at their limit: every one refuses through the same check_run, so these stand
#: for the rest (running all of them compiles about a dozen kernels, ten minutes on a fresh clone)
RUN_AT_LIMIT = ["simulate RK4", "simulate_translational RK4", "simulate_reconfiguration"]


@pytest.mark.parametrize("name", RUN_AT_LIMIT)
def test_the_limit_is_inclusive_and_does_not_change_the_result(name):
    """Exactly t_final / dt steps run, and the result is the default limit's."""
    fn, has_dt = ENTRIES[name]
    dt = 0.01 if has_dt else ADAPTIVE_S_PER_STEP
    steps = 40
    T = steps * dt
    at_limit = fn(T, dt, steps)
    assert np.array_equal(np.asarray(at_limit, float), np.asarray(fn(T, dt, DEFAULT_MAX_STEPS), float))
    assert np.all(np.isfinite(np.asarray(at_limit, float)))


@pytest.mark.parametrize("bad", [0, -5, 2.5, "many", True])
def test_max_steps_must_be_a_positive_integer(bad):
    for call in (lambda: simulate(ClosedLoop(), Q, W, 1.0, solver="RK4", max_steps=bad),
                 lambda: simulate_batch(ClosedLoop(), Q[None], W[None], 1.0, max_steps=bad)):
        with pytest.raises(ToolboxInputError) as exc:
            call()
        assert exc.value.field == "max_steps" and "integer >= 1" in exc.value.problem


def test_recorded_samples_past_the_memory_cap_name_the_horizon():
    """With the step limit raised, a run whose records would pass 4 GiB is refused on t_final, with the size."""

    T, dt = 1e6, 1e-3  # 1e9 steps
    for call, row in ((lambda: simulate(ClosedLoop(), Q, W, T, solver="RK4", dt=dt, max_steps=10**12), 8 * 18),
                      (lambda: simulate_batch(ClosedLoop(), Q[None], W[None], T, dt=dt, record=[0],
                                              max_steps=10**12), 8 * 17)):
        err, wall = _refused(call)
        assert wall < 1.0 and err.field == "t_final", err
        gib = float(err.problem.split("about ")[1].split(" GiB")[0])
        assert gib >= 0.99 * row * T / dt / 2**30 > MEMORY_CAP_BYTES / 2**30  # at least the recorded rows (3 digits)
    # every 10^4-th step recorded: 10^5 samples, well under the cap, so only the step limit speaks
    with pytest.raises(ToolboxInputError) as exc:
        simulate(ClosedLoop(), Q, W, T, solver="RK4", dt=dt, record_every=10**4)
    assert exc.value.field == "max_steps"


# -- the scenario and campaign paths hand their [simulation] max_steps to the simulators ------------------------
class _Handed(Exception):
    pass


def _spy(monkeypatch, module, name):
    """Replace ``module.name`` by a stand-in that raises _Handed with the max_steps it was given."""
    mod = importlib.import_module(module)

    def stand_in(*args, **kwargs):
        raise _Handed(kwargs.get("max_steps"))

    monkeypatch.setattr(mod, name, stand_in)


LIMIT = 12_345_678  # above the default: a simulator using its own default would show it

SCENARIO_RUNNERS = {
    "hybrid_pd_plus": ("toolbox.sim.hybrid_attitude", "simulate_hybrid_attitude"),
    "pd_plus": ("toolbox.sim.simulate", "simulate"),
    "synchronization": ("toolbox.formation.sync", "simulate_sync"),
    "formation_translation": ("toolbox.formation.translational", "simulate_translational"),
    "formation_rotation": ("toolbox.formation.rotational", "simulate_formation_attitude"),
    "pointing_nadir": ("toolbox.guidance.pointing", "simulate_pointing"),
    "relative_orbit_leader_orbit": ("toolbox.orbit.relative", "simulate_relative"),
}


@pytest.mark.parametrize("example", list(SCENARIO_RUNNERS))
def test_a_scenario_hands_its_max_steps_to_the_simulator(example, monkeypatch):
    raw = copy.deepcopy(_example(example))
    raw.setdefault("simulation", {})["max_steps"] = LIMIT
    _spy(monkeypatch, *SCENARIO_RUNNERS[example])
    with pytest.raises(_Handed) as got:
        simulate_any(raw)
    assert got.value.args == (LIMIT,)


def test_a_reconfiguration_case_carries_the_scenario_max_steps():
    raw = copy.deepcopy(_example("reconfiguration_static"))
    raw.setdefault("simulation", {})["max_steps"] = LIMIT
    assert reconfiguration_case(raw).max_steps == LIMIT
    assert reconfiguration_case(_example("reconfiguration_static")).max_steps == DEFAULT_MAX_STEPS


def test_a_campaign_hands_its_max_steps_to_every_batch(monkeypatch):
    seen = []
    real = C.simulate_batch

    def spy(*args, **kwargs):
        seen.append(kwargs.get("max_steps"))
        return real(*args, **kwargs)

    monkeypatch.setattr(C, "simulate_batch", spy)
    d = {"controller": {"law": "pd+"}, "simulation": {"t_final": 0.5, "solver": "RK4", "max_steps": LIMIT},
         "campaign": {"runs": 8, "q": "uniform", "w": "normal", "record": [1]}}
    res = run_campaign(d, progress=False)
    assert res.spec.max_steps == LIMIT and res.trajectories[1]["t"][-1] == pytest.approx(0.5)
    chunk_calls = [m for m in seen if m is not None]
    assert chunk_calls and set(chunk_calls) == {LIMIT}  # every chunk and the recorded run (the warm-up: 1 step)
    with pytest.raises(ToolboxInputError) as exc:
        run_campaign(dict(d, simulation={"t_final": 0.5, "solver": "RK4", "max_steps": 49}), progress=False)
    assert exc.value.field == "simulation.max_steps" and "= 50 steps" in exc.value.problem


def test_a_relative_orbit_file_and_simulate_relative_state_the_same_estimate():
    """Both estimate an adaptive orbit at one step per 10 s and say so; only the key to raise differs."""
    raw = copy.deepcopy(_example("relative_orbit_leader_orbit"))
    raw["simulation"]["t_final"] = 1e9
    with pytest.raises(ToolboxInputError) as file_err:
        simulate_any(raw)
    py_err, _ = _refused(_relative, 1e9, None, DEFAULT_MAX_STEPS)
    assert file_err.value.field == "simulation.max_steps" and py_err.field == "max_steps"
    estimate = file_err.value.problem.split(";")[0]
    assert estimate == py_err.problem.split(";")[0]
    assert f"one step per {ADAPTIVE_S_PER_STEP:g} s" in estimate and f"{1e9 / ADAPTIVE_S_PER_STEP:.3g} steps" in estimate
