"""Benchmark: one adaptive 30 s PD+ run (Table 5.2 sim 1), against a plain-NumPy baseline.

Target: at most 10 ms wall time per run with the default adaptive solver
(solve_ivp DOP853 at rtol = atol = 1e-9); RK45 at the same tolerances is reported too.
For scale, Basilisk's C++ core takes about 50 ms for the comparable run
(docs/findings.md).  The baseline, measured in the same process, is the same closed loop
written as an ordinary NumPy right-hand side fed to the same solve_ivp call.

A second pair of rows times one orbit (5896 s) of the noisy Table 4.3 hybrid PD+ run through the
fixed-step hybrid loop (RK4 at 0.01 s, the jump sets checked at every step), against the same
steps of the continuous PD+ law through the Chapter 3 engine (same noise, same gains), measured
in the same process: the cost of the hybrid loop per step over the plain closed loop.

Run: ``python -m benchmarks.single_run`` (or ``make bench`` for all benchmarks).
"""

from __future__ import annotations

import time

import numpy as np

TARGET_S = 0.010


def _numpy_baseline(q0, w0, t_final=30.0, kp=1.0, kd=2.0, sign=1.0):
    """PD+ (3.15) regulation written as an ordinary NumPy RHS, integrated by solve_ivp RK45 at 1e-9; J_p."""
    from scipy.integrate import solve_ivp

    J = np.diag([4.35, 4.33, 3.664])
    J_inv = np.linalg.inv(J)

    def S(v):
        return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])

    def f(t, x):
        q, w = x[0:4], x[4:7]
        eps = q[1:4]
        tau = -kp * sign * 0.5 * eps - kd * w
        T = 0.5 * np.vstack((-eps, q[0] * np.eye(3) + S(eps)))
        dx = np.empty(8)
        dx[0:4] = T @ w
        dx[4:7] = J_inv @ (tau - S(w) @ (J @ w))
        dx[7] = tau @ tau
        return dx

    x0 = np.concatenate((q0, w0, [0.0]))
    sol = solve_ivp(f, (0.0, t_final), x0, method="RK45", rtol=1e-9, atol=1e-9)
    return sol.y[7, -1]


def _best(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(repeats: int = 20) -> list[dict]:
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop, simulate

    q0 = np.array([0.0, 1.0, 0.0, 0.0])
    w0 = np.array([0.01, 0.0, 0.0])
    loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(1.0, 2.0), equilibrium="+"))
    jp = simulate(loop, q0, w0, 30.0).J_p  # warm-up (JIT cache load)
    jp_base = _numpy_baseline(q0, w0)
    assert abs(jp - jp_base) < 1e-6 * jp, (jp, jp_base)  # same closed loop, same answer
    ours = _best(lambda: simulate(loop, q0, w0, 30.0), repeats)
    rk45 = _best(lambda: simulate(loop, q0, w0, 30.0, solver="RK45"), repeats)
    base = _best(lambda: _numpy_baseline(q0, w0), max(3, repeats // 4))
    rows = _hybrid_orbit_rows(max(2, repeats // 10))
    return [
        {"name": "adaptive 30 s PD+ run (default DOP853, 1e-9)", "value": ours * 1e3, "unit": "ms",
         "target": "<= 10 ms", "baseline": f"plain NumPy RHS + RK45: {base * 1e3:.1f} ms ({base / ours:.1f}x slower)"},
        {"name": "adaptive 30 s PD+ run (RK45, 1e-9)", "value": rk45 * 1e3, "unit": "ms", "target": "<= 10 ms",
         "baseline": f"plain NumPy RHS + RK45: {base * 1e3:.1f} ms ({base / rk45:.1f}x slower)"},
    ] + rows


def _hybrid_orbit_rows(repeats: int) -> list[dict]:
    from toolbox.attitude.dynamics import RigidBody
    from toolbox.control.gains import PDPlusGains
    from toolbox.control.hybrid import law_spec
    from toolbox.control.law import Controller
    from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
    from toolbox.sim.noise import MeasurementNoise
    from toolbox.sim.simulate import ClosedLoop, simulate

    q0 = np.array([-0.3772, -0.4329, 0.6645, 0.4783])
    q0 = q0 / np.linalg.norm(q0)
    w0 = np.array([0.1, -0.3, 0.2])
    T = 5896.0
    spec = law_spec("hybrid-pd+", {"kp": 4.0, "kd": 5.0, "sigma": 0.1})
    loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(4.0, 5.0), equilibrium="-"),
                      noise=MeasurementNoise(seed=0))

    def hybrid():
        return simulate_hybrid_attitude(RigidBody(), spec, q0, w0, T, noise=MeasurementNoise(seed=0), record_every=100)

    def plain():
        return simulate(loop, q0, w0, T, solver="RK4", dt=0.01, record_every=100)

    hybrid(), plain()  # warm-up (JIT cache load)
    h = _best(hybrid, repeats)
    p = _best(plain, repeats)
    steps = round(T / 0.01)
    per_step = f"{h / steps * 1e6:.2f} against {p / steps * 1e6:.2f} us/step"
    return [{"name": "one orbit of noisy hybrid PD+ (Table 4.3), fixed-step RK4 at 0.01 s", "value": h, "unit": "s",
             "target": None,
             "baseline": f"continuous PD+ through the Chapter 3 engine, same steps: {p:.2f} s ({h / p:.2f}x; {per_step})"}]


if __name__ == "__main__":
    for r in run():
        print(f"{r['name']}: {r['value']:.2f} {r['unit']} (target {r['target']}; baseline {r['baseline']})")
