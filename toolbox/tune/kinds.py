r"""Tuning the Chapter 6 and Chapter 8 gains: which keys vary and what a run is scored on, per kind.

A ``synchronization``, ``formation`` or ``reconfiguration`` scenario keeps its gains in several
sections, so ``[tune] vary`` names them as ``"section.key"``:

* synchronization, ``pd+`` (Theorem 6.1): ``leader.kp``, ``leader.kd``, ``follower.kp``,
  ``follower.kd``; ``sliding`` (Theorem 6.2): ``kq``, ``kw``, ``gamma`` of ``leader`` and
  ``follower``;
* formation, ``rotation`` (Theorem 6.3): ``kq``, ``kw``, ``gamma``, ``sigma`` of ``leader`` and
  ``follower``;
* formation, ``translation``: ``controller.K_p``, ``controller.K_d`` and ``controller.gamma``
  (``sliding``, Theorem 6.4) or ``controller.k1``, ``k2``, ``k_i``, ``k_xi`` (``i2-exp``,
  Theorem 6.5);
* reconfiguration (Theorem 8): ``controller.K_p``, ``K_d``, ``gamma``, ``formation.Lambda_r``,
  ``avoidance.lambda_o``, ``avoidance.k_o``.

``formation`` with ``mode = "6dof"`` tunes the part its theorem checks: the translational part
(6.4/6.5), or the rotational part with ``[controller] theorem = "6.3"``.

Each gain point is one run of the scenario itself (these kinds have no ``[campaign]`` draws),
scored on the metrics of its summary (:func:`toolbox.scenario.simulate_any`):

* attitude parts (synchronization, formation rotation): ``J_q``, ``J_p``, ``J_w`` of the follower
  ((6.29)-(6.30), the ``*_follower`` keys of the formation summary), ``peak_torque``,
  ``peak_torque_axis`` of the follower's torque and ``settling_time`` of its synchronization error
  to ``[simulation] settle_deg``;
* translational parts: ``J_pos``, ``J_vel``, ``J_pow`` (2.125), ``peak_force``, ``peak_force_axis``
  and ``settling_time`` of the position error to ``settle_m``;
* reconfiguration: ``J_pow`` summed over the followers, ``peak_force``, ``peak_force_axis``,
  ``settling_time`` (every follower within ``settle_m`` of its slot) and ``min_distance``, whose
  constraint is a lower limit (``min_distance = 10.0``: never closer than 10 m).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

from ..errors import ToolboxInputError

__all__ = ["KindTuning", "kind_tuning", "with_gains", "TUNED_KINDS"]

TUNED_KINDS = ("attitude", "synchronization", "formation", "reconfiguration")

_ATT = ("J_q", "J_p", "J_w", "peak_torque", "peak_torque_axis", "settling_time")
_TRANS = ("J_pos", "J_vel", "J_pow", "peak_force", "peak_force_axis", "settling_time")


@dataclass(frozen=True)
class KindTuning:
    """What ``tune`` varies and scores for one scenario: the gains, the theorem's part and the metrics.

    ``metrics`` maps each metric name to its key in the run's summary (``"sum:J_pow"``: the sum
    of a per-follower list); ``lower``: the metrics whose constraints are lower limits.
    """

    kind: str
    part: str
    gain_keys: tuple
    metrics: dict
    default_objectives: tuple
    lower: frozenset = field(default_factory=frozenset)

    def values(self, summary: dict) -> dict:
        """The metrics of one run's summary (a missing or non-numeric entry is nan)."""
        out = {}
        for name, key in self.metrics.items():
            if key.startswith("sum:"):
                v = summary.get(key[4:])
                out[name] = float(sum(v)) if isinstance(v, (list, tuple)) else float("nan")
            else:
                v = summary.get(key)
                out[name] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else float("nan")
        return out


def _pair(prefix: str, keys) -> tuple:
    return tuple(f"{s}.{k}" for s in ("leader", "follower") for k in keys)


def _attitude_part(part: str, prefix: str = "", suffix: str = "") -> dict:
    m = {k: f"{prefix}{k}{suffix}" for k in ("J_q", "J_p", "J_w")}
    m.update({k: f"{prefix}{k}" for k in ("peak_torque", "peak_torque_axis", "settling_time")})
    return m


def kind_tuning(d: dict) -> KindTuning:
    """The :class:`KindTuning` of a non-attitude scenario dict (its kind, law and mode)."""
    kind = d.get("kind")
    ctrl = d.get("controller") or {}
    if not isinstance(ctrl, dict):
        raise ToolboxInputError("controller", "must be a table")
    if kind == "synchronization":
        law = ctrl.get("law", "pd+")
        if law == "pd+":
            gains = _pair("", ("kp", "kd"))
        elif law == "sliding":
            gains = _pair("", ("kq", "kw", "gamma"))
        else:
            raise ToolboxInputError("controller.law", f"synchronization laws are 'pd+' (6.6) and 'sliding'; got {law!r}")
        return KindTuning(kind, f"synchronization, {law}", gains, _attitude_part(""), ("J_p", "settling_time"))
    if kind == "formation":
        mode = d.get("mode", "translation")
        rotation = mode == "rotation" or (mode == "6dof" and str(ctrl.get("theorem", "")).strip() == "6.3")
        prefix = "" if mode != "6dof" else ("rotation." if rotation else "translation.")
        if rotation:
            return KindTuning(kind, f"formation {mode}, rotational part (6.13)-(6.15)",
                              _pair("", ("kq", "kw", "gamma", "sigma")), _attitude_part("", prefix, "_follower"),
                              ("J_p", "settling_time"))
        law = ctrl.get("law", "sliding")
        extra = ("gamma",) if law == "sliding" else ("k1", "k2", "k_i", "k_xi") if law == "i2-exp" else None
        if extra is None:
            raise ToolboxInputError("controller.law", f"the translational laws with a theorem are 'sliding' (6.19) and "
                                                      f"'i2-exp' (6.23); got {law!r}")
        return KindTuning(kind, f"formation {mode}, translational part ({law})",
                          tuple(f"controller.{k}" for k in ("K_p", "K_d") + extra),
                          {k: f"{prefix}{k}" for k in _TRANS}, ("J_pow", "settling_time"))
    if kind == "reconfiguration":
        gains = ("controller.K_p", "controller.K_d", "controller.gamma", "formation.Lambda_r", "avoidance.lambda_o",
                 "avoidance.k_o")
        metrics = {"J_pow": "sum:J_pow", "peak_force": "peak_force", "peak_force_axis": "peak_force_axis",
                   "settling_time": "settling_time", "min_distance": "min_distance"}
        return KindTuning(kind, "reconfiguration (8.6)-(8.7) with avoidance", gains, metrics, ("J_pow", "settling_time"),
                          frozenset({"min_distance"}))
    raise ToolboxInputError("kind", f"toolbox tune tunes the gains of {', '.join(TUNED_KINDS)} scenarios; "
                                    f"got kind {kind!r}")


def with_gains(d: dict, names, values) -> dict:
    """A copy of the scenario dict with ``names`` (``"section.key"``) set to ``values``."""
    out = copy.deepcopy(d)
    for name, v in zip(names, values):
        section, key = name.split(".", 1)
        table = out.get(section)
        if table is None:
            table = out[section] = {}
        if not isinstance(table, dict):
            raise ToolboxInputError(section, "must be a table")
        table[key] = float(v)
    return out
