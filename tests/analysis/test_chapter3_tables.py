"""The Section 3.5 table studies: protocol, numbers and honest notes."""

from __future__ import annotations

import functools

import pytest
from hypothesis import given, settings, strategies as st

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


def test_exp_eps_noisy_kernel_is_the_toolbox_static_law_at_zero_exponents():
    # the noisy RK4 of the exponent-on-eps~ reading, with k1 = k2 = 0, is static PD+ under the same noise
    # samples: the toolbox's compiled engine gives the same functionals to rounding
    from analysis._section_3_5 import Q0, W0
    from analysis.table_3_2 import exp_eps_variant
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.noise import MeasurementNoise
    from toolbox.sim.simulate import ClosedLoop, simulate

    noise = MeasurementNoise(seed=3)
    v = exp_eps_variant(kp=2.0, kd=2.0, k1=0.0, k2=0.0, t_final=100.0, noise=noise)
    tr = simulate(ClosedLoop(controller=Controller("pd+", PDPlusGains(2.0, 2.0)), noise=noise), Q0, W0, 100.0)
    for key in ("J_p", "J_q", "J_w"):
        assert v[key] == pytest.approx(getattr(tr, key), rel=1e-13), key


def test_table_3_3_exponential_row_within_5_percent_under_the_exp_eps_reading():
    # the reading that reproduces Table 3.2's exponential row, with the default noise over the orbit:
    # 4.015 / 4.014 / 0.764 against 3.961 / 4.171 / 0.797 (seed 0)
    from analysis import table_3_3

    rows = _rows({"rows": table_3_3.exp_eps_rows(1)})
    for key in ("J_p", "J_q", "J_w"):
        assert abs(rows[f"Exponential PD+ {key}, exponent on eps~^T eps~ (noise, 1 seeds)"]["rel_diff"]) < 0.05, key


def test_held_noise_repeats_each_sample_and_refuses_a_bad_hold():
    import numpy as np

    from analysis._section_3_5 import HeldNoise
    from toolbox.errors import ToolboxInputError
    from toolbox.sim.noise import MeasurementNoise

    base = MeasurementNoise(seed=5).samples(4)
    assert np.array_equal(HeldNoise(seed=5).samples(4), base)
    held = HeldNoise(seed=5, hold_steps=3).samples(10)
    assert held.shape == (10, 7)
    assert np.array_equal(held, np.repeat(base, 3, axis=0)[:10])
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ToolboxInputError, match="noise.hold_steps"):
            HeldNoise(hold_steps=bad)


def test_noise_gain_ratio_bound_against_the_closed_forms():
    import numpy as np

    from analysis.table_3_3 import HYBRID_PD, STATIC_PD, noise_gain, noise_gain_ratio_bound

    # a loop against itself: 1; at w = 0 the n_eps path has unit gain for any gains
    assert noise_gain_ratio_bound(STATIC_PD, STATIC_PD) == pytest.approx(1.0, abs=1e-12)
    assert noise_gain(0.0, 4.35, 2.0, 2.0, 0) == pytest.approx(1.0) == noise_gain(0.0, 4.35, 4.0, 5.0, 0)
    # n_w at w = 0: (kd / (kp/2))^2; at high frequency the n_eps ratio tends to (kp_a/kp_b)^2
    assert noise_gain(0.0, 4.35, 4.0, 5.0, 1) == pytest.approx(6.25)
    assert noise_gain(1e4, 4.35, 2.0, 2.0, 0) / noise_gain(1e4, 4.35, 4.0, 5.0, 0) == pytest.approx(0.25, rel=1e-6)
    bound = noise_gain_ratio_bound()
    # brute force on a fine linear grid around the static loop's resonance never passes it
    w = np.linspace(0.0, 3.0, 300001)
    brute = max(float((noise_gain(w, J, *STATIC_PD, p) / noise_gain(w, J, *HYBRID_PD, p)).max())
                for J in (4.35, 4.33, 3.664) for p in (0, 1))
    assert brute <= bound * (1 + 1e-12) and brute == pytest.approx(bound, rel=1e-6)
    assert bound == pytest.approx(1.767, abs=1e-3)


def _increment_ratio(w, S, moment):
    """Ratio static / hybrid PD+ of the linearised J_q (moment 0) or J_w (moment 1) increments under noise
    of spectra S = (S_eps, S_w) on the frequencies w (rad/s)."""
    import numpy as np

    from analysis.table_3_3 import HYBRID_PD, INERTIA, STATIC_PD, noise_gain

    weight = (4.0 * w * w) if moment else np.ones_like(w)

    def increment(gains):
        return sum(float(np.sum(noise_gain(w, J, *gains, p) * S[p] * weight)) for J in INERTIA for p in (0, 1))

    b = increment(HYBRID_PD)
    return increment(STATIC_PD) / b if b > 0 else 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=40, max_size=40), st.lists(st.floats(0.0, 1.0), min_size=40, max_size=40),
       st.integers(0, 1))
def test_no_noise_spectrum_passes_the_increment_ratio_bound(s_eps, s_w, moment):
    # any non-negative spectra of the two noise paths on a grid of 40 frequencies: the ratio of the two
    # loops' J_q or J_w increments stays below the bound
    import numpy as np

    from analysis.table_3_3 import noise_gain_ratio_bound

    w = np.logspace(-3, 2, 40)
    assert _increment_ratio(w, (np.asarray(s_eps), np.asarray(s_w)), moment) <= noise_gain_ratio_bound() * (1 + 1e-9)


@settings(max_examples=100, deadline=None)
@given(st.floats(0.1, 0.6), st.integers(0, 1), st.integers(0, 1))
def test_a_spectral_line_near_the_resonances_stays_below_the_bound(f, path, moment):
    # all the noise power at one frequency on one path, where the ratio peaks (0.23-0.37 rad/s on n_eps)
    import numpy as np

    from analysis.table_3_3 import noise_gain_ratio_bound

    S = [np.zeros(1), np.zeros(1)]
    S[path][0] = 1.0
    assert _increment_ratio(np.array([f]), S, moment) <= noise_gain_ratio_bound() * (1 + 1e-9)


def test_linearised_noise_increments_match_the_runs_and_the_thesis_ratios_pass_the_bound():
    # what the default noise adds after the loops settle (60-1000 s, seed 0), simulated, against the
    # linearisation's white-noise prediction (within 2-7 %); the thesis's Table 3.3 / Table 4.3 ratios
    # (22, 17) are far beyond what any noise spectrum can give (1.77)
    from analysis.table_3_3 import noise_spectrum_rows

    rows, raw = noise_spectrum_rows(1000.0, holds=False)
    for law in ("Static PD+", "Hybrid PD+"):
        for key in ("J_q", "J_w"):
            settled, predicted = raw["hold_1"][law]["settled"][key], raw["prediction"][law][key]
            assert settled == pytest.approx(predicted, rel=0.15), (law, key)
    ratios = _rows({"rows": rows})
    for key, thesis in (("J_q", 22.08), ("J_w", 16.6)):
        r = ratios[f"noise-driven {key} increment, static PD+ (Table 3.3) / hybrid PD+ (Table 4.3), 60-1000 s, seed 0"]
        assert r["thesis"] == pytest.approx(thesis, rel=1e-3)
        assert r["measured"] < raw["bound"] < r["thesis"] / 5
