"""Section 6.4 (end): the 6DOF formation as rotation (Section 6.3.1) and translation (2.62) stacked.

The translational model (2.62) is written in the leader orbit frame with the force in that
frame, so with ideal force actuation it does not see the follower's attitude, and the rotational
cascade does not see the relative position: the stacked loop is block-diagonal.  These tests
check that the 6DOF result is exactly the pair of the separately run parts, that each block is
blind to the other's initial state, and that the body-frame force of
:func:`toolbox.formation.sixdof.body_frame_force` is the same vector as the orbit-frame force.
"""

import copy
import math

import numpy as np
import pytest

from toolbox.attitude.dynamics import RigidBody
from toolbox.core.quaternion import qconj as _qconj, qmul as _qmul, rotation_matrix as _rotation_matrix
from toolbox.formation.rotational import FormationAttitudeSystem, HybridSyncGains, simulate_formation_attitude
from toolbox.formation.scenario import simulate_formation
from toolbox.formation.sixdof import SixDofRun, body_frame_force
from toolbox.formation.sync import chapter6_reference
from toolbox.formation.translational import TranslationalCase, TranslationalGains, simulate_translational

# Section 6.5.2 initial state (leader q, w; follower relative q, w), as in tests/formation/test_rotational.py
QL0 = [0.5, 0.5, 0.5, 0.5]
WL0 = [0.8, -0.2, 0.05]
QR0 = np.array([-0.866, 0.5, 0.0, 0.0]) / np.linalg.norm([-0.866, 0.5, 0.0, 0.0])
WR0 = [0.8, -0.2, 1.0]

SIXDOF = {"kind": "formation", "mode": "6dof",
          "orbit": {"perigee_altitude": 600e3, "apogee_altitude": 750e3, "inclination": 71.0},
          "leader": {"q": QL0, "w": WL0, "mass": 100.0},
          "follower": {"q": [-0.866, 0.5, 0.0, 0.0], "normalize": True, "w": WR0,
                       "rho": [0.0, -100.0, 0.0], "rho_d": [0.0, -1000.0, 500.0], "mass": 100.0},
          "controller": {"law": "sliding", "K_p": 0.1, "K_d": 2.0, "gamma": 0.01},
          "reference": {"type": "chapter6"}, "relative_reference": {"type": "chapter6"},
          "simulation": {"t_final": 20.0}}


def _split(d: dict, mode: str) -> dict:
    """The single-mode scenario that ``d`` (a 6DOF scenario) stacks."""
    out = copy.deepcopy(d)
    out["mode"] = mode
    rot_only = {"q", "w", "normalize", "inertia", "kq", "kw", "gamma", "sigma", "h0", "torque_feedforward"}
    tr_only = {"rho", "rho_dot", "rho_d"}
    if mode == "rotation":
        for k in ("orbit", "controller", "perturbations"):
            out.pop(k, None)
        for who in ("leader", "follower"):
            for k in tr_only | {"mass"}:
                out[who].pop(k, None)
    else:
        for k in ("reference", "relative_reference", "disturbance_torque"):
            out.pop(k, None)
        for who in ("leader", "follower"):
            for k in rot_only:
                out[who].pop(k, None)
    return out


def test_6dof_scenario_is_the_pair_of_the_separate_runs():
    six = simulate_formation(SIXDOF)
    rot = simulate_formation(_split(SIXDOF, "rotation"))
    tr = simulate_formation(_split(SIXDOF, "translation"))
    # block-diagonal stacking: every number of each block equals the separate run's, bit for bit
    for k, v in rot.items():
        if k not in ("kind", "mode"):
            assert six[f"rotation.{k}"] == v, k
    for k, v in tr.items():
        if k not in ("kind", "mode"):
            assert six[f"translation.{k}"] == v, k
    # and the functionals are non-trivial (the Section 6.5.2 rates make the leader work and switch)
    assert six["rotation.J_p_leader"] > 0.1 and six["rotation.jumps_leader"] >= 1
    assert six["translation.J_pow"] > 0.0


def test_each_block_is_blind_to_the_other_blocks_initial_state():
    base = simulate_formation(SIXDOF)
    rot_keys = [k for k in base if k.startswith("rotation.")]
    tr_keys = [k for k in base if k.startswith("translation.")]
    moved_rho = copy.deepcopy(SIXDOF)
    moved_rho["follower"]["rho"] = [50.0, -300.0, 20.0]  # translation initial state only
    a = simulate_formation(moved_rho)
    assert a["translation.J_pos"] != base["translation.J_pos"]  # the translation did change ...
    assert all(a[k] == base[k] for k in rot_keys)            # ... and the rotation block did not
    moved_w = copy.deepcopy(SIXDOF)
    moved_w["follower"]["w"] = [0.0, 0.0, 0.0]  # rotation initial state only
    b = simulate_formation(moved_w)
    assert b["rotation.J_p_follower"] != base["rotation.J_p_follower"]
    assert all(b[k] == base[k] for k in tr_keys)


def _runs():
    body = RigidBody()
    sysm = FormationAttitudeSystem(body, body, HybridSyncGains(), HybridSyncGains(), chapter6_reference(),
                                   chapter6_reference())
    rot = simulate_formation_attitude(sysm, QL0, WL0, QR0, WR0, 10.0, n_samples=501)
    tr = simulate_translational(TranslationalCase(), TranslationalGains(K_p=0.1, K_d=2.0, gamma=0.01), 600.0,
                                n_samples=6001)
    return rot, tr


def test_sixdofrun_summary_stacks_both_summaries():
    rot, tr = _runs()
    s = SixDofRun(rot, tr).summary()
    r, t = rot.summary(), tr.summary()
    assert len(s) == len(r) + len(t)
    assert all(s[f"rotation.{k}"] == v for k, v in r.items())
    assert all(s[f"translation.{k}"] == v for k, v in t.items())
    # the stacked summary is the runs' own final states: J_q of the follower is state 26 (rotational.NXR layout)
    assert s["rotation.J_q_follower"] == float(rot.x[-1, 26]) > 0.0
    assert s["translation.J_pow"] == float(tr.x[-1, 14]) > 0.0


def test_body_frame_force_known_rotation_and_norm():
    # follower body yawed +90 deg about the common z axis of an identity leader orbit frame:
    # R^i_fb = Rz(90), so F^fb = Rz(90)^T F^l maps e_x -> -e_y and e_y -> e_x (exact rotation)
    c = math.cos(math.pi / 4)
    q_yaw = [c, 0.0, 0.0, c]
    ident = [1.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(body_frame_force([1.0, 0.0, 0.0], ident, q_yaw), [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(body_frame_force([0.0, 1.0, 0.0], ident, q_yaw), [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(body_frame_force([0.3, -2.0, 5.0], q_yaw, q_yaw), [0.3, -2.0, 5.0], atol=1e-15)
    rng = np.random.default_rng(4)
    for _ in range(20):
        qa, qb = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 4)))
        F = rng.normal(size=3) * 10.0
        Fb = body_frame_force(F, qa, qb)
        # a rotation keeps the norm to rounding (1e-14 relative)
        assert np.linalg.norm(Fb) == pytest.approx(np.linalg.norm(F), rel=1e-14)
        # it is R(q_l,fb)^T F with the relative quaternion q_l,fb = q_il^* (x) q_ifb of (2.86)
        q_rel = _qmul(_qconj(qa), qb)
        np.testing.assert_allclose(Fb, _rotation_matrix(q_rel).T @ F, atol=1e-13)


def test_body_frame_force_keeps_the_power_functional():
    """J_pow (2.125) is the same whether the force is written in F^l or in the follower body frame."""
    _, tr = _runs()
    rng = np.random.default_rng(0)
    qs = rng.normal(size=(len(tr.t), 2, 4))
    qs /= np.linalg.norm(qs, axis=2, keepdims=True)
    Fb = np.array([body_frame_force(F, a, b) for F, (a, b) in zip(tr.force, qs)])
    p_l = np.einsum("ni,ni->n", tr.force, tr.force)
    p_b = np.einsum("ni,ni->n", Fb, Fb)
    np.testing.assert_allclose(p_b, p_l, rtol=1e-13)
    # the trapezoid of |F|^2 on the 0.1 s samples reproduces the integrated J_pow state to 1e-4 relative
    trap = float(np.sum(0.5 * (p_b[1:] + p_b[:-1]) * np.diff(tr.t)))
    assert trap == pytest.approx(tr.functionals()["J_pow"], rel=1e-4)
