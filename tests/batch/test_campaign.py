"""Campaign spec validation, seeding, determinism and results."""

import json
import os
import signal
import time

import numpy as np
import pytest

from toolbox.batch import DEFAULT_CAMPAIGN, CampaignSpec, run_campaign
from toolbox.batch.distributions import SEED_BLOCK, draw_attitudes, initial_states
from toolbox.errors import ToolboxInputError


def _spec(**camp):
    d = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    d["simulation"]["t_final"] = 2.0
    d["campaign"].update(camp)
    return d


@pytest.mark.parametrize(
    "section, key, value, field",
    [
        ("campaign", "runs", -5, "campaign.runs"),
        ("campaign", "runs", 0, "campaign.runs"),
        ("campaign", "q", "gaussian-ish", "campaign.q"),
        ("campaign", "w_sd", -0.1, "campaign.w_sd"),
        ("campaign", "w_sd", [0.1, 0.2, 0.3], "campaign.w_sd"),
        ("campaign", "bogus", 1, "campaign.bogus"),
        ("campaign", "compare", "nonsense", "campaign.compare"),
        ("controller", "kp", -1.0, "controller.kp"),
        ("controller", "law", "pid", "controller.law"),
        ("simulation", "dt", 0.007, "simulation.dt"),
        ("simulation", "solver", "RK45", "simulation.solver"),
    ],
)
def test_bad_specs_name_the_field(section, key, value, field):
    d = _spec()
    d[section][key] = value
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == field


def test_unknown_section_and_compare_entry():
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict({**_spec(), "noize": {}})
    assert e.value.field == "noize"
    assert CampaignSpec.from_dict({**_spec(), "output": {}}, ignore_sections=("output",)).runs == 100000
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(_spec(compare=[{"law": "pd+exp", "kq": 1}]))
    assert e.value.field == "campaign.compare[0].kq"


def test_seeding_independent_of_chunking():
    q_all = draw_attitudes(3, 0, 3 * SEED_BLOCK + 5)
    pieces = np.concatenate([draw_attitudes(3, a, min(a + 777, len(q_all))) for a in range(0, len(q_all), 777)])
    np.testing.assert_array_equal(q_all, pieces)
    st = initial_states(3, 10, 20, 100, "uniform", (0.01, 0.5))
    full = initial_states(3, 0, 100, 100, "uniform", (0.01, 0.5))
    np.testing.assert_array_equal(st["w0"], full["w0"][10:20])
    # the attitude distribution does not touch the angular-velocity stream (paired sensitivity)
    alt = initial_states(3, 0, 100, 100, "uniform-angle", (0.01, 0.5))
    np.testing.assert_array_equal(alt["w0"], full["w0"])
    np.testing.assert_allclose(np.linalg.norm(alt["q0"], axis=1), 1.0, atol=1e-15)


def test_uniform_quaternions_are_haar():
    """Haar on S^3: eta^2 ~ Beta(1/2, 3/2), mean 1/4, and E|eta| = 4/(3 pi) (seeded, 4 sigma)."""
    q = draw_attitudes(11, 0, 40000)
    eta = q[:, 0]
    assert np.mean(eta**2) == pytest.approx(0.25, abs=4 * np.sqrt(0.05 / 40000) * 1.2)
    assert np.mean(np.abs(eta)) == pytest.approx(4 / (3 * np.pi), abs=0.005)


def _same(a, b):
    assert list(a.variants) == list(b.variants)
    for n in a.variants:
        for k in a.variants[n]:
            np.testing.assert_array_equal(a.variants[n][k], b.variants[n][k])
    np.testing.assert_array_equal(a.q0, b.q0)


def test_deterministic_across_workers_and_chunks():
    d = _spec(runs=1500, seed=5, w_sd=[0.01, 0.5])
    a = run_campaign(d, workers=1, chunk_size=1500, progress=False)
    b = run_campaign(d, workers=2, chunk_size=333, progress=False)
    c = run_campaign(d, chunk_size=1024)
    _same(a, b)
    _same(a, c)
    other = run_campaign(d, seed=6)
    assert not np.array_equal(other.variants["base"]["J_p"], a.variants["base"]["J_p"])


def test_result_json_and_save(tmp_path):
    d = _spec(runs=600, seed=2, compare="equilibria", accuracy_sample=2)
    res = run_campaign(d)
    j = res.to_json_dict()
    json.dumps(j)  # serialisable
    for k in ("runs", "wall_s", "runs_per_s", "startup_s"):
        assert k in j
    assert j["runs"] == 600 and j["startup_s"] < j["wall_s"]
    for name in ("+", "-"):
        for f in ("J_p", "J_q", "J_w"):
            assert {"mean", "max"} <= set(j["variants"][name][f])
    jp, jm = res["+"]["J_p"], res["-"]["J_p"]
    hits = np.sum(np.where(jp <= jm, 1, -1) == np.where(res.q0[:, 0] >= 0, 1, -1))
    assert j["selector"]["hits"] == hits
    assert 0.0 <= j["win_rates"]["+ vs -"]["J_p"]["a_wins"] <= 1.0
    assert j["accuracy"]["passed"] and max(j["accuracy"]["max_rel_diff"].values()) < 1e-8
    res.save(tmp_path / "c.npz")
    z = np.load(tmp_path / "c.npz")
    np.testing.assert_array_equal(z["+/J_p"], jp)
    prov = json.loads(str(z["provenance_json"]))["provenance"]
    assert prov["spec"]["seed"] == 2 and prov["spec"]["dt"] == 0.01 and "numba" in prov


def test_compare_list_and_records():
    d = _spec(runs=300, record=[3], compare=[{"name": "a", "kp": 2, "kd": 1}, {"name": "b", "law": "pd+exp"}])
    res = run_campaign(d)
    assert set(res.variants) == {"a", "b"}
    assert res.spec.variants[1].controller.gains.kp == 1.0  # gains of another law are not inherited
    assert res.trajectories[3]["x"].shape == (201, 14)
    assert res.trajectories[3]["x"][-1, 13] == pytest.approx(res["a"]["J_p"][3], rel=1e-15)


@pytest.mark.slow
def test_dask_equals_in_process_and_survives_killed_worker():
    import threading

    from dask.distributed import Client, LocalCluster

    small = _spec(runs=2048, seed=9, w_sd=[0.01, 1.0])
    local = run_campaign(small)
    on_dask = run_campaign(small, dask=True, workers=2, chunk_size=512)
    _same(local, on_dask)
    assert on_dask.execution["mode"] == "dask"

    big = _spec(runs=40000, seed=9, w_sd=[0.01, 1.0])
    big["simulation"]["t_final"] = 30.0
    ref = run_campaign(big)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        run_campaign(_spec(runs=10), scheduler=addr)  # workers compile / load their kernels
        with Client(addr) as c:
            pids = list(c.run(os.getpid).values())

        def kill_one():
            time.sleep(0.6)  # while the chunks are running
            os.kill(pids[0], signal.SIGKILL)

        threading.Thread(target=kill_one, daemon=True).start()
        killed = run_campaign(big, scheduler=addr, chunk_size=512)
        with Client(addr) as c:
            assert pids[0] not in c.run(os.getpid).values()  # the worker really died
    _same(ref, killed)
