"""Energy rule (Section 9.2.1 future work): Lyapunov energy (B.10) and the turning-point variant."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from toolbox.attitude.quaternion import from_angle_axis
from toolbox.errors import ToolboxInputError
from toolbox.selection import energy_rule, lyapunov_energies

J_SC = np.diag([4.35, 4.33, 3.664])


@settings(max_examples=80, deadline=None)
@given(v=st.lists(st.floats(-1, 1), min_size=4, max_size=4), w=st.lists(st.floats(-2, 2), min_size=3, max_size=3),
       kp=st.floats(0.1, 10))
def test_lyapunov_difference_identity(v, w, kp):
    # |e_q+-|^2 = 2 -+ 2 eta, so V+ - V- = -2 kp eta: the kinetic energy cancels exactly
    n = np.linalg.norm(v)
    if n < 1e-3:
        return
    q = np.asarray(v) / n
    w = np.asarray(w)
    vp, vm = lyapunov_energies(q, w, J_SC, kp)
    assert vp - vm == pytest.approx(-2 * kp * q[0], abs=1e-12 * (1 + kp))
    assert vp + vm == pytest.approx(w @ J_SC @ w + 2 * kp, rel=1e-12)
    r = energy_rule(q, w, J_SC, kp)
    if q[0] != 0.0:
        assert r.choice == (1 if q[0] > 0 else -1)  # the Lyapunov rule is sgn(eta)


def test_lyapunov_decreases_along_pd_plus():
    # (B.10)-(B.12): dV/dt = -kd |w|^2 along PD+; check the rule's V on a simulated trajectory
    from scipy.integrate import solve_ivp

    kp, kd = 1.0, 2.0
    Ji = np.linalg.inv(J_SC)

    def rhs(t, x):
        q, w = x[:4], x[4:]
        tau = -kp * q[1:] / 2 - kd * w
        qd = np.concatenate(([-0.5 * q[1:] @ w], 0.5 * (q[0] * w + np.cross(q[1:], w))))
        return np.concatenate((qd, Ji @ (tau - np.cross(w, J_SC @ w))))

    x0 = np.concatenate((from_angle_axis(2.0, [0, 0.6, 0.8]), [0.1, -0.2, 0.05]))
    sol = solve_ivp(rhs, (0, 5), x0, rtol=1e-11, atol=1e-11, dense_output=True)
    t = np.linspace(0, 5, 201)
    V = np.array([lyapunov_energies(sol.sol(s)[:4], sol.sol(s)[4:], J_SC, kp)[0] for s in t])
    assert np.all(np.diff(V) <= 1e-10)
    dV = -kd * np.sum(sol.sol(t)[4:] ** 2, axis=0)
    # second-order differences, h = 0.025 s: error ~ h^2 |V'''| / 6 < 1e-4
    assert np.allclose(np.gradient(V, t, edge_order=2), dV, atol=1e-4)


def test_turning_point_closed_form():
    # rotation theta about z, spinning about z: theta_dot = w_z, T_par = 1/2 J_z w_z^2
    theta, wz, kp = 2.0, 0.5, 1.0
    q = from_angle_axis(theta, [0, 0, 1])
    eta = np.cos(theta / 2)
    r = energy_rule(q, [0, 0, wz], J_SC, kp, variant="turning_point")  # moving away from +
    t_par = 0.5 * 3.664 * wz**2
    assert r.evidence["T_par"] == pytest.approx(t_par, rel=1e-14)
    assert r.evidence["peak_plus"] == pytest.approx(kp * (1 - eta) + t_par, rel=1e-14)
    assert r.evidence["peak_minus"] == pytest.approx(kp * (1 + eta), rel=1e-14)
    # 2 kp eta = 1.0806 > T_par = 0.458: still +
    assert r.choice == 1
    # faster spin away from +: 2 kp eta < T_par -> the kinetic energy carries it to -
    r2 = energy_rule(q, [0, 0, 0.9], J_SC, kp, variant="turning_point")
    assert 0.5 * 3.664 * 0.81 > 2 * kp * eta and r2.choice == -1
    # spinning toward +: the kinetic energy is never counted against +
    r3 = energy_rule(q, [0, 0, -0.9], J_SC, kp, variant="turning_point")
    assert r3.choice == 1 and r3.evidence["peak_plus"] == pytest.approx(kp * (1 - eta))
    # rotation about an axis that does not change eta adds nothing
    r4 = energy_rule(q, [0.9, 0, 0], J_SC, kp, variant="turning_point")
    assert r4.evidence["T_par"] == 0.0 and r4.choice == 1


def test_turning_point_at_identity():
    # at q = [1, 0] every rotation moves away from +: switch to - iff 1/2 w^T J w > 2 kp
    q = np.array([1.0, 0, 0, 0])
    assert energy_rule(q, [0.9, 0, 0], J_SC, 1.0, variant="turning_point").choice == 1  # T = 1.76 < 2
    assert energy_rule(q, [1.0, 0, 0], J_SC, 1.0, variant="turning_point").choice == -1  # T = 2.175 > 2
    assert energy_rule(-q, [1.0, 0, 0], J_SC, 1.0, variant="turning_point").choice == 1


@settings(max_examples=60, deadline=None)
@given(v=st.lists(st.floats(-1, 1), min_size=4, max_size=4), w=st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_turning_point_sign_flip(v, w):
    n = np.linalg.norm(v)
    if n < 1e-3 or np.linalg.norm(v[1:]) < 1e-3:
        return
    q = np.asarray(v) / n
    a = energy_rule(q, w, J_SC, 1.0, variant="turning_point")
    b = energy_rule(-q, w, J_SC, 1.0, variant="turning_point")
    assert a.evidence["peak_plus"] == pytest.approx(b.evidence["peak_minus"], rel=1e-12, abs=1e-15)
    if abs(a.evidence["peak_plus"] - a.evidence["peak_minus"]) > 1e-9:
        assert a.choice == -b.choice
    # equivalent form: + iff 2 kp eta + sgn(eta_dot) T_par > 0
    s = 2 * q[0] + np.sign(a.evidence["eta_dot"]) * a.evidence["T_par"]
    if abs(s) > 1e-9:
        assert a.choice == (1 if s > 0 else -1)


def test_energy_validation():
    with pytest.raises(ToolboxInputError) as ei:
        energy_rule([0.9, 0, 0, 0], [0, 0, 0], J_SC, 1.0)
    assert ei.value.field == "q0"
    with pytest.raises(ToolboxInputError, match="kp"):
        energy_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, 0.0)
    with pytest.raises(ToolboxInputError, match="variant"):
        energy_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, 1.0, variant="kinetic")
