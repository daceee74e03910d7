"""Section 8.5 reproduction (analysis/section_8_5_1.py, section_8_5_2.py)."""

import pytest

ROW_KEYS = {"label", "thesis", "measured", "rel_diff", "note"}


@pytest.fixture(scope="module")
def s851():
    from analysis import section_8_5_1

    return section_8_5_1.run()


def _rows(res, prefix):
    return {r["label"]: r for r in res["rows"] if r["label"].startswith(prefix)}


def test_rows_format(s851):
    assert all(set(r) == ROW_KEYS for r in s851["rows"])


def test_table_8_1_follower_1_reference(s851):
    # follower 1 meets no obstacle: a pure 27 N-per-axis transfer; thesis 2.125 / 2.114 / 2.114 (x 1e4)
    for r in _rows(s851, "Table 8.1").values():
        if "follower 1 " in r["label"]:
            assert abs(r["rel_diff"]) < 0.02, r
    # every Table 8.1 entry within 30 % (measured: -26 % .. +5 %)
    assert all(abs(r["rel_diff"]) < 0.30 for r in _rows(s851, "Table 8.1").values())


def test_table_8_1_ordering(s851):
    # dynamic 5 m < dynamic 10 m for every follower involved; dynamic 10 m <= static 10 m for 3, 4, 5
    order = s851["ordering"]
    assert sorted(order) == [2, 3, 4, 5]  # follower 1 is never involved (as in the thesis: 2.114 twice)
    assert all(o["dyn5<dyn10"] for o in order.values())
    assert all(order[i]["dyn10<=static"] for i in (3, 4, 5))
    J = s851["J_pow"]
    print({k: [round(x / 1e4, 3) for x in v] for k, v in J.items() if k.endswith("axis")})


def test_table_8_1_follower_2_ordering_is_a_documented_deviation(s851):
    # measured (FINDINGS, noise seed 0): follower 2 needs 4.685e4 N^2 s with dynamic spheres at 10 m
    # against 4.270e4 static (thesis 5.223 below 5.406); summed over the followers the thesis's
    # ordering holds: dynamic 12.09 below static 12.47 (thesis 13.31 below 14.19)
    J = {k: [x / 1e4 for x in v] for k, v in s851["J_pow"].items()}
    assert J["dynamic-10|axis"][1] == pytest.approx(4.685, abs=0.002)
    assert J["static-10|axis"][1] == pytest.approx(4.270, abs=0.002)
    assert not s851["ordering"][2]["dyn10<=static"]
    S = {k: v / 1e4 for k, v in s851["J_pow_sum"].items()}
    assert S["dynamic-10"] == pytest.approx(12.09, abs=0.01) and S["static-10"] == pytest.approx(12.47, abs=0.01)
    assert S["dynamic-5"] < S["dynamic-10"] < S["static-10"]
    from analysis.section_8_5_1 import TABLE_8_1

    assert sum(TABLE_8_1["dynamic-10"]) == pytest.approx(13.309) and sum(TABLE_8_1["static-10"]) == pytest.approx(14.192)


def test_k_o_auto_keeps_d_in_the_saturated_runs(s851):
    # the braking-only k_o of auto_k_o (0.2155 / 0.3048 s/m with one 0.01 s step of late detection):
    # (8.7) then keeps d at d = 10 and 5 m, with and without noise
    k = s851["k_o_auto"]
    assert k["dynamic-10"]["k_o"] == pytest.approx(0.2155) and k["dynamic-5"]["k_o"] == pytest.approx(0.3048)
    assert all(0.0 <= v["margin"] < 0.01 and v["any_law_margin"] > 1.0 for v in k.values())
    m = s851["auto_min_distance"]
    assert m["dynamic-10|noise"] >= 10.0 and m["dynamic-10|noise-free"] >= 10.0
    assert m["dynamic-5|noise"] >= 5.0 and m["dynamic-5|noise-free"] >= 5.0
    # the price: follower 2's J_pow rises with the larger spheres (4.685 -> 4.911, 3.715 -> 4.688 x 1e4)
    assert s851["auto_J_pow"]["dynamic-10"][1] > s851["J_pow"]["dynamic-10|axis"][1]
    assert s851["auto_J_pow"]["dynamic-5"][1] > s851["J_pow"]["dynamic-5|axis"][1]


def test_minimum_distances_against_text(s851):
    m = s851["min_distance"]
    assert m["static-10|none"] == pytest.approx(8.0, abs=0.75)  # "about eight meters"
    assert m["static-10|axis"] == pytest.approx(6.0, abs=0.5)  # "about six meters"
    assert m["dynamic-10|none"] >= 10.0 - 1e-3  # "never below 10 m"
    assert m["dynamic-5|none"] >= 5.0 - 1e-3
    # saturated dynamic spheres: the thesis says >= d, we measure a shallow entry (reported,
    # and bounded below by physics: test_saturated_dynamic_spheres_against_the_escape_bound)
    assert 9.5 < m["dynamic-10|axis"] < 10.0
    assert 4.5 < m["dynamic-5|axis"] < 5.0


def test_saturated_dynamic_spheres_against_the_escape_bound(s851):
    # k_o = 0.15, saturated: from the sphere entry no run beats the tight bound (exact frame terms),
    # a control attains the bound within 6 mm, and the bound is below d only at d = 5 m
    nf = s851["noise_free_min_distance"]
    b5, b10 = s851["escape_bounds"]["dynamic-5"], s851["escape_bounds"]["dynamic-10"]
    assert {tuple(b["pair"]) for b in b5} >= {("leader", "follower 2"), ("follower 2", "follower 3")}
    for b in b5 + b10:
        assert b["min_distance"] <= b["bound"] and b["attained"] <= b["bound"] + 1e-6, b
        assert b["bound"] - b["attained"] < 0.006 and b["bound"] < b["bound_adversarial"], b
        assert b["box"] and b["t_start"] == b["t_entry"] and 0.0 < b["a_rem"] < 1e-7
    assert all(b["bound"] < 5.0 for b in b5)
    # attainable at d = 10 (10.23 m leader - follower 2, 11.43 m followers 2-3): (8.7) falls short
    assert all(b["attained"] > 10.0 > b["min_distance"] for b in b10)
    assert {round(b["bound"], 2) for b in b10} == {10.23, 11.43}
    assert nf["dynamic-5|axis"] < 5.0 and nf["dynamic-10|axis"] < 10.0  # not a noise artefact
    # the noisy runs (9.82 / 4.69 m) stay below the noise-free runs' bounds too
    m = s851["min_distance"]
    assert m["dynamic-10|axis"] <= min(b["bound"] for b in b10) and m["dynamic-5|axis"] <= min(b["bound"] for b in b5)
    rows = _rows(s851, "escape bound dynamic-5")
    assert rows and all(r["thesis"] == 5.0 and r["measured"] < 5.0 for r in rows.values())
    assert _rows(s851, "shortfall of (8.7) dynamic-10") and not _rows(s851, "shortfall of (8.7) dynamic-5")


def test_drifting_spacecraft():
    from analysis import section_8_5_2

    res = section_8_5_2.run(quick=True)
    assert all(set(r) == ROW_KEYS for r in res["rows"])
    assert res["min_distance_free"] < 1.0  # the assumed drift would hit follower 1's slot
    assert res["min_distance_f1_drifter"] > 7.5  # avoided (soft sphere entered by < 2.5 m)
    assert res["max_excursion"] > 5.0  # follower 1 leaves its slot ...
    assert res["t_back"] > res["t_exit"]  # ... and returns after the drifter has left the 10 m sphere


def test_reachable_set_k_o_does_not_carry_over_to_the_law():
    # why auto_k_o uses braking, not the full reachable set: the smallest k_o for which a head-on box
    # escape (line of sight along an axis or a diagonal) keeps d for closing speeds up to 13.3 m/s is
    # 0.178 s/m at d = 10 (measured), below the braking 0.2155; with it (8.7) ends at 9.973 m with noise
    import dataclasses

    import numpy as np

    from analysis import section_8_5_1 as m
    from toolbox.guidance.nsb_escape import escape_bound
    from toolbox.guidance.reconfiguration import simulate_reconfiguration

    a, d, e = 0.27, 10.0, np.ones(3) / np.sqrt(3.0)

    def keeps(k):
        for v in np.linspace(0.05, 13.3, 200):
            if k * v < 1.0:
                D = d / (1.0 - k * v)
                if min(escape_bound([D, 0, 0], [-v, 0, 0], a, samples=4001)[0],
                       escape_bound(D * e, -v * e, a, samples=4001)[0]) < d:
                    return False
        return True

    lo, hi = 0.0, 0.4
    for _ in range(16):
        lo, hi = (lo, 0.5 * (lo + hi)) if keeps(0.5 * (lo + hi)) else (0.5 * (lo + hi), hi)
    assert hi == pytest.approx(0.178, abs=1e-3)
    r = simulate_reconfiguration(dataclasses.replace(m.make_case("dynamic-10", "axis"), k_o=round(hi, 4)))
    assert r.min_distance == pytest.approx(9.973, abs=2e-3) and r.min_distance < d
