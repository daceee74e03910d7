"""The numbers behind the notes of Section 4.4.1, Table 4.2, Figure 6.4, Section 7.3.1 and Tables 6.3-6.4.

A row more than 5 % from the thesis must say why (tests/analysis/test_reproduce_baseline.py checks
that on every study); these tests re-derive the numbers the notes quote, so a note cannot silently
go stale.
"""

import math

import numpy as np
import pytest


# ---------------------------------------------------------------------------
# the numbers behind the notes
# ---------------------------------------------------------------------------
@pytest.mark.xdist_group("study-section-4.4.1")
def test_section_4_4_1_energy_balance(quick_study):
    """Jump-free runs of (3.17)/(4.15) meet kw int s^T s + kq gamma J_q/4 = V(0); the printed Table 4.1 does not."""
    from analysis import section_4_4_1 as m

    res = quick_study("section-4.4.1")  # m.run(), shared with the reproduce baseline
    rows = {r["label"]: r["measured"] for r in res["rows"]}
    thesis = m.THESIS
    cases = [("hybrid", "Fig. 4.2", 1.5, 2.0, 1, -0.244), ("continuous", "Fig. 4.2", 1.5, 2.0, -1, 0.304),
             ("continuous", "Fig. 4.4", 3.5, 2.0, -1, 0.109), ("continuous", "Fig. 4.5", 3.5, 1.0, 1, -0.091)]
    for name, fig, a, kw, h, printed_off in cases:
        ours = m.energy_balance(rows[f"Table 4.1 {name} ({fig}) J_q"], rows[f"Table 4.1 {name} ({fig}) J_w"], a, kw, h)
        # ours: an identity along the solution, RK45 at 1e-9 (1e-4 relative)
        assert ours[0] == pytest.approx(ours[1], rel=1e-4), (name, fig)
        th = m.energy_balance(thesis[(name, fig)][0], thesis[(name, fig)][1], a, kw, h)
        # the printed pair is off by the percentage the note states (rounded to 0.1 %)
        assert th[0] / th[1] - 1 == pytest.approx(printed_off, abs=1e-3), (name, fig)
    assert rows["Fig. 4.2 hybrid jumps (thesis: none)"] == 0  # the Fig. 4.2 hybrid row is jump-free


def test_table_4_2_sliding_energy_balance():
    from analysis import table_4_2 as m
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
    from toolbox.attitude.dynamics import RigidBody

    tr = simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-sliding", dict(kq=1, kw=2, gamma=1, sigma=0.1)),
                                  m.Q0, m.W0, 100.0)
    assert tr.jumps == 0
    lhs, V0 = m.sliding_energy_balance(tr.J_q, tr.J_w)
    assert lhs == pytest.approx(V0, rel=1e-5)  # identity along our run (settled by 100 s)
    lhs_t, _ = m.sliding_energy_balance(*m.THESIS_42["Sliding surface"][:2])
    assert lhs_t == pytest.approx(2.087, abs=1e-3) and V0 == pytest.approx(1.709, abs=1e-3)  # the note's numbers


def test_table_4_2_sliding_readings_the_note_rules_out():
    """The two readings the sliding note quotes, re-run: h(0) = +1, and kq = 0.8, kw = 1.43 (a point of the
    energy balance's line that fits the printed J_q and J_w but not J_p)."""
    from analysis import table_4_2 as m
    from toolbox.attitude.dynamics import RigidBody
    from toolbox.control.hybrid import law_spec
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude

    th = m.THESIS_42["Sliding surface"]
    up = simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-sliding", dict(kq=1, kw=2, gamma=1, sigma=0.1)),
                                  m.Q0, m.W0, 200.0, max_step=0.25, h0=1)
    assert up.jumps == 0
    assert (up.J_q, up.J_w, up.J_p) == pytest.approx((4.725, 1.864, 3.239), abs=1e-3)
    line = simulate_hybrid_attitude(RigidBody(), law_spec("hybrid-sliding", dict(kq=0.8, kw=1.43, gamma=1, sigma=0.1)),
                                    m.Q0, m.W0, 200.0, max_step=0.25)
    assert line.J_q == pytest.approx(th[0], rel=5e-3) and line.J_w == pytest.approx(th[1], rel=5e-3)
    assert line.J_p == pytest.approx(3.795, abs=1e-3) and line.J_p < 0.8 * th[2]
    assert "3.795 against 5.021" in m._sliding_note() and "4.725 / 1.864 / 3.239" in m._sliding_note()


def test_figure_6_4_follower_criterion_never_near_the_jump_set():
    """min over the noise-free run of c_f = h_f (k_q eta~_f - gamma/2 eps~_f^T J e_fhw) is +0.776 (FINDINGS)."""
    from analysis import section_6_5_2 as m

    run = m.rotation(60.0)
    d = np.array([run.system.jump_distance(t, x)[1] for t, x in zip(run.t, run.x)])
    c_f = d - run.system.gf.sigma
    assert run.jumps_of(23) == 0 and run.jumps_of(22) == 1
    # on the 3001-sample grid; the note rounds to 0.776 / "stays >= +0.78" is its 2-digit form
    assert c_f.min() == pytest.approx(0.776, abs=2e-3)


def test_section_7_3_1_acquisition_bound():
    """Bang-bang about pitch from the orbit normal to the limb at 600 km: 8.5 s (FINDINGS)."""
    from toolbox.orbit.constants import R_EARTH

    limb = math.asin(R_EARTH / (R_EARTH + 600e3))  # angle of the limb from nadir
    assert math.degrees(limb) == pytest.approx(66.1, abs=0.05)
    turn = math.pi / 2 - limb
    t_min = math.sqrt(2.0 * turn / (0.05 / 4.33))  # 0.05 N m about the J_y = 4.33 kg m^2 axis
    assert t_min == pytest.approx(8.5, abs=0.05)


def test_table_6_3_j2_holding_cost():
    """int (m |a_J2|)^2 dt over one orbit of the Section 2.8.1 orbit is 1.07e4 N^2 s (FINDINGS)."""
    from scipy.integrate import solve_ivp

    from toolbox.orbit.constants import MU_EARTH, R_EARTH
    from toolbox.orbit.perturbations import j2_acceleration

    rp, ra = R_EARTH + 600e3, R_EARTH + 750e3
    a, e, inc = (rp + ra) / 2, (ra - rp) / (ra + rp), math.radians(71.0)
    v = math.sqrt(MU_EARTH * (1 + e) / rp)
    T = 2 * math.pi * math.sqrt(a**3 / MU_EARTH)

    def f(t, x):
        r = x[0:3]
        return np.r_[x[3:6], -MU_EARTH * r / np.linalg.norm(r) ** 3, (100.0 * np.linalg.norm(j2_acceleration(r))) ** 2]

    sol = solve_ivp(f, (0.0, T), [rp, 0, 0, 0, v * math.cos(inc), v * math.sin(inc), 0.0], rtol=1e-10, atol=1e-6)
    # the note's 1.07e4, to its 3 digits
    assert sol.y[6, -1] == pytest.approx(1.07e4, rel=5e-3)


def test_table_6_4_sliding_energy_balance():
    """(6.19) without disturbance: k_d int s^T s + gamma k_p J_pos = V(0) - V(T) along a run (B.277)-(B.280)."""
    from analysis import table_6_4 as m
    from toolbox.formation.translational import TranslationalCase, TranslationalGains, simulate_translational

    p0, v0, p_d = np.array([40.0, -30.0, 60.0]), np.array([3.0, -4.0, 2.0]), np.array([10.0, 20.0, -30.0])
    g = TranslationalGains("sliding", K_p=0.1, K_d=10.0, gamma=1e-3)
    tr = simulate_translational(TranslationalCase(rho0=p0, rho_dot0=v0, rho_d=p_d), g, 3000.0, n_samples=301)
    f = tr.functionals()
    e0, eT = p0 - p_d, tr.p_err[-1]
    s0, sT = v0 + 1e-3 * e0, tr.s[-1]
    V = lambda s, e: 0.5 * 100.0 * s @ s + 0.5 * 0.1 * e @ e
    lhs = 10.0 * (f["J_vel"] + 1e-3 * (eT @ eT - e0 @ e0) + 1e-6 * f["J_pos"]) + 1e-4 * f["J_pos"]
    # an identity along the solution (DOP853 at 1e-10): 1e-6 relative
    assert lhs == pytest.approx(V(s0, e0) - V(sT, eT), rel=1e-6)
    # the note's numbers: the printed (6.19) means give 8972 against E[V(0)] = 4195 for the stated draw
    th, V0 = m.sliding_energy_balance(*m.THESIS["(6.19)"][:2])
    assert th == pytest.approx(8972.1, abs=0.1) and V0 == pytest.approx(4195.4, abs=0.1)


def test_section_8_5_1_static_follower_2_search():
    """Table 8.1 static-10 follower 2 (thesis 5.406e4): the variants the FINDINGS list stay far below it."""
    import dataclasses

    from analysis import section_8_5_1 as m
    from toolbox.guidance.reconfiguration import ReconfigurationGains, simulate_reconfiguration

    base = m.make_case("static-10", "axis")
    J2 = lambda c: simulate_reconfiguration(c).J_pow[-1] / 1e4
    # the note's numbers (full 200 s runs, noise seed 0), to their 3 decimals
    assert J2(base)[1] == pytest.approx(4.270, abs=5e-4) and J2(base)[0] == pytest.approx(2.114, abs=5e-4)
    assert J2(dataclasses.replace(base, noise=None))[1] == pytest.approx(4.216, abs=5e-4)
    assert J2(dataclasses.replace(base, gains=ReconfigurationGains(lambda_o=2.0)))[1] == pytest.approx(4.597, abs=5e-4)
    assert J2(dataclasses.replace(base, saturation="norm"))[1] == pytest.approx(2.459, abs=5e-4)
    assert "cause not found" in m.FINDINGS.lower() and "4.597" in m.FINDINGS and "2.459" in m.FINDINGS
