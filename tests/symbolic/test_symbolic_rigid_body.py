"""The CasADi rigid body (2.82)-(2.85) and its Jacobians against the NumPy right-hand sides, and the
linearizations (5.22)-(5.24) in closed form."""

import control
import numpy as np
import pytest

from toolbox import symbolic as S
from toolbox.attitude.dynamics import RigidBody, _rigid_body_rhs, orbit_relative_acceleration
from toolbox.core.quaternion import kinematics as _kinematics

J_SC = np.diag([4.35, 4.33, 3.664])  # Section 2.8.1


def _spd(rng):
    M = rng.normal(size=(3, 3))
    return M @ M.T + 3 * np.eye(3)


def _random_inertia(rng):
    """A rigid body's inertia: J = R diag(b + c, a + c, a + b) R^T from second moments a, b, c of the
    mass (so J satisfies the triangle inequality J_i <= J_j + J_k), in a random frame R."""
    a, b, c = rng.uniform(0.5, 3.0, size=3)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q @ np.diag([b + c, a + c, a + b]) @ Q.T


def _state(rng):
    q = rng.normal(size=4)
    return np.concatenate((q / np.linalg.norm(q), rng.normal(size=3)))


def _fd(fun, x, h=1e-6):
    return np.column_stack([(fun(x + h * e) - fun(x - h * e)) / (2 * h) for e in np.eye(x.size)])


@pytest.mark.parametrize("seed", range(6))
def test_rigid_body_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    J = _random_inertia(rng)
    Ji = np.linalg.inv(J)
    x, tau = _state(rng), rng.normal(size=3)
    rhs = lambda x_, u_: _rigid_body_rhs(J, Ji, x_, u_)
    m = S.rigid_body_model()
    assert np.allclose(np.array(m["f"](x, tau, J)).ravel(), rhs(x, tau), rtol=0, atol=1e-13)
    A = np.array(m["A"](x, tau, J))
    B = np.array(m["B"](x, tau, J))
    # central differences: truncation ~h^2 |f'''|, round-off ~1e-16/h
    assert np.max(np.abs(A - _fd(lambda z: rhs(z, tau), x))) < 1e-8 * max(1.0, np.abs(A).max())
    assert np.max(np.abs(B - _fd(lambda u: rhs(x, u), tau))) < 1e-8 * max(1.0, np.abs(B).max())
    # the generic linearize gives the model's own Jacobians
    lin = S.linearize(m["f"], state="x", input="tau", x=x, tau=tau, J=J)
    assert np.array_equal(lin.A, A) and np.array_equal(lin.B, B)
    assert lin.name == "rigid_body_f" and lin.ss is None


@pytest.mark.parametrize("seed", range(3))
def test_orbit_relative_model_matches_2_85(seed):
    rng = np.random.default_rng(40 + seed)
    J = _random_inertia(rng)
    body = RigidBody(J)
    w_io, wdot_io = 1e-3 * rng.normal(size=3), 1e-6 * rng.normal(size=3)
    x, tau = _state(rng), rng.normal(size=3)

    def rhs(x_, u_):
        q = x_[:4] / np.linalg.norm(x_[:4])  # the NumPy form wants a unit quaternion
        return np.concatenate((_kinematics(x_[:4], x_[4:]), orbit_relative_acceleration(body, q, x_[4:], w_io,
                                                                                          wdot_io, u_)))

    m = S.orbit_relative_model()
    args = (x, tau, J, w_io, wdot_io)
    assert np.allclose(np.array(m["f"](*args)).ravel(), rhs(x, tau), rtol=0, atol=1e-13)
    B = np.array(m["B"](*args))
    assert np.max(np.abs(B - _fd(lambda u: rhs(x, u), tau))) < 1e-8
    # the rate block of A (the quaternion block differs off the sphere because the NumPy form normalises q)
    A = np.array(m["A"](*args))
    assert np.max(np.abs(A[:, 4:] - _fd(lambda z: rhs(np.concatenate((x[:4], z)), tau), x[4:]))) < 1e-8
    # omega_OB = omega_IB - R^B_O omega_IO (2.84)
    w_ib = rng.normal(size=3)
    w_ob = np.array(S.orbit_relative_rate(x[:4], w_ib, w_io)).ravel()
    from toolbox.attitude.dynamics import orbit_relative_rate

    assert np.allclose(w_ob, orbit_relative_rate(x[:4], w_ib, w_io), atol=1e-15)


@pytest.mark.parametrize("sign", [1, -1])
def test_rigid_body_linearization_is_5_24(sign):
    lin = S.rigid_body_linearization(J_SC, sign, state_space=True)
    A = np.zeros((7, 7))
    A[1:4, 4:7] = 0.5 * sign * np.eye(3)
    B = np.zeros((7, 3))
    B[4:] = np.linalg.inv(J_SC)
    assert np.allclose(lin.A, A, rtol=0, atol=1e-15) and np.allclose(lin.B, B, rtol=0, atol=1e-15)
    assert isinstance(lin.ss, control.StateSpace) and np.allclose(lin.ss.A, lin.A)
    red = S.rigid_body_linearization(J_SC, sign, reduced=True)
    assert red.A.shape == (6, 6) and red.B.shape == (6, 3)
    assert np.array_equal(red.A, lin.A[1:, 1:]) and np.array_equal(red.B, lin.B[1:])
    with pytest.raises(ValueError):
        S.rigid_body_linearization(J_SC, 0)


@pytest.mark.parametrize("sign", [1, -1])
def test_pd_plus_closed_loop_linearization(sign):
    rng = np.random.default_rng(3)
    J = _random_inertia(rng)
    kp, kd = 1.3, 2.1
    p = np.zeros(10)
    p[0], p[1], p[9] = kp, kd, np.inf
    lin, K = S.closed_loop_linearization(S.LAW_PD, (5, 5, 5), p, J, sign, state_space=True)
    Ji = np.linalg.inv(J)
    A = np.block([[np.zeros((3, 3)), 0.5 * sign * np.eye(3)], [-0.5 * sign * kp * Ji, -kd * Ji]])
    assert np.allclose(lin.A, A, rtol=0, atol=1e-14)
    assert np.allclose(K, np.hstack((0.5 * sign * kp * np.eye(3), kd * np.eye(3))), rtol=0, atol=1e-14)
    assert lin.B.shape == (6, 0)
    assert np.allclose(np.sort_complex(lin.ss.poles()), np.sort_complex(np.linalg.eigvals(A)), atol=1e-10)
    # A_cl = A_ol - B K: the closed loop is the open-loop linearization with the law's gain
    ol = S.rigid_body_linearization(J, sign, reduced=True)
    assert np.allclose(lin.A, ol.A - ol.B @ K, rtol=0, atol=1e-14)
    # the PD+ model parametrised by the gains is the same closed loop
    A7 = np.array(S.pd_plus_model()["A"](np.r_[float(sign), np.zeros(6)], J, kp, kd, float(sign)))
    assert np.allclose(A7[1:, 1:], lin.A, rtol=0, atol=1e-14)


def test_models_are_cached_named_functions():
    m = S.rigid_body_model()
    assert m is S.rigid_body_model()
    assert (m["f"].name(), m["A"].name(), m["B"].name()) == ("rigid_body_f", "rigid_body_A", "rigid_body_B")
    assert m["f"].name_in() == ["x", "tau", "J"] and m["A"].name_out() == ["A"]
    assert S.jacobian_model(m["f"], "x", "tau") is S.jacobian_model(m["f"], "x", "tau")
    cl = S.closed_loop_model(0, (5, 5, 5))
    assert cl is S.closed_loop_model(0, (5, 5, 5))
    assert cl["A_z"].name_in() == ["z", "p", "s", "J"]
