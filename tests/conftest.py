"""Shared test configuration.

Hypothesis runs deterministically (``derandomize=True``): the same examples on
every run and every machine, so a red test is reproducible and a green one is
not luck.  ``deadline=None`` because the first call of a Numba kernel compiles
it (or loads it from the cache), which would otherwise trip the per-example
deadline.  Set ``HYPOTHESIS_PROFILE=thorough`` for a longer local search.
"""

import importlib
import inspect
import os

import pytest
from hypothesis import HealthCheck, settings

from toolbox.reproduce import STUDIES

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
) + (
    # tests that take 2 s or more each with the kernels in Numba's cache (``pytest --durations=0
    # -m "not slow"`` on 2 cores): closed-loop runs over an orbit or many reconfigurations, searches,
    # the CLI in a subprocess, the SIGINT tests; left out of ``make test-fast``, which then stays
    # under 2 minutes
    "tests/analysis/test_notes.py::test_section_4_4_1_energy_balance",
    "tests/analysis/test_notes.py::test_section_8_5_1_static_follower_2_search",
    "tests/analysis/test_notes.py::test_table_4_2_sliding_readings_the_note_rules_out",
    "tests/cli/test_init.py::test_init_refuses_to_overwrite_and_bad_names",
    "tests/conditions/test_certify.py::test_tight_never_more_conservative[3.11-gains2]",
    "tests/conditions/test_certify.py::test_tight_never_more_conservative[4.3-gains3]",
    "tests/conditions/test_certify.py::test_tight_superset_of_closed_form_3_10",
    "tests/conditions/test_chapter8_scenario.py::test_certify_8_tight_threshold_below_the_closed_form",
    "tests/conditions/test_chapter8_scenario.py::test_verify_8_runs_closed_loop_random_reconfigurations",
    "tests/conditions/test_chapter8_scenario.py::test_verify_reconfigurations_unsaturated_keeps_d",
    "tests/guidance/test_nsb.py::test_conflicting_secondary_task_is_sacrificed_primary_kept",
    "tests/guidance/test_nsb.py::test_non_conflicting_tasks_both_converge",
    "tests/guidance/test_nsb.py::test_primary_task_converges_exponentially",
    "tests/guidance/test_nsb_closed_loop.py::test_saturation_respected_and_thesis_dynamic_runs_converge",
    "tests/guidance/test_nsb_escape.py::test_pair_escape_bounds_on_a_fixed_obstacle",
    "tests/guidance/test_nsb_hill_escape.py::test_cw_propagation_matches_the_closed_form",
    "tests/guidance/test_nsb_hill_escape.py::test_no_control_beats_the_hill_bound",
    "tests/guidance/test_nsb_reproduction.py::",
    "tests/guidance/test_pointing_hybrid_formation.py::test_nadir_hybrid_formation_footprints_coincide",
    "tests/guidance/test_pointing_hybrid_formation.py::test_saturated_slew_jumps_during_flow_and_still_converges",
    "tests/hardening/test_bad_inputs.py::test_bad_input_is_one_line[lp-1e9]",
    "tests/hardening/test_bad_inputs.py::test_bad_input_is_one_line_in_a_real_process[w-1e200]",
    "tests/hardening/test_interrupt_and_atomic.py::test_sigint_",
    "tests/hardening/test_wrong_types.py::test_wrong_type_names_the_key",
    "tests/hybrid/test_analyses.py::test_section_4_4_1_claims",
    "tests/hybrid/test_attitude_hybrid.py::test_noise_robustness_hysteresis_vs_sign_feedback",
    "tests/hybrid/test_hybrid_scenarios.py::test_cli_reports_jumps",
    "tests/orbit/test_orbit_scenarios.py::test_cli_relative_orbit_json",
    "tests/orbit/test_orbit_scenarios.py::test_models_agree_through_the_cli",
    "tests/orbit/test_relative.py::test_control_hook_and_functionals_2_125",
    "tests/orbit/test_relative.py::test_true_anomaly_model_in_plane",
    "tests/orbit/test_relative.py::test_unperturbed_section_2_8_2_follower_nearly_at_rest",
    "tests/selection/test_selection_rollout.py::test_cli_select_json",
    "tests/test_examples.py::test_every_axis_has_a_unit_and_legends_cover_no_data[pd_plus]",
    "tests/test_examples.py::test_long_noisy_runs_are_decimated_for_the_figures_only",
    "tests/test_layout.py::test_no_cross_package_private_imports",
    "tests/test_layout.py::test_the_graph_sees_known_edges",
    "tests/tune/test_tune_kinds.py::test_tune_cli_on_a_synchronization_file",
)


#: Files whose tests are spread over both workers (each is long and compiles little of its own);
#: every other file runs whole on one worker (below).
SPREAD_FILES = ("tests/test_examples.py", "tests/test_notebooks.py", "tests/cli/test_cli.py")

#: Tests in other files that need one family of compiled kernels, run on the worker that compiles
#: it: the Chapter 7 pointing kernels take about 70 s to compile on a fresh clone, and these tests
#: sat in four file groups, so both workers compiled them.
KERNEL_GROUPS = {
    "kernels:pointing": (
        "tests/guidance/test_pointing_scenario.py::",
        "tests/guidance/test_pointing_hybrid_formation.py::",
        "tests/sim/test_integrate.py::test_pointing_hybrid_loop",
        "tests/analysis/test_reproduce_baseline.py::test_quick_mode_values_unchanged_and_explained[section-7.3",
    ),
}


def pytest_collection_modifyitems(config, items):
    """Mark the slow tests, and keep each test file on one ``make test`` worker.

    The first call of a compiled kernel in a process compiles it (15-40 s for a batched
    campaign kernel on a fresh clone; later processes load it from Numba's cache), so two
    workers running tests of one file side by side compile the same kernels twice.  Each file
    is therefore one ``xdist_group`` (``--dist loadgroup`` hands whole groups to a worker),
    except :data:`SPREAD_FILES`, the tests that already name a group (the shared
    reproduction studies) and the tests of a kernel family (:data:`KERNEL_GROUPS`).
    """
    for item in items:
        if item.nodeid.startswith(SLOW_TESTS):
            item.add_marker(pytest.mark.slow)
        for group, prefixes in KERNEL_GROUPS.items():
            if item.nodeid.startswith(prefixes) and item.get_closest_marker("xdist_group") is None:
                item.add_marker(pytest.mark.xdist_group(group))
        path = item.nodeid.split("::", 1)[0]
        if path not in SPREAD_FILES and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(f"file:{path}"))


# ---------------------------------------------------------------------------
# Reproduction-study results shared within a test session.
#
# A study's quick-mode result (what ``toolbox.reproduce.run_study(id, quick=True)`` computes, all
# keys kept) is computed once per worker and handed to every test that reads it; the tests that
# share one carry the same ``xdist_group`` (``study-<id>``, or the kernel family's group), so
# ``make test`` (``--dist loadgroup``) runs them on one worker.  The results are read, never modified.
# ---------------------------------------------------------------------------
_RESULTS: dict = {}


def quick_result(study: str) -> dict:
    """``run(quick=True)`` of the study's module (``run()`` when it has no quick mode), once per session."""
    if study not in _RESULTS:
        module = importlib.import_module(STUDIES[study][0])
        kwargs = {"quick": True} if "quick" in inspect.signature(module.run).parameters else {}
        _RESULTS[study] = module.run(**kwargs)
    return _RESULTS[study]


@pytest.fixture(scope="session")
def quick_study():
    """The session's :func:`quick_result`."""
    return quick_result
