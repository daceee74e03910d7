"""Shared protocol of the Section 3.5.1-3.5.2 functional tables (3.2, 3.3, 3.5, 3.6).

Each law is run (a) noise-free with the default DOP853 at rtol = atol = 1e-9 and (b) with the
Section 2.8.1 measurement noise (sigma_q = 0.05, sigma_w = 0.01; by default per component
uniform in [-sigma/2, sigma/2], :class:`~toolbox.sim.noise.MeasurementNoise`) under RK4 at
dt = 0.01 s, over several seeds (mean and sample standard deviation).  The
thesis's runs used one noise realisation of its own, which cannot be recreated:
with noise, agreement can only be statistical.  The noisy runs also carry the
Section 2.8.1 orbital disturbance torques, as the thesis's did: gravity gradient
(2.121) and the drag force at the centre-of-mass offset r_c = [0.1, 0, 0] m
(2.122), on the 600 x 750 km, i = 71 deg orbit perturbed by J2 and drag
(:func:`toolbox.orbit.scenario.attitude_disturbance`).  At about 1e-6 N m they
change the 30 s functionals by less than 1e-3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.orbit.perturbations import PerturbationModel, Spacecraft
from toolbox.orbit.scenario import attitude_disturbance, orbit_from_dict
from toolbox.sim.disturbance import Disturbance
from toolbox.sim.noise import DEFAULT_NOISE_DISTRIBUTION, MeasurementNoise
from toolbox.sim.simulate import ClosedLoop, simulate

from ._common import mean_sd, provenance, row, thesis_q

#: Section 3.5.1 initial state (printed to 4 decimals; normalised explicitly).
Q0 = thesis_q([-0.3772, -0.4329, 0.6645, 0.4783])
W0 = (0.1, -0.3, 0.2)
#: Section 3.5.2 runs (Tables 3.5, 3.6): the text (line 2851) says "the same initial conditions as in
#: Section 3.5.1", but the printed functionals fit only eta(0) = +0.3772, the quaternion printed for
#: Section 3.5.3 (line 2901), with the Section 3.5.1 rate W0.  Equivalently conj(Q0) (the inverse
#: rotation).  Of the 64 sign patterns of (q0, w0) only this one, printed in the thesis, fits within 1 %.
Q0_352 = thesis_q([0.3772, -0.4329, 0.6645, 0.4783])
ORBIT_PERIOD = 5896.0  # s, Tables 3.3 / 3.6
CLEAN = "no noise, no disturbance"
NOISY = ("Section 2.8.1 noise and orbital disturbance torques (gravity gradient, drag at r_c; J2 and drag on the "
         "orbit); the thesis's own noise realisation cannot be recreated, so agreement is statistical")


@dataclass(frozen=True)
class HeldNoise(MeasurementNoise):
    """The Section 2.8.1 noise with each sample held for ``hold_steps`` RK4 steps (a noise source whose
    sample time is ``hold_steps`` dt, as a Simulink noise block with its own sample time).

    A reading for the studies only: the same per-step variance as :class:`MeasurementNoise` with its
    power moved to frequencies below 1/(hold_steps dt).  ``hold_steps = 1`` is that class, sample for
    sample.
    """

    hold_steps: int = 1

    def __post_init__(self):
        super().__post_init__()
        h = self.hold_steps
        if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1:
            from toolbox.errors import ToolboxInputError

            raise ToolboxInputError("noise.hold_steps", f"must be a positive integer, got {self.hold_steps!r}")

    def samples(self, n: int) -> np.ndarray:
        base = MeasurementNoise(self.sigma_q, self.sigma_w, self.seed, self.distribution)
        return np.repeat(base.samples(-(-n // self.hold_steps)), self.hold_steps, axis=0)[:n]


def orbital_disturbance(t_final: float) -> Disturbance:
    """The Section 2.8.1 disturbance torques on the Section 2.8.1 spacecraft and orbit."""
    body = RigidBody()
    torque = attitude_disturbance(orbit_from_dict(None), PerturbationModel(include=["drag", "j2"]), body.J_B,
                                  Spacecraft(body.mass), (0.1, 0.0, 0.0), t_final)
    return Disturbance(torque=torque)


def functional_rows(controllers: dict, thesis: dict, t_final: float, seeds: int, q0=Q0, w0=W0,
                    distribution: str = DEFAULT_NOISE_DISTRIBUTION, noise_free: bool = True) -> tuple[list, dict]:
    """Rows for each controller x (J_p, J_q, J_w): noise-free (unless ``noise_free=False``) and noisy
    mean over seeds, with the noise ``distribution`` of :class:`MeasurementNoise`."""
    rows = []
    raw = {}
    record = max(1, int(t_final / 0.01) // 2000)
    dist = orbital_disturbance(t_final)
    ball = distribution == "ball"
    for label, ctrl in controllers.items():
        clean = simulate(ClosedLoop(controller=ctrl), q0, w0, t_final) if noise_free else None
        noisy = []
        for seed in range(seeds):
            noise = MeasurementNoise(seed=seed, distribution=distribution)
            loop = ClosedLoop(controller=ctrl, disturbance=dist, noise=noise)
            noisy.append(simulate(loop, q0, w0, t_final, record_every=record).functionals)
        raw[label] = {"noise_free": clean.functionals if clean else None, "noisy": noisy,
                      "equilibrium": clean.sign if clean else None}
        for key, thesis_value in zip(("J_p", "J_q", "J_w"), thesis[label]):
            if clean:
                rows.append(row(f"{label} {key} (noise-free)", thesis_value, clean.functionals[key], CLEAN))
            m, sd = mean_sd([n[key] for n in noisy])
            what = ("noise uniform in the ball sigma B^n" if ball else "noise per component U(-sigma/2, sigma/2)") + "; "
            rows.append(row(f"{label} {key} ({'ball ' if ball else ''}noise + disturbances, {seeds} seeds)",
                            thesis_value, m, f"mean, sd {sd:.3g}; {what}{NOISY}"))
    return rows, raw


def study(study_id: str, title: str, controllers: dict, thesis: dict, t_final: float, seeds: int,
          q0=Q0, w0=W0) -> dict:
    rows, raw = functional_rows(controllers, thesis, t_final, seeds, q0, w0)
    return {
        "id": study_id,
        "title": title,
        "rows": rows,
        "raw": raw,
        "provenance": provenance(
            noise_free_solver="DOP853 rtol=atol=1e-9 (simulate default)",
            noisy_solver="RK4 dt=0.01",
            noise=f"Section 2.8.1: sigma_q=0.05, sigma_w=0.01, {DEFAULT_NOISE_DISTRIBUTION}",
            disturbance="gravity gradient + drag at r_c=[0.1,0,0] m; orbit 600x750 km, i=71 deg, J2 + drag",
            seeds=list(range(seeds)),
            t_final=t_final,
            q0=[float(v) for v in q0],
            w0=[float(v) for v in w0],
        ),
    }
