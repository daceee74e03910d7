"""Campaign figures (toolbox.plots.campaign, ``toolbox campaign --plot``): valid PNGs, written atomically.

The band of the error angle is checked against the recorded trajectories themselves, and the
angle against its closed form 2 arccos|eta~| of the roll-180 state (180 deg).
"""

from __future__ import annotations

import copy
import json

import matplotlib.image as mpimg
import numpy as np
import pytest
from click.testing import CliRunner

from toolbox.batch import CampaignSpec, run_campaign
from toolbox.cli import main
from toolbox.plots.campaign import (
    HISTOGRAM_METRICS,
    error_angle_deg,
    plot_campaign_bands,
    plot_campaign_histograms,
    write_campaign_figures,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TINY = {
    "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "equilibrium": "shortest"},
    "initial": {"q": [0.0, 1.0, 0.0, 0.0], "w": [0.01, 0.0, 0.0]},
    "simulation": {"t_final": 2.0, "solver": "RK4"},
    "campaign": {"runs": 12, "seed": 3, "q": "uniform", "w": "normal", "w_sd": 0.02, "record": [0, 1, 2, 3]},
}


@pytest.fixture(scope="module")
def tiny():
    return run_campaign(CampaignSpec.from_dict(copy.deepcopy(TINY)), progress=False)


def _valid_png(path):
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100


def test_error_angle_closed_form():
    x = np.zeros((3, 11))
    x[:, 7] = 1.0  # q_d = identity
    x[0, 0:4] = [0.0, 1.0, 0.0, 0.0]  # roll 180
    x[1, 0:4] = [np.cos(np.pi / 8), 0.0, np.sin(np.pi / 8), 0.0]  # 45 deg about y
    x[2, 0:4] = [-np.cos(np.pi / 8), 0.0, -np.sin(np.pi / 8), 0.0]  # the same attitude, other sign
    np.testing.assert_allclose(error_angle_deg(x), [180.0, 45.0, 45.0], atol=1e-9)


def test_figures_are_valid_pngs_and_no_temp_files_remain(tiny, tmp_path):
    paths = write_campaign_figures(tiny, tmp_path / "figs")
    assert [p.name for p in paths] == ["campaign_histograms.png", "campaign_error_bands.png"]
    for p in paths:
        _valid_png(p)
    assert sorted(q.name for q in (tmp_path / "figs").iterdir()) == sorted(p.name for p in paths)


def test_band_is_the_percentiles_of_the_recorded_runs(tiny):
    import matplotlib.pyplot as plt

    fig = plot_campaign_bands(tiny)
    ax = fig.axes[0]
    theta = np.stack([error_angle_deg(tr["x"]) for tr in tiny.trajectories.values()])
    median = ax.get_lines()[0].get_ydata()
    np.testing.assert_allclose(median, np.median(theta, axis=0), atol=1e-12)
    assert len(tiny.trajectories) == 4
    assert "[deg]" in ax.get_ylabel() and "[s]" in ax.get_xlabel()
    assert ax.get_legend() is not None
    plt.close(fig)


def test_histograms_use_extra_metrics_when_the_summary_has_them(tiny):
    import matplotlib.pyplot as plt

    # a result whose summary has the functionals only: two panels
    plain = copy.copy(tiny)
    plain.variants = {n: dict(a) for n, a in tiny.variants.items()}
    only = tiny.summary()
    for n in only["variants"]:
        for k in ("peak_torque", "peak_torque_axis", "settling_time"):
            only["variants"][n].pop(k, None)
    plain.summary = lambda: only
    fig = plot_campaign_histograms(plain)
    assert [a.get_xlabel() for a in fig.axes] == [HISTOGRAM_METRICS["J_p"], HISTOGRAM_METRICS["J_q"]]
    plt.close(fig)
    # a result whose kernels also report the peak torque, its axis and the settling time
    extra = copy.copy(tiny)
    extra.variants = {n: dict(a) for n, a in tiny.variants.items()}
    base = tiny.summary()
    for n, a in extra.variants.items():
        a["peak_torque"] = np.linspace(0.1, 0.5, tiny.runs)
        a["peak_torque_axis"] = np.arange(tiny.runs) % 3
        a["settling_time"] = np.linspace(5.0, 9.0, tiny.runs)
        for k in ("peak_torque", "peak_torque_axis", "settling_time"):
            base["variants"][n][k] = {"mean": float(np.mean(a[k]))}
    extra.summary = lambda: base
    fig = plot_campaign_histograms(extra)
    labels = [a.get_xlabel() for a in fig.axes]
    assert labels == [HISTOGRAM_METRICS[k] for k in ("J_p", "J_q", "peak_torque", "peak_torque_axis", "settling_time")]
    assert all("[" in lab and "]" in lab for lab in labels)  # a unit on every axis
    bars = fig.axes[3].patches
    assert [b.get_height() for b in bars] == [4, 4, 4]  # 12 runs over 3 axes
    plt.close(fig)


def test_cli_campaign_plot(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("""
[controller]
law = "pd+"
kp = 1.0
kd = 2.0
[initial]
q = [0.0, 1.0, 0.0, 0.0]
w = [0.01, 0.0, 0.0]
[simulation]
t_final = 2.0
solver = "RK4"
[campaign]
runs = 8
seed = 0
q = "initial"
q_sd_deg = 10.0
w = "initial"
record = [0, 1]
""")
    res = CliRunner().invoke(main, ["campaign", str(f), "--out", str(tmp_path / "c.npz"), "--plot",
                                    str(tmp_path / "figs"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert len(out["figures"]) == 2
    for p in out["figures"]:
        _valid_png(tmp_path / "figs" / p.split("/")[-1])
