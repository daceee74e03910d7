"""Section 6.2: Theorems 6.1/6.2 (two rigid bodies)."""

import numpy as np
import pytest

from toolbox.control.gains import PDPlusGains, SlidingGains
from toolbox.formation.sync import SyncLoop, b254_weight, simulate_sync
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.reference import Reference

QL = np.array([-0.3772, -0.4329, 0.6645, 0.4783]) / np.linalg.norm([-0.3772, -0.4329, 0.6645, 0.4783])
QF = 0.5 * np.ones(4)
WL, WF = [0.1, -0.3, 0.2], [0.2, -0.3, 0.1]
TABLE_6_2_DIST = Disturbance(amplitude=[0.02, -0.04, 0.025], frequency=[0.005, 0.005, 0.01], phase=[0, np.pi / 2, 0])


def _rand_q(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_theorem_6_1_sync_errors_converge(seed):
    rng = np.random.default_rng(seed)
    ref = Reference(q_d0=_rand_q(rng), amplitude=[0.01, 0.02, -0.01], frequency=[0.05, 0.1, 0.02], phase=[0, 1, 2])
    loop = SyncLoop(reference=ref)
    tr = simulate_sync(loop, _rand_q(rng), rng.normal(size=3) * 0.2, _rand_q(rng), rng.normal(size=3) * 0.2, 80.0,
                       n_samples=401)
    qe, we = tr.sync_error()
    # (6.1)-(6.2): eps of q_l^* (x) q_f -> 0 and omega_f - R omega_l -> 0 (to well below 1e-4)
    assert np.linalg.norm(qe[-1, 1:4]) < 1e-4
    assert np.linalg.norm(we[-1]) < 1e-4
    assert np.linalg.norm(qe[0, 1:4]) > 1e-2  # the test starts out of sync


def test_alternative_reference_6_3_6_4():
    qr = np.array([np.cos(0.3), np.sin(0.3), 0.0, 0.0])
    rel = Reference(q_d0=qr, amplitude=[0.0, 0.01, 0.0], frequency=[0.0, 0.05, 0.0], phase=[0.0, 0.0, 0.0])
    tr = simulate_sync(SyncLoop(relative_reference=rel), QL, WL, QF, WF, 80.0, n_samples=401)
    qe, we = tr.sync_error()
    assert np.linalg.norm(qe[-1, 1:4]) < 1e-4 and np.linalg.norm(we[-1]) < 1e-4


def test_b254_nonincreasing_theorem_6_2():
    """(B.254) along the disturbance-free Theorem 6.2 loop (thesis gains: weight c = 1 suffices)."""
    lg = fg = SlidingGains(1.0, 2.0, 1.0)
    assert b254_weight(lg, fg) == pytest.approx(1.0)
    loop = SyncLoop(law="sliding", leader_gains=lg, follower_gains=fg)
    tr = simulate_sync(loop, QL, WL, QF, WF, 40.0, n_samples=4001)
    V = tr.lyapunov_b254(1.0)
    assert np.max(np.diff(V)) <= 1e-10 * V[0]
    assert V[-1] < 1e-6 * V[0]


def test_table_6_1_tracking_reference_value():
    """Table 6.1 tracking row: thesis J_q = 10.158, J_p = 0.884; tolerance 0.5%."""
    tr = simulate_sync(SyncLoop(follower_mode="track"), QL, WL, QF, WF, 100.0, n_samples=201)
    f = tr.functionals()
    assert f["J_q"] == pytest.approx(10.158, rel=5e-3)
    assert f["J_p"] == pytest.approx(0.884, rel=5e-3)


def test_table_6_1_sync_unrotated_reference_value():
    """Table 6.1 synchronizing row (8.302, 0.977) is matched by (6.6) with k_fd e_lw unrotated; 0.5%."""
    tr = simulate_sync(SyncLoop(rotate_coupling=False), QL, WL, QF, WF, 100.0, n_samples=201)
    f = tr.functionals()
    assert f["J_q"] == pytest.approx(8.302, rel=5e-3)
    assert f["J_p"] == pytest.approx(0.977, rel=5e-3)


@pytest.mark.slow
def test_table_6_2_sync_beats_tracking_over_one_orbit():
    """Leader disturbance of Table 6.2 (unknown to the leader's (3.15)): J_q(sync) < J_q(track) over one orbit."""
    res = {}
    for mode in ("sync", "track"):
        loop = SyncLoop(follower_mode=mode, leader_disturbance=TABLE_6_2_DIST)
        res[mode] = simulate_sync(loop, QL, WL, QF, WF, 5928.0, n_samples=201).functionals()["J_q"]
    # measured: sync 9.84, track 42.0 (margin ~4.3x); assert at least a factor 2
    assert res["sync"] < 0.5 * res["track"]


def test_bad_gains_type():
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError, match="follower_gains"):
        SyncLoop(law="sliding", leader_gains=SlidingGains(), follower_gains=PDPlusGains())
