"""A campaign's warm-up: every kernel it needs compiled, or loaded from Numba's cache, and which of the two.

A kernel compiles once per configuration (law, function codes, saturation, noise, inertia, ...)
and machine, in 2-14 s (``benchmarks/compile.py``); afterwards Numba's disk cache loads it in
milliseconds.  The warm-up counts the compilations through Numba's event API (a cache load is
not a ``numba:compile`` event), so that the progress line can say when a first run compiles.
"""

from __future__ import annotations

import time

import numpy as np
from numba.core import event

from .engine import simulate_batch

__all__ = ["CompileCounter", "warm_up", "warmup_message"]


class CompileCounter(event.Listener):
    """Counts Numba's outermost compilations while installed (nested ones, a kernel's helpers, are part
    of their kernel)."""

    def __init__(self):
        self.count = 0
        self._depth = 0

    def on_start(self, event):
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            self.count += 1


def warm_up(spec, check=lambda: None) -> tuple:
    """Compile (or load from cache) every kernel the campaign ``spec`` needs: one single-step run per
    variant (and the record kernel when ``spec.record``).  ``check`` runs after each kernel (the
    campaign's Ctrl-C check, so that a Ctrl-C the JIT compiler dropped stops it before the next one).

    Returns (seconds, kernels compiled); 0 compiled means every kernel came from the Numba cache.
    """
    t = time.perf_counter()
    q = np.array([[1.0, 0.0, 0.0, 0.0]])
    w = np.zeros((1, 3))
    counter = CompileCounter()
    with event.install_listener("numba:compile", counter):
        for v in spec.variants:
            simulate_batch(spec.loop(v), q, w, spec.dt, dt=spec.dt, sign=1)
            check()
        if spec.record:
            simulate_batch(spec.loop(spec.variants[0]), q, w, spec.dt, dt=spec.dt, sign=1, record=[0])
            check()
    return time.perf_counter() - t, counter.count


def warmup_message(seconds: float, compiled: int) -> str:
    """The progress line after the warm-up: compiled (a first run of this configuration) or loaded."""
    if compiled:
        return (f"compiled {compiled} kernel{'s' if compiled != 1 else ''} in {seconds:.1f} s (the first run of this "
                "configuration on this machine; later runs load them from the Numba cache)")
    return f"loaded the kernels from the Numba cache in {seconds:.2f} s"
