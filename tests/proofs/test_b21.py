"""Proof B.21 (Theorem 6.3): the identities and bounds the check and the certificate rest on,
evaluated at seeded random states against the simulator's own kernels."""

import casadi as ca
import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.conditions import Bounds
from toolbox.conditions.chapter6_hybrid import interconnection_6_3, leader_torque_casadi
from toolbox.conditions.params import HybridFormationGains
from toolbox.core.laws import reference_rate
from toolbox.core.quaternion import qconj, qmul, rotation_matrix
from toolbox.formation.rotational import FormationAttitudeSystem, HybridSyncGains, formation_torques
from toolbox.sim.reference import Reference

J = np.diag([4.35, 4.33, 3.664])
Ji = np.linalg.inv(J)
G = HybridFormationGains(kq=1.3, kw=2.1, gamma=0.7, sigma=0.1)
REF = Reference(amplitude=[0.01, -0.02, 0.005], frequency=[0.1, 0.2, 0.05], phase=[0.1, 0.2, 0.3])


def _unit(rng, n):
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def _state(rng, h=1.0):
    x = np.zeros(30)
    x[0:4], x[7:11], x[14:18], x[18:22] = (_unit(rng, 4) for _ in range(4))
    x[4:7], x[11:14] = rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.2
    x[22] = x[23] = h
    return x


_q, _s, _a, _b = (ca.SX.sym(n, k) for n, k in (("q", 4), ("s", 3), ("a", 3), ("b", 3)))
TAU = ca.Function("tau", [_q, _s, _a, _b], [leader_torque_casadi(G, J, _q, _s, _a, _b)])


def test_casadi_leader_torque_is_the_kernel_torque():
    """(4.15a) as written in the certificate equals the simulator's leader torque (h = +1)."""
    rng = np.random.default_rng(5)
    hs = HybridSyncGains(G.kq, G.kw, G.gamma, G.sigma)
    for _ in range(20):
        x = _state(rng)
        t = float(rng.uniform(0, 50))
        tau_l, _ = formation_torques(t, x, hs.packed(), hs.packed(), J, Ji, J, REF.packed(), REF.packed(), np.zeros(3),
                                     0.0)
        wd, wdd = reference_rate(t, REF.packed())
        qt = qmul(qconj(x[14:18]), x[0:4])
        s = x[4:7] - rotation_matrix(qt).T @ wd + 0.5 * G.gamma * qt[1:4]
        assert np.allclose(np.array(TAU(qt, s, wd, wdd)).ravel(), tau_l, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("h", [1.0, -1.0])
def test_jump_identity_B274(h):
    """V_f(G_f(x)) - V_f(x) = 2 h_f (k_fq eta~ - gamma_f/2 eps~^T J_f e_fw) (B.274), exactly."""
    rng = np.random.default_rng(6)
    hs = HybridSyncGains(G.kq, G.kw, G.gamma, G.sigma)
    sysm = FormationAttitudeSystem(RigidBody(J), RigidBody(J), hs, hs, REF, REF)
    for _ in range(20):
        x = _state(rng, h)
        t = float(rng.uniform(0, 50))
        Vl, Vf = sysm.lyapunov(t, x)
        xg = x.copy()
        xg[23] = -h
        Vl2, Vf2 = sysm.lyapunov(t, xg)
        q = qmul(qconj(x[0:4]), x[7:11])
        R = rotation_matrix(q).T
        qt = qmul(qconj(x[18:22]), q)
        wr, _ = reference_rate(t, REF.packed())
        e_fw = x[11:14] - R @ x[4:7] - rotation_matrix(qt).T @ wr
        assert Vf2 - Vf == pytest.approx(2 * h * (G.kq * qt[0] - 0.5 * G.gamma * qt[1:4] @ J @ e_fw), abs=1e-12)
        assert Vl2 == Vl  # a follower jump leaves the leader alone


def test_term_by_term_torque_bound_B268_holds_on_the_region():
    """|tau_l| <= B_ltau for |s_l| <= A, |w_d| <= beta_w, |w_d_dot| <= beta_w_dot, any q~ (seeded samples)."""
    b = Bounds(w_d=0.05, w_d_dot=0.01, disturbance=0.002, delta_w=0.8)
    k = interconnection_6_3(G, b)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(2000):
        q = _unit(rng, 4)
        s = _unit(rng, 3) * k["A"] * rng.random() ** (1 / 3)
        wd, wdd = _unit(rng, 3) * b.w_d, _unit(rng, 3) * b.w_d_dot
        worst = max(worst, float(np.linalg.norm(np.array(TAU(q, s, wd, wdd)).ravel())))
    assert worst <= k["B_ltau"]
    assert worst > 0.3 * k["B_ltau"]  # the bound is of the right size (a test that can fail both ways)
