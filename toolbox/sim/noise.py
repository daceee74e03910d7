r"""Measurement noise of Section 2.8.1: inside the ball sigma B^n.

The controller sees ``q_m = (q + n_q) / |q + n_q|`` (renormalised, as the thesis
states) and ``omega_m = omega + n_w``, with n_q in sigma_q B^4 and n_w in sigma_w B^3.
By default (``distribution = "box"``) every component is uniform in [-sigma/2, sigma/2];
``"ball"`` draws n uniform in the ball sigma B^n.  Without noise (or with n_q = 0) the controller sees q itself: the normalisation
is part of the noise model, not a silent correction of the integrated state
(:func:`toolbox.attitude.quaternion._measured_q_s`).  Samples are drawn once per fixed integration step (zero-order hold over
the step, as a Simulink noise block at the solver's sample time), from a seeded
:class:`numpy.random.Generator`, so a run repeats exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validate import nonnegative
from ..errors import ToolboxInputError

__all__ = ["DEFAULT_NOISE_DISTRIBUTION", "MeasurementNoise", "NOISE_DISTRIBUTIONS", "uniform_ball"]


def uniform_ball(rng: np.random.Generator, n: int, dim: int, radius: float) -> np.ndarray:
    """n samples uniform in the ball of the given radius in R^dim, shape (n, dim)."""
    g = rng.standard_normal((n, dim))
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    r = radius * rng.random(n) ** (1.0 / dim)
    return g * r[:, None]


#: how the noise fills sigma B^n: uniformly (our reading of Section 2.8.1), or per component
#: uniform in [-sigma/2, sigma/2] (the largest cube inside sigma B^4; what a Simulink uniform
#: block or ``sigma*(rand(n,1) - 0.5)`` gives)
NOISE_DISTRIBUTIONS = ("ball", "box")
#: the distribution of every single run and campaign that does not name one
DEFAULT_NOISE_DISTRIBUTION = "box"


@dataclass(frozen=True)
class MeasurementNoise:
    """Section 2.8.1 noise: sigma_q = 0.05 on q, sigma_w = 0.01 rad/s on omega.

    The thesis says only that the noise lies in sigma B^n.  ``distribution = "box"``
    (default) is uniform per component in [-sigma/2, sigma/2], the largest cube inside
    sigma B^n: with it Table 4.3's hybrid PD+ J_p is 22.75 against the thesis's 22.78 and
    Table 3.3's static J_p is within 3 % (analysis/table_4_2.py, analysis/table_3_3.py),
    where ``"ball"`` (uniform in the ball sigma B^n) gives +87 % and +72 %.  The batched
    campaign kernels draw both (``[noise] distribution``), from their own counter-based
    stream: a campaign run is statistically, not sample-for-sample, this one.
    """

    sigma_q: float = 0.05
    sigma_w: float = 0.01
    seed: int = 0
    distribution: str = DEFAULT_NOISE_DISTRIBUTION

    def __post_init__(self):
        object.__setattr__(self, "sigma_q", nonnegative(self.sigma_q, "noise.sigma_q"))
        object.__setattr__(self, "sigma_w", nonnegative(self.sigma_w, "noise.sigma_w"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ToolboxInputError("noise.seed", f"must be a non-negative integer, got {self.seed!r}")
        if self.distribution not in NOISE_DISTRIBUTIONS:
            raise ToolboxInputError("noise.distribution",
                                    f"unknown distribution {self.distribution!r}; expected one of {list(NOISE_DISTRIBUTIONS)}")

    def variances(self) -> tuple[float, float]:
        """(var n_q, var n_w) of one component of each sample: sigma^2/12 for the box, sigma^2/(n + 2) in
        the ball sigma B^n (E|n|^2 = n sigma^2/(n + 2)); the components are uncorrelated in both."""
        if self.distribution == "box":
            return self.sigma_q ** 2 / 12.0, self.sigma_w ** 2 / 12.0
        return self.sigma_q ** 2 / 6.0, self.sigma_w ** 2 / 5.0

    def samples(self, n: int) -> np.ndarray:
        """(n, 7): columns 0-3 the quaternion noise, 4-6 the rate noise."""
        rng = np.random.default_rng(self.seed)
        out = np.empty((n, 7))
        if self.distribution == "box":
            out[:, 0:4] = self.sigma_q * (rng.random((n, 4)) - 0.5)
            out[:, 4:7] = self.sigma_w * (rng.random((n, 3)) - 0.5)
            return out
        out[:, 0:4] = uniform_ball(rng, n, 4, self.sigma_q)
        out[:, 4:7] = uniform_ball(rng, n, 3, self.sigma_w)
        return out
