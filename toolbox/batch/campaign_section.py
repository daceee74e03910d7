"""The ``[campaign]`` section of a scenario file: keys, the initial-state draw, and its validation.

Every command validates this section (unknown keys are errors everywhere); the campaign
runner turns the parsed values into a :class:`~toolbox.batch.spec.CampaignSpec`.
"""

from __future__ import annotations

import numpy as np

from ..validate import finite_float
from ..errors import ToolboxInputError
from .distributions import Q_DISTRIBUTIONS, W_DISTRIBUTIONS


__all__ = ["campaign_section"]


_CAMPAIGN_KEYS = ("runs", "seed", "q", "q_sd_deg", "w", "w_sd", "rho_sd", "rho_dot_sd", "compare", "record",
                  "accuracy_sample")
#: [campaign] keys of a translational campaign (a [translational] section, Table 6.4)
_TRANSLATIONAL_CAMPAIGN_KEYS = ("runs", "seed", "rho_sd", "rho_dot_sd")


def _section(d, name) -> dict:
    s = d.get(name, {})
    if not isinstance(s, dict):
        raise ToolboxInputError(name, "must be a table")
    return s


def _unknown(sec: dict, allowed, where: str):
    extra = sorted(set(sec) - set(allowed))
    if extra:
        raise ToolboxInputError(f"{where}.{extra[0]}", f"unknown key; expected one of {sorted(allowed)}")


def _int(value, field_name, minimum=None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ToolboxInputError(field_name, f"must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ToolboxInputError(field_name, f"must be >= {minimum}, got {value}")
    return value


def _sd(value, field_name) -> tuple:
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ToolboxInputError(field_name, f"must be a number or [a, b], got {value!r}")
        a, b = (finite_float(v, field_name) for v in value)
    else:
        a = b = finite_float(value, field_name)
    if a < 0 or b < 0:
        raise ToolboxInputError(field_name, f"standard deviations must be >= 0, got {value!r}")
    return (a, b)


def _translational_only(d: dict) -> bool:
    """A [translational] campaign without an attitude loop (Table 6.4)."""
    return "translational" in d and not any(k in d for k in ("spacecraft", "controller", "simulation", "initial"))


def campaign_section(d: dict) -> dict:
    """Validate the ``[campaign]`` table of a scenario dict and return its parsed values.

    The initial-state distribution is stated explicitly: ``q`` is one of
    :data:`~toolbox.batch.distributions.Q_DISTRIBUTIONS` (``"uniform"``: Haar, ...) or
    ``"initial"`` (around ``[initial]``, dispersed by ``q_sd_deg``, default 0); ``w`` is
    ``"normal"`` (N(0, w_sd^2 I), w_sd default 0.1) or ``"initial"`` (``[initial].w`` plus
    N(0, w_sd^2 I), w_sd default 0).  A file with an ``[initial]`` section must name both
    choices; without one they default to ``"uniform"`` and ``"normal"``.
    """
    camp = _section(d, "campaign")
    translational = _translational_only(d)
    _unknown(camp, _TRANSLATIONAL_CAMPAIGN_KEYS if translational else _CAMPAIGN_KEYS, "campaign")
    out = {
        "runs": _int(camp.get("runs", 1000), "campaign.runs", 1),
        "seed": _int(camp.get("seed", 0), "campaign.seed", 0),
        "rho_sd": _sd(camp["rho_sd"], "campaign.rho_sd") if "rho_sd" in camp else None,
        "rho_dot_sd": _sd(camp["rho_dot_sd"], "campaign.rho_dot_sd") if "rho_dot_sd" in camp else None,
    }
    if translational:
        return out
    has_initial = "initial" in d
    for key, options, default in (("q", Q_DISTRIBUTIONS, "uniform"), ("w", W_DISTRIBUTIONS, "normal")):
        if key not in camp and has_initial:
            raise ToolboxInputError(
                f"campaign.{key}", f"the file has [initial]: say which {'attitudes' if key == 'q' else 'rates'} to "
                f"draw, {key} = \"initial\" (around [initial]) or {key} = \"{default}\"")
        value = camp.get(key, default)
        if not isinstance(value, str) or value not in options:
            raise ToolboxInputError(f"campaign.{key}", f"unknown distribution {value!r}; expected one of {list(options)}")
        if value == "initial" and not has_initial:
            raise ToolboxInputError(f"campaign.{key}", "'initial' draws around the [initial] section; the file has none")
        out[key] = value
    if "q_sd_deg" in camp and out["q"] != "initial":
        raise ToolboxInputError("campaign.q_sd_deg", f"disperses q = \"initial\"; q is {out['q']!r}")
    out["q_sd_deg"] = _sd(camp.get("q_sd_deg", 0.0), "campaign.q_sd_deg")
    out["w_sd"] = _sd(camp.get("w_sd", 0.1 if out["w"] == "normal" else 0.0), "campaign.w_sd")
    record = camp.get("record", [])
    if not isinstance(record, (list, tuple)):
        raise ToolboxInputError("campaign.record", "must be a list of run indices")
    out["record"] = tuple(sorted({_int(r, "campaign.record", 0) for r in record}))
    out["accuracy_sample"] = _int(camp.get("accuracy_sample", 0), "campaign.accuracy_sample", 0)
    compare = camp.get("compare")
    if not (compare is None or compare in ("none", "equilibria") or isinstance(compare, (list, tuple))):
        raise ToolboxInputError("campaign.compare", f"must be 'equilibria' or a list of controller tables, got {compare!r}")
    out["compare"] = compare
    return out
