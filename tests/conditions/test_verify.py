"""Seeded Monte Carlo check of the predictions (200 runs per simulable theorem)."""

import pytest

from toolbox.conditions import Bounds, verify
from toolbox.control.gains import DecayFunction, ExpGains, GainFunction, NonlinearGains, SlidingGains

B = Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.001, delta_w=1.0)
NL = NonlinearGains(40.0, 3.0, GainFunction("cosh", 0.1), GainFunction("cosh", 0.1), DecayFunction("1-tanh", 0.1))


@pytest.mark.slow
@pytest.mark.parametrize("theorem,gains", [("3.5", SlidingGains(1.0, 2.0, 1.0)), ("3.9", ExpGains(1.0, 3.0, 0.1, 0.1)),
                                           ("3.10", NL)])
def test_verify_feasible_200_runs(theorem, gains):
    r = verify(theorem, gains, B, runs=200, seed=2024)
    assert r.feasible
    assert r.v_increase_violations == 0, r
    assert r.entered == r.runs and r.stayed == r.runs and r.ended_inside == r.runs, r
    assert r.prediction_holds


def test_verify_infeasible_reports_failed_condition():
    # residual outside the region (closed form) -- simulation shows the prediction is conservative
    r = verify("3.9", ExpGains(1.0, 3.0, 0.1, 0.1), Bounds(w_d=0.01, w_d_dot=0.001, disturbance=0.0017), runs=10, seed=1)
    assert not r.feasible and "ultimate bound inside operating region" in r.failed_conditions
    assert r.v_increase_violations == 0  # behaviour does not break
    d = r.to_dict()
    assert d["prediction_holds"] is True


def test_verify_rejects_unsimulable():
    from toolbox.errors import ToolboxInputError
    from toolbox.conditions import HybridOutputFeedbackGains

    with pytest.raises(ToolboxInputError):
        verify("4.3", HybridOutputFeedbackGains(), B, runs=1)
