"""The Chapter 5 optimal rule and the gain conditions take their models from the symbolic layer."""

import subprocess
import sys

import numpy as np
import pytest

import toolbox.symbolic.linearization as L
from toolbox import symbolic as S
from toolbox.selection import batched as B
from toolbox.selection import h_matrix, optimal_rule
from toolbox.selection import linear_models as LM
from toolbox.selection import optimal as O

J_SC = np.diag([4.35, 4.33, 3.664])
_CACHED = (LM._error_model, LM._lq_terms, LM._pd_plus_error_model, LM.closed_loop_gramians)


@pytest.fixture
def fresh_caches():
    for f in _CACHED:
        f.cache_clear()
    yield
    for f in _CACHED:
        f.cache_clear()


@pytest.fixture
def spy(monkeypatch, fresh_caches):
    calls = []
    real = L.linearize

    def spying(f, **kw):
        calls.append(f.name())
        return real(f, **kw)

    monkeypatch.setattr(L, "linearize", spying)
    return calls


def _sample(n, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True), 0.05 * rng.normal(size=(n, 3))


def test_scalar_rule_linearizes_the_symbolic_rigid_body(spy):
    optimal_rule([0, 1, 0, 0], [0.01, 0, 0], J_SC)
    assert spy == ["rigid_body_f", "rigid_body_f"]  # one linearization per equilibrium
    optimal_rule([0.6, 0.8, 0, 0], [0.0, 0.02, 0], J_SC)
    assert len(spy) == 2  # computed once per inertia, then reused


def test_batched_rule_linearizes_once_not_per_run(spy):
    q, w = _sample(2000)
    B.optimal_choices(q, w, J_SC)
    assert spy == ["rigid_body_f", "rigid_body_f"]
    B.optimal_choices(q, w, J_SC, model="pd_plus")
    # the PD+ variant: the closed loop and the law's gain, at both equilibria
    assert sorted(spy[2:]) == ["closed_loop_f", "closed_loop_f", "closed_loop_tau", "closed_loop_tau"]


def test_rule_follows_the_symbolic_matrices(monkeypatch, fresh_caches):
    # replace the symbolic linearization by one with twice the input matrix: W scales by 4 and so does H - I
    real = S.rigid_body_linearization

    def doubled(J, sign=1, **kw):
        lin = real(J, sign, **kw)
        return S.Linearization(lin.A, 2.0 * lin.B, lin.point, lin.name)

    H = h_matrix(J_SC, 30.0)
    for f in _CACHED:
        f.cache_clear()
    monkeypatch.setattr(S, "rigid_body_linearization", doubled)
    H2 = h_matrix(J_SC, 30.0)
    assert np.allclose(H2 - np.eye(3), 4.0 * (H - np.eye(3)), rtol=1e-14, atol=0)
    r = optimal_rule([0, 1, 0, 0], [0.01, 0, 0], J_SC)
    assert np.array_equal(r.evidence["H"], H2)


def test_pd_plus_prediction_follows_the_symbolic_closed_loop(monkeypatch, fresh_caches):
    real = S.closed_loop_linearization

    def stiffer(law, codes, p, J, sign=1, **kw):
        p = np.array(p, dtype=float)
        p[0] *= 4.0  # the rule would now see kp = 4
        return real(law, codes, p, J, sign, **kw)

    e0, w0 = np.array([0.4, -0.2, 0.7]), np.array([0.01, 0.03, -0.02])
    ref = O.closed_loop_prediction(e0, w0, J_SC, 4.0, 2.0, 30.0)
    for f in _CACHED:
        f.cache_clear()
    monkeypatch.setattr(S, "closed_loop_linearization", stiffer)
    # with kp = 1 the rule now predicts what the true linearization predicts for kp = 4
    assert O.closed_loop_prediction(e0, w0, J_SC, 1.0, 2.0, 30.0) == pytest.approx(ref, rel=1e-12)


def test_batched_and_scalar_rules_agree_on_symbolic_terms(fresh_caches):
    q, w = _sample(300, seed=4)
    for model in ("lq", "pd_plus"):
        for reading in ("angle", "eps"):
            c = B.optimal_choices(q, w, J_SC, error_reading=reading, model=model)
            ref = [optimal_rule(qi, wi, J_SC, error_reading=reading, model=model).choice for qi, wi in zip(q, w)]
            assert np.array_equal(c, np.array(ref, dtype=np.int8))


def test_selection_reexports_the_symbolic_models():
    from toolbox.selection import pd_plus_model, rigid_body_model

    assert rigid_body_model() is S.rigid_body_model()
    assert pd_plus_model() is S.pd_plus_model()
    from toolbox.conditions import certificate, linearized

    assert linearized.closed_loop_model is S.closed_loop_model
    assert certificate.skew is S.skew


def test_conditions_do_not_import_selection():
    code = ("import sys, toolbox.conditions, toolbox.conditions.linearized, toolbox.conditions.chapter3; "
            "bad = sorted(m for m in sys.modules if m.startswith('toolbox.selection')); "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
