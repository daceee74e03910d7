"""Certified tuning at interactive speed: a 40 x 40 PD+ grid with 256 runs per gain point.

``toolbox.tune.tune`` on a 30 degree slew (dispersed by 3 degrees and 0.005 rad/s over 256
``[campaign]`` runs, 30 s at RK4 dt = 0.01 s, torque_limit 0.5 N m): 1,600 gain points, 409,600
runs in batched kernels with per-run gains, the closed-form conditions of Corollary 3.1 and the
region coverage at every point, the torque coverage (IPOPT) on the Pareto front.  Targets: at most
30 s on 2 cores for the grid with closed-form certification, and at most 60 s more for the tight
certificates (``certify = "tight"``) of the Pareto points.

Baseline, measured in the same run: the same grid evaluated one gain point at a time (one batched
campaign per point with shared gains), timed on 40 points and extrapolated to 1,600.

``python -m benchmarks.tune [grid] [runs]``
"""

from __future__ import annotations

import copy
import math
import sys
import time

import numpy as np


def scenario(grid: int = 40, runs: int = 256, certify: str = "closed-form") -> dict:
    half = math.radians(30.0) / 2
    return {
        "spacecraft": {"inertia": [4.35, 4.33, 3.664]},
        "controller": {"law": "pd+", "kp": 1.0, "kd": 2.0, "torque_limit": 0.5},
        "bounds": {"delta_w": 1.0},
        "initial": {"q": [math.cos(half), math.sin(half), 0.0, 0.0], "w": [0.0, 0.0, 0.0]},
        "simulation": {"t_final": 30.0, "solver": "RK4", "dt": 0.01},
        "campaign": {"runs": runs, "seed": 1, "q": "initial", "q_sd_deg": 3.0, "w": "initial", "w_sd": 0.005},
        "tune": {"vary": {"kp": [0.05, 10.0], "kd": [0.1, 20.0]}, "grid": grid,
                 "objectives": ["J_p", "settling_time"], "peak_torque_axis": 0.5, "settling_time": 25.0,
                 "certify": certify},
    }


def _per_point_baseline(d: dict, n_points: int) -> float:
    """Seconds per gain point with one shared-gain batched campaign per point."""
    from toolbox.batch.engine import simulate_batch
    from toolbox.batch.spec import CampaignSpec
    from toolbox.scenario import scenario_from_dict

    base = copy.deepcopy(d)
    base.pop("tune")
    spec = CampaignSpec.from_dict(base)
    st = spec.initial_states()
    kps = np.geomspace(0.05, 10.0, n_points)
    sc = scenario_from_dict(base)
    simulate_batch(sc.loop, st["q0"][:1], st["w0"][:1], spec.dt, dt=spec.dt)  # compiled
    t = time.perf_counter()
    for kp in kps:
        b = copy.deepcopy(base)
        b["controller"]["kp"] = float(kp)
        simulate_batch(scenario_from_dict(b).loop, st["q0"], st["w0"], spec.t_final, dt=spec.dt)
    return (time.perf_counter() - t) / n_points


def run(grid: int = 40, runs: int = 256) -> list:
    from toolbox.tune import tune

    tune(scenario(4, 8), progress=False)  # compile (or load) the kernels outside the timing
    t = time.perf_counter()
    res = tune(scenario(grid, runs), progress=False)
    wall = time.perf_counter() - t
    t = time.perf_counter()
    tight = tune(scenario(grid, runs, "tight"), progress=False)
    wall_tight = time.perf_counter() - t
    per_point = _per_point_baseline(scenario(grid, runs), 40)
    n = grid * grid
    return [
        {"name": f"tune: {grid}x{grid} PD+ grid x {runs} runs ({n * runs} runs), closed-form certified",
         "value": wall, "unit": "s", "target": 30.0, "baseline": per_point * n},
        {"name": "tune: ... with the tight certificates of the Pareto points (extra)",
         "value": wall_tight - wall, "unit": "s", "target": 60.0},
        {"name": "tune: runs/s through the per-run-gain kernels", "value": n * runs / wall, "unit": "runs/s"},
        {"name": f"tune: Pareto points (certified {sum(r['certified'] == 'closed-form+tight' for r in tight.pareto)} "
                 f"tight)", "value": len(res.pareto), "unit": "points"},
    ]


if __name__ == "__main__":
    from benchmarks import format_table

    args = [int(a) for a in sys.argv[1:]]
    print(format_table(run(*args)))
