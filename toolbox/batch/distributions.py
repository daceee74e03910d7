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

* ``"initial"``: the scenario's ``[initial]`` attitude q_c, rotated by a random rotation
  vector phi ~ N(0, sd^2 I) (sd = ``q_sd_deg`` in degrees, per component):
  q = q_c (x) [cos(|phi|/2), phi/|phi| sin(|phi|/2)].  With sd = 0 every run starts at q_c
  exactly.  The rotation vectors come from the attitude stream (k = 0).

Angular velocity (``w``): ``"normal"``: ``omega_IB_B(0) ~ N(0, sd^2 I)`` per component;
``"initial"``: the scenario's ``[initial]`` rate plus the same N(0, sd^2 I) draw (with sd = 0,
the rate itself).  ``sd`` is
either a number or a pair ``[a, b]``: run r of N gets ``sd_r = a + (b - a) r /
(N - 1)`` ("standard deviation in equal steps from a to b during N consecutive
runs", Sections 3.5.1 and 5.4.1).  Relative position and velocity (Table 6.4):
``N(0, sd^2 I)`` in R^3 each.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ToolboxInputError

__all__ = ["SEED_BLOCK", "Q_DISTRIBUTIONS", "W_DISTRIBUTIONS", "draw_attitudes", "draw_normal3", "stepped_sd",
           "initial_states"]

#: runs per seed block (fixed: part of the definition of a campaign's random stream)
SEED_BLOCK = 1024
_RANDOM_Q = ("uniform", "uniform-angle", "cube", "euler")
#: attitude choices of [campaign] q: the random distributions, or "initial" (around [initial])
Q_DISTRIBUTIONS = _RANDOM_Q + ("initial",)
#: rate choices of [campaign] w
W_DISTRIBUTIONS = ("normal", "initial")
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
    """Initial attitudes of runs start..stop-1, shape (stop - start, 4) (the random distributions)."""
    if kind not in _RANDOM_Q:
        raise ToolboxInputError("campaign.q", f"unknown distribution {kind!r}; expected one of {list(_RANDOM_Q)}")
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


def _around(q_c, phi: np.ndarray) -> np.ndarray:
    """q_c (x) exp(phi/2) for rotation vectors phi (n, 3)."""
    from ..attitude.quaternion import qmul

    ang = np.linalg.norm(phi, axis=1)
    half = 0.5 * ang
    axis = np.divide(phi, ang[:, None], out=np.zeros_like(phi), where=ang[:, None] > 0)
    dq = np.column_stack((np.cos(half), axis * np.sin(half)[:, None]))
    q = np.array([qmul(q_c, d) for d in dq]).reshape(-1, 4)
    q[ang == 0.0] = q_c
    return q


def initial_states(seed: int, start: int, stop: int, runs: int, q_kind: str, w_sd, rho_sd=None, rho_dot_sd=None, *,
                   w_kind: str = "normal", q_initial=None, q_sd_deg=(0.0, 0.0), w_initial=None):
    """dict of the initial states of runs start..stop-1 (q0, w0 and, if asked, rho0, rho_dot0).

    ``q_kind = "initial"`` draws around ``q_initial`` with the stepped sd ``q_sd_deg`` [deg];
    ``w_kind = "initial"`` adds the N(0, w_sd^2 I) draw to ``w_initial``.
    """
    if q_kind == "initial":
        if q_initial is None:
            raise ToolboxInputError("campaign.q", "'initial' needs the [initial] attitude")
        q_c = np.asarray(q_initial, dtype=float)
        sd = np.radians(stepped_sd(q_sd_deg, start, stop, runs))
        if np.all(sd == 0.0):
            q0 = np.tile(q_c, (stop - start, 1))
        else:
            q0 = _around(q_c, draw_normal3(seed, start, stop, "q") * sd[:, None])
    else:
        q0 = draw_attitudes(seed, start, stop, q_kind)
    dw = draw_normal3(seed, start, stop, "w") * stepped_sd(w_sd, start, stop, runs)[:, None]
    if w_kind == "initial":
        if w_initial is None:
            raise ToolboxInputError("campaign.w", "'initial' needs the [initial] rate")
        w0 = np.asarray(w_initial, dtype=float)[None, :] + dw
    elif w_kind == "normal":
        w0 = dw
    else:
        raise ToolboxInputError("campaign.w", f"unknown distribution {w_kind!r}; expected one of {list(W_DISTRIBUTIONS)}")
    out = {"q0": q0, "w0": w0}
    if rho_sd is not None:
        out["rho0"] = draw_normal3(seed, start, stop, "rho") * stepped_sd(rho_sd, start, stop, runs)[:, None]
    if rho_dot_sd is not None:
        out["rho_dot0"] = draw_normal3(seed, start, stop, "rho_dot") * stepped_sd(rho_dot_sd, start, stop, runs)[:, None]
    return out
