"""Section 5.3 optimal rule: CasADi model, linearization (5.22)-(5.24), LQ closed form (5.25)-(5.34)."""

import control
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from toolbox.errors import ToolboxInputError
from toolbox.selection import h_matrix, linearize, optimal_rule, pd_plus_model, rigid_body_model, terminal_lq
from toolbox.selection.optimal import (
    closed_loop_prediction,
    initial_errors,
    ErrorReading,
    pd_plus_rhs,
    rigid_body_rhs,
)

J_SC = np.diag([4.35, 4.33, 3.664])  # Section 2.8.1


def _random_spd(rng, n=3, scale=1.0):
    M = rng.normal(size=(n, n))
    return scale * (M @ M.T + n * np.eye(n))


def _random_inertia(rng):
    """A rigid body's inertia: J = R diag(b + c, a + c, a + b) R^T from second moments a, b, c of the
    mass (so J satisfies the triangle inequality J_i <= J_j + J_k), in a random frame R."""
    a, b, c = rng.uniform(0.5, 3.0, size=3)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q @ np.diag([b + c, a + c, a + b]) @ Q.T


def _random_state(rng):
    q = rng.normal(size=4)
    return np.concatenate((q / np.linalg.norm(q), rng.normal(size=3)))


def _fd_jac(fun, x, h=1e-5):
    cols = []
    for i in range(x.size):
        d = np.zeros_like(x)
        d[i] = h
        cols.append((fun(x + d) - fun(x - d)) / (2 * h))
    return np.column_stack(cols)


def test_models_are_named_casadi_functions_built_once():
    assert rigid_body_model() is rigid_body_model()
    m = rigid_body_model()
    assert (m["f"].name(), m["A"].name(), m["B"].name()) == ("rigid_body_f", "rigid_body_A", "rigid_body_B")
    assert pd_plus_model()["A"].name() == "pd_plus_A"


@pytest.mark.parametrize("seed", range(5))
def test_casadi_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    J = _random_inertia(rng)
    x = _random_state(rng)
    tau = rng.normal(size=3)
    m = rigid_body_model()
    # the CasADi right-hand side equals the NumPy one (double precision)
    assert np.allclose(np.array(m["f"](x, tau, J)).ravel(), rigid_body_rhs(x, tau, J), atol=1e-14)
    A = np.array(m["A"](x, tau, J))
    B = np.array(m["B"](x, tau, J))
    # central differences: truncation O(h^2) ~ 1e-10, round-off ~ 1e-11
    assert np.max(np.abs(A - _fd_jac(lambda z: rigid_body_rhs(z, tau, J), x))) < 1e-7
    assert np.max(np.abs(B - _fd_jac(lambda u: rigid_body_rhs(x, u, J), tau))) < 1e-7
    kp, kd, s = rng.uniform(0.5, 3), rng.uniform(0.5, 3), rng.choice([-1.0, 1.0])
    Acl = np.array(pd_plus_model()["A"](x, J, kp, kd, s))
    assert np.max(np.abs(Acl - _fd_jac(lambda z: pd_plus_rhs(z, J, kp, kd, s), x))) < 1e-7


@pytest.mark.parametrize("sign", [1, -1])
def test_linearization_is_5_24(sign):
    lin = linearize(J_SC, sign)
    A_ref = np.zeros((7, 7))
    A_ref[1:4, 4:7] = 0.5 * sign * np.eye(3)  # (5.24): 1/2 [0_{1x3}; +-I]; first row vanishes
    B_ref = np.zeros((7, 3))
    B_ref[4:, :] = np.linalg.inv(J_SC)
    assert np.allclose(lin.A, A_ref, atol=1e-15)
    assert np.allclose(lin.B, B_ref, atol=1e-15)
    assert isinstance(lin.ss, control.StateSpace)
    assert np.allclose(lin.ss.A, lin.A) and np.allclose(lin.ss.B, lin.B)
    # double integrator: all poles at 0, and (A, B) restricted to (eps, w) is controllable
    assert np.allclose(lin.ss.poles(), 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(control.ctrb(lin.A[1:, 1:], lin.B[1:])) == 6


@pytest.mark.parametrize("sign", [1, -1])
def test_closed_loop_poles_equal_casadi_eigenvalues(sign):
    rng = np.random.default_rng(7)
    J = _random_inertia(rng)
    lin = linearize(J, sign, closed_loop=True, kp=1.3, kd=2.1)
    ev = np.sort_complex(np.linalg.eigvals(lin.A))
    assert np.allclose(np.sort_complex(lin.ss.poles()), ev, atol=1e-10)
    # the 6 nonzero poles: e_dot = w/2, J w_dot = -kp/2 e - kd w (both equilibria alike)
    Ji = np.linalg.inv(J)
    A6 = np.block([[np.zeros((3, 3)), 0.5 * np.eye(3)], [-0.65 * Ji, -2.1 * Ji]])
    ref = np.sort_complex(np.concatenate(([0.0], np.linalg.eigvals(A6))))
    assert np.allclose(ev, ref, atol=1e-10)
    assert np.all(np.linalg.eigvals(A6).real < 0)


def _riccati_solution(J, Qt, R, e0, w0, tf):
    """Numerical optimum: backward Riccati for P(t), then the optimal feedback forward."""
    A = np.zeros((6, 6))
    A[:3, 3:] = 0.5 * np.eye(3)
    B = np.vstack((np.zeros((3, 3)), np.linalg.inv(J)))
    G = B @ np.linalg.solve(R, B.T)
    Pf = np.zeros((6, 6))
    Pf[:3, :3] = Qt

    def ric(t, p):
        P = p.reshape(6, 6)
        return (-(A.T @ P) - P @ A + P @ G @ P).ravel()

    back = solve_ivp(ric, (tf, 0.0), Pf.ravel(), method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert back.success

    def fwd(t, z):
        P = back.sol(t).reshape(6, 6)
        u = -np.linalg.solve(R, B.T @ P @ z[:6])
        return np.concatenate((A @ z[:6] + B @ u, [u @ R @ u]))

    res = solve_ivp(fwd, (0.0, tf), np.concatenate((e0, w0, [0.0])), method="DOP853", rtol=1e-12, atol=1e-12)
    assert res.success
    zf = res.y[:6, -1]
    return zf, 0.5 * zf[:3] @ Qt @ zf[:3] + 0.5 * res.y[6, -1]


@pytest.mark.parametrize("seed", range(3))
def test_closed_form_lq_matches_riccati(seed):
    rng = np.random.default_rng(100 + seed)
    J = _random_inertia(rng)
    Qt = _random_spd(rng, scale=0.5)  # full Q
    R = _random_spd(rng, scale=0.3)  # full R
    tf = rng.uniform(1.0, 6.0)
    e0, w0 = rng.normal(size=3), rng.normal(size=3)
    H = h_matrix(J, tf, Qt, R)
    ef = np.linalg.solve(H, e0 + 0.5 * tf * w0)  # (5.33)
    zf, cost = _riccati_solution(J, Qt, R, e0, w0, tf)
    assert np.allclose(ef, zf[:3], atol=1e-8)
    # general Gramian closed form gives the same end point and cost
    A = np.zeros((6, 6))
    A[:3, 3:] = 0.5 * np.eye(3)
    B = np.vstack((np.zeros((3, 3)), np.linalg.inv(J)))
    Qf = np.zeros((6, 6))
    Qf[:3, :3] = Qt
    sol = terminal_lq(A, B, Qf, R, np.concatenate((e0, w0)), tf)
    assert np.allclose(sol.z_f, zf, atol=1e-8)
    assert sol.cost == pytest.approx(cost, rel=1e-8)


def test_h_matrix_formula_and_rank_check():
    # (5.34) with derived coefficient 1/12, diagonal case: H_ii = 1 + tf^3 Q_i / (12 J_i^2 R_i)
    H = h_matrix(J_SC, 30.0, np.diag([1.0, 2.0, 3.0]), np.diag([0.5, 1.0, 2.0]))
    ref = 1 + 30.0**3 * np.array([1, 2, 3]) / (12 * np.diag(J_SC) ** 2 * np.array([0.5, 1.0, 2.0]))
    assert np.allclose(H, np.diag(ref), rtol=1e-14)
    # 4x4 Q: the eta row/column is dropped (eta is lost in the linearization, (5.27))
    Q4 = np.diag([7.0, 1.0, 2.0, 3.0])
    assert np.allclose(h_matrix(J_SC, 30.0, Q4, np.diag([0.5, 1.0, 2.0])), H)
    # an indefinite Q that zeroes H_11 makes H rank 2 -> rejected
    q_bad = -12 * 4.35**2 / 30.0**3
    with pytest.raises(ToolboxInputError, match="rank"):
        h_matrix(J_SC, 30.0, np.diag([q_bad, 1.0, 1.0]))
    with pytest.raises(ToolboxInputError, match="rank"):
        optimal_rule([0, 1, 0, 0], [0.01, 0, 0], J_SC, Q=[0.0, q_bad, 1.0, 1.0])


def test_closed_loop_prediction_matches_simulation():
    kp, kd, tf = 1.0, 2.0, 30.0
    e0, w0 = np.array([0.4, -0.2, 0.7]), np.array([0.01, 0.03, -0.02])
    Ji = np.linalg.inv(J_SC)

    def rhs(t, z):
        e, w = z[:3], z[3:6]
        tau = -0.5 * kp * e - kd * w
        return np.concatenate((0.5 * w, Ji @ tau, [tau @ tau, e @ e]))

    r = solve_ivp(rhs, (0, tf), np.concatenate((e0, w0, [0, 0])), method="DOP853", rtol=1e-12, atol=1e-12)
    P, Je = closed_loop_prediction(e0, w0, J_SC, kp, kd, tf)
    assert P == pytest.approx(r.y[6, -1], rel=1e-8)
    assert Je == pytest.approx(r.y[7, -1], rel=1e-8)


TABLE_5_2 = [
    # (q~(t0), w(t0), equilibrium with the smaller simulated energy: thesis Table 5.2 / docs/findings.md)
    ([0.0, 1.0, 0.0, 0.0], [0.01, 0, 0], -1),  # P+ 0.3358, P- 0.2923
    ([np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0], [0.01, 0, 0], 1),  # P+ 0.1402, P- 0.2205
    ([-0.1209, 0.8739, -0.1209, 0.4550], [-0.01, 0.04, 0.02], 1),  # P+ 0.3014, P- 0.3109
]


@pytest.mark.parametrize("reading", ["angle", "eps"])
@pytest.mark.parametrize("case", range(3))
def test_table_5_2_choices(case, reading):
    # the thesis's LQ rule (Q = R = I, tf = 30) picks the cheaper equilibrium in all three runs
    q, w, cheaper = TABLE_5_2[case]
    q = np.asarray(q) / np.linalg.norm(q)
    r = optimal_rule(q, w, J_SC, kp=1.0, kd=2.0, t_final=30.0, error_reading=reading)
    assert r.choice == cheaper
    assert {"e_f_plus", "e_f_minus"} <= set(r.evidence)


def test_table_5_2_sim1_values():
    # sim 1, eps reading: e_f+- = (+-1 + 15*0.01) / (1 + 30^3/(12*4.35^2)) along x
    r = optimal_rule([0, 1, 0, 0], [0.01, 0, 0], J_SC, t_final=30.0, error_reading="eps")
    h = 1 + 30.0**3 / (12 * 4.35**2)
    assert r.evidence["e_f_plus_norm"] == pytest.approx(1.15 / h, rel=1e-12)
    assert r.evidence["e_f_minus_norm"] == pytest.approx(0.85 / h, rel=1e-12)
    # angle reading: e0+- = +-pi/2 along x
    r = optimal_rule([0, 1, 0, 0], [0.01, 0, 0], J_SC, t_final=30.0, error_reading="angle")
    assert r.evidence["e_f_plus_norm"] == pytest.approx((np.pi / 2 + 0.15) / h, rel=1e-12)
    assert r.evidence["e_f_minus_norm"] == pytest.approx((np.pi / 2 - 0.15) / h, rel=1e-12)


def test_readings_differ_without_rate():
    # w0 = 0: the eps reading ties exactly (NOTES), the angle reading sees the path length
    q = np.array([np.cos(1.0), 0.0, 0.0, np.sin(1.0)])  # theta = 2 rad
    re = optimal_rule(q, [0, 0, 0], J_SC, error_reading="eps")
    ra = optimal_rule(q, [0, 0, 0], J_SC, error_reading="angle")
    assert re.evidence["e_f_plus_norm"] == re.evidence["e_f_minus_norm"]
    h3 = 1 + 30.0**3 / (12 * 3.664**2)
    assert ra.evidence["e_f_plus_norm"] == pytest.approx(1.0 / h3, rel=1e-12)
    assert ra.evidence["e_f_minus_norm"] == pytest.approx((np.pi - 1.0) / h3, rel=1e-12)
    assert re.choice == ra.choice == 1 and re.evidence["decided_by"] == "sign(eta)"


def test_initial_errors_at_identity_use_rate_axis():
    e_p, e_m = initial_errors(np.array([1.0, 0, 0, 0]), np.array([0, 0.3, 0.4]), ErrorReading.ANGLE)
    assert np.allclose(e_p, 0.0)
    assert np.allclose(e_m, -np.pi * np.array([0, 0.6, 0.8]))


@settings(max_examples=40, deadline=None)
@given(v=st.lists(st.floats(-1, 1), min_size=4, max_size=4), w=st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3),
       reading=st.sampled_from(["angle", "eps"]), model=st.sampled_from(["lq", "pd_plus"]))
def test_sign_flip_property(v, w, reading, model):
    # q and -q are the same attitude: the two candidate rotations swap, so the choice flips
    n = np.linalg.norm(v)
    if n < 1e-3 or np.linalg.norm(v[1:]) < 1e-6:
        return
    q = np.asarray(v) / n
    a = optimal_rule(q, w, J_SC, error_reading=reading, model=model)
    b = optimal_rule(-q, w, J_SC, error_reading=reading, model=model)
    key = ("e_f_plus_norm", "e_f_minus_norm") if model == "lq" else ("P_plus", "P_minus")
    assert a.evidence[key[0]] == pytest.approx(b.evidence[key[1]], rel=1e-9, abs=1e-15)
    gap = abs(a.evidence[key[0]] - a.evidence[key[1]])
    if gap > 1e-9 * max(a.evidence[key[0]], 1e-300) and a.evidence["eta"] != 0.0:
        assert a.choice == -b.choice


def test_optimal_input_validation():
    with pytest.raises(ToolboxInputError) as ei:
        optimal_rule([1.0, 0.1, 0, 0], [0, 0, 0], J_SC)
    assert ei.value.field == "q0"
    with pytest.raises(ToolboxInputError, match="error_reading"):
        optimal_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, error_reading="degrees")
    with pytest.raises(ToolboxInputError, match="inertia"):
        optimal_rule([1.0, 0, 0, 0], [0, 0, 0], [1.0, -1.0, 1.0])
    with pytest.raises(ToolboxInputError, match="t_final"):
        optimal_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, t_final=0.0)
    with pytest.raises(ToolboxInputError, match="R"):
        optimal_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, R=np.diag([1.0, 0.0, 1.0]))
    with pytest.raises(TypeError):
        optimal_rule([1.0, 0, 0, 0], [0, 0, 0], J_SC, tf=30.0)
