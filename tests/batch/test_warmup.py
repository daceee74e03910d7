"""The campaign warm-up counts compilations (not cache loads), and its progress line says which happened."""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.core import event

from toolbox.batch import DEFAULT_CAMPAIGN
from toolbox.batch.spec import CampaignSpec
from toolbox.batch.warmup import CompileCounter, warm_up, warmup_message


def test_the_counter_counts_outermost_compilations_only():
    @njit
    def inner(x):
        return 2.0 * x

    @njit
    def outer(x):
        return inner(x) + 1.0  # inner compiles inside outer's compilation: one outermost event

    counter = CompileCounter()
    with event.install_listener("numba:compile", counter):
        assert outer(1.0) == 3.0
        assert counter.count == 1
        outer(2.0)  # compiled: no event
        assert counter.count == 1
        outer(np.float32(1.0))  # a new signature compiles again
        assert counter.count == 2


def test_a_second_warm_up_loads_everything():
    spec = CampaignSpec.from_dict({k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()})
    warm_up(spec)  # compiled or loaded: either way in this process now
    seconds, compiled = warm_up(spec)
    assert compiled == 0 and seconds >= 0.0
    assert warmup_message(seconds, 0).startswith("loaded the kernels from the Numba cache in ")


def test_the_message_names_the_compilations():
    assert warmup_message(5.26, 1) == ("compiled 1 kernel in 5.3 s (the first run of this configuration on this "
                                       "machine; later runs load them from the Numba cache)")
    assert warmup_message(9.0, 2).startswith("compiled 2 kernels in 9.0 s")
    assert warmup_message(0.044, 0) == "loaded the kernels from the Numba cache in 0.04 s"


def test_a_warm_up_that_compiles_says_so(monkeypatch):
    """warm_up counts what its runs compile: here each run compiles a new function (a kernel's stand-in)."""
    import toolbox.batch.warmup as W

    def run_compiling(*args, **kwargs):
        @njit
        def kernel(x):
            return x + 1.0

        return kernel(1.0)

    monkeypatch.setattr(W, "simulate_batch", run_compiling)
    spec = CampaignSpec.from_dict({k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()})
    checks = []
    seconds, compiled = warm_up(spec, check=lambda: checks.append(1))
    assert compiled == len(spec.variants) == len(checks) == 1
    assert warmup_message(seconds, compiled).startswith("compiled 1 kernel in ")


def test_startup_counts_the_warm_up_once(monkeypatch):
    """startup_s is the time from the call to the end of the warm-up: a warm-up of 0.3 s adds 0.3 s to it,
    not 0.6 s, and startup_s never exceeds wall_s."""
    import time

    import toolbox.batch.campaign as C
    from toolbox.batch import run_campaign

    real = C._warmup

    def slow_warmup(spec, check=lambda: None):
        real(spec, check)  # the kernels are in this process after this
        time.sleep(0.3)
        return 0.3, 0

    spec = {k: dict(v) for k, v in DEFAULT_CAMPAIGN.items()}
    run_campaign(spec, runs=64, progress=False)
    monkeypatch.setattr(C, "_warmup", slow_warmup)
    res = run_campaign(spec, runs=64, progress=False)
    assert 0.3 <= res.startup_s < 0.55, res.startup_s  # counted twice, it would be 0.6 s or more
    assert res.startup_s <= res.wall_s
