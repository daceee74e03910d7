"""Closed-loop pointing (Section 7.3) and the ``kind = "pointing"`` scenario handler.

Bounds are measured values of this implementation (noise-free: footprint distance after the
slew ~1 cm for both modes with DOP853 at rtol 1e-11), asserted with margin.
"""

import copy
import json
import math

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.guidance.pointing import case_from_dict, simulate_pointing, simulate_scenario
from toolbox.scenario import simulate_any

_q = np.array([0.9437, 0.1277, 0.1449, -0.2685])
Q0 = (_q / np.linalg.norm(_q)).tolist()
W0 = [1.745e-2, -3.491e-2, 0.873e-2]

NADIR = {  # Section 7.3.1
    "kind": "pointing",
    "reference": {"type": "nadir"},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 600e3, "inclination": 79.0},
    "follower": {"p": [200.0, 100.0, -300.0], "p_d": [-200.0, 1000.0, -300.0],
                 "q": [1.0, 0.0, 0.0, 0.0], "q_frame": "orbit", "w_frame": "orbit"},
    "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "torque_limit": 0.05,
                   "kp_translation": 0.003, "kd_translation": 2.0, "force_limit": 0.2},
    "simulation": {"t_final": 1000.0, "sample": 2.0},
}
TARGET = {  # Section 7.3.2, first 300 s of the pass
    "kind": "pointing",
    "reference": {"type": "target", "lon": 0.0, "lat": 0.0},
    "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 79.0},
    "leader": {"q": Q0, "w": W0},
    "follower": {"p": [0.0, -100.0, 0.0], "p_d": [0.0, -1000.0, 500.0], "q": Q0, "w": W0},
    "controller": {"law": "sliding", "kq": 5.0, "kw": 10.0, "gamma": 1.0,
                   "kp_translation": 0.5, "kd_translation": 0.5},
    "simulation": {"t_final": 300.0, "sample": 1.0},
}


def _run(raw):
    case, opts = case_from_dict(raw)
    return simulate_pointing(case, opts.pop("t_final"), **opts)


def test_nadir_closed_loop_footprints_coincide():
    tr = _run(NADIR)
    d = tr.footprint_distance()
    # follower starts with z along e_h, off the Earth: no intersection first (thesis: ~8 s)
    _, _, _, hit = tr.footprints("follower")
    assert not hit[0] and hit[-1]
    first = tr.t[np.argmax(hit)]
    assert 6.0 <= first <= 14.0  # measured 12 s (sample 2 s); thesis "the first eight seconds"
    assert np.nanmax(d[tr.t >= 100.0]) < 0.05  # m; measured 0.0096 m during the manoeuvre
    assert np.abs(tr.torque_follower).max() <= 0.05 + 1e-12
    assert np.abs(tr.force).max() <= 0.2 + 1e-12
    wl, wf = tr.boresight_rates()
    assert np.abs(wl[:, 2]).max() < 1e-12 and np.abs(wf[:, 2]).max() < 1e-12


def test_nadir_line_up_closed_loop_has_no_nan():
    raw = copy.deepcopy(NADIR)
    raw["follower"] = {"p": [150.0, 0.0, 0.0], "p_d": [150.0, 0.0, 0.0]}
    raw["simulation"] = {"t_final": 200.0, "sample": 10.0}
    tr = _run(raw)
    assert np.all(np.isfinite(tr.x)) and np.all(np.isfinite(tr.aux))
    assert np.nanmax(tr.footprint_distance()) < 1e-3  # both nadir pointing: same subpoint


def test_target_closed_loop_noise_free_and_noisy():
    tr = _run(TARGET)
    d = tr.footprint_distance()
    assert np.nanmax(d[tr.t >= 50.0]) < 0.05  # m; measured 0.011 m
    wl, wf = tr.boresight_rates()
    assert np.abs(wl[:, 2]).max() < 1e-12 and np.abs(wf[:, 2]).max() < 1e-12
    raw = copy.deepcopy(TARGET)
    raw["noise"] = {"seed": 1}
    raw["simulation"] = {"t_final": 150.0, "sample": 1.0}
    trn = _run(raw)
    dn = trn.footprint_distance()[trn.t >= 50.0]
    # measured ~100-1000 m: the 0.001 eps noise jitters the attitude by ~1e-4 rad at 600-1000 km range
    assert 5.0 < np.nanmedian(dn) < 1000.0
    assert trn.solver["solver"] == "RK4"


def test_summary_is_json_and_dispatched():
    raw = copy.deepcopy(NADIR)
    raw["simulation"] = {"t_final": 200.0, "sample": 10.0}
    out = simulate_any(raw)
    json.dumps(out)
    assert out["kind"] == "pointing" and out["reference"] == "nadir"
    assert out["footprint_error_km"] is not None and out["footprint_error_km"] < 1e-3
    assert set(out["functionals"]) == {"J_pos", "J_vel", "J_pow", "leader", "follower"}
    assert out == simulate_scenario(raw)


@pytest.mark.parametrize(
    "mutate,field",
    [
        (lambda r: r["reference"].update(lat=90.5), "reference.lat"),
        (lambda r: r["reference"].update(lat=-95.0), "reference.lat"),
        (lambda r: r["reference"].update(lon=360.0), "reference.lon"),
        (lambda r: r["reference"].update(lon=-181.0), "reference.lon"),
        (lambda r: r["reference"].pop("lat"), "reference.lat"),
        (lambda r: r.pop("orbit"), "orbit"),
        (lambda r: r["reference"].update(colour="red"), "reference.colour"),
        (lambda r: r["reference"].update(type="sun"), "reference.type"),
        (lambda r: r["orbit"].update(inclination=200.0), "orbit.inclination"),
        (lambda r: r["follower"].update(q=[1.0, 1.0, 0.0, 0.0]), "follower.q"),
        (lambda r: r["controller"].update(force_limit=-1.0), "controller.force_limit"),
        (lambda r: r["controller"].update(kq=-1.0), "controller.kq"),
        (lambda r: r.update(noise={"sigma_q": -0.1}), "noise.sigma_q"),
        (lambda r: r["simulation"].pop("t_final"), "simulation.t_final"),
        (lambda r: r.update(extra={}), "scenario.extra"),
    ],
)
def test_bad_input_names_the_field(mutate, field):
    raw = copy.deepcopy(TARGET)
    mutate(raw)
    with pytest.raises(ToolboxInputError) as exc:
        simulate_scenario(raw)
    assert exc.value.field == field


def test_longitude_range_edges_are_accepted():
    for lon in (-180.0, 359.999):
        raw = copy.deepcopy(TARGET)
        raw["reference"]["lon"] = lon
        case, _ = case_from_dict(raw)
        assert case.target.lon_deg == lon


@pytest.mark.slow
def test_translational_energy_identity_over_one_orbit():
    """Unsaturated exact PD+ (gamma = 0) gives m e'' + (C + Kd) e' + Kp e = 0 with C skew, so the energy
    1/2 m |e'|^2 + 1/2 Kp |e|^2 decays at Kd |e'|^2: int |e'|^2 dt -> Kp |e0|^2 / (2 Kd) = 530000 m^2/s
    (closed form; the integral is a state of the simulation, measured 529999.99999)."""
    raw = copy.deepcopy(TARGET)
    raw["simulation"] = {"t_final": 5896.0, "sample": 20.0}
    tr = _run(raw)
    e0 = np.array([0.0, 900.0, -500.0])
    expected = 0.5 * 0.5 * (e0 @ e0) / 0.5  # (kp/2) |e0|^2 / kd with kp = kd = 0.5
    assert math.isclose(tr.functionals()["J_vel"], expected, rel_tol=1e-6)


@pytest.mark.slow
def test_section_7_3_analyses_quick(quick_study):
    # the reproduce baseline's quick runs, shared (tests/conftest.py; both in the pointing kernels' group)
    r1 = quick_study("section-7.3.1")
    rows = {r["label"]: r for r in r1["rows"]}
    assert rows["max footprint distance after 100 s [m]"]["measured"] < 0.05
    assert 6.0 <= rows["follower boresight misses the Earth until [s]"]["measured"] <= 14.0
    r2 = quick_study("section-7.3.2")
    rows = {r["label"]: r for r in r2["rows"]}
    # the text: smaller desired rates on the second pass (Earth rotation lengthens the range)
    assert rows["max |omega_fd| first pass / second pass"]["measured"] > 2.0
    assert rows["eta_fd after one revolution"]["measured"] < 0.0  # thesis: negative after one revolution
    assert rows["max boresight (z) component of omega_d [rad/s]"]["measured"] < 1e-12
    for r in r1["rows"] + r2["rows"]:
        assert set(r) == {"label", "thesis", "measured", "rel_diff", "note"}


def test_the_adaptive_and_hybrid_paths_share_the_rhs_compilation():
    """The adaptive path hands the kernel C-contiguous rows, and the jump distances call the right-hand side
    with a run-time flag: one compiled signature of ``_rhs`` (each extra one took 10-20 s on a fresh clone)."""
    from toolbox.guidance import _pointing_kernel as K
    from toolbox.guidance.pointing import PointingHybridSystem

    raw = copy.deepcopy(TARGET)
    raw["simulation"] = {"t_final": 2.0, "sample": 1.0}
    tr = _run(raw)  # adaptive (DOP853)
    raw["controller"].pop("law")
    raw["controller"].update({"attitude_law": "hybrid-formation", "sigma": 0.1})
    case, _ = case_from_dict(raw)
    d = PointingHybridSystem(case).jump_distance(0.0, tr.x[0])
    assert d.shape == (2,) and np.all(np.isfinite(d))
    # called from Python, so its signatures are listed even when they came from the disk cache
    sigs = [str(s) for s in K.pointing_rhs.signatures]
    assert sigs and not [s for s in sigs if "'A'" in s], sigs
    # _rhs is called from compiled code only: listed when it was compiled in this process (a fresh cache)
    assert not [s for s in map(str, K._rhs.signatures) if "'A'" in s or "Literal" in s]
