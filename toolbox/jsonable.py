"""Plain JSON values from the toolbox's results: what ``--json`` prints and ``summary.json`` holds."""

from __future__ import annotations

import math

__all__ = ["jsonable"]


def jsonable(obj):
    """``obj`` with NumPy arrays and scalars made plain; non-finite floats become ``None`` (JSON null).

    Parameters
    ----------
    obj : dict, list, tuple, numpy.ndarray, number or any JSON value
        Dictionary keys are made strings.

    Returns
    -------
    object
        A value :func:`json.dumps` accepts.
    """
    import numpy as np  # only when there is something to convert: ``toolbox --help`` stays light

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
