"""The top level of a scenario file, checked once for every kind and every command.

Each kind reads its own sections (:data:`KIND_SECTIONS`); its module then checks
the keys inside them.  Here, before any kind-specific parsing:

* an empty file is an error (a scenario needs at least one section);
* ``kind``, ``name``, ``description`` (and the formation's ``mode``) are strings;
* a section read only by other kinds is an error that names the kinds that read it;
* an unknown section is an error listing the sections the file's kind reads;
* a section is a table (``[[followers]]`` and ``[[obstacles]]`` are arrays of tables),
  never a scalar or a list;
* the run's step estimate is within ``[simulation] max_steps`` (:mod:`toolbox.budget`).
"""

from __future__ import annotations

from .budget import check_scenario_budget
from .errors import ToolboxInputError

__all__ = ["KIND_SECTIONS", "TOP_KEYS", "check_structure"]

#: top-level string keys of every kind
TOP_KEYS = {"kind", "name", "description"}
#: sections each kind reads (also the ones other commands read, ``[campaign]`` and ``[bounds]``)
KIND_SECTIONS: dict[str, frozenset] = {
    "attitude": frozenset({"spacecraft", "controller", "initial", "simulation", "reference", "noise", "disturbance",
                           "campaign", "bounds", "orbit", "perturbations", "translational", "tune"}),
    "relative-orbit": frozenset({"orbit", "follower", "leader", "perturbations", "controller", "simulation"}),
    "synchronization": frozenset({"controller", "leader", "follower", "reference", "relative_reference",
                                  "disturbance", "noise", "simulation", "bounds", "tune"}),
    "formation": frozenset({"mode", "leader", "follower", "simulation", "bounds", "orbit", "controller",
                            "disturbance", "perturbations", "noise", "reference", "relative_reference",
                            "disturbance_torque", "tune"}),
    "pointing": frozenset({"reference", "orbit", "spacecraft", "leader", "follower", "controller", "noise",
                           "simulation"}),
    "reconfiguration": frozenset({"orbit", "avoidance", "formation", "controller", "followers", "obstacles", "noise",
                                  "perturbations", "simulation", "supervisor", "tune"}),
}
_ARRAYS_OF_TABLES = {"followers", "obstacles"}
_STRING_KEYS = {"mode"}  # formation: a top-level string, not a section


def _type_name(v) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean", int: "an integer",
            float: "a number"}.get(type(v), type(v).__name__)


def check_structure(d, source: str = "scenario", *, allow_empty: bool = False) -> str:
    """Check a parsed scenario's top level; returns its kind.

    Raises :class:`ToolboxInputError` naming the key (or ``source`` for an empty file).
    """
    if not isinstance(d, dict):
        raise ToolboxInputError(source, f"must be a TOML table, got {_type_name(d)}")
    if not d and not allow_empty:
        raise ToolboxInputError(source, "is empty; a scenario needs at least one section (see examples/)")
    kind = d.get("kind", "attitude")
    if not isinstance(kind, str):
        raise ToolboxInputError("kind", f"must be a string, one of {sorted(KIND_SECTIONS)}; got {_type_name(kind)}")
    if kind not in KIND_SECTIONS:
        raise ToolboxInputError("kind", f"unknown scenario kind {kind!r}; expected one of {sorted(KIND_SECTIONS)}")
    for key in ("name", "description"):
        if key in d and not isinstance(d[key], str):
            raise ToolboxInputError(key, f"must be a string, got {_type_name(d[key])}")
    own = KIND_SECTIONS[kind]
    for key, value in d.items():
        if key in TOP_KEYS:
            continue
        if key not in own:
            readers = sorted(k for k, s in KIND_SECTIONS.items() if key in s)
            if readers:
                raise ToolboxInputError(key, f"[{key}] is read by kind = {' or '.join(map(repr, readers))}; this file "
                                             f"has kind = {kind!r}, which reads {sorted(own)}")
            raise ToolboxInputError(key, f"unknown section or key for kind = {kind!r}; expected one of "
                                         f"{sorted(own | TOP_KEYS)}")
        if key in _STRING_KEYS:
            if not isinstance(value, str):
                raise ToolboxInputError(key, f"must be a string, got {_type_name(value)}")
        elif key in _ARRAYS_OF_TABLES and isinstance(value, list):
            for i, item in enumerate(value):
                if not isinstance(item, dict):
                    raise ToolboxInputError(f"{key}[{i}]", f"must be a table ([[{key}]]), got {_type_name(item)}")
        elif not isinstance(value, dict):
            raise ToolboxInputError(key, f"must be a table ([{key}]), got {_type_name(value)}")
    check_scenario_budget(d, kind)
    return kind
