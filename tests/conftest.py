"""Shared test configuration.

Hypothesis runs deterministically (``derandomize=True``): the same examples on
every run and every machine, so a red test is reproducible and a green one is
not luck.  ``deadline=None`` because the first call of a Numba kernel compiles
it (or loads it from the cache), which would otherwise trip the per-example
deadline.  Set ``HYPOTHESIS_PROFILE=thorough`` for a longer local search.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "toolbox",
    derandomize=True,
    max_examples=60,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    derandomize=True,
    max_examples=1000,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "toolbox"))


#: Tests that are not unit tests: whole scenarios end to end (every example through every CLI
#: command, every notebook in a fresh kernel, every ``toolbox reproduce`` study in quick mode),
#: the 200-run simulation checks of the theorems, the CLI in subprocesses and the Dask campaigns.
#: Marked ``slow`` so ``make test-fast`` (``-m "not slow"``) leaves them out; ``make test`` runs
#: them all.  (Tests can also carry ``@pytest.mark.slow`` themselves.)
SLOW_TESTS = (
    "tests/test_examples.py::test_example_simulates_and_reports",
    "tests/test_examples.py::test_report_of_kind_variants_keeps_the_summary",
    "tests/test_examples.py::test_example_checks",
    "tests/test_examples.py::test_example_campaign",
    "tests/test_notebooks.py::",
    "tests/analysis/test_reproduce_baseline.py::test_quick_mode_values_unchanged_and_explained",
    "tests/conditions/test_verify.py::test_verify_feasible_200_runs",
    "tests/conditions/test_verify.py::test_verify_new_theorems_feasible_200_runs",
    "tests/conditions/test_verify.py::test_verify_6_1_cascade_200_runs",
    "tests/conditions/test_verify.py::test_verify_6_2_cascade_200_runs",
    "tests/conditions/test_verify.py::test_verify_6_5_i2_200_runs",
    "tests/conditions/test_verify.py::test_verify_8_nsb_200_runs",
    "tests/cli/test_cli.py::",
    "tests/batch/test_campaign.py::",
    "tests/batch/test_campaign_cli.py::",
)


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        if item.nodeid.startswith(SLOW_TESTS):
            item.add_marker(pytest.mark.slow)
