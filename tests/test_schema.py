"""One scenario file per law through simulate, check and campaign (the law table of
toolbox.control.schema), the campaign's initial-state choices, and unknown-key errors."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest
from click.testing import CliRunner

from toolbox.cli import main
from toolbox.conditions import check_from_scenario
from toolbox.control.schema import LAWS
from toolbox.errors import ToolboxInputError
from toolbox.scenario import parse_toml, scenario_from_dict, simulate_any

# one non-default gain set per law (every key of the law's gains class that is a number)
GAINS = {
    "pd+": 'kp = 1.5\nkd = 2.5\nequilibrium = "shortest"',
    "sliding": "kq = 1.2\nkw = 2.2\ngamma = 0.9",
    "pd+exp": "kp = 1.1\nkd = 1.7\nk1 = 0.2\nk2 = 0.3",
    "pd+nonlinear": 'kp = 0.8\nkd = 2.1\nalpha = {kind = "cosh", k = 0.5}\nbeta = {kind = "cosh", k = 0.5}\n'
                    'nu = {kind = "1-tanh", k = 0.5}',
    "hybrid-pd+": "kp = 1.3\nkd = 2.4\nsigma = 0.15",
    "hybrid-sliding": "kq = 1.0\nkw = 2.0\ngamma = 1.0\nsigma = 0.2",
    "supervisor": "pd = {kp = 4.0, kd = 5.0}\nsliding = {kq = 0.5, kw = 1.0, gamma = 1.0}",
    "output-feedback": "kp = 39.15\nkd = 2.42\nlp = 62.0\nld = 9.834",
    "output-feedback-exp": "kp = 45.0\nkd = 3.0\nlp = 80.0\nld = 12.0\nk1 = 0.05\nk2 = 0.05\nk3 = 0.05",
    "hybrid-output-feedback": "kp = 38.77\nkd = 2.3751\nlp = 61.2155\nld = 19.4758\nsigma = 0.1\ndelta = 0.8\nlam = 0.1",
}

BASE = """
name = "schema {law}"
[spacecraft]
inertia = [4.35, 4.33, 3.664]
[controller]
law = "{law}"
{gains}
[initial]
euler = [150.0, -20.0, 40.0]
w = [0.05, -0.02, 0.03]
[simulation]
t_final = 2.0
solver = "RK4"
dt = 0.01
[bounds]
w_d = 0.0
disturbance = 0.001
delta_w = 1.0
[campaign]
runs = 3
seed = 2
q = "initial"
w = "initial"
"""


def scenario_text(law: str, extra: str = "") -> str:
    return textwrap.dedent(BASE.format(law=law, gains=GAINS[law])) + textwrap.dedent(extra)


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def cli(*args):
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.output


def test_every_law_has_a_row_and_the_gains_keys_are_the_class_fields():
    assert set(GAINS) == set(LAWS)
    for name, s in LAWS.items():
        assert set(s.gain_keys) <= s.keys
        assert {"law", "disturbance_known", "torque_limit", "theorem"} <= s.keys


@pytest.mark.parametrize("law", list(GAINS))
def test_one_file_through_simulate_check_and_campaign(law, tmp_path):
    path = write(tmp_path, scenario_text(law))
    code, out = cli("simulate", path, "--json")
    assert code == 0, out
    sim = json.loads(out)
    assert sim["law"] == law and sim["J_p"] > 0

    theorem = LAWS[law].theorem
    code, out = cli("check", path, "--json")
    if theorem is None:
        assert code == 2 and "controller.law" in out and "no stability theorem" in out
    else:
        v = json.loads(out)
        assert v["theorem"] == theorem
        assert code == (0 if v["passed"] else 1), out

    code, out = cli("campaign", path, "--json", "--out", str(tmp_path / "c.npz"))
    if not LAWS[law].batched:
        assert code == 2
        assert f"controller.law: law '{law}' has no batched kernel" in out
        return
    assert code == 0, out
    camp = json.loads(out)
    assert camp["runs"] == 3
    # q = "initial", w = "initial", no dispersion: every run is the scenario's manoeuvre
    for f in ("J_p", "J_q", "J_w"):
        assert camp[f]["min"] == pytest.approx(sim[f], rel=1e-9)
        assert camp[f]["max"] == pytest.approx(sim[f], rel=1e-9)


@pytest.mark.parametrize("law", ["pd+", "hybrid-sliding"])
def test_campaign_runs_equal_simulate_rk4(law):
    """q = "initial", q_sd_deg = 0, w = "initial", w_sd = 0: each run equals simulate (RK4, same dt) to 1e-9,
    with the file's [disturbance], [reference] and torque_limit (every batched law without them:
    test_one_file_through_simulate_check_and_campaign)."""
    from toolbox.batch import CampaignSpec, run_campaign

    extra = ("[disturbance]\nconstant = [0.002, -0.001, 0.0005]\namplitude = [0.001, 0.0, 0.002]\n"
             "frequency = [0.5, 0.0, 1.0]\n[reference]\ntype = \"sinusoid\"\n")
    d = parse_toml_text(scenario_text(law, extra))
    d["controller"]["torque_limit"] = 0.4
    sim = simulate_any(d)
    res = run_campaign(CampaignSpec.from_dict(d), progress=False)
    for f in ("J_p", "J_q", "J_w"):
        np.testing.assert_allclose(res["base"][f], sim[f], rtol=1e-9, atol=0.0)
    if LAWS[law].hybrid:
        np.testing.assert_array_equal(res["base"]["jumps"], sim["jumps"])


def parse_toml_text(text):
    import tomllib

    return tomllib.loads(text)


def test_campaign_disperses_around_initial():
    from toolbox.batch import CampaignSpec, run_campaign
    from toolbox.attitude.quaternion import from_euler

    d = parse_toml_text(scenario_text("pd+"))
    d["campaign"].update(runs=64, q_sd_deg=10.0, w_sd=0.01)
    res = run_campaign(CampaignSpec.from_dict(d), progress=False)
    q_c = from_euler(150.0, -20.0, 40.0, degrees=True)
    ang = np.degrees(2 * np.arccos(np.clip(np.abs(res.q0 @ q_c), 0, 1)))
    assert 3.0 < np.median(ang) < 25.0 and ang.max() < 60.0  # ~ chi_3 * 10 deg, never a random attitude
    np.testing.assert_allclose(np.linalg.norm(res.q0, axis=1), 1.0, rtol=1e-12)
    assert np.std(res.w0 - np.array([0.05, -0.02, 0.03]), axis=0) == pytest.approx([0.01] * 3, rel=0.3)


def test_campaign_with_initial_must_say_what_it_draws(tmp_path):
    text = scenario_text("pd+").replace('q = "initial"\n', "")
    code, out = cli("campaign", write(tmp_path, text), "--json", "--out", str(tmp_path / "c.npz"))
    assert code == 2 and "error: campaign.q: the file has [initial]" in out
    text = scenario_text("pd+").replace('w = "initial"\n', "")
    code, out = cli("campaign", write(tmp_path, text), "--json", "--out", str(tmp_path / "c.npz"))
    assert code == 2 and "error: campaign.w: the file has [initial]" in out
    # a file without [initial] may leave the choice to the defaults (Haar q, normal w)
    from toolbox.batch import CampaignSpec

    d = parse_toml_text(scenario_text("pd+"))
    del d["initial"]
    del d["campaign"]["q"], d["campaign"]["w"]
    spec = CampaignSpec.from_dict(d)
    assert (spec.q, spec.w, spec.w_sd) == ("uniform", "normal", (0.1, 0.1))
    d["campaign"]["q"] = "initial"
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == "campaign.q" and "has none" in e.value.problem


@pytest.mark.parametrize("section, key", [("campaign", "bogus"), ("bounds", "w_dd"), ("controller", "kq")])
@pytest.mark.parametrize("command", ["simulate", "check", "campaign"])
def test_unknown_keys_are_errors_in_every_command(section, key, command, tmp_path):
    text = scenario_text("pd+").replace(f"[{section}]\n", f"[{section}]\n{key} = 1.0\n")
    args = [command, write(tmp_path, text)]
    if command == "campaign":
        args += ["--out", str(tmp_path / "c.npz")]
    code, out = cli(*args)
    assert code == 2
    assert out.startswith(f"error: {section}.{key}: unknown")


@pytest.mark.parametrize("new, field, problem", [
    ('w = "initial"\nq_sd_deg = -1.0\n', "campaign.q_sd_deg", ">= 0"),
    ('w = "gaussian"\n', "campaign.w", "unknown distribution"),
    ('w = "initial"\nruns = "3"\n', "campaign.runs", "integer"),
])
def test_bad_campaign_values(new, field, problem):
    text = scenario_text("pd+").replace("runs = 3\n", "") if "runs" in new else scenario_text("pd+")
    d = parse_toml_text(text.replace('w = "initial"\n', new))
    with pytest.raises(ToolboxInputError) as e:
        scenario_from_dict(d)  # simulate validates [campaign] too
    assert e.value.field == field and problem in e.value.problem


def test_campaign_solver_noise_and_perturbations_are_stated():
    from toolbox.batch import CampaignSpec, run_campaign

    d = parse_toml_text(scenario_text("pd+"))
    d["simulation"]["solver"] = "RK45"  # an adaptive solver asked for by name: the kernels cannot honour it
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == "simulation.solver" and "adaptive" in e.value.problem
    d["simulation"]["solver"] = "auto"  # the default: campaigns run RK4 at dt, as their provenance says
    assert CampaignSpec.from_dict(d).solver == "rk4"
    d["simulation"]["solver"] = "RK4"
    d["noise"] = {"sigma_q": 0.05, "sigma_w": 0.01, "seed": 4}
    spec = CampaignSpec.from_dict(d)
    assert (spec.noise.sigma_q, spec.noise.sigma_w, spec.noise.seed) == (0.05, 0.01, 4)
    assert spec.noise.distribution == "box" and spec.describe()["noise"]["distribution"] == "box"  # the default
    noisy = run_campaign(spec, progress=False)["base"]["J_p"]
    d["noise"]["distribution"] = "box"  # stated: the same campaign
    assert np.array_equal(run_campaign(CampaignSpec.from_dict(d), progress=False)["base"]["J_p"], noisy)
    d["noise"]["distribution"] = "ball"  # still selectable, and a different stream
    spec_ball = CampaignSpec.from_dict(d)
    assert spec_ball.noise.distribution == "ball" and spec_ball.describe()["noise"]["distribution"] == "ball"
    ball = run_campaign(spec_ball, progress=False)["base"]["J_p"]
    assert np.all(ball != noisy)
    d["noise"]["distribution"] = "gauss"
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == "noise.distribution"
    del d["noise"]
    clean = run_campaign(CampaignSpec.from_dict(d), progress=False)["base"]["J_p"]
    assert np.all(noisy != clean) and np.all(clean == clean[0])
    d["perturbations"] = {"drag": True}
    d["orbit"] = {}
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(d)
    assert e.value.field == "perturbations"


def test_hybrid_output_feedback_delta_is_one_value(tmp_path):
    """simulate and check read the same delta: the reset level of (4.33) is Theorem 4.3's delta_q."""
    d = parse_toml_text(scenario_text("hybrid-output-feedback"))
    spec, _ = scenario_from_dict(d).hybrid
    v = check_from_scenario(d)
    assert spec.gains.delta == v.gains["delta"] == 0.8
    kd, ld, jM = 2.3751, 19.4758, 4.35
    psi = v.condition("psi positive (ld above ld*)")
    assert psi.bound == pytest.approx(2 * (kd + 0.5 * jM * 1.0) / 0.8, rel=1e-12)  # (B.223) at delta_q = delta
    # left out: the Section 4.4.3 value 0.9 in both
    del d["controller"]["delta"]
    spec, _ = scenario_from_dict(d).hybrid
    v = check_from_scenario(d)
    assert spec.gains.delta == v.gains["delta"] == 0.9
    assert v.condition("psi positive (ld above ld*)").bound == pytest.approx(2 * (kd + 0.5 * jM) / 0.9, rel=1e-12)
    # the checker's old name is not a key of the law
    d["controller"]["delta_q"] = 0.5
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(d)
    assert e.value.field == "controller.delta_q"


FORMATION = """
kind = "formation"
mode = "translation"
[follower]
mass = 80.0
rho = [0.0, -100.0, 0.0]
[controller]
law = "{law}"
K_p = 0.2
K_d = 3.0
gamma = 0.05
{extra}
[bounds]
force = 0.01
[simulation]
t_final = 20.0
"""


@pytest.mark.parametrize("law, extra, theorem, gamma_t", [
    ("sliding", "", "6.4", 0.05),
    ("i2-exp", "k_i = 0.02\nk_xi = 0.5", "6.5", 0.04),
])
def test_check_on_a_formation_goes_to_its_chapter_6_theorem(law, extra, theorem, gamma_t, tmp_path):
    path = write(tmp_path, textwrap.dedent(FORMATION.format(law=law, extra=extra)))
    code, out = cli("check", path, "--json")
    v = json.loads(out)
    assert code == (0 if v["passed"] else 1), out
    assert v["theorem"] == theorem
    assert (v["gains"]["kpt"], v["gains"]["kdt"], v["gains"]["m_f"]) == (0.2, 3.0, 80.0)
    assert v["gains"]["gamma_t"] == pytest.approx(gamma_t, rel=1e-15)
    code, out = cli("simulate", path, "--json")  # the same file simulates, [bounds] included
    assert code == 0, out
    code, out = cli("campaign", path, "--out", str(tmp_path / "c.npz"))
    assert code == 2 and out.startswith("error: kind: campaigns run attitude scenarios")
    # an attitude theorem on a formation file: named, not silently remapped
    d = parse_toml(path)
    d["controller"]["theorem"] = "3.5"
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(d)
    assert e.value.field == "controller.theorem" and f"Theorem {theorem}" in e.value.problem


def test_check_on_synchronization_reads_leader_and_follower_gains():
    d = {"kind": "synchronization", "controller": {"law": "sliding"},
         "leader": {"kq": 1.0, "kw": 2.0, "gamma": 1.0}, "follower": {"kq": 1.5, "kw": 2.5, "gamma": 0.5},
         "bounds": {"disturbance": 0.001}}
    v = check_from_scenario(d)
    assert v.theorem == "6.2"
    assert (v.gains["kp"], v.gains["kd"], v.gains["kfp"], v.gains["kfd"], v.gains["gamma_f"]) == (1.0, 2.0, 1.5, 2.5, 0.5)
    d["leader"]["kp"] = 1.0  # a PD+ key under the sliding law
    with pytest.raises(ToolboxInputError) as e:
        check_from_scenario(d)
    assert e.value.field == "leader.kp"
