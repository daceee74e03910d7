"""Spacecraft formation toolbox: Schlanbusch's thesis as working code.

Subpackages are imported lazily so that ``import toolbox`` and the CLI start fast;
``toolbox.simulate`` and friends resolve on first use.
"""

from __future__ import annotations

import importlib
import os
import sys

__version__ = "0.1.0"


def _wide_simd() -> str | None:
    """Let LLVM use 512-bit vectors on AVX-512 hosts (the batched campaign kernels).

    LLVM's tuning for AVX-512 CPUs prefers 256-bit vectors ("prefer-256-bit").  The
    batched kernels vectorise across runs, one run per SIMD lane, so zmm registers do
    eight runs per instruction instead of four: 37k -> 49k PD+ runs/s on one thread here
    (benchmarks/campaign.py).  Lanes are independent and no float reduction is
    vectorised (no ``reassoc``), so results are bit-identical either way.  Numba keys
    its cache on the feature string, so kernels compiled either way never mix.

    Applied at ``import toolbox`` unless the user chose: ``NUMBA_CPU_FEATURES`` set, or
    ``TOOLBOX_SIMD=256`` (LLVM's default tuning).  Must run before Numba creates its
    code generator (before the first compilation in the process), so it sets the
    environment variable when Numba is not yet imported and Numba's config otherwise.
    Returns the feature string applied, or None.
    """
    if os.environ.get("TOOLBOX_SIMD", "").strip() == "256" or "NUMBA_CPU_FEATURES" in os.environ:
        return None
    cfg = sys.modules.get("numba.core.config")
    if cfg is not None and cfg.CPU_FEATURES is not None:
        return None
    try:
        import llvmlite.binding as ll

        feats = ll.get_host_cpu_features().flatten()
    except Exception:  # no LLVM host information: keep Numba's defaults
        return None
    if "+avx512f" not in feats.split(","):
        return None
    feats += ",-prefer-256-bit"
    if cfg is None:
        os.environ["NUMBA_CPU_FEATURES"] = feats
    else:
        cfg.CPU_FEATURES = feats
    return feats


SIMD_FEATURES = _wide_simd()

_LAZY = {
    "simulate": ("toolbox.sim.simulate", "simulate"),
    "ClosedLoop": ("toolbox.sim.simulate", "ClosedLoop"),
    "RigidBody": ("toolbox.attitude.dynamics", "RigidBody"),
    "load_scenario": ("toolbox.scenario", "load_scenario"),
    "ToolboxInputError": ("toolbox.errors", "ToolboxInputError"),
}

#: the top-level API: resolved lazily from the modules named in ``_LAZY``
__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'toolbox' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))
