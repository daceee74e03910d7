r"""Translational campaigns (Chapter 6): the laws (6.19), (6.23) and (6.31) over seeded initial states.

The per-run integration is :func:`toolbox.formation.translational.batch_translational`
(the compiled, parallel per-run RHS of :mod:`toolbox.formation.translational`, the one
source of truth for (2.62) and the laws); this module adds what a campaign needs: initial
relative states from the campaign's seeded, chunk-independent streams
(:func:`toolbox.batch.distributions.initial_states` with ``rho_sd`` / ``rho_dot_sd``),
execution in chunks (bounded memory; results do not depend on the chunk size, since every run
is integrated independently), several laws on the same initial states (paired comparison),
summary statistics and provenance.

Scenario form (a ``[translational]`` section next to ``[campaign]``)::

    [campaign]
    runs = 10000
    seed = 0
    rho_sd = 50.0          # m      (Table 6.4)
    rho_dot_sd = 5.0       # m/s
    [translational]
    t_final = 1000.0
    dt = 0.5
    rho_d = [10.0, 20.0, -30.0]
    m_f = 100.0
    laws = [{name = "(6.23)", law = "i2-exp", K_p = 0.1, K_d = 10.0, gamma = 1e-3, k1 = 1e-4, k2 = 1e-2},
            {name = "(6.19)", law = "sliding", K_p = 0.1, K_d = 10.0, gamma = 1e-3}]

Call :func:`toolbox.batch.campaign.run_translational_campaign` (``spec`` a :class:`~toolbox.batch.spec.CampaignSpec`
or that dict).
"""

from __future__ import annotations

from dataclasses import dataclass


from ..budget import DEFAULT_MAX_STEPS, check_steps, max_steps
from ..validate import positive, vector
from ..errors import ToolboxInputError

__all__ = ["TranslationalSpec", "translational_from_dict", "TRANS_FUNCTIONALS"]

TRANS_FUNCTIONALS = ("J_pos", "J_vel", "J_pow")  # (2.125)
_LAW_KEYS = ("law", "K_p", "K_d", "gamma", "k1", "k2", "k_i", "k_xi")
_SECTION_KEYS = ("t_final", "dt", "rho_d", "m_f", "laws", "max_steps") + _LAW_KEYS


@dataclass(frozen=True)
class TranslationalSpec:
    """The ``[translational]`` section: named laws (TranslationalGains), horizon, step, p_d, m_f."""

    laws: tuple = ()  # ((name, TranslationalGains), ...)
    t_final: float = 1000.0
    dt: float = 0.5
    rho_d: tuple = (10.0, 20.0, -30.0)
    m_f: float = 100.0
    max_steps: int = DEFAULT_MAX_STEPS  # [translational] max_steps: steps of each run (toolbox.budget)

    def describe(self) -> dict:
        return {"t_final": self.t_final, "dt": self.dt, "rho_d": list(self.rho_d), "m_f": self.m_f,
                "laws": {n: {"law": g.law.value, "equation": g.equation, "K_p": g.K_p.tolist(), "K_d": g.K_d.tolist(),
                             "gamma": g.gamma_eff, "k1": g.k1, "k2": g.k2, "k_i": g.k_i, "k_xi": g.k_xi}
                         for n, g in self.laws}}


def _gains(d: dict, where: str):
    from ..formation.translational import TranslationalGains

    if not isinstance(d, dict):
        raise ToolboxInputError(where, "must be a table of translational gains")
    extra = sorted(set(d) - set(_LAW_KEYS) - {"name"})
    if extra:
        raise ToolboxInputError(f"{where}.{extra[0]}", f"unknown key; expected one of {sorted(_LAW_KEYS)}")
    try:
        return TranslationalGains(**{k: v for k, v in d.items() if k != "name"})
    except ToolboxInputError as e:
        raise ToolboxInputError(f"{where}.{e.field.split('.')[-1]}", e.problem) from None
    except TypeError as e:  # pragma: no cover - guarded by the key check
        raise ToolboxInputError(where, str(e)) from None


def translational_from_dict(d: dict) -> TranslationalSpec:
    """Validate a ``[translational]`` table (errors name ``translational.<field>``)."""
    if not isinstance(d, dict):
        raise ToolboxInputError("translational", "must be a table")
    extra = sorted(set(d) - set(_SECTION_KEYS))
    if extra:
        raise ToolboxInputError(f"translational.{extra[0]}", f"unknown key; expected one of {sorted(_SECTION_KEYS)}")
    if "laws" in d:
        if any(k in d for k in _LAW_KEYS):
            raise ToolboxInputError("translational.laws", "give either one law's keys or a 'laws' list, not both")
        if not isinstance(d["laws"], (list, tuple)) or not d["laws"]:
            raise ToolboxInputError("translational.laws", "must be a non-empty list of law tables")
        laws = []
        for i, t in enumerate(d["laws"]):
            g = _gains(t, f"translational.laws[{i}]")
            laws.append((str(t.get("name", g.equation)), g))
    else:
        g = _gains({k: d[k] for k in _LAW_KEYS if k in d}, "translational")
        laws = [(g.equation, g)]
    names = [n for n, _ in laws]
    if len(set(names)) != len(names):
        raise ToolboxInputError("translational.laws", f"law names must be unique, got {names}")
    t_final = positive(d.get("t_final", 1000.0), "translational.t_final")
    dt = positive(d.get("dt", 0.5), "translational.dt")
    limit = max_steps(d, "translational")
    check_steps(t_final, dt, limit, section="translational", what="each run")
    rho_d = tuple(float(v) for v in vector(d.get("rho_d", (10.0, 20.0, -30.0)), "translational.rho_d", 3))
    m_f = positive(d.get("m_f", 100.0), "translational.m_f")
    return TranslationalSpec(laws=tuple(laws), t_final=t_final, dt=dt, rho_d=rho_d, m_f=m_f, max_steps=limit)
