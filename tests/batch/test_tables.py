"""The analysis modules of the Monte Carlo tables, at small sizes."""

import pytest

import analysis.table_3_4 as t34
import analysis.table_3_7 as t37
import analysis.table_5_1_baseline as t51

ROW_KEYS = {"label", "thesis", "measured", "rel_diff", "note"}


def test_table_3_4_small():
    r = t34.run(runs=400, sensitivity=False)
    assert all(set(row) == ROW_KEYS for row in r["rows"])
    jp = {row["label"]: row for row in r["rows"]}
    # thesis Table 3.4: static J_p = 2.140, exponential 4.174; reading (B) of the gains gives
    # 2.19 / 4.48 at 10,000 runs; 400 seeded runs stay within 20 %.
    assert abs(jp["static J_p"]["rel_diff"]) < 0.2
    assert abs(jp["exponential J_p"]["rel_diff"]) < 0.2


def test_table_3_7_small():
    r = t37.run(runs=200, sensitivity=False, t_final=10.0)
    assert len(r["rows"]) == 6 and all(row["measured"] > 0 for row in r["rows"])


def test_table_5_1_small():
    r = t51.run(runs=300)
    rates = [row["measured"] for row in r["rows"]]
    # shortest-rule baseline: good for slow spins (84 % at 10,000 runs), worse than chance
    # at sd 1 rad/s (25 %), where the thesis notes the preferred equilibrium is the far one
    assert rates[0] > 70.0 and rates[2] < 50.0
    assert all(row["rel_diff"] is None for row in r["rows"])
