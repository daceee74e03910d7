"""The analysis modules of the Monte Carlo tables, at small sizes."""

import pytest

import analysis.table_3_4 as t34
import analysis.table_3_7 as t37
import analysis.table_5_1_baseline as t51

ROW_KEYS = {"label", "thesis", "measured", "rel_diff", "note"}


def test_table_3_4_small():
    r = t34.run(runs=400, sensitivity=False)
    assert all(set(row) == ROW_KEYS for row in r["rows"])
    rows = {row["label"]: row for row in r["rows"]}
    # the energy identity on the thesis's static J_w, gains (A): E[1 - |eta0|] = 0.2111 (Haar: 0.576)
    ident = rows["E[1 - |eta0|] of the random attitudes, gains (A)"]
    assert ident["thesis"] == pytest.approx(0.2111, abs=2e-4) and ident["measured"] == pytest.approx(0.5756, abs=1e-4)
    # on the draw calibrated on Table 3.7's static J_w, Table 3.4's static row is a prediction:
    # within 1 % at 10,000 runs (README); 400 seeded runs stay within 8 %
    for f in ("J_p", "J_q", "J_w"):
        assert abs(rows[f"static {f}, inferred mild draw"]["rel_diff"]) < 0.08, f
    assert r["mild_theta_max"] == pytest.approx(2.331, abs=1e-3)


def test_table_3_4_gain_readings_against_the_identity():
    # only reading (A) makes Table 3.4 imply the same attitude statistic as Table 3.7
    from analysis._random_attitudes import implied_attitude_mean

    t37_value = implied_attitude_mean(3.0, 1.0, t37.THESIS["static"]["J_w"])
    for reading, expect_consistent in (("A", True), ("B", False)):
        st = t34.GAINS[reading][0]
        v = implied_attitude_mean(st["kp"], st["kd"], t34.THESIS["static"]["J_w"])
        assert (abs(v - t37_value) < 0.002) is expect_consistent, (reading, v, t37_value)


def test_energy_identity_holds_on_our_runs():
    # static PD+ without disturbance: kd J_w = 1/2 w0^T J w0 + kp (1 - |eta0|), run by run
    import numpy as np

    from toolbox.batch.distributions import initial_states
    from toolbox.batch.engine import simulate_batch
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop

    st = initial_states(3, 0, 200, 200, "uniform", (0.01, 0.5))
    kp, kd = 2.0, 1.0
    r = simulate_batch(ClosedLoop(controller=Controller("pd+", PDPlusGains(kp, kd))), st["q0"], st["w0"], 60.0,
                       sign="shortest")
    J = np.array([4.35, 4.33, 3.664])
    V0 = 0.5 * (st["w0"] ** 2 * J).sum(axis=1) + kp * (1.0 - np.abs(st["q0"][:, 0]))
    np.testing.assert_allclose(kd * r.J_w, V0, rtol=2e-3, atol=1e-6)


def test_table_3_7_small():
    r = t37.run(runs=200, sensitivity=False, t_final=10.0)
    assert len(r["rows"]) == 13 and all(row["measured"] > 0 for row in r["rows"])


def test_table_5_1_small():
    r = t51.run(runs=300)
    rates = [row["measured"] for row in r["rows"]]
    # shortest-rule baseline: good for slow spins (84 % at 10,000 runs), worse than chance
    # at sd 1 rad/s (25 %), where the thesis notes the preferred equilibrium is the far one
    assert rates[0] > 70.0 and rates[2] < 50.0
    assert all(row["rel_diff"] is None for row in r["rows"])


class _Asked(Exception):
    pass


@pytest.mark.parametrize("module, quick, expect", [
    (t34, True, 1000), (t34, False, 10000), (t37, True, 1000), (t37, False, 10000),
    (t51, True, 250), (t51, False, 10000),
])
def test_quick_mode_asks_for_the_smaller_campaign(module, quick, expect, monkeypatch):
    # ``toolbox reproduce ID --quick`` passes quick=True: the first campaign it asks for is the quick size
    def first_campaign(spec, **kw):
        raise _Asked(spec["campaign"]["runs"])

    monkeypatch.setattr(module, "run_campaign", first_campaign)
    with pytest.raises(_Asked) as asked:
        module.run(quick=quick)
    assert asked.value.args == (expect,)


def test_every_monte_carlo_study_has_a_quick_mode():
    # the studies that take a campaign size (``runs``); the few-seed studies (``seeds``, e.g. section-4.4.3 at
    # five 10 s runs, under a second) have one size only
    import importlib
    import inspect

    from toolbox.reproduce import STUDIES

    params = {sid: set(inspect.signature(importlib.import_module(mod).run).parameters)
              for sid, (mod, _) in STUDIES.items()}
    sampled = [sid for sid, names in params.items() if {"runs", "n_runs"} & names]
    assert {"table-3.4", "table-3.7", "table-5.1-baseline", "table-5.1"} <= set(sampled)
    assert [sid for sid in sampled if "quick" not in params[sid]] == []
