r"""Initial-state distributions of the Monte Carlo campaigns, with chunk-independent seeding.

Seeding
-------
Run ``r`` of a campaign belongs to *seed block* ``b = r // SEED_BLOCK``.  Seed
block ``b`` draws from ``numpy.random.SeedSequence(seed).spawn(n_blocks)[b]``
(equivalently ``SeedSequence(seed, spawn_key=(b,))``, which is what is built
here, without spawning all of them), and within it every quantity has its own
child stream (``spawn_key=(b, k)``, k = 0 attitude, 1 angular velocity, 2
relative position, 3 relative velocity).  A seed block always draws all of its
``SEED_BLOCK`` samples and a chunk slices the runs it needs, so a run's initial
state depends on (seed, run index) only -- never on how the campaign is cut
into execution chunks, on the number of workers, on retries, or on where it
runs.  Changing the attitude distribution leaves the angular velocities
untouched (separate streams), which makes sensitivity studies paired.

Attitude distributions (``q``)
------------------------------
* ``"uniform"``: uniformly random unit quaternions (Haar measure on S^3),
  a normalised 4-D standard Gaussian.  **The default and our reading** of the
  thesis's "random initial values for the quaternion vector".
* ``"uniform-angle"``: rotation angle theta uniform in [0, 2 pi), axis uniform
  on S^2, q = [cos(theta/2), k sin(theta/2)].  Not Haar (it over-weights small
  and near-2 pi rotations), a common alternative.
* ``"cube"``: a normalised uniform sample of [-1, 1]^4 (what
  ``q = 2 rand(4,1) - 1; q = q/norm(q)`` gives in MATLAB); close to, but not,
  Haar.
* ``"euler"``: roll and yaw uniform in [-pi, pi), pitch uniform in [-pi/2, pi/2),
  q = from_euler(...) (sign as the product gives).

Angular velocity: ``omega_IB_B(0) ~ N(0, sd^2 I)`` per component.  ``sd`` is
either a number or a pair ``[a, b]``: run r of N gets ``sd_r = a + (b - a) r /
(N - 1)`` ("standard deviation in equal steps from a to b during N consecutive
runs", Sections 3.5.1 and 5.4.1).  Relative position and velocity (Table 6.4):
``N(0, sd^2 I)`` in R^3 each.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ToolboxInputError

__all__ = ["SEED_BLOCK", "Q_DISTRIBUTIONS", "draw_attitudes", "draw_normal3", "stepped_sd", "initial_states"]

#: runs per seed block (fixed: part of the definition of a campaign's random stream)
SEED_BLOCK = 1024
Q_DISTRIBUTIONS = ("uniform", "uniform-angle", "cube", "euler")
_STREAM = {"q": 0, "w": 1, "rho": 2, "rho_dot": 3}


def _rng(seed: int, block: int, quantity: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(block), _STREAM[quantity])))


def _block_attitudes(rng: np.random.Generator, kind: str, n: int) -> np.ndarray:
    if kind == "uniform":
        q = rng.standard_normal((n, 4))
        return q / np.linalg.norm(q, axis=1, keepdims=True)
    if kind == "uniform-angle":
        th = rng.uniform(0.0, 2.0 * math.pi, n)
        k = rng.standard_normal((n, 3))
        k /= np.linalg.norm(k, axis=1, keepdims=True)
        return np.column_stack((np.cos(th / 2), k * np.sin(th / 2)[:, None]))
    if kind == "cube":
        while True:  # reject the (measure-zero) origin
            q = rng.uniform(-1.0, 1.0, (n, 4))
            nrm = np.linalg.norm(q, axis=1, keepdims=True)
            if np.all(nrm > 0):
                return q / nrm
    if kind == "euler":
        from ..attitude.quaternion import from_euler

        e = rng.uniform(-1.0, 1.0, (n, 3)) * np.array([math.pi, math.pi / 2, math.pi])
        q = np.array([from_euler(*row) for row in e])
        return q / np.linalg.norm(q, axis=1, keepdims=True)
    raise ToolboxInputError("campaign.q", f"unknown distribution {kind!r}; expected one of {list(Q_DISTRIBUTIONS)}")


def _blocks(start: int, stop: int):
    return range(start // SEED_BLOCK, (stop - 1) // SEED_BLOCK + 1) if stop > start else range(0)


def _gather(seed, start, stop, quantity, draw) -> np.ndarray:
    parts = []
    for b in _blocks(start, stop):
        full = draw(_rng(seed, b, quantity))
        lo = max(start, b * SEED_BLOCK) - b * SEED_BLOCK
        hi = min(stop, (b + 1) * SEED_BLOCK) - b * SEED_BLOCK
        parts.append(full[lo:hi])
    return np.concatenate(parts) if parts else np.empty((0, 0))


def draw_attitudes(seed: int, start: int, stop: int, kind: str = "uniform") -> np.ndarray:
    """Initial attitudes of runs start..stop-1, shape (stop - start, 4)."""
    if kind not in Q_DISTRIBUTIONS:
        raise ToolboxInputError("campaign.q", f"unknown distribution {kind!r}; expected one of {list(Q_DISTRIBUTIONS)}")
    return _gather(seed, start, stop, "q", lambda g: _block_attitudes(g, kind, SEED_BLOCK)).reshape(-1, 4)


def draw_normal3(seed: int, start: int, stop: int, quantity: str = "w") -> np.ndarray:
    """Standard-normal 3-vectors of runs start..stop-1 from the quantity's stream."""
    return _gather(seed, start, stop, quantity, lambda g: g.standard_normal((SEED_BLOCK, 3))).reshape(-1, 3)


def stepped_sd(sd, start: int, stop: int, runs: int) -> np.ndarray:
    """Per-run standard deviation: constant, or stepped evenly from a to b over ``runs``."""
    a, b = sd
    r = np.arange(start, stop, dtype=float)
    if runs <= 1 or a == b:
        return np.full(stop - start, float(a))
    return a + (b - a) * r / (runs - 1)


def initial_states(seed: int, start: int, stop: int, runs: int, q_kind: str, w_sd, rho_sd=None, rho_dot_sd=None):
    """dict of the initial states of runs start..stop-1 (q0, w0 and, if asked, rho0, rho_dot0)."""
    out = {
        "q0": draw_attitudes(seed, start, stop, q_kind),
        "w0": draw_normal3(seed, start, stop, "w") * stepped_sd(w_sd, start, stop, runs)[:, None],
    }
    if rho_sd is not None:
        out["rho0"] = draw_normal3(seed, start, stop, "rho") * stepped_sd(rho_sd, start, stop, runs)[:, None]
    if rho_dot_sd is not None:
        out["rho_dot0"] = draw_normal3(seed, start, stop, "rho_dot") * stepped_sd(rho_dot_sd, start, stop, runs)[:, None]
    return out
