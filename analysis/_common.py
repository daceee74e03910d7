"""Shared helpers for the analysis studies."""

from __future__ import annotations

import platform
from importlib import metadata

import numpy as np


def row(label: str, thesis, measured: float, note: str = "") -> dict:
    """One reproduction row; rel_diff = (measured - thesis)/|thesis| (None without a thesis value)."""
    measured = float(measured)
    if thesis is None:
        rel = None
    else:
        thesis = float(thesis)
        rel = (measured - thesis) / abs(thesis) if thesis != 0 else None
    return {"label": label, "thesis": thesis, "measured": measured, "rel_diff": rel, "note": note}


def provenance(**extra) -> dict:
    """Package versions and settings that produced a result."""
    versions = {}
    for pkg in ("numpy", "scipy", "numba", "spacecraft-formation-toolbox"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:  # pragma: no cover
            versions[pkg] = None
    return {"python": platform.python_version(), "versions": versions, **extra}


def mean_sd(values) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


def thesis_q(q) -> np.ndarray:
    """A thesis quaternion printed to 4 decimals, normalised explicitly (|q| - 1 ~ 1e-5)."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q)
