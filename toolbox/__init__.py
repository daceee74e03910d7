"""Spacecraft formation toolbox: Schlanbusch's thesis as working code.

Subpackages are imported lazily so that ``import toolbox`` and the CLI start fast;
``toolbox.simulate`` and friends resolve on first use.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {
    "simulate": ("toolbox.sim.simulate", "simulate"),
    "ClosedLoop": ("toolbox.sim.simulate", "ClosedLoop"),
    "RigidBody": ("toolbox.attitude.dynamics", "RigidBody"),
    "load_scenario": ("toolbox.scenario", "load_scenario"),
    "ToolboxInputError": ("toolbox.errors", "ToolboxInputError"),
}


def __getattr__(name):
    if name in _LAZY:
        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'toolbox' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))
