"""Section 8.5.2, drifting spacecraft through an arrowhead formation (Figure 8.9).

Arrowhead slots rho = [(-50, 0, 0), (-25, 15, 0), (0, 30, 0), (25, 15, 0), (50, 0, 0)] m,
held by the leader rigid-formation task (sigma_rd = rho_init); follower 2 loses its
actuators at t = 0 and drifts under orbital mechanics and the perturbations (J2 + drag on
the followers; the leader compensates its own, so the drifter sees the full J2 pull,
~0.011 m/s^2 toward the Earth at 600 km).  Dynamic spheres, d = 10 m, k_o = 0.15,
Section 8.5 gains and noise, no saturation.

The thesis does not give the drifter's initial velocity.  We give it the along-track
velocity that makes its uncontrolled path pass closest to follower 1's slot (found by a
1-D search on the drift alone, before any avoidance is simulated), so that the encounter of
Figure 8.9 happens; this is an assumption, stated in the result.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from toolbox.guidance.reconfiguration import Member, ReconfigurationCase, simulate_reconfiguration
from toolbox.orbit.perturbations import PerturbationModel

from ._common import provenance, row

ARROWHEAD = [(-50.0, 0.0, 0.0), (-25.0, 15.0, 0.0), (0.0, 30.0, 0.0), (25.0, 15.0, 0.0), (50.0, 0.0, 0.0)]
PERT = ("j2", "drag")


def _case(v_y: float, t_final: float, dt: float, avoidance: str = "dynamic", priority=("avoidance", "formation")):
    members = tuple(Member(p, p) if i != 1 else Member(p, p, rho_dot0=(0.0, v_y, 0.0), malfunction_time=0.0)
                    for i, p in enumerate(ARROWHEAD))
    return ReconfigurationCase(members=members, avoidance=avoidance, d=10.0, k_o=0.15, noise=(0.1, 0.02), seed=0,
                               perturbations=PerturbationModel(include=PERT), t_final=t_final, dt=dt,
                               priority=priority)


def drift_velocity(t_final: float = 150.0) -> float:
    """Along-track start velocity [m/s] whose free drift passes closest to follower 1's slot."""
    def miss(v):
        r = simulate_reconfiguration(_case(v, t_final, 0.05, priority=("formation", "avoidance")))
        return float(np.linalg.norm(r.rho[:, 1] - np.array(ARROWHEAD[0]), axis=1).min())

    return float(minimize_scalar(miss, bounds=(-0.6, 0.0), method="bounded", options={"xatol": 1e-3}).x)


def run(quick: bool = False, keep_runs: bool = False) -> dict:
    t_final, dt = (150.0, 0.02) if quick else (200.0, 0.01)
    v_y = drift_velocity()
    res = simulate_reconfiguration(_case(v_y, t_final, dt))
    free = simulate_reconfiguration(_case(v_y, t_final, dt, priority=("formation", "avoidance")))
    slot1 = np.array(ARROWHEAD[0])
    d12 = res.distance(1, 2)
    exc = np.linalg.norm(res.rho[:, 0] - slot1, axis=1)
    drift_to_slot = np.linalg.norm(res.rho[:, 1] - slot1, axis=1)
    inside = np.flatnonzero(drift_to_slot < 10.0)
    t_exit = float(res.t[inside[-1]]) if inside.size else float("nan")
    after = res.t > t_exit
    back = np.flatnonzero(after & (exc < 0.5))
    t_back = float(res.t[back[0]]) if back.size else float("nan")
    act = res.obstacle[:, 0] >= 0
    rows = [
        row("follower 1 - drifter min distance, avoidance on [m]", None, d12.min(),
            f"Figure 8.9 right; dynamic spheres d = 10 m; drift v_y = {v_y:.3f} m/s (assumed)"),
        row("follower 1 - drifter min distance, avoidance projected away [m]", None, free.distance(1, 2).min(),
            "same run with the leader task ranked first: (8.30) removes the avoidance"),
        row("follower 1 max excursion from its slot [m]", None, exc.max(), "the 'looping motion' of Figure 8.9 left"),
        row("drifter leaves the 10 m sphere around slot 1 [s]", None, t_exit, ""),
        row("follower 1 back within 0.5 m of its slot [s]", None, t_back,
            "thesis: returns once the drifter has left the 10 m sphere around the slot"),
        row("min distance over all pairs [m]", None, res.min_distance, f"pair {res.min_pair[0]} - {res.min_pair[1]}"),
    ]
    out = {
        "rows": rows,
        "drift_velocity_y": v_y,
        "min_distance_f1_drifter": float(d12.min()),
        "min_distance_free": float(free.distance(1, 2).min()),
        "max_excursion": float(exc.max()),
        "t_exit": t_exit,
        "t_back": t_back,
        "avoidance_time_f1": float(act.sum() * dt),
        "provenance": provenance(quick=quick, dt=dt, t_final=t_final, perturbations=list(PERT), noise_seed=0),
    }
    if keep_runs:
        out["runs"] = {"avoid": res, "free": free}
    return out


if __name__ == "__main__":  # pragma: no cover
    r = run()
    for x in r["rows"]:
        print(f"{x['label']:62s} {x['measured']:9.3f}  {x['note']}")
