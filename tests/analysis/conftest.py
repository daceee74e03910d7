"""Reproduction-study results shared within a test session.

A study's quick-mode result (what ``toolbox.reproduce.run_study(id, quick=True)`` computes, all
keys kept) is computed once per worker and handed to every test that reads it; the tests that
share one carry the same ``xdist_group`` (``study-<id>``), so ``make test`` (``--dist loadgroup``)
runs them on one worker.  The results are read, never modified.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

from toolbox.reproduce import STUDIES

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
