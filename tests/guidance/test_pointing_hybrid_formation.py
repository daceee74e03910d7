"""Pointing scenarios tracked by the Section 6.3.1 hybrid formation attitude law (Theorem 6.3).

Leader: hybrid sliding (4.15)-(4.17); follower: relative law (6.13)-(6.15) on (7.31), (7.36)-(7.37);
both evaluated by toolbox.formation.rotational through the adapter of _pointing_kernel.
Bounds are measured values of this implementation (DOP853, rtol = atol = 1e-11, max_step 0.5 s),
asserted with margin; each comment gives the measured number.
"""

import copy

import numpy as np
import pytest

from toolbox.core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from toolbox.errors import ToolboxInputError
from toolbox.guidance.pointing import HybridFormationLaw, case_from_dict, simulate_pointing, simulate_scenario

_q = np.array([0.9437, 0.1277, 0.1449, -0.2685])
Q0 = (_q / np.linalg.norm(_q)).tolist()
W0 = [1.745e-2, -3.491e-2, 0.873e-2]

TARGET = {  # Section 7.3.2 set-up (first 300 s), attitude by the Section 6.3 laws
    "kind": "pointing",
    "reference": {"type": "target", "lon": 0.0, "lat": 0.0},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 79.0},
    "leader": {"q": Q0, "w": W0},
    "follower": {"p": [0.0, -100.0, 0.0], "p_d": [0.0, -1000.0, 500.0], "q": Q0, "w": W0},
    "controller": {"attitude_law": "hybrid-formation", "kq": 5.0, "kw": 10.0, "gamma": 1.0, "sigma": 0.1,
                   "kp_translation": 0.5, "kd_translation": 0.5},
    "simulation": {"t_final": 300.0, "sample": 1.0},
}
NADIR = {  # Section 7.3.1 set-up (first 1000 s)
    "kind": "pointing",
    "reference": {"type": "nadir"},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 600e3, "inclination": 79.0},
    "follower": {"p": [200.0, 100.0, -300.0], "p_d": [-200.0, 1000.0, -300.0],
                 "q": [1.0, 0.0, 0.0, 0.0], "q_frame": "orbit", "w_frame": "orbit"},
    "controller": {"attitude_law": "hybrid-formation", "torque_limit": 0.05,
                   "kp_translation": 0.003, "kd_translation": 2.0, "force_limit": 0.2},
    "simulation": {"t_final": 1000.0, "sample": 2.0},
}


def _run(raw):
    case, opts = case_from_dict(raw)
    return simulate_pointing(case, opts.pop("t_final"), **opts)


def _with(raw, **ctrl):
    out = copy.deepcopy(raw)
    out["controller"].update(ctrl)
    return out


def test_target_thesis_law_is_practically_stable_with_the_interconnection_bias():
    """(6.13) without leader-torque feed-forward: the leader converges exactly; the follower keeps the
    bias of the interconnection -J_f R^fb_lb J_l^-1 tau_l (2.89), steady |eps~_f| = 2|d|/(k_q + k_w gamma)."""
    tr = _run(TARGET)
    assert tr.check().ok
    s = tr.summary()
    assert s["attitude_law"] == "hybrid-formation" and s["jumps_leader"] == s["jumps_follower"] == 0
    assert s["h_leader"] == s["h_follower"] == 1
    assert s["final"]["leader_attitude_error_deg"] < 1e-8  # measured 4e-14
    late = np.nonzero(tr.t >= 150.0)[0]
    eps = np.linalg.norm(tr.attitude_error("follower")[late, 1:], axis=1)
    J = tr.case.body.J_B
    pred = []
    for k in late:
        R = _rotation_matrix(_qmul(_qconj(tr.x[k, 12:16]), tr.x[k, 19:23])).T
        pred.append(2.0 * np.linalg.norm(J @ R @ np.linalg.solve(J, tr.torque_leader[k])) / (5.0 + 10.0 * 1.0))
    ratio = eps / np.array(pred)
    assert 0.97 < ratio.min() and ratio.max() < 1.08  # measured 1.028 .. 1.042
    d = tr.footprint_distance()
    assert 100.0 < np.nanmax(d[tr.t >= 150.0]) < 200.0  # m; measured 129.7 (bias x ~1200 km range)


def test_target_with_leader_torque_feedforward_converges_and_footprints_coincide():
    tr = _run(_with(TARGET, leader_torque_feedforward=True))
    assert tr.check().ok
    d = tr.footprint_distance()
    assert np.nanmax(d[tr.t >= 50.0]) < 2e-3  # m; measured 2.9e-4
    assert np.nanmax(d[tr.t >= 150.0]) < 1e-6  # m; measured 1.3e-8
    s = tr.summary()
    assert s["final"]["follower_attitude_error_deg"] < 1e-6 and s["final"]["follower_rate_error_rad_s"] < 1e-8
    wl, wf = tr.boresight_rates()
    assert np.abs(wl[:, 2]).max() < 1e-12 and np.abs(wf[:, 2]).max() < 1e-12


def test_saturated_slew_jumps_during_flow_and_still_converges():
    """0.05 N m saturation and a 0.3 rad/s initial spin: h_f jumps mid-flow (measured t = 1.11 s, 20.10 s)."""
    raw = _with(TARGET, leader_torque_feedforward=True, torque_limit=0.05)
    raw["leader"]["w"] = [0.0, -0.3, 0.0]
    raw["follower"]["w"] = [0.0, 0.3, 0.0]
    tr = _run(raw)
    chk = tr.check()
    assert chk.ok, chk.violations
    s = tr.summary()
    assert s["jumps_follower"] >= 1 and min(s["jump_times_follower_s"]) > 0.5
    assert len(tr.hybrid.jump_times) == chk.n_jumps >= 1
    # every jump of h_f starts in D_f (6.14b) and lands strictly inside C_f: distance ~ -sigma -> >= +sigma
    for i in tr.hybrid.jump_index:
        d0 = tr.system.jump_distance(tr.hybrid.t[i - 1], tr.hybrid.x[i - 1])
        d1 = tr.system.jump_distance(tr.hybrid.t[i], tr.hybrid.x[i])
        assert min(d0) <= 1e-9 and min(d1) >= 0.1
    assert np.abs(tr.torque_follower).max() <= 0.05 + 1e-12
    assert s["final"]["leader_attitude_error_deg"] < 1e-6 and s["final"]["follower_attitude_error_deg"] < 1e-6
    assert np.nanmax(tr.footprint_distance()[tr.t >= 250.0]) < 1e-5  # m; measured 1.5e-8


def test_initial_h_against_the_nearer_equilibrium_jumps_at_t0():
    tr = _run(_with(TARGET, equilibrium="-"))
    assert tr.check().ok
    s = tr.summary()
    assert s["h0"] == [-1, -1] and s["h_leader"] == s["h_follower"] == 1
    assert s["jump_times_leader_s"] == [0.0] and s["jump_times_follower_s"] == [0.0]


def test_nadir_hybrid_formation_footprints_coincide():
    tr = _run(NADIR)
    assert tr.check().ok
    d = tr.footprint_distance()
    assert np.nanmax(d[tr.t >= 100.0]) < 1e-3  # m; measured 3.4e-5
    assert np.abs(tr.torque_follower).max() <= 0.05 + 1e-12 and np.abs(tr.force).max() <= 0.2 + 1e-12


def test_noisy_fixed_step_hybrid_run_passes_check_solution():
    raw = _with(TARGET, leader_torque_feedforward=True)
    raw["noise"] = {"seed": 1}
    raw["simulation"] = {"t_final": 30.0, "sample": 1.0, "dt": 0.01}
    tr = _run(raw)
    assert tr.solver["solver"] == "RK4" and tr.hybrid.termination.value == "tspan"
    chk = tr.check()
    assert chk.ok, chk.violations
    assert tr.summary()["final"]["follower_attitude_error_deg"] < 0.1  # noise-limited; measured 0.015 at 100 s


def test_summary_through_scenario_handler():
    raw = copy.deepcopy(TARGET)
    raw["simulation"] = {"t_final": 20.0, "sample": 5.0}
    out = simulate_scenario(raw)
    for k in ("jumps_leader", "jumps_follower", "h_leader", "h_follower", "h0", "sigma", "termination"):
        assert k in out
    assert out["sigma"] == [0.1, 0.1]


@pytest.mark.parametrize("sigma", [0.0, 1.0, 1.5, -0.1, float("nan")])
def test_sigma_outside_unit_interval_names_the_field(sigma):
    with pytest.raises(ToolboxInputError) as exc:
        case_from_dict(_with(TARGET, sigma=sigma))
    assert exc.value.field == "controller.sigma"


def test_bad_attitude_law_input_names_the_field():
    with pytest.raises(ToolboxInputError) as exc:
        case_from_dict(_with(TARGET, attitude_law="hybrid"))
    assert exc.value.field == "controller.attitude_law"
    with pytest.raises(ToolboxInputError) as exc:
        case_from_dict(_with(TARGET, kp=1.0))
    assert exc.value.field == "controller.kp"
    with pytest.raises(ToolboxInputError) as exc:
        case_from_dict(_with(TARGET, law="pd+"))
    assert exc.value.field == "controller.law"
    with pytest.raises(ToolboxInputError) as exc:
        HybridFormationLaw(equilibrium="near")
    assert exc.value.field == "controller.equilibrium"


def test_attitude_law_names_the_chapter3_laws_too():
    raw = copy.deepcopy(TARGET)
    raw["controller"] = {"attitude_law": "sliding", "kq": 5.0, "kw": 10.0, "gamma": 1.0,
                         "kp_translation": 0.5, "kd_translation": 0.5}
    case, _ = case_from_dict(raw)
    assert case.attitude.law.value == "sliding" and not case.hybrid
