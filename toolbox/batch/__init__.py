"""Compiled batched Monte Carlo kernels and the campaign runner.

Public API::

    from toolbox.batch import CampaignSpec, run_campaign, DEFAULT_CAMPAIGN
    spec = CampaignSpec.from_dict(parsed_toml)          # ToolboxInputError on bad input
    res = run_campaign(spec, runs=None, seed=None, workers=None, chunk_size=None,
                       dask=False, scheduler=None, progress=None)
    res.to_json_dict(); res.save("campaign.npz"); res.summary()

    simulate_batch(loop, q0s, w0s, t_final, dt=0.01, sign=None,   # array level; loop: ClosedLoop
                   noise_samples=None, run_index=None)             # or HybridLoop(body, law_spec(...))
    run_translational_campaign(spec, runs=None, seed=None, chunk_size=4096, orbit=None)  # Chapter 6

Scenario keys added: ``[controller] law = "hybrid-pd+" | "hybrid-sliding"`` (with sigma),
``[campaign] noise = {sigma_q, sigma_w, seed}``, and a ``[translational]`` section.
"""

from .campaign import CampaignResult, accuracy_check, run_campaign
from .engine import BatchRun, HybridLoop, equilibrium_signs, simulate_batch
from .models import BATCH_MODELS, register_model
from .spec import DEFAULT_CAMPAIGN, CampaignSpec, Variant, controller_from_dict
from .campaign import run_translational_campaign

__all__ = [
    "CampaignSpec",
    "CampaignResult",
    "Variant",
    "DEFAULT_CAMPAIGN",
    "run_campaign",
    "accuracy_check",
    "simulate_batch",
    "BatchRun",
    "HybridLoop",
    "equilibrium_signs",
    "controller_from_dict",
    "register_model",
    "run_translational_campaign",
    "BATCH_MODELS",
]
