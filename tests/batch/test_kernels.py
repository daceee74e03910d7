"""Batched kernels against the single-run simulator (toolbox.sim.simulate)."""

import numpy as np
import pytest

from toolbox.batch import simulate_batch
from toolbox.batch.distributions import initial_states
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, SlidingGains
from toolbox.control.law import Controller
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

LOOPS = {
    "pd+": ClosedLoop(),
    "pd+exp": ClosedLoop(controller=Controller("pd+exp", ExpGains())),
    "pd+nonlinear": ClosedLoop(controller=Controller("pd+nonlinear", NonlinearGains(
        alpha=GainFunction("log", 1.0), beta=GainFunction("power", 1.0, a=2.0), nu=DecayFunction("cos-tanh", 1.0)))),
    "sliding": ClosedLoop(controller=Controller("sliding", SlidingGains())),
    "pd+ tracking": ClosedLoop(reference=Reference.sinusoid(scale=0.1)),
}
F = ("J_p", "J_q", "J_w")


@pytest.fixture(scope="module")
def states():
    # seeded random initial states, sd stepped 0.01 -> 0.8 rad/s
    return initial_states(seed=7, start=0, stop=300, runs=300, q_kind="uniform", w_sd=(0.01, 0.8))


@pytest.mark.parametrize("name", list(LOOPS))
def test_matches_single_run_rk4(name, states):
    """Same RK4 arithmetic as toolbox.sim.engine: functionals agree to 1e-12 relative."""
    loop = LOOPS[name]
    idx = [0, 1, 77, 299]
    r = simulate_batch(loop, states["q0"], states["w0"], 10.0, dt=0.01, record=[77])
    for i in idx:
        tr = simulate(loop, states["q0"][i], states["w0"][i], 10.0, solver="RK4", dt=0.01)
        assert r.sign[i] == tr.sign
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(tr, f), rel=1e-12, abs=0)
    tr = simulate(loop, states["q0"][77], states["w0"][77], 10.0, solver="RK4", dt=0.01)
    rec = r.trajectories[77]
    np.testing.assert_allclose(rec["x"], tr.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec["tau"], tr.tau, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rec["t"], tr.t)


def test_matches_adaptive_solvers(states):
    """RK4 at dt = 0.01 against RK45 at rtol = atol = 1e-9 (thesis ODE45) to 1e-6 relative,
    and against DOP853 at 1e-12 to 1e-8 (the RK4 global error, O(dt^4), is ~1e-11 here)."""
    loop = LOOPS["pd+"]
    r = simulate_batch(loop, states["q0"][:4], states["w0"][:4], 30.0, dt=0.01)
    for i in range(4):
        a = simulate(loop, states["q0"][i], states["w0"][i], 30.0, solver="RK45")
        b = simulate(loop, states["q0"][i], states["w0"][i], 30.0, solver="DOP853", rtol=1e-12, atol=1e-12)
        for f in F:
            assert getattr(r, f)[i] == pytest.approx(getattr(a, f), rel=1e-6)
            assert getattr(r, f)[i] == pytest.approx(getattr(b, f), rel=1e-8)


def test_both_equilibria_and_block_independence(states):
    """A run's result does not depend on the other runs in its block or on padding."""
    loop = LOOPS["pd+"]
    full = simulate_batch(loop, states["q0"], states["w0"], 5.0, sign="+")
    part = simulate_batch(loop, states["q0"][100:103], states["w0"][100:103], 5.0, sign="+")
    np.testing.assert_array_equal(full.J_p[100:103], part.J_p)
    minus = simulate_batch(loop, states["q0"][:3], states["w0"][:3], 5.0, sign="-")
    assert np.all(minus.sign == -1) and not np.array_equal(minus.J_p, full.J_p[:3])


def test_lyapunov_decreases_along_batched_trajectory(states):
    """V of (B.10) is nonincreasing along a recorded batched PD+ run (analytic property)."""
    loop = LOOPS["pd+"]
    r = simulate_batch(loop, states["q0"][:2], states["w0"][:2], 20.0, record=[1], record_every=10)
    from toolbox.sim.trajectory import Trajectory

    rec = r.trajectories[1]
    V, _ = loop.lyapunov(Trajectory(t=rec["t"], x=rec["x"], tau=rec["tau"], sign=rec["sign"]))
    assert np.all(np.diff(V) <= 1e-12)


def test_every_kernel_option_is_in_numbas_cache_key():
    """Numba keys its on-disk cache on a kernel's bytecode and the contents of its closure, not on its
    globals or njit options.  The per-lane loads and the right-hand side reach run_block as globals, so
    every option must also sit in the closure: two kernels that differ in one option and shared a
    closure would load each other's machine code from the cache in a later process."""
    import pickle

    from toolbox.batch import _kernels as K

    base = dict(law=0, codes=(5, 5, 5), track=False, diag=True)
    variants = [{}, {"noise": K.NOISE_ARRAY}, {"noise": K.NOISE_STREAM}, {"noise": K.NOISE_BOX},
                {"gains": K.GAINS_LAW}, {"gains": K.GAINS_ALL}, {"gains": K.GAINS_ALL, "sat": False},
                {"sat": False}, {"hyb": K.HYB_PD}, {"record": True}, {"track": True}, {"law": 1},
                {"codes": (0, 0, 5)}, {"fastmath": frozenset({"nnan"})}, {"J": np.diag([4.0, 4.33, 3.664])}]
    closures = []
    for v in variants:
        run_block, _ = K.get_kernels(**{**base, **v})  # (no compilation: Numba compiles at the first call)
        closures.append(pickle.dumps(tuple(c.cell_contents for c in run_block.py_func.__closure__)))
    assert len(set(closures)) == len(variants)
