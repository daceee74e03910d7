"""Shared protocol of the Section 3.5.1-3.5.2 functional tables (3.2, 3.3, 3.5, 3.6).

Each law is run (a) noise-free with the default DOP853 at rtol = atol = 1e-9 and (b) with the
Section 2.8.1 measurement noise (sigma_q = 0.05, sigma_w = 0.01) under RK4 at
dt = 0.01 s, over several seeds (mean and sample standard deviation).  The
thesis's runs used one noise realisation of its own, which cannot be recreated:
with noise, agreement can only be statistical.  The orbital disturbance torques
(drag, J2, gravity gradient) belong to the Chapter 2 models and are not applied
here; every row says so.
"""

from __future__ import annotations

from toolbox.sim.noise import MeasurementNoise
from toolbox.sim.simulate import ClosedLoop, simulate

from ._common import mean_sd, provenance, row, thesis_q

#: Section 3.5.1 initial state (printed to 4 decimals; normalised explicitly).
Q0 = thesis_q([-0.3772, -0.4329, 0.6645, 0.4783])
W0 = (0.1, -0.3, 0.2)
ORBIT_PERIOD = 5896.0  # s, Tables 3.3 / 3.6
NO_DIST = "no orbital disturbance torques (Chapter 2 models not wired into this study)"


def functional_rows(controllers: dict, thesis: dict, t_final: float, seeds: int) -> tuple[list, dict]:
    """Rows for each controller x (J_p, J_q, J_w): noise-free and noisy mean over seeds."""
    rows = []
    raw = {}
    record = max(1, int(t_final / 0.01) // 2000)
    for label, ctrl in controllers.items():
        clean = simulate(ClosedLoop(controller=ctrl), Q0, W0, t_final)
        noisy = []
        for seed in range(seeds):
            loop = ClosedLoop(controller=ctrl, noise=MeasurementNoise(seed=seed))
            noisy.append(simulate(loop, Q0, W0, t_final, record_every=record).functionals)
        raw[label] = {"noise_free": clean.functionals, "noisy": noisy, "equilibrium": clean.sign}
        for key, thesis_value in zip(("J_p", "J_q", "J_w"), thesis[label]):
            rows.append(row(f"{label} {key} (noise-free)", thesis_value, clean.functionals[key], NO_DIST))
            m, sd = mean_sd([n[key] for n in noisy])
            rows.append(
                row(
                    f"{label} {key} (noise, {seeds} seeds)",
                    thesis_value,
                    m,
                    f"mean, sd {sd:.3g}; the thesis's own noise realisation cannot be recreated, so "
                    f"agreement is statistical; {NO_DIST}",
                )
            )
    return rows, raw


def study(study_id: str, title: str, controllers: dict, thesis: dict, t_final: float, seeds: int) -> dict:
    rows, raw = functional_rows(controllers, thesis, t_final, seeds)
    return {
        "id": study_id,
        "title": title,
        "rows": rows,
        "raw": raw,
        "provenance": provenance(
            noise_free_solver="DOP853 rtol=atol=1e-9 (simulate default)",
            noisy_solver="RK4 dt=0.01",
            noise="Section 2.8.1: sigma_q=0.05, sigma_w=0.01",
            seeds=list(range(seeds)),
            t_final=t_final,
        ),
    }
