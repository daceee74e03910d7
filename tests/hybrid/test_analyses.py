"""The Chapter 4 / Section 3.5.3 reproduction modules, at short horizons (full sizes are their defaults)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import section_4_4_1, section_4_4_3, table_3_8, table_4_2

from hyb_helpers import assert_lyapunov, checked_traj
from toolbox.control.hybrid import HybridPDGains, HybridSlidingGains


def _rows_ok(result):
    assert result["rows"]
    for r in result["rows"]:
        assert set(r) >= {"label", "thesis", "measured", "rel_diff", "note"}
        if r["thesis"] is not None and r["thesis"] != 0 and math.isfinite(r["measured"]):
            assert r["rel_diff"] == pytest.approx((r["measured"] - r["thesis"]) / abs(r["thesis"]))
    return {r["label"]: r for r in result["rows"]}


def test_section_4_4_1_claims():
    res = section_4_4_1.run(t_final=30.0)
    rows = _rows_ok(res)
    for fig, case in res["runs"].items():
        checked_traj(case["hybrid"])
        kw = section_4_4_1.CASES[fig][1]
        assert_lyapunov(case["hybrid"], "sliding", HybridSlidingGains(kq=1, kw=kw, gamma=1, sigma=0.1))
        for tr in case["continuous"].values():
            checked_traj(tr)
    assert rows["Fig. 4.2 hybrid jumps (thesis: none)"]["measured"] == 0
    assert rows["Fig. 4.4 final h (thesis: negative equilibrium)"]["measured"] == -1
    assert rows["Fig. 4.3 min criterion (4.40), w0 = 1.5 v"]["measured"] > -0.1
    # (4.39) through the statistical rule's Case 1: k_eta eta + k_etadot etadot, etadot = -eps.w/2
    assert section_4_4_1.rule_4_39([1.0, 0.0, 0.0, 0.0], [0.3, -0.4, 0.5]) == 1
    q = [-0.2, 0.96 ** 0.5, 0.0, 0.0]
    assert section_4_4_1.rule_4_39(q, [-0.2, 0.0, 0.0]) == -1  # -0.2 + 0.098 < 0
    assert section_4_4_1.rule_4_39(q, [-0.5, 0.0, 0.0]) == 1  # -0.2 + 0.245 > 0


def test_table_4_2_short():
    res = table_4_2.run(t_final=30.0, noisy_t_final=20.0, seeds=(0, 1), record_every=10)
    rows = _rows_ok(res)
    for tr in res["runs"].values():
        checked_traj(tr)
    assert_lyapunov(res["runs"][("PD+", "noise-free")], "pd", HybridPDGains(kp=4, kd=5, sigma=0.1))
    assert_lyapunov(res["runs"][("Sliding surface", "noise-free")], "sliding", HybridSlidingGains())
    # Table 4.2 PD+ reproduces to 0.5 % (thesis 3.861 | 0.556 | 4.439)
    for key, th in zip(("J_q", "J_w", "J_p"), (3.861, 0.556, 4.439)):
        assert rows[f"Table 4.2 PD+ {key}"]["measured"] == pytest.approx(th, rel=0.005)
    # noise raises J_p, barely touches J_q; the default box noise (half the ball's variance) raises it less
    assert rows["Table 4.3 PD+ J_p"]["measured"] > rows["Table 4.2 PD+ J_p"]["measured"]
    assert rows["Table 4.2 PD+ J_p"]["measured"] < rows["Table 4.3 PD+ J_p"]["measured"] \
        < rows["Table 4.3 PD+ J_p, ball noise"]["measured"]
    assert rows["Table 4.3 PD+ J_q"]["measured"] == pytest.approx(rows["Table 4.2 PD+ J_q"]["measured"], rel=0.01)
    # the Section 2.8.1 orbital torques (~1e-6 N m) move the functionals by far less than 1e-4
    for name in ("PD+", "Sliding surface", "Supervisor"):
        for key in ("J_q", "J_w", "J_p"):
            assert rows[f"Table 4.2 {name} {key} (with orbital torques)"]["measured"] == pytest.approx(
                rows[f"Table 4.2 {name} {key}"]["measured"], rel=1e-4)


def test_section_4_4_3_jump_times():
    res = section_4_4_3.run(t_final=3.0, seeds=(0, 1, 2))
    rows = _rows_ok(res)
    for tr in res["runs"].values():
        checked_traj(tr)
    # thesis: h after about 1 s, observer reset after about 0.4 s (Figure 4.9)
    assert rows["Fig. 4.9 h switch time, noise-free (s)"]["measured"] == pytest.approx(1.0, abs=0.1)
    assert rows["Fig. 4.9 first observer reset with noise (s)"]["measured"] == pytest.approx(0.4, abs=0.15)


def test_table_3_8_short():
    res = table_3_8.run(t_short=15.0, t_orbit=30.0, seeds=(0,))
    rows = _rows_ok(res)
    for tr in res["runs"].values():
        checked_traj(tr)
    assert rows["Table 3.8 Static gains J_p (noise-free)"]["measured"] == pytest.approx(96.3, rel=0.02)
    assert rows["Table 3.8 Variable gains J_q (noise-free)"]["measured"] == pytest.approx(0.800, rel=0.02)
    # variable gains are less noise-sensitive (Section 3.5.3's conclusion)
    s = rows["Table 3.9 Static gains J_p (noise 0.01)"]["measured"]
    v = rows["Table 3.9 Variable gains J_p (noise 0.01)"]["measured"]
    assert v < s


@pytest.mark.slow
def test_table_4_3_pd_plus_with_the_default_noise_over_the_orbit():
    # the default Section 2.8.1 noise (per component U(-sigma/2, sigma/2)): hybrid PD+ over one orbit
    # gives Table 4.3's J_p = 22.78 within 1 % (measured 22.748; the ball gives 42.6), and J_q, J_w within 1 %
    from toolbox.attitude.dynamics import RigidBody
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
    from toolbox.sim.noise import MeasurementNoise

    assert MeasurementNoise().distribution == "box"
    law, gains = table_4_2.LAWS["PD+"]
    tr = simulate_hybrid_attitude(RigidBody(), law_spec(law, gains), table_4_2.Q0, table_4_2.W0, 5896.0,
                                  noise=MeasurementNoise(seed=0), record_every=1000)
    for key, th in zip(("J_q", "J_w", "J_p"), table_4_2.THESIS_43["PD+"]):
        assert getattr(tr, key) == pytest.approx(th, rel=0.01), key


@pytest.mark.parametrize("law, gains", [("pd+", dict(kp=4, kd=5)), ("sliding", dict(kq=1, kw=2, gamma=1)),
                                        ("sliding", dict(kq=0.5, kw=1, gamma=1))])
def test_feedthrough_prediction_is_what_noise_adds_to_a_settled_loop(law, gains):
    # station keeping from the equilibrium under the default noise: J_p / t is the variance the law passes
    # straight into the torque, sum_i (a^2 var_eps + b_i^2 var_w), to 1 % (the noise-driven state's own
    # torque is the rest). For sliding b_i = kw + gamma J_i/4: without the feed-forward's share (b = kw)
    # the prediction would be 8 % low
    from toolbox.attitude.dynamics import RigidBody
    from toolbox.control.gains import PDPlusGains, SlidingGains
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
    from toolbox.sim.noise import MeasurementNoise

    spec = law_spec("hybrid-pd+" if law == "pd+" else "hybrid-sliding", {**gains, "sigma": 0.1})
    tr = simulate_hybrid_attitude(RigidBody(), spec, [1, 0, 0, 0], [0, 0, 0], 600.0, noise=MeasurementNoise(seed=4),
                                  h0=1, record_every=1000)
    g = PDPlusGains(**gains) if law == "pd+" else SlidingGains(**gains)
    rate = table_4_2.feedthrough_jp_rate(law, g)
    assert tr.jumps == 0
    assert tr.J_p / 600.0 == pytest.approx(rate, rel=0.01)
    var_e, var_w = MeasurementNoise().variances()
    if law == "pd+":
        assert rate == pytest.approx(3 * ((gains["kp"] / 2) ** 2 * var_e + gains["kd"] ** 2 * var_w), rel=1e-12)
    else:
        plain = 3 * (((gains["kq"] + gains["kw"]) / 2) ** 2 * var_e + gains["kw"] ** 2 * var_w)
        assert tr.J_p / 600.0 > 1.03 * plain


def test_table_4_3_noise_driven_increments_against_the_feedthrough_prediction():
    # the thesis's J_p increments over Table 4.2 against the prediction on the stated gains: PD+ 1.00x;
    # Table 3.3's static and exponential PD+ (kp = kd = 2; kp = 1, kd = 1.6 at the equilibrium) 0.95x and
    # 0.96x; hybrid sliding 0.60x; the supervisor's settled sliding mode 1.30x
    from toolbox.control.gains import PDPlusGains, SlidingGains

    orbit = 5896.0
    cases = [("pd+", PDPlusGains(4, 5), 22.78 - 4.439, 1.00), ("pd+", PDPlusGains(2, 2), 6.476 - 2.409, 0.95),
             ("pd+", PDPlusGains(1, 1.6), 3.961 - 2.719, 0.96), ("sliding", SlidingGains(1, 2, 1), 10.84 - 5.021, 0.60),
             ("sliding", SlidingGains(0.5, 1, 1), 7.921 - 4.438, 1.30)]
    for law, g, thesis, ratio in cases:
        assert thesis / (table_4_2.feedthrough_jp_rate(law, g) * orbit) == pytest.approx(ratio, abs=0.006), (law, g)
    from toolbox.errors import ToolboxInputError

    with pytest.raises(ToolboxInputError, match="law"):
        table_4_2.feedthrough_jp_rate("hybrid-pd+", PDPlusGains(4, 5))


@pytest.mark.slow
def test_no_single_switch_between_the_supervisor_laws_gives_the_printed_row():
    # either law until t_s, the other after (0-30 s): the closest to Table 4.2's supervisor row
    # (4.002 / 0.556 / 4.438) is sliding for 0.08 s then PD+, 1.9 % off; switching at 100 s is PD+ alone,
    # the Table 4.2 PD+ row of the hybrid engine
    pd_alone = table_4_2.single_switch("pd+", 100.0)
    assert table_4_2.single_switch("sliding", 0.0) == pd_alone
    for key, v in zip(("J_q", "J_w", "J_p"), (3.8596811851169046, 0.5562180191655278, 4.432074218606124)):
        assert pd_alone[key] == pytest.approx(v, rel=1e-6), key
    best = table_4_2.closest_single_switch()
    assert (best["first"], best["t_s"]) == ("sliding", pytest.approx(0.08))
    assert best["max_rel"] == pytest.approx(0.0195, abs=5e-4)
    assert "1.9 % off" in table_4_2._SUPERVISOR


@pytest.mark.slow
def test_gains_fitted_to_the_sliding_row_do_not_carry_over_to_table_4_1():
    # three gains fitted to Table 4.2's three sliding values: exact, and they predict Table 4.3's noise
    # increment within 5 % (5.58 against 5.82; the stated gains: 9.64); the same factors on Table 4.1's
    # gains put its 18 values 163 % rms off, against 29 % with the stated gains
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
    from toolbox.attitude.dynamics import RigidBody

    fit = table_4_2.fit_sliding_gains()
    assert fit["max_rel"] < 1e-6
    assert (fit["kq"], fit["kw"], fit["gamma"]) == pytest.approx((0.632, 1.124, 1.423), abs=2e-3)
    assert fit["increment_43"] == pytest.approx(5.819, rel=0.05)

    def rms(fq, fw, fg):
        errs = []
        for fig, (a, kw, s_text) in section_4_4_1.CASES.items():
            g = dict(kq=fq, kw=kw * fw, gamma=fg)
            w0 = a * section_4_4_1.V_DIR
            runs = {"hybrid": simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-sliding", {**g, "sigma": 0.1}),
                                                       [1, 0, 0, 0], w0, 60.0),
                    "continuous": simulate_hybrid_attitude(RigidBody(), law_spec("continuous", g), [1, 0, 0, 0], w0,
                                                           60.0, h0=s_text)}
            for name, tr in runs.items():
                errs += [getattr(tr, k) / t - 1 for k, t in zip(("J_q", "J_w", "J_p"), section_4_4_1.THESIS[(name, fig)])]
        return math.sqrt(sum(e * e for e in errs) / len(errs))

    assert rms(1.0, 1.0, 1.0) == pytest.approx(0.29, abs=0.01)
    assert rms(fit["kq"], fit["kw"] / 2.0, fit["gamma"]) == pytest.approx(1.63, abs=0.02)


@given(seed=st.integers(0, 2**32 - 1), kq=st.floats(0.1, 10.0), kw=st.floats(0.1, 10.0), t=st.floats(0.0, 1.0))
@settings(max_examples=60, deadline=None)
def test_scaled_gains_bound_holds_for_any_noise_torque_affine_in_the_gains(seed, kq, kw, t):
    # tau_n = kq X + kw Y + Z with X, Y, Z linear in the same noise samples: the sample mean of |tau_n|^2 at
    # t kq, t kw never exceeds the bound, and equals it when Z is a non-negative multiple of kq X + kw Y
    rng = np.random.default_rng(seed)
    n = rng.uniform(-0.5, 0.5, (400, 6))
    A, B, C = (rng.normal(size=(6, 3)) for _ in range(3))

    def R(s, Cm):
        tau = n @ (s * (kq * A + kw * B) + Cm)
        return float(np.mean(np.sum(tau * tau, axis=1)))

    bound = table_4_2.scaled_gains_increment_bound(R(1.0, C), R(0.0, C), t)
    assert R(t, C) <= bound * (1 + 1e-12) + 1e-15
    c = float(rng.uniform(0.0, 3.0))
    aligned = c * (kq * A + kw * B)
    assert R(t, aligned) == pytest.approx(table_4_2.scaled_gains_increment_bound(R(1.0, aligned), R(0.0, aligned), t),
                                          rel=1e-9)
    if t < 0.9:  # the inverse divides by 1 - t
        assert table_4_2.gain_free_share_needed(R(1.0, C), bound, t) == pytest.approx(R(0.0, C), rel=1e-9, abs=1e-15)


def test_the_sliding_feedthrough_is_affine_in_the_gains_with_the_feed_forward_as_its_gain_free_share():
    # feedthrough_jp_rate at (s kq, s kw, gamma) is a quadratic in s; through s = 1, 2, 3 it meets s = 0 at
    # gain_free_jp_rate, sum_i (gamma J_i/4)^2 sigma_w^2/12
    from toolbox.control.gains import SlidingGains
    from toolbox.errors import ToolboxInputError

    for kq, kw, gamma in ((1.0, 2.0, 1.0), (0.3, 1.7, 2.5)):
        s = np.array([1.0, 2.0, 3.0])
        r = [table_4_2.feedthrough_jp_rate("sliding", SlidingGains(si * kq, si * kw, gamma)) for si in s]
        free = table_4_2.gain_free_jp_rate(gamma)
        assert np.polyfit(s, r, 2)[-1] == pytest.approx(free, rel=1e-9)
        assert free == pytest.approx(sum((gamma * J / 4) ** 2 for J in (4.35, 4.33, 3.664)) * 0.01**2 / 12, rel=1e-12)
        half = table_4_2.feedthrough_jp_rate("sliding", SlidingGains(kq / 2, kw / 2, gamma))
        assert half <= table_4_2.scaled_gains_increment_bound(r[0], free, 0.5)
    for bad in (-0.1, 1.5):
        with pytest.raises(ToolboxInputError, match="^t: "):
            table_4_2.scaled_gains_increment_bound(1.0, 0.1, bad)
    with pytest.raises(ToolboxInputError, match="^t: "):
        table_4_2.gain_free_share_needed(1.0, 0.5, 1.0)
    with pytest.raises(ToolboxInputError, match="^full: "):
        table_4_2.scaled_gains_increment_bound(-1.0, 0.1)
    with pytest.raises(ToolboxInputError, match="^gain_free: "):
        table_4_2.scaled_gains_increment_bound(1.0, float("nan"))
    with pytest.raises(ToolboxInputError, match="^scaled: "):
        table_4_2.gain_free_share_needed(1.0, -0.5)


def test_noise_driven_changes_compare_with_the_thesis_only_over_its_orbit():
    # a 50 s horizon is not Table 4.3's orbit: no thesis value to compare with; two seeds give a finite sd
    d = table_4_2.noise_driven_changes("PD+", seeds=range(2), t_final=50.0)
    assert set(d) == {"J_q", "J_w", "J_p"}
    for v in d.values():
        assert v["thesis"] is None and math.isfinite(v["mean"]) and v["sd"] > 0
    assert d["J_p"]["mean"] > 0


def test_the_printed_sliding_and_supervisor_noise_increments_contradict_each_other():
    # the supervisor settles in sliding (0.5, 1, 1), the hybrid-sliding gains with kq and kw halved: the
    # thesis's hybrid-sliding increment 10.840 - 5.021 = 5.819 and (4.19)'s gain-free share 0.157 allow at
    # most 1.972 there; the printed 7.921 - 4.438 = 3.483 needs a gain-free share of 1.743 (11x). Our own
    # predictions (9.64 and 2.68) are within the same bound
    from toolbox.control.gains import SlidingGains

    b = table_4_2.supervisor_increment_bound()
    assert b["t"] == 0.5
    assert (b["sliding"], b["supervisor"]) == pytest.approx((5.819, 3.483), abs=1e-12)
    assert b["gain_free"] == pytest.approx(0.15691, rel=1e-4)
    assert b["bound"] == pytest.approx(((math.sqrt(5.819) + math.sqrt(b["gain_free"])) / 2) ** 2, rel=1e-12)
    assert b["bound"] == pytest.approx(1.9717, abs=1e-4)
    assert b["needed"] == pytest.approx((2 * math.sqrt(3.483) - math.sqrt(5.819)) ** 2, rel=1e-12)
    assert b["needed"] == pytest.approx(1.7432, abs=1e-4)
    assert b["supervisor"] > 1.7 * b["bound"]
    ours = [table_4_2.feedthrough_jp_rate("sliding", SlidingGains(*g)) * 5896.0 for g in ((1, 2, 1), (0.5, 1, 1))]
    assert ours[1] <= table_4_2.scaled_gains_increment_bound(ours[0], b["gain_free"], 0.5)
    for text in ("5.819", "1.972", "1.743", "0.157"):
        assert text in table_4_2.__doc__


def test_the_printed_supervisor_row_breaks_the_energy_balance_of_its_sliding_tail():
    # PD+ until eta~ = -0.85 (t = 5.21 s), then the sliding law: the printed (J_q, J_w) leave a tail that must
    # dissipate 73 % more than V(t_s) (56 % for a switch at -0.8); our hybrid engine's supervisor meets the
    # balance to 1e-6; the printed row meets it only for a switch near eta~ = -0.395, inside region 1
    from toolbox.attitude.dynamics import RigidBody
    from toolbox.control.hybrid import law_spec
    from toolbox.errors import ToolboxInputError
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude

    b = table_4_2.supervisor_tail_balance()
    assert b["eta_switch"] == -0.85 and b["t_s"] == pytest.approx(5.2085, abs=1e-3)
    assert (b["J_q_tail"], b["J_w_tail"]) == pytest.approx((0.7638, 0.1447), abs=2e-4)
    assert b["rel"] == pytest.approx(0.731, abs=0.002)
    assert table_4_2.supervisor_tail_balance(eta_switch=-0.8)["rel"] == pytest.approx(0.562, abs=0.002)
    tr = simulate_hybrid_attitude(RigidBody(), law_spec("supervisor"), table_4_2.Q0, table_4_2.W0, 100.0, max_step=0.25)
    assert tr.jumps == 1
    assert abs(table_4_2.supervisor_tail_balance(totals=(tr.J_q, tr.J_w))["rel"]) < 1e-6
    rel = [table_4_2.supervisor_tail_balance(eta_switch=e)["rel"] for e in (-0.39, -0.40, -0.6, -0.8, -0.95)]
    assert rel[0] < 0 < rel[1] and all(a < b for a, b in zip(rel[1:], rel[2:]))
    with pytest.raises(ToolboxInputError, match="^eta_switch: "):
        table_4_2.supervisor_tail_balance(eta_switch=-0.2)
    note = table_4_2._supervisor_note((tr.J_q, tr.J_w))
    for text in ("+73 %", "+56 %", "-0.395", "t = 0.93 s", "J_q 0.764, J_w 0.145"):
        assert text in note


@pytest.mark.slow
def test_the_stated_noise_cannot_lower_the_supervisor_j_w_as_the_printed_rows_do():
    # Table 4.3 minus 4.2 for the supervisor: J_w -0.023, J_q +0.022; the default noise moves ours by
    # +0.0035 (sd 0.0011) and -0.0014 (sd 0.0040) over 8 seeds, 25 and 6 sd away
    from toolbox.errors import ToolboxInputError

    d = table_4_2.noise_driven_changes("Supervisor", seeds=range(8))
    assert d["J_w"]["thesis"] == pytest.approx(-0.023, abs=1e-12)
    assert d["J_w"]["mean"] == pytest.approx(0.0035, abs=2e-4) and d["J_w"]["sd"] == pytest.approx(0.0011, abs=2e-4)
    assert d["J_q"]["mean"] == pytest.approx(-0.0014, abs=2e-4) and d["J_q"]["sd"] == pytest.approx(0.0040, abs=3e-4)
    assert (d["J_w"]["thesis"] - d["J_w"]["mean"]) / d["J_w"]["sd"] < -24
    assert (d["J_q"]["thesis"] - d["J_q"]["mean"]) / d["J_q"]["sd"] > 5
    assert d["J_p"]["mean"] == pytest.approx(table_4_2.feedthrough_jp_rate(
        "sliding", table_4_2.law_spec("supervisor").gains.sliding) * 5896.0, rel=0.01)
    for text in ("+0.0035", "sd 0.0011", "25 sd", "-0.0014 (sd 0.0040)"):
        assert text in table_4_2._SUPERVISOR_43
    with pytest.raises(ToolboxInputError, match="^name: "):
        table_4_2.noise_driven_changes("PD")
