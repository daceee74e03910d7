"""Per-run gains and the in-kernel design metrics of simulate_batch."""

import math

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.batch import HybridLoop, simulate_batch
from toolbox.batch.distributions import initial_states
from toolbox.control.gains import DecayFunction, GainFunction, NonlinearGains, PDPlusGains, SlidingGains
from toolbox.control.hybrid import law_spec
from toolbox.control.law import Controller
from toolbox.errors import ToolboxInputError
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.sim.reference import Reference
from toolbox.sim.simulate import ClosedLoop, simulate

FIELDS = ("J_p", "J_q", "J_w", "q_f", "w_f", "peak_torque", "peak_torque_axis", "settling_time")
T = 10.0
#: long enough for most runs to settle to 1 deg
TM = 30.0


def _nonlinear(kp, kd):
    return NonlinearGains(kp=kp, kd=kd, alpha=GainFunction("log", 1.0), beta=GainFunction("power", 1.0, a=2.0),
                          nu=DecayFunction("cos-tanh", 1.0))


# law -> builder of a loop from (gain scale g, torque limit)
BUILD = {
    "pd+": lambda g, lim: ClosedLoop(controller=Controller("pd+", PDPlusGains(g, 2.0 * g), torque_limit=lim)),
    "pd+nonlinear": lambda g, lim: ClosedLoop(controller=Controller("pd+nonlinear", _nonlinear(g, 1.5 * g),
                                                                    torque_limit=lim)),
    "sliding": lambda g, lim: ClosedLoop(controller=Controller("sliding", SlidingGains(g, 2.0 * g, 0.5 * g),
                                                               torque_limit=lim)),
    "hybrid-pd+": lambda g, lim: HybridLoop(law=law_spec("hybrid-pd+", {"kp": g, "kd": 2.0 * g, "sigma": 0.1},
                                                         torque_limit=lim)),
}


def _p(loop):
    return (loop.packed() if isinstance(loop, HybridLoop) else loop.controller.packed())[1]


@pytest.fixture(scope="module")
def states():
    st = initial_states(seed=5, start=0, stop=12, runs=12, q_kind="uniform", w_sd=(0.05, 0.6))
    q0, w0 = st["q0"].copy(), st["w0"].copy()
    # run 0 starts inside the 1 deg settling cone and at rest: settling time 0
    q0[0] = [math.cos(0.001), math.sin(0.001), 0.0, 0.0]
    w0[0] = 0.0
    return q0, w0


def _assert_runs_equal(a, b, ia, ib):
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f)[ia], getattr(b, f)[ib], err_msg=f)
    if a.jumps is not None:
        np.testing.assert_array_equal(a.jumps[ia], b.jumps[ib])
        np.testing.assert_array_equal(a.h_f[ia], b.h_f[ib])


#: a continuous law without and with the saturation compiled in, the sliding law and a hybrid law; each
#: case compiles two kernels on a fresh clone, and the row plumbing is the same for every law
#: (``test_distinct_rows_equal_single_gain_runs`` and the metrics tests cover the other laws)
SHARED_CASES = [("pd+", math.inf), ("sliding", 0.3), ("hybrid-pd+", 0.3)]
UNIFORM, MIXED, NONE = (0.3,) * 4, (0.2, math.inf, 0.5, 1.0), (math.inf,) * 4


@pytest.mark.parametrize("name, lim", SHARED_CASES)
def test_shared_rows_are_bit_identical(name, lim, states):
    """gains = the shared p on every row reproduces the shared-gain kernel bit for bit."""
    q0, w0 = states
    loop = BUILD[name](1.0, lim)
    ref = simulate_batch(loop, q0, w0, T)
    per = simulate_batch(loop, q0, w0, T, gains=np.tile(_p(loop), (len(q0), 1)))
    _assert_runs_equal(per, ref, slice(None), slice(None))


@pytest.mark.parametrize("name, limits", [("pd+", NONE), ("pd+", UNIFORM), ("sliding", UNIFORM), ("pd+", MIXED),
                                          ("hybrid-pd+", UNIFORM), ("hybrid-pd+", MIXED)])
def test_distinct_rows_equal_single_gain_runs(name, limits, states):
    """Run i with gain row i equals simulate_batch of that gain alone (saturation p[9] included:
    one limit shared by every run, the kernel's shared-limit path, and limits that differ per run,
    with and without a limit mixed in one batch)."""
    q0, w0 = states
    scales = (0.5, 1.0, 2.0, 3.0)
    loops = [BUILD[name](g, lim) for g, lim in zip(scales, limits)]
    idx = np.arange(len(q0)) % 4
    G = np.array([_p(loops[j]) for j in idx])
    per = simulate_batch(loops[1], q0, w0, T, gains=G)
    for i in range(len(q0)):
        alone = simulate_batch(loops[idx[i]], q0[i:i + 1], w0[i:i + 1], T)
        _assert_runs_equal(per, alone, i, 0)
    # the gains matter: the rows with different gains give different results
    assert len(set(per.J_p[1:5])) == 4
    if limits[0] < math.inf:
        assert per.peak_torque_axis[4] <= limits[0] + 1e-15  # run 4 has row 0 and its limit


def test_recorded_trajectory_uses_the_run_gains(states):
    q0, w0 = states
    loops = [BUILD["pd+"](g, 0.4) for g in (0.5, 2.0)]
    G = np.array([_p(loops[i % 2]) for i in range(len(q0))])
    per = simulate_batch(loops[0], q0, w0, T, gains=G, record=[3])
    alone = simulate_batch(loops[1], q0[3:4], w0[3:4], T, record=[0])
    np.testing.assert_array_equal(per.trajectories[3]["x"], alone.trajectories[0]["x"])
    np.testing.assert_array_equal(per.trajectories[3]["tau"], alone.trajectories[0]["tau"])


@pytest.mark.parametrize("gains, problem", [
    (np.zeros((3, 10)), "shape"),
    (np.ones((12, 9)), "shape"),
    (np.full((12, 10), np.nan), "finite"),
    (np.column_stack([np.ones((12, 9)), np.zeros(12)]), "torque limit"),
    (np.column_stack([np.ones((12, 9)), np.full(12, -np.inf)]), "torque limit"),
])
def test_bad_gains_raise(gains, problem, states):
    q0, w0 = states
    with pytest.raises(ToolboxInputError, match=problem) as e:
        simulate_batch(ClosedLoop(), q0, w0, 1.0, gains=gains)
    assert e.value.field == "gains"


@pytest.mark.parametrize("settle", [0.0, -1.0, 180.0, np.nan, np.inf, "x"])
def test_bad_settle_deg_raises(settle, states):
    q0, w0 = states
    with pytest.raises(ToolboxInputError) as e:
        simulate_batch(ClosedLoop(), q0, w0, 1.0, settle_deg=settle)
    assert e.value.field == "settle_deg"


def _metrics(t, q, qd, tau, settle_deg):
    """The design metrics in NumPy from a recorded trajectory (one sample per grid time)."""
    eta = np.abs(np.sum(qd * q, axis=1))  # eta~ of conj(q_d) (x) q
    ang = np.degrees(2.0 * np.arccos(np.minimum(eta, 1.0)))
    out = np.flatnonzero(ang > settle_deg)
    if len(out) == 0:
        ts = 0.0
    elif out[-1] == len(t) - 1:
        ts = math.inf
    else:
        ts = t[out[-1] + 1]
    return np.max(np.linalg.norm(tau, axis=1)), np.max(np.abs(tau)), ts


CONT = {
    "pd+": ClosedLoop(),
    "pd+ saturated": ClosedLoop(controller=Controller("pd+", PDPlusGains(1.0, 2.0), torque_limit=0.15)),
    "pd+nonlinear": BUILD["pd+nonlinear"](1.0, math.inf),
    "sliding": ClosedLoop(controller=Controller("sliding", SlidingGains())),
    "pd+ tracking": ClosedLoop(reference=Reference.sinusoid(scale=0.1)),
}


@pytest.mark.parametrize("name", list(CONT))
@pytest.mark.parametrize("settle", [1.0, 5.0])
def test_metrics_match_single_run_trajectory(name, settle, states):
    q0, w0 = states
    loop = CONT[name]
    dt = 0.01
    r = simulate_batch(loop, q0, w0, TM, dt=dt, settle_deg=settle)
    kinds = set()
    for i in range(len(q0)):
        tr = simulate(loop, q0[i], w0[i], TM, solver="RK4", dt=dt)
        pk, pa, ts = _metrics(tr.t, tr.x[:, 0:4], tr.x[:, 7:11], tr.tau, settle)
        assert r.peak_torque[i] == pytest.approx(pk, rel=1e-12, abs=0)
        assert r.peak_torque_axis[i] == pytest.approx(pa, rel=1e-12, abs=0)
        assert r.settling_time[i] == ts
        kinds.add("zero" if ts == 0 else ("inf" if ts == math.inf else "finite"))
    assert "finite" in kinds
    if name != "pd+ tracking":
        assert "zero" in kinds  # run 0 starts settled
    if name == "pd+ saturated":
        assert np.all(r.peak_torque_axis <= 0.15) and np.max(r.peak_torque_axis) == 0.15


@pytest.mark.parametrize("lim", [math.inf, 0.2])
def test_hybrid_metrics_match_single_run_trajectory(lim, states):
    """Hybrid PD+ (4.9)-(4.11): the applied torque is the post-jump one (the pre-jump sample
    of the hybrid time domain is never applied over a step)."""
    q0, w0 = states
    body = RigidBody()
    spec = law_spec("hybrid-pd+", {"kp": 1.0, "kd": 2.0, "sigma": 0.4}, torque_limit=lim)
    r = simulate_batch(HybridLoop(body=body, law=spec), q0, w0, TM, dt=0.01, sign="+")
    jumped = 0
    for i in range(len(q0)):
        tr = simulate_hybrid_attitude(body, spec, q0[i], w0[i], TM, solver="RK4", dt=0.01, h0=1)
        assert r.jumps[i] == tr.jumps
        last = np.r_[tr.t[1:] != tr.t[:-1], True]  # the last sample at each grid time
        pk, pa, ts = _metrics(tr.t[last], tr.x[last, 0:4], tr.x[last, 7:11], tr.tau[last], 1.0)
        assert r.peak_torque[i] == pytest.approx(pk, rel=1e-12, abs=0)
        assert r.peak_torque_axis[i] == pytest.approx(pa, rel=1e-12, abs=0)
        assert r.settling_time[i] == ts
        jumped += tr.jumps > 0
    assert jumped >= 1
