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
