"""The one TranslationalGains of (6.19) ('sliding', 'pd+'), (6.23) and (6.31), shared by Chapters 6 and 7."""

import math

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.formation.translational import TranslationalCase, simulate_translational
from toolbox.formation.translational_gains import TransLaw, TranslationalGains
from toolbox.guidance import pointing
from toolbox.guidance.pointing_case import translation_from_dict


def test_one_class_for_both_packages():
    assert pointing.TranslationalGains is TranslationalGains


@pytest.mark.parametrize("field,value", [
    ("K_p", "0.1"), ("K_p", True), ("K_d", ["1", 2.0, 3.0]), ("gamma", "0.01"), ("gamma", False),
    ("k1", "1e-4"), ("force_limit", "0.2"), ("force_limit", None),
])
def test_a_string_or_bool_is_never_a_number(field, value):
    law = "scalar-exp" if field == "k1" else "sliding"
    with pytest.raises(ToolboxInputError, match=f"controller.{field}"):
        TranslationalGains(law, **{field: value})


def test_gamma_defaults_and_pd_plus():
    assert TranslationalGains().gamma == 0.01
    assert TranslationalGains("pd+").gamma == 0.0
    assert TranslationalGains("pd+", gamma=0).gamma_eff == 0.0
    with pytest.raises(ToolboxInputError, match="controller.gamma.*'pd\\+'"):
        TranslationalGains("sliding", gamma=0.0)
    with pytest.raises(ToolboxInputError, match="controller.gamma"):
        TranslationalGains("pd+", gamma=0.1)
    with pytest.raises(ToolboxInputError, match="controller.k1"):
        TranslationalGains("pd+", k1=1e-4)
    # the packed kernel parameters of pd+ are those of (6.19) with gamma = 0
    a = TranslationalGains("pd+", K_p=0.1, K_d=2.0).packed()
    b = TranslationalGains("sliding", K_p=0.1, K_d=2.0, gamma=0.5).packed()
    assert a[0] == b[0] and a[1] == 0.0 and b[1] == 0.5 and np.array_equal(a[6:], b[6:])


@pytest.mark.parametrize("bad", [0.0, -0.2, math.nan, -math.inf])
def test_force_limit_positive(bad):
    with pytest.raises(ToolboxInputError, match="controller.force_limit"):
        TranslationalGains(force_limit=bad)
    assert TranslationalGains(force_limit=0.2).saturated and not TranslationalGains().saturated


def test_isotropic_names_the_field():
    g = TranslationalGains(K_p=[0.1, 0.2, 0.1])
    assert g.isotropic("K_d") == 2.0
    with pytest.raises(ToolboxInputError, match="controller.K_p"):
        g.isotropic("K_p")


def test_pointing_keys_map_to_the_shared_fields():
    g = translation_from_dict({"kp_translation": 0.5, "kd_translation": 0.5, "gamma_translation": 1.0,
                               "force_limit": 0.2})
    assert g.law is TransLaw.SLIDING and g.gamma == 1.0 and g.force_limit == 0.2
    assert np.array_equal(g.K_p, 0.5 * np.eye(3))
    d = translation_from_dict({})
    assert d.law is TransLaw.PD_PLUS and d.isotropic("K_p") == 0.003 and d.isotropic("K_d") == 2.0
    assert d.force_limit == math.inf
    for key, bad in (("kp_translation", "1"), ("kd_translation", -2.0), ("gamma_translation", -1.0),
                     ("gamma_translation", "0"), ("force_limit", -1.0)):
        with pytest.raises(ToolboxInputError, match=f"controller.{key}"):
            translation_from_dict({key: bad})


def test_pointing_rejects_laws_and_matrices_its_kernel_does_not_evaluate():
    from toolbox.guidance.pointing import PointingCase
    from toolbox.orbit.kepler import elements_from_altitudes

    orbit = elements_from_altitudes(600e3, 600e3, 79.0)
    with pytest.raises(ToolboxInputError, match="controller.law"):
        PointingCase("nadir", orbit, translation=TranslationalGains("scalar-exp", gamma=1e-3, k1=1e-4))
    with pytest.raises(ToolboxInputError, match="controller.kp_translation"):
        PointingCase("nadir", orbit, translation=TranslationalGains("pd+", K_p=[0.1, 0.2, 0.3]))


def test_chapter6_simulator_refuses_a_saturation_it_does_not_apply():
    with pytest.raises(ToolboxInputError, match="controller.force_limit"):
        simulate_translational(TranslationalCase(), TranslationalGains(force_limit=0.2), 10.0)


def test_pd_plus_on_2_62_dissipates_as_K_d():
    """gamma = 0: V = 1/2 m |p_dot|^2 + 1/2 p~^T K_p p~ (B.277 with s = p~_dot) has
    V_dot = -p_dot^T K_d p_dot (C_t = 2 m S(omega) is skew), checked by the trapezoid rule."""
    Kd = np.diag([2.0, 3.0, 2.5])
    g = TranslationalGains("pd+", K_p=0.1, K_d=Kd)
    tr = simulate_translational(TranslationalCase(), g, 600.0, n_samples=6001)
    V = tr.lyapunov()
    pd = tr.x[:, 3:6]
    diss = np.einsum("ni,ij,nj->n", pd, Kd, pd)
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (diss[1:] + diss[:-1]) * np.diff(tr.t))))
    assert np.max(np.diff(V)) <= 1e-12 * V[0]
    assert np.allclose(V[0] - V, integral, rtol=0.0, atol=1e-5 * V[0])
