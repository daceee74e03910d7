"""The Section 3.5 table studies: protocol, numbers and honest notes."""

from __future__ import annotations

import functools

import pytest

from analysis import table_3_2, table_3_5


def _rows(result):
    return {r["label"]: r for r in result["rows"]}


def test_table_3_2_static_pd_plus_matches_notes():
    rows = _rows(table_3_2.run(seeds=2))
    # docs/findings.md, independently measured: noise-free static PD+ gives 2.385 / 4.296 / 0.768.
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


def test_table_3_5_from_the_section_3_5_3_state():
    res = table_3_5.run(seeds=1)
    rows = _rows(res)
    # from eta(0) = +0.3772 (the quaternion printed for Section 3.5.3) all six noise-free values
    # are within 1 % of Table 3.5, with the gains as printed; the shortest rule picks +
    for law in ("Static PD+", "Variable PD+"):
        for key in ("J_p", "J_q", "J_w"):
            assert abs(rows[f"{law} {key} (noise-free)"]["rel_diff"]) < 0.01, (law, key)
    assert res["raw"]["Static PD+"]["equilibrium"] == 1
    assert res["provenance"]["q0"][0] > 0


def test_static_pd_identities_behind_the_table_3_5_reading():
    # dV/dt = -kd |w|^2 (B.10)-(B.12), noise-free: J_w = V(0)/kd whatever the path, with
    # V = 1/2 w^T J w + kp (1 - |eta|); so J_w checks the gains, and J_q the path
    import numpy as np

    from analysis._section_3_5 import Q0, Q0_352, W0
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop, simulate

    J = np.diag([4.35, 4.33, 3.664])
    w0 = np.asarray(W0)
    loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(1.8, 3.0)))
    for q0 in (Q0, Q0_352):
        tr = simulate(loop, q0, w0, 50.0)
        V0 = 0.5 * w0 @ J @ w0 + 1.8 * (1.0 - abs(q0[0]))
        assert tr.J_w == pytest.approx(V0 / 3.0, rel=1e-6)
    # the Section 3.5.1 state cannot give the printed J_q = 4.147 (it needs a longer rotation)
    assert simulate(loop, Q0, w0, 50.0).J_q > 5.0


@functools.lru_cache(maxsize=None)
def _table_3_3_one_seed(quick_study):
    """``table_3_3.run(quick=True)`` (one seed), shared with the reproduce baseline (tests/conftest.py)."""
    return quick_study("table-3.3")


@pytest.mark.slow
@pytest.mark.xdist_group("study-table-3.3")
def test_table_3_3_static_row_within_5_percent_with_the_default_noise(quick_study):
    """The default (box) Section 2.8.1 noise over one orbit: static PD+ J_p 6.657 against the printed 6.476
    (+2.8 %), J_q 4.303 against 4.489 (-4.1 %); uniform in the ball J_p is 11.14 (+72 %)."""
    from toolbox.sim.noise import MeasurementNoise

    assert MeasurementNoise().distribution == "box"
    rows = _rows(_table_3_3_one_seed(quick_study))
    noisy = "Static PD+ {} (noise + disturbances, 1 seeds)"
    for key, th in (("J_p", 6.476), ("J_q", 4.489)):
        assert rows[noisy.format(key)]["measured"] == pytest.approx(th, rel=0.05), key
    assert rows["Static PD+ J_p (ball noise + disturbances, 1 seeds)"]["rel_diff"] > 0.5
    # J_w's -9.6 % is there noise-free (-9.7 %): the noise moves it by < 0.2 %, and the row says why
    jw, jw_clean = rows[noisy.format("J_w")], rows["Static PD+ J_w (noise-free)"]
    assert jw["measured"] == pytest.approx(jw_clean["measured"], rel=0.002) and jw["note"].strip()


@pytest.mark.slow
@pytest.mark.xdist_group("study-table-3.3")
def test_table_3_3_one_orbit_noise_dominates_energy(quick_study):
    res = _table_3_3_one_seed(quick_study)
    raw = res["raw"]
    for law in ("Static PD+", "Exponential PD+"):
        clean, noisy = raw[law]["noise_free"], raw[law]["noisy"][0]
        # noise-free station keeping adds nothing after convergence; noise keeps the actuators busy
        assert noisy["J_p"] > clean["J_p"] + 0.5
    # Thesis claim (Section 3.5.1): the exponential law is less affected by noise over an orbit.
    extra = {law: raw[law]["noisy"][0]["J_p"] - raw[law]["noise_free"]["J_p"] for law in raw}
    assert extra["Exponential PD+"] < extra["Static PD+"]


def test_table_3_2_exponential_row_with_the_exponent_on_eps():
    # (3.20) as printed misses the exponential row (J_p +48 %); with exp(k1 eps~^T eps~) the same
    # gains land within 0.5 %: the thesis's simulation most likely used eps~^T eps~
    from analysis.table_3_2 import THESIS, exp_eps_variant

    v = exp_eps_variant()
    for key, th in zip(("J_p", "J_q", "J_w"), THESIS["Exponential PD+"]):
        assert v[key] == pytest.approx(th, rel=0.005), key
    rows = _rows(table_3_2.run(seeds=1))
    assert rows["Exponential PD+ J_p (noise-free)"]["rel_diff"] > 0.4  # the printed law stays far off


def test_exp_eps_variant_reduces_to_the_toolbox_static_law():
    # with k1 = k2 = 0 the analysis-only variant is static PD+: same plant and functionals as simulate
    from analysis._section_3_5 import Q0, W0
    from analysis.table_3_2 import exp_eps_variant
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop, simulate

    v = exp_eps_variant(kp=2.0, kd=2.0, k1=0.0, k2=0.0)
    tr = simulate(ClosedLoop(controller=Controller("pd+", PDPlusGains(2.0, 2.0))), Q0, W0, 30.0)
    for key in ("J_p", "J_q", "J_w"):
        assert v[key] == pytest.approx(getattr(tr, key), rel=1e-7), key
