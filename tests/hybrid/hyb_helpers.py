"""Shared helpers: every hybrid run in these tests goes through :func:`checked`."""

import numpy as np


from toolbox.sim.hybrid import check_solution

V_DIR = np.array([3.0, -4.0, 5.0]) / np.linalg.norm([3.0, -4.0, 5.0])  # Section 4.4.1


def checked(system, sol):
    """Assert HyEQ solution semantics (CONVENTIONS item 11) and return the solution."""
    res = check_solution(system, sol)
    assert res.ok, "\n".join(res.violations)
    return sol


def checked_traj(traj):
    checked(traj.system, traj.solution)
    return traj




def assert_lyapunov(traj, which, gains):
    """V nonincreasing on flows ((B.174)/(B.193)); each jump lowers V by >= 2 sigma k ((B.177)/(B.199)).

    ``which``: "pd" (V of (B.173), k = k_p) or "sliding" (V of (B.191); the threshold sigma is on the
    criterion c itself, so the bound is 2 sigma, = 2 sigma k_q for k_q = 1).  Noise-free runs only.
    """
    from toolbox.control.hybrid import hybrid_pd_lyapunov, hybrid_sliding_lyapunov

    ref = traj.system.ref
    J = traj.system.J
    if which == "pd":
        V = np.array([hybrid_pd_lyapunov(x, t, gains.kp, J, ref) for t, x in zip(traj.t, traj.x)])
    else:
        V = np.array([hybrid_sliding_lyapunov(x, t, gains.kq, gains.gamma, J, ref) for t, x in zip(traj.t, traj.x)])
    flow = np.nonzero(np.diff(traj.t) > 0)[0]
    rise = np.diff(V)[flow]
    assert np.all(rise <= 1e-7 * (1.0 + V[flow])), f"V increases on a flow by {rise.max():.3g}"
    k = gains.kp if which == "pd" else 1.0
    for i in traj.solution.jump_index:
        assert V[i] - V[i - 1] <= -2.0 * gains.sigma * k + 1e-8, (traj.t[i], V[i] - V[i - 1])
    return V
