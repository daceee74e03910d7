"""Hypothesis: a value of the wrong TOML type in any key of any kind's schema is one ToolboxInputError
naming that key, in the Python API (``simulate_any``) as on the command line."""

from __future__ import annotations

import copy

from hypothesis import HealthCheck, given, settings, strategies as st

from toolbox.errors import ToolboxInputError
from toolbox.scenario import simulate_any

from .cases import EXAMPLES, leaves, load

#: every key of every example file: each kind, each law's gains and extra keys, [campaign], [bounds]
KEYS = [(p.stem, sec, key, v) for p in sorted(EXAMPLES.glob("*.toml")) for sec, key, v in leaves(load(p.stem))]
SCALARS = st.one_of(st.booleans(), st.integers(-10, 10), st.floats(-1e3, 1e3, allow_nan=False), st.text(max_size=4))


def wrong_type(v):
    """A strategy of TOML values whose type differs from the valid value ``v``."""
    text = st.text(max_size=5)
    tables = st.dictionaries(st.sampled_from(["a", "k", "x"]), SCALARS, min_size=1, max_size=2)
    if isinstance(v, bool):
        return st.one_of(text, st.floats(-1e3, 1e3, allow_nan=False), st.lists(SCALARS, max_size=3), tables)
    if isinstance(v, (int, float)):  # a list of text: some gains take 3 numbers or a 3x3 matrix
        return st.one_of(text, st.booleans(), st.lists(text, min_size=1, max_size=3), tables)
    if isinstance(v, str):  # not +-1: an equilibrium may be given as +1 or -1
        return st.one_of(st.integers(2, 50), st.floats(2.0, 1e3), st.booleans(),
                         st.lists(text, min_size=1, max_size=2), tables)
    if isinstance(v, list):
        return st.one_of(text, st.booleans(), tables, st.lists(text, min_size=1, max_size=4))
    return st.one_of(text, st.integers(), st.lists(SCALARS, max_size=2))  # a table


def test_the_keys_span_every_kind():
    from toolbox.scenario import KINDS

    kinds = {load(base).get("kind", "attitude") for base, *_ in KEYS}
    assert kinds == KINDS and len(KEYS) > 300


@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_wrong_type_names_the_key(data):
    base, sec, key, v = data.draw(st.sampled_from(KEYS), label="key")
    bad = data.draw(wrong_type(v), label="value")
    d = copy.deepcopy(load(base))
    d[sec][key] = bad
    try:
        simulate_any(d, source=base)
    except ToolboxInputError as exc:
        assert key in exc.field, f"{base} [{sec}] {key} = {bad!r}: field {exc.field!r}"
        assert "\n" not in str(exc)
    else:
        raise AssertionError(f"{base} [{sec}] {key} = {bad!r} was accepted")
