"""The Section 3.5 table studies: protocol, numbers and honest notes."""

from __future__ import annotations

import pytest

from analysis import table_3_2, table_3_3, table_3_5


def _rows(result):
    return {r["label"]: r for r in result["rows"]}


def test_table_3_2_static_pd_plus_matches_notes():
    rows = _rows(table_3_2.run(seeds=2))
    # NOTES.md, independently measured: noise-free static PD+ gives 2.385 / 4.296 / 0.768.
    assert rows["Static PD+ J_p (noise-free)"]["measured"] == pytest.approx(2.385, abs=1e-3)
    assert rows["Static PD+ J_q (noise-free)"]["measured"] == pytest.approx(4.296, abs=1e-3)
    assert rows["Static PD+ J_w (noise-free)"]["measured"] == pytest.approx(0.768, abs=1e-3)
    # and that is within 2.5% of the printed table (which includes noise and disturbances)
    for key in ("J_p", "J_q", "J_w"):
        assert abs(rows[f"Static PD+ {key} (noise-free)"]["rel_diff"]) < 0.025
    # every row carries the thesis value and a note saying what it includes
    for r in rows.values():
        assert r["thesis"] is not None and "disturbance" in r["note"]


def test_noise_moves_the_short_manoeuvre_little_and_is_seeded():
    a = table_3_2.run(seeds=2)
    b = table_3_2.run(seeds=2)
    assert a["raw"] == b["raw"]  # seeded: bit-identical repeat
    rows = _rows(a)
    for law in ("Static PD+", "Exponential PD+"):
        for key in ("J_p", "J_q", "J_w"):
            clean = rows[f"{law} {key} (noise-free)"]["measured"]
            noisy = rows[f"{law} {key} (noise + disturbances, 2 seeds)"]["measured"]
            assert noisy == pytest.approx(clean, rel=0.05)


def test_table_3_5_protocol():
    res = table_3_5.run(seeds=1)
    rows = _rows(res)
    # J_w of the static law reproduces to 1%, J_p does not (README: the set-up differs from the text).
    assert abs(rows["Static PD+ J_w (noise-free)"]["rel_diff"]) < 0.01
    assert res["raw"]["Static PD+"]["equilibrium"] == -1


@pytest.mark.slow
def test_table_3_3_one_orbit_noise_dominates_energy():
    res = table_3_3.run(seeds=1)
    raw = res["raw"]
    for law in ("Static PD+", "Exponential PD+"):
        clean, noisy = raw[law]["noise_free"], raw[law]["noisy"][0]
        # noise-free station keeping adds nothing after convergence; noise keeps the actuators busy
        assert noisy["J_p"] > clean["J_p"] + 0.5
    # Thesis claim (Section 3.5.1): the exponential law is less affected by noise over an orbit.
    extra = {law: raw[law]["noisy"][0]["J_p"] - raw[law]["noise_free"]["J_p"] for law in raw}
    assert extra["Exponential PD+"] < extra["Static PD+"]
