"""Table 5.1 study (analysis/table_5_1.py) and the batched selection rules (toolbox/selection/batched.py).

A 2,000-trial quick run (250 / 250 / 250 / 1,250 runs at sd 0.01, 0.1, 1 and 0.01..1.5 rad/s).
The bounds come from that run (seed 1, Haar-uniform q). The measured values are in the comments,
and each bound leaves a margin of several binomial standard errors.
"""

from __future__ import annotations

import numpy as np
import pytest

from analysis import table_5_1
from toolbox.batch.distributions import initial_states
from toolbox.selection import batched as B
from toolbox.selection import energy_rule, optimal_rule, rollout_rule, select_equilibrium, statistical_rule

CASE1, CASE2, CASE3, TOTAL = (c[0] for c in table_5_1.CASES)


@pytest.fixture(scope="module")
def quick():
    return table_5_1.run(quick=True, keep_arrays=True)


def test_quick_run_has_2000_trials_and_complete_rows(quick):
    assert sum(c["runs"] for c in quick["cases"].values()) == 2000
    assert len(quick["rows"]) == 3 * len(table_5_1.RULES) * len(table_5_1.CASES)
    for r in quick["rows"]:
        assert set(r) == {"label", "thesis", "measured", "rel_diff", "note"}
        assert np.isfinite(r["measured"])
    stat = [r for r in quick["rows"] if r["label"].endswith("statistical hit rate [%]")]
    assert [r["thesis"] for r in stat] == [99.7, 85.5, 92.0, 89.2]  # Table 5.1


def test_rollout_rule_hits_every_run_and_nothing_beats_it(quick):
    for label, case in quick["cases"].items():
        Pp, Pm, best = case["P_plus"], case["P_minus"], case["best"]
        assert np.all((Pp > 0) & (Pm > 0))
        assert np.array_equal(best, np.where(Pp <= Pm, 1, -1))
        s_roll = case["scores"]["rollout"]
        assert s_roll["hit_rate"] == 1.0 and s_roll["regret_mean"] == 0.0 and s_roll["regret_max"] == 0.0
        Pbest = np.minimum(Pp, Pm)
        for name, choice in case["choices"].items():
            s = case["scores"][name]
            assert 0.0 <= s["hit_rate"] <= 1.0, (label, name)
            assert s["hit_rate"] <= s_roll["hit_rate"]
            regret = np.where(choice > 0, Pp, Pm) / Pbest - 1.0
            assert np.all(regret >= 0.0), (label, name)  # per run: no rule beats the cheaper rollout
            assert s["regret_mean"] == pytest.approx(regret.mean(), abs=1e-15)
            assert s["regret_mean"] >= s_roll["regret_mean"] and s["regret_p95"] >= 0.0
            assert s["hit_rate"] == pytest.approx(np.mean(choice == best))
            assert s["hit_rate"] <= s["hit_rate_ties_0.001"] <= s["hit_rate_ties_0.01"] <= 1.0


def test_statistical_bounds(quick):
    sc = {lab: quick["cases"][lab]["scores"] for lab in quick["cases"]}
    # quick run (seed 1): 99.2 % at sd 0.01 (250 runs, s.e. 0.6 pt); the full 10,000-run study gives 99.1 %
    assert sc[CASE1]["statistical"]["hit_rate"] >= 0.95
    # quick 98.4 %, full 96.5 %; the thesis prints 85.5 %
    assert sc[CASE2]["statistical"]["hit_rate"] >= 0.90
    # quick 78.0 % (s.e. 2.6 pt), full 76.1 %; thesis 92.0 %
    assert 0.65 <= sc[CASE3]["statistical"]["hit_rate"] <= 0.87
    # the statistical rule beats shortest by >= 15 pt in every case (quick: 99/98/78/78 % vs 84/52/22/33 %)
    for lab in sc:
        assert sc[lab]["statistical"]["hit_rate"] >= sc[lab]["shortest"]["hit_rate"] + 0.10
        assert sc[lab]["statistical"]["regret_mean"] <= sc[lab]["shortest"]["regret_mean"]


def test_optimal_readings_and_energy_variants(quick):
    sc = {lab: quick["cases"][lab]["scores"] for lab in quick["cases"]}
    # small rates: the eps reading ignores eta, the angle reading sees path length (quick 92.8 vs 65.2 %,
    # full 92.1 vs 64.7 %)
    assert sc[CASE1]["optimal/angle"]["hit_rate"] >= sc[CASE1]["optimal/eps"]["hit_rate"] + 0.15
    assert sc[CASE1]["optimal/angle"]["hit_rate"] >= 0.85
    # V+ - V- = -2 kp eta: the Lyapunov energy rule is the shortest rule
    for lab, case in quick["cases"].items():
        assert np.array_equal(case["choices"]["energy/lyapunov"], case["choices"]["shortest"])


# ---------------------------------------------------------------------------
# batched rules == scalar rules
# ---------------------------------------------------------------------------
def _edge_states():
    r2 = np.sqrt(0.5)
    q = [[1, 0, 0, 0], [-1, 0, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0], [r2, r2, 0, 0], [-r2, 0, r2, 0],
         [0.5, 0.5, 0.5, 0.5], [1.0, 1e-13, 0, 0], [-1.0, 0, 1e-13, 0], [0, 0, 0, 1], [0, 0, 0, 1]]
    # eps = 0 with w != 0, eta = 0 with eta_dot = 0 in each case, w = 0, |w| on the cut-offs, |eps| < 1e-12
    w = [[0.2, 0, 0], [0, 0.05, 0], [0, 0.3, 0], [0, 0, 0], [0.5, 0, 0], [0.1, 0, 0], [0, 0.4, 0],
         [0, 0, 0], [0.0, 0.02, 0.0], [1.0, 0, 0], [0.01, 0.0, 0.0], [0.0, 0.5, 0.0]]
    q = np.array(q, dtype=float)
    return q / np.linalg.norm(q, axis=1, keepdims=True), np.array(w, dtype=float)


def _sample():
    qs, ws = [_edge_states()[0]], [_edge_states()[1]]
    for i, sd in enumerate(((0.01, 0.01), (0.1, 0.1), (1.0, 1.0), (0.01, 1.5))):
        st = initial_states(100 + i, 0, 60, 60, "uniform-angle" if i % 2 else "uniform", list(sd))
        qs.append(st["q0"])
        ws.append(st["w0"])
    return np.vstack(qs), np.vstack(ws)


SCALAR = {
    "shortest": (lambda q, w: select_equilibrium(q, w, method="shortest").choice, lambda q, w: B.shortest_choices(q)),
    "statistical": (lambda q, w: statistical_rule(q, w).choice, B.statistical_choices),
    "statistical/tuned": (lambda q, w: statistical_rule(q, w, k_eta=2.0, k_eta_dot=30.0, w_c1=0.05, w_c2=0.6).choice,
                          lambda q, w: B.statistical_choices(q, w, k_eta=2.0, k_eta_dot=30.0, w_c1=0.05, w_c2=0.6)),
    "optimal/angle": (lambda q, w: optimal_rule(q, w).choice, B.optimal_choices),
    "optimal/eps": (lambda q, w: optimal_rule(q, w, error_reading="eps").choice,
                    lambda q, w: B.optimal_choices(q, w, error_reading="eps")),
    "optimal/angle/tf10/Q": (lambda q, w: optimal_rule(q, w, t_final=10.0, Q=(1.0, 2.0, 3.0)).choice,
                             lambda q, w: B.optimal_choices(q, w, t_final=10.0, Q=(1.0, 2.0, 3.0))),
    "optimal/pd_plus": (lambda q, w: optimal_rule(q, w, model="pd_plus").choice,
                        lambda q, w: B.optimal_choices(q, w, model="pd_plus")),
    "optimal/pd_plus/theta": (lambda q, w: optimal_rule(q, w, model="pd_plus", theta=0.3).choice,
                              lambda q, w: B.optimal_choices(q, w, model="pd_plus", theta=0.3)),
    "energy/lyapunov": (lambda q, w: energy_rule(q, w).choice, B.energy_choices),
    "energy/turning_point": (lambda q, w: energy_rule(q, w, variant="turning_point").choice,
                             lambda q, w: B.energy_choices(q, w, variant="turning_point")),
}


@pytest.mark.parametrize("name", list(SCALAR))
def test_batched_rules_agree_with_scalar_rules(name):
    q, w = _sample()
    scalar, batched = SCALAR[name]
    expected = np.array([scalar(q[i], w[i]) for i in range(len(q))])
    got = batched(q, w)
    assert got.dtype == np.int8 and got.shape == (len(q),)
    assert np.array_equal(got, expected), np.flatnonzero(got != expected)


def test_batched_rollouts_agree_with_the_scalar_rollout_rule():
    st = initial_states(7, 0, 24, 24, "uniform", [0.01, 1.5])
    q, w = st["q0"], st["w0"]
    choice, Pp, Pm = B.rollout_choices(q, w)
    for i in range(len(q)):
        ev = rollout_rule(q[i], w[i]).evidence  # adaptive DOP853 at 1e-9
        # RK4 at dt = 0.01 against the adaptive solver: J_p to 1e-6 relative
        assert Pp[i] == pytest.approx(ev["P_plus"], rel=1e-6)
        assert Pm[i] == pytest.approx(ev["P_minus"], rel=1e-6)
        if abs(ev["P_plus"] - ev["P_minus"]) > 1e-5 * min(ev["P_plus"], ev["P_minus"]):
            assert choice[i] == (1 if ev["P_plus"] <= ev["P_minus"] else -1)


def test_statistical_case_split_and_thesis_example():
    # Section 5.4.1 worked example: score 1 (-0.3772) - 70 0.5 eps^T w = 0.0096 > 0, case 1, e_q+
    q = np.array([[-0.3772, -0.4329, 0.6645, 0.4783]])
    q /= np.linalg.norm(q)
    w = np.array([[0.0212, -0.0283, 0.0354]])
    choice, case = B.statistical_choices(q, w, return_case=True)
    assert choice[0] == 1 and case[0] == 1
    # |w| = 0.1 exactly falls in case 2, |w| = 0.4 in case 3 (>= cut-offs, Section 5.2)
    _, case = B.statistical_choices(np.tile([1.0, 0, 0, 0], (2, 1)), np.array([[0.1, 0, 0], [0, 0.4, 0]]),
                                    return_case=True)
    assert case.tolist() == [2, 3]
