"""Translational campaigns (Chapter 6 laws) from a CampaignSpec."""

import numpy as np
import pytest

from toolbox.batch import DEFAULT_CAMPAIGN, CampaignSpec, run_translational_campaign
from toolbox.batch.distributions import initial_states
from toolbox.errors import ToolboxInputError
from toolbox.formation.translational import TranslationalGains, batch_translational


def _spec(**tr):
    d = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    d["campaign"].update(runs=96, seed=3, rho_sd=50.0, rho_dot_sd=[0.5, 5.0])
    d["translational"] = {"t_final": 40.0, "dt": 0.5, "rho_d": [10.0, 20.0, -30.0], "laws": [
        {"name": "(6.23)", "law": "i2-exp", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3, "k1": 1e-4, "k2": 1e-2},
        {"name": "(6.19)", "law": "sliding", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3},
        {"name": "(6.31)", "law": "scalar-exp", "K_p": 0.1, "K_d": 10.0, "gamma": 1e-3, "k1": 1e-4, "k2": 1e-2}]}
    d["translational"].update(tr)
    return d


def test_translational_campaign_runs_the_three_laws_on_seeded_states():
    a = run_translational_campaign(_spec(), chunk_size=96)
    b = run_translational_campaign(_spec(), chunk_size=17)
    st = initial_states(3, 0, 96, 96, "uniform", (0.1, 0.1), (50.0, 50.0), (0.5, 5.0))
    np.testing.assert_array_equal(a["rho0"], st["rho0"])
    np.testing.assert_array_equal(a["rho_dot0"], st["rho_dot0"])
    assert set(a["laws"]) == {"(6.23)", "(6.19)", "(6.31)"}
    for name in a["laws"]:
        for f in ("J_pos", "J_vel", "J_pow"):
            np.testing.assert_array_equal(a["laws"][name][f], b["laws"][name][f])  # chunk-independent
            assert a["laws"][name]["summary"][f]["mean"] == pytest.approx(np.mean(a["laws"][name][f]))
    # the same numbers as the formation module's own batch (one source of truth)
    g = TranslationalGains("sliding", K_p=0.1, K_d=10.0, gamma=1e-3)
    ref = batch_translational(g, st["rho0"], st["rho_dot0"], t_final=40.0, dt=0.5, rho_d=(10.0, 20.0, -30.0))
    np.testing.assert_array_equal(a["laws"]["(6.19)"]["J_pow"], ref["J_pow"])
    assert a["provenance"]["translational"]["laws"]["(6.23)"]["equation"] == "(6.23)"


@pytest.mark.parametrize("over, field", [({"dt": -1.0}, "translational.dt"), ({"bogus": 1}, "translational.bogus"),
                                         ({"laws": [{"law": "pid"}]}, "translational.laws[0].law"),
                                         ({"laws": [{"law": "sliding", "K_p": -1.0}]}, "translational.laws[0].K_p")])
def test_bad_translational_sections_name_the_field(over, field):
    with pytest.raises(ToolboxInputError) as e:
        CampaignSpec.from_dict(_spec(**over))
    assert e.value.field == field


def test_translational_needs_rho_sd():
    d = _spec()
    del d["campaign"]["rho_sd"]
    with pytest.raises(ToolboxInputError, match="rho_sd"):
        run_translational_campaign(d)
