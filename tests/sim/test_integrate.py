"""The shared fixed-step loops of toolbox.sim.integrate and the models plugged into them.

* RK4 on known ODEs: fourth order (error ratio ~16 on halving dt), exact stage times (Simpson's
  rule is exact for a cubic), records, and the interpreter twin giving the same numbers;
* the hybrid (t, j) loop on a clock with a reset: every termination cause, check_solution;
* every compiled hybrid model (hybrid PD+, hybrid sliding, supervisor, hybrid output feedback,
  the Section 6.3.1 formation, the hybrid pointing loop): check_solution accepts the solution,
  and the causes mean the same thing in each (jspan before a jump beyond jmax, tspan at t_final);
* the compiled entry points are loaded from Numba's disk cache by a fresh process.
"""

import copy
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec
from toolbox.sim.hybrid import HybridSystem, Termination, check_solution, fixed_step_solution
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.integrate import (
    Cause,
    hybrid_rk4_run,
    no_projection,
    python_hybrid_rk4_run,
    python_rk4_run,
    rk4_run,
)
from toolbox.sim.noise import MeasurementNoise

# ---------------------------------------------------------------------------
# RK4 on known ODEs
# ---------------------------------------------------------------------------
@njit(cache=True)
def _oscillator(t, x, k, stage, P):
    dx = np.empty(2)
    dx[0] = P[0] * x[1]
    dx[1] = -P[0] * x[0]
    return dx, x[0:1].copy()


@njit(cache=True)
def _oscillator_run(x0, dt, n, rec):
    return rk4_run(_oscillator, x0, 0.0, dt, n, rec, (1.0,), 1)


@njit(cache=True)
def _cubic(t, x, k, stage, P):
    dx = np.empty(1)
    dx[0] = 4.0 * t**3
    return dx, np.empty(0)


@njit(cache=True)
def _cubic_run(dt, n):
    return rk4_run(_cubic, np.zeros(1), 0.0, dt, n, 1, (0.0,), 0)


def test_rk4_is_fourth_order():
    """x'' = -x from (1, 0): the error at t = 2 falls 16-fold per halving of dt."""
    errs = []
    for n in (20, 40, 80):
        T, X, _ = _oscillator_run(np.array([1.0, 0.0]), 2.0 / n, n, n)
        assert T[-1] == pytest.approx(2.0, abs=1e-14)
        errs.append(np.hypot(X[-1, 0] - np.cos(2.0), X[-1, 1] + np.sin(2.0)))
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 15.0 < r1 < 17.0 and 15.0 < r2 < 17.0, (r1, r2)


def test_rk4_stage_times_make_it_exact_for_a_cubic_in_t():
    """x' = 4 t^3: RK4 is Simpson's rule, exact for cubics, only with stages at t, t + dt/2, t + dt."""
    T, X, A = _cubic_run(0.1, 10)
    assert A.shape == (11, 0)
    assert np.allclose(X[:, 0], T**4, rtol=0.0, atol=1e-14)


def test_records_every_rec_steps_and_the_last():
    T, X, A = _oscillator_run(np.array([1.0, 0.0]), 0.1, 10, 3)
    assert np.allclose(T, [0.0, 0.3, 0.6, 0.9, 1.0], rtol=0.0, atol=1e-15)
    assert np.array_equal(A[:, 0], X[:, 0])  # the output row is the flow's aux at each recorded sample


def test_interpreter_twin_gives_the_same_numbers():
    def flow(t, x, k, stage, P):
        return np.array([P[0] * x[1], -P[0] * x[0]]), x[0:1].copy()

    a = _oscillator_run(np.array([1.0, 0.0]), 0.05, 40, 7)
    b = python_rk4_run(flow, np.array([1.0, 0.0]), 0.0, 0.05, 40, 7, (1.0,), 1)
    for u, v in zip(a, b):
        assert np.array_equal(u, v)


# ---------------------------------------------------------------------------
# the hybrid loop on a clock: x' = 1 on C, reset x -> x - 1 on D = {x >= 1}
# P[0]: 0 plain, 1 the reset keeps x in D (Zeno), 2 D empty and C = {x <= 1.02}, 3 the flow blows up
# ---------------------------------------------------------------------------
@njit(cache=True)
def _clock_flow(t, x, k, stage, P):
    dx = np.ones(1)
    if P[0] == 3 and t > 0.5:
        dx[0] = np.inf
    return dx, np.empty(0)


@njit(cache=True)
def _clock_jump_distance(t, x, k, P):
    d = np.empty(1)
    d[0] = 1.0 - x[0] if P[0] != 2 else 1.0
    return d


@njit(cache=True)
def _clock_flow_distance(t, x, k, P):
    d = np.empty(1)
    d[0] = 1.02 - x[0] if P[0] == 2 else 1.0 - x[0]
    return d


@njit(cache=True)
def _clock_jump(t, x, k, P, tol):
    xp = x.copy()
    if P[0] != 1:
        xp[0] = x[0] - 1.0
    return xp, 7


@njit(cache=True)
def _clock_run(mode, n, jmax, zeno_n):
    return hybrid_rk4_run(_clock_flow, _clock_jump_distance, _clock_flow_distance, _clock_jump, no_projection,
                          np.zeros(1), 0.0, 0.25, n, 1, (mode,), 0, 1e-10, jmax, zeno_n, 100)


class _Clock(HybridSystem):
    def flow_map(self, t, x):
        return np.ones(1)

    def jump_map(self, t, x):
        return np.asarray(x, float) - 1.0

    def jump_distance(self, t, x):
        return np.array([1.0 - x[0]])

    def flow_distance(self, t, x):
        return np.array([1.0 - x[0]])


def _clock_solution(mode, n=10, jmax=100, zeno_n=100):
    T, JJ, X, A, C, cause, kend = _clock_run(mode, n, jmax, zeno_n)
    sol = fixed_step_solution(T, JJ, X, cause, t_final=n * 0.25, dt=0.25, n=n, k_end=kend, jmax=jmax, jcap=100,
                              zeno_jumps=zeno_n)
    return sol, C


def test_clock_resets_on_the_grid_and_passes_check_solution():
    sol, C = _clock_solution(0)
    assert sol.termination is Termination.TSPAN and sol.t[-1] == 2.5
    assert list(sol.jump_times) == [1.0, 2.0] and list(C[sol.jump_index]) == [7, 7]
    assert np.array_equal(sol.x[sol.jump_index, 0], [0.0, 0.0])
    chk = check_solution(_Clock(), sol)
    assert chk.ok, chk.violations
    assert chk.n_jumps == 2


def test_clock_termination_causes():
    sol, _ = _clock_solution(0, jmax=1)  # the second reset would exceed jmax: stop before it
    assert sol.termination is Termination.JSPAN and sol.jumps == 1 and sol.t[-1] == 2.0
    sol, _ = _clock_solution(1, zeno_n=5)  # the reset leaves x in D: 5 jumps at t = 1, then stop
    assert sol.termination is Termination.ZENO and sol.jumps == 5 and np.all(sol.jump_times == 1.0)
    sol, _ = _clock_solution(2)  # D empty, C = {x <= 1.02}: leaves C at t = 1.25
    assert sol.termination is Termination.OUTSIDE and sol.t[-1] == 1.25 and sol.jumps == 0
    sol, _ = _clock_solution(3)  # non-finite flow after t = 0.5
    assert sol.termination is Termination.NONFINITE and np.all(np.isfinite(sol.x))
    assert "reduce dt" in sol.message


@pytest.mark.parametrize("mode, jmax, zeno_n", [(0, 100, 100), (0, 1, 100), (1, 100, 5), (2, 100, 100), (3, 100, 100)])
def test_interpreted_hybrid_loop_gives_the_compiled_numbers(mode, jmax, zeno_n):
    """python_hybrid_rk4_run (the loop source run by the interpreter) against the compiled loop, every cause."""
    a = _clock_run(mode, 10, jmax, zeno_n)
    with np.errstate(invalid="ignore"):
        b = python_hybrid_rk4_run(_clock_flow.py_func, _clock_jump_distance.py_func, _clock_flow_distance.py_func,
                                  _clock_jump.py_func, no_projection, np.zeros(1), 0.0, 0.25, 10, 1, (mode,), 0,
                                  1e-10, jmax, zeno_n, 100)
    for u, v in zip(a, b):
        assert np.array_equal(u, v)


def test_generic_hybrid_system_on_the_shared_loop():
    """simulate_hybrid(solver="RK4") of a Python HybridSystem: the compiled clock's samples, jumps and cause."""
    from toolbox.sim.hybrid import simulate_hybrid

    ref, _ = _clock_solution(0)
    sol = simulate_hybrid(_Clock(), [0.0], (0.0, 2.5), solver="RK4", dt=0.25)
    assert sol.termination is ref.termination is Termination.TSPAN
    assert np.array_equal(sol.t, ref.t) and np.array_equal(sol.j, ref.j) and np.array_equal(sol.x, ref.x)
    assert check_solution(_Clock(), sol).ok
    # j0 and jmax: jspan = (3, 4) allows one jump, counted from j0
    sol = simulate_hybrid(_Clock(), [0.0], (0.0, 2.5), (3, 4), solver="RK4", dt=0.25)
    assert sol.termination is Termination.JSPAN and sol.j[0] == 3 and sol.j[-1] == 4 and sol.t[-1] == 2.0


def test_termination_mirrors_the_cause_enum():
    assert [m.name for m in Termination] == [c.name for c in Cause]
    for c in Cause:
        assert Termination.from_cause(int(c)).cause is c


# ---------------------------------------------------------------------------
# every compiled hybrid model
# ---------------------------------------------------------------------------
Q_FAR = [-0.5, 0.8660254037844386, 0.0, 0.0]  # eta~ = -0.5: with h0 = +1 every Chapter 4 law jumps at t0


def _attitude(name, **kw):
    h0 = None if name == "supervisor" else 1
    return simulate_hybrid_attitude(RigidBody(), law_spec(name), Q_FAR, [0.05, -0.02, 0.01], 5.0, h0=h0,
                                    noise=MeasurementNoise(seed=3), **kw)


@pytest.mark.parametrize("name", ["hybrid-pd+", "hybrid-sliding", "hybrid-output-feedback"])
def test_attitude_hybrid_loops(name):
    tr = _attitude(name)
    assert tr.termination is Termination.TSPAN and tr.t[-1] == 5.0
    assert tr.jumps >= 1 and tr.jump_times[0] == 0.0
    chk = check_solution(tr.system, tr.solution)
    assert chk.ok, chk.violations
    tr = _attitude(name, jmax=0)
    assert tr.termination is Termination.JSPAN and tr.jumps == 0 and tr.t[-1] == 0.0


def test_supervisor_loop():
    # eta~ = -0.5 starts in region 1; the rate drives eta~ across a hysteresis edge within 40 s
    tr = simulate_hybrid_attitude(RigidBody(), law_spec("supervisor"), Q_FAR, [0.3, 0.0, 0.0], 40.0,
                                  noise=MeasurementNoise(seed=3))
    assert tr.termination is Termination.TSPAN
    assert tr.jumps >= 1 and set(tr.jump_kinds) <= {"mode-up", "mode-down"}
    chk = check_solution(tr.system, tr.solution)
    assert chk.ok, chk.violations


def _formation(**kw):
    from toolbox.formation.rotational import (
        FormationAttitudeSystem,
        HybridSyncGains,
        simulate_formation_attitude,
    )
    from toolbox.formation.sync import chapter6_reference

    b = RigidBody()
    sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference())
    qr = np.array([-0.866, 0.5, 0.0, 0.0]) / np.linalg.norm([-0.866, 0.5, 0.0, 0.0])
    return simulate_formation_attitude(sysm, 0.5 * np.ones(4), [0.8, -0.2, 0.05], qr, [0.8, -0.2, 1.0], 5.0,
                                       h_f0=1, noise=MeasurementNoise(seed=0), check=False, **kw)


def test_formation_rotational_loop():
    run = _formation()
    sol = run.solution
    assert sol.termination is Termination.TSPAN and sol.t[-1] == pytest.approx(5.0, abs=1e-12)
    assert sol.jumps >= 1 and sol.jump_times[0] == 0.0  # h_f0 = +1 against eta~_f < 0
    chk = check_solution(run.system, sol)
    assert chk.ok, chk.violations
    sol = _formation(jmax=0).solution
    assert sol.termination is Termination.JSPAN and sol.jumps == 0 and sol.t[-1] == 0.0


def test_a_blown_up_state_is_nonfinite_in_every_loop():
    """A rate of 1e155 rad/s overflows w x J w: each loop stops at the first non-finite step start."""
    from toolbox.errors import SimulationError
    from toolbox.formation.rotational import (
        FormationAttitudeSystem,
        HybridSyncGains,
        simulate_formation_attitude,
    )
    from toolbox.formation.sync import chapter6_reference

    for name in ("hybrid-pd+", "hybrid-sliding", "supervisor", "hybrid-output-feedback"):
        tr = simulate_hybrid_attitude(RigidBody(), law_spec(name), [1, 0, 0, 0], [1e155, 1e155, 0.0], 1.0,
                                      solver="RK4")
        assert tr.termination is Termination.NONFINITE and np.all(np.isfinite(tr.x)), name
        assert tr.t[-1] < 1.0
    b = RigidBody()
    sysm = FormationAttitudeSystem(b, b, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference())
    with pytest.raises(SimulationError, match="non-finite"):
        simulate_formation_attitude(sysm, [1, 0, 0, 0], [1e155, 1e155, 0.0], [1, 0, 0, 0], [0, 0, 0], 1.0,
                                    solver="RK4")


def _pointing(**kw):
    from toolbox.guidance.pointing import case_from_dict, simulate_pointing

    q = np.array([0.9437, 0.1277, 0.1449, -0.2685])
    q = (q / np.linalg.norm(q)).tolist()
    w = [1.745e-2, -3.491e-2, 0.873e-2]
    raw = {
        "kind": "pointing",
        "reference": {"type": "target", "lon": 0.0, "lat": 0.0},
        "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 79.0},
        "leader": {"q": q, "w": w},
        "follower": {"p": [0.0, -100.0, 0.0], "p_d": [0.0, -1000.0, 500.0], "q": q, "w": w},
        "controller": {"attitude_law": "hybrid-formation", "kq": 5.0, "kw": 10.0, "gamma": 1.0, "sigma": 0.1,
                       "kp_translation": 0.5, "kd_translation": 0.5, "equilibrium": "-"},
        "noise": {"seed": 1},
        "simulation": {"t_final": 5.0, "sample": 1.0, "dt": 0.01},
    }
    case, opts = case_from_dict(copy.deepcopy(raw))
    opts.update(kw)
    return simulate_pointing(case, opts.pop("t_final"), **opts)


def test_pointing_hybrid_loop():
    tr = _pointing()
    sol = tr.hybrid
    assert sol.termination is Termination.TSPAN and sol.t[-1] == pytest.approx(5.0, abs=1e-12)
    assert sol.jumps >= 1 and sol.jump_times[0] == 0.0  # equilibrium "-" against eta~ > 0
    chk = tr.check()
    assert chk.ok, chk.violations
    sol = _pointing(jmax=0).hybrid
    assert sol.termination is Termination.JSPAN and sol.jumps == 0 and sol.t[-1] == 0.0


# ---------------------------------------------------------------------------
# Numba's disk cache
# ---------------------------------------------------------------------------
_CACHE_PROBE = """
import numpy as np
from toolbox.attitude.dynamics import RigidBody
from toolbox.control import hybrid_kernels
from toolbox.control.hybrid import law_spec
from toolbox.sim.engine import attitude_rk4 as _rk4_run
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.simulate import ClosedLoop, simulate
simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-pd+"), [1, 0, 0, 0], [0, 0, 0], 0.1,
                         noise=MeasurementNoise(seed=1))
simulate(ClosedLoop(noise=MeasurementNoise(seed=1)), [1, 0, 0, 0], [0, 0, 0], 0.1)
for f in (hybrid_kernels.hybrid_rk4, _rk4_run):
    print(f.__name__, sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))
"""


@pytest.mark.slow
def test_entry_points_load_from_the_disk_cache_in_a_fresh_process():
    """No function object crosses a compiled call boundary: a second process compiles nothing."""
    for _ in range(2):  # the first run may populate the cache
        out = subprocess.run([sys.executable, "-c", _CACHE_PROBE], capture_output=True, text=True, check=True)
    lines = [ln.split() for ln in out.stdout.strip().splitlines()]
    assert len(lines) == 2
    for name, hits, misses in lines:
        assert int(hits) >= 1 and int(misses) == 0, (name, hits, misses)


# not disk-cached: the flow's signatures are then the ones the loop typed in this process
@njit
def _stage_probe(t, x, k, stage, P):
    dx = np.empty(1)
    dx[0] = P[0] * t + stage
    return dx, np.empty(0)


@njit
def _stage_probe_run(dt, n):
    return rk4_run(_stage_probe, np.zeros(1), 0.0, dt, n, 1, (1.0,), 0)


def test_model_flows_compile_once_for_all_four_stages():
    """The loops pass the RK4 stage as a run-time int64: one compiled flow, not one per literal stage
    (each literal 0..3 was a compilation of its own, 4-5 s for the pointing model on a fresh clone)."""
    _stage_probe_run(0.1, 3)
    sigs = [str(s) for s in _stage_probe.signatures]
    assert len(sigs) == 1 and "Literal" not in sigs[0], sigs
