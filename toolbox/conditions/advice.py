r"""Which gain to move, which way and how far: advice for a failing verdict.

For every failing required condition of a :class:`~toolbox.conditions.verdict.Verdict`,
:func:`advise` finds the gains it depends on (those whose change moves the condition's
value or bound) and, along each of them alone, the threshold where the condition starts to
hold: "raise kp above 44.0 (B.223)".  Because a condition's threshold can depend on several
gains (and raising one gain can break another condition: ``kd`` in the PD+ theorems enters
the lambda bounds and the residual), it also gives, along each gain alone, the smallest
change that makes the *whole* verdict hold, or says that no value in the searched range does.

The thresholds are found numerically from the closed-form check itself (a log-spaced scan
of the gain over ``[v/10^4, 10^4 v]`` and then bisection to ``rtol``), so they are exact for
the check that decides the verdict: just past the threshold the condition holds, just short
it fails.  Every gain is a positive number; the proof parameter ``lam`` and the non-numeric
fields (Table 3.1 functions) are not moved.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

__all__ = ["Advice", "advise", "tunable_gains", "threshold_along"]

#: fields of a gains class that are proof parameters or options, not gains to move
NOT_TUNED = frozenset({"lam", "torque_limit", "seed"})
#: scan of multipliers around the current value, and the bisection tolerance (relative)
SCAN = np.geomspace(1e-4, 1e4, 81)
RTOL = 1e-10


@dataclass(frozen=True)
class Advice:
    """One piece of advice: move ``gain`` ``direction`` ("raise" / "lower") past ``threshold``.

    ``condition``: the condition it repairs (or ``"verdict"`` for the whole verdict);
    ``equation``: its thesis equation; ``current``: the gain's value now.  ``threshold`` is
    None when no value in the searched range works (``reachable`` False).
    """

    condition: str
    equation: str
    gain: Optional[str]
    direction: Optional[str]
    threshold: Optional[float]
    current: float
    reachable: bool = True

    @property
    def text(self) -> str:
        where = f" ({self.equation})" if self.equation else ""
        target = "the whole verdict" if self.condition == "verdict" else repr(self.condition)
        if self.gain is None:
            return f"no gain moves {target}{where}: it depends on the bounds or the proof parameter (see the notes)"
        if not self.reachable:
            return f"no value of {self.gain} alone in [{self.current * SCAN[0]:.3g}, {self.current * SCAN[-1]:.3g}] " \
                   f"makes {target} hold{where}"
        rel = "above" if self.direction == "raise" else "below"
        return f"{self.direction} {self.gain} {rel} {self.threshold:.6g} (now {self.current:.6g}) to make {target} " \
               f"hold{where}"

    def to_dict(self) -> dict:
        return {"condition": self.condition, "equation": self.equation, "gain": self.gain,
                "direction": self.direction, "threshold": self.threshold, "current": self.current,
                "reachable": self.reachable, "text": self.text}


def tunable_gains(gains) -> tuple:
    """Names of the positive float fields of a gains dataclass that advice and tuning may move."""
    out = []
    for f in dataclasses.fields(gains):
        v = getattr(gains, f.name)
        if f.name in NOT_TUNED or isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if math.isfinite(v) and v > 0:
            out.append(f.name)
    return tuple(out)


def _with(gains, name, value):
    try:
        return dataclasses.replace(gains, **{name: float(value)})
    except ValueError:  # outside the field's own domain (e.g. sigma >= 1, delta >= 1)
        return None


def threshold_along(holds: Callable[[float], Optional[bool]], v0: float) -> Optional[tuple]:
    """Nearest value of one gain (from ``v0``, in log distance) where ``holds`` turns True.

    ``holds(v)`` returns True/False, or None where the gain value is not admissible.  Returns
    ``(threshold, direction)`` with ``holds(threshold * (1 + 1e-9))`` True for "raise" (and
    ``holds(threshold * (1 - 1e-9))`` True for "lower"), or None if no scanned value holds.
    """
    vals = v0 * SCAN
    ok = [holds(v) for v in vals]
    i0 = int(np.argmin(np.abs(np.log(SCAN))))
    cands = [i for i, o in enumerate(ok) if o]
    if not cands:
        return None
    i = min(cands, key=lambda k: (abs(k - i0), k < i0))
    if i == i0:
        return (v0, "raise")  # already holds: nothing to move
    if i > i0:  # raise: failing at vals[i-1], holding at vals[i]
        lo, hi = vals[i - 1], vals[i]
        for _ in range(200):
            if hi - lo <= RTOL * hi:
                break
            mid = math.sqrt(lo * hi)
            lo, hi = (lo, mid) if holds(mid) else (mid, hi)
        return (float(lo), "raise")  # the last failing value: anything above it (to RTOL) holds
    lo, hi = vals[i], vals[i + 1]  # lower: holding at vals[i], failing at vals[i+1]
    for _ in range(200):
        if hi - lo <= RTOL * hi:
            break
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return (float(hi), "lower")


def advise(check: Callable, gains, verdict, *, gains_to_move=None) -> list:
    """Advice for every failing required condition of ``verdict`` and for the whole verdict.

    ``check(gains) -> Verdict`` is the closed-form check with the bounds fixed.  Returns a list of
    :class:`Advice` (empty when the verdict is feasible).
    """
    failing = [c for c in verdict.conditions if c.required and not c.holds]
    if not failing:
        return []
    names = tuple(gains_to_move) if gains_to_move is not None else tunable_gains(gains)
    cache: dict = {}

    def verdict_at(name, v):
        key = (name, float(v))
        if key not in cache:
            g = _with(gains, name, v)
            if g is None:
                cache[key] = None
            else:
                try:
                    cache[key] = check(g)
                except (ValueError, ArithmeticError):  # outside the gain's domain, or the closed form overflows
                    cache[key] = None
        return cache[key]

    def cond_holds(name, cname):
        def f(v):
            w = verdict_at(name, v)
            if w is None:
                return None
            try:
                return w.condition(cname).holds
            except KeyError:
                return None
        return f

    def depends(name, cname):
        v0 = getattr(gains, name)
        base = verdict.condition(cname)
        for m in (1.0 - 1e-3, 1.0 + 1e-3):
            w = verdict_at(name, v0 * m)
            if w is None:
                continue
            try:
                c = w.condition(cname)
            except KeyError:
                continue
            for a, b in ((c.value, base.value), (c.bound, base.bound)):
                a, b = float(a), float(b)
                if math.isfinite(a) and math.isfinite(b) and abs(a - b) > 1e-12 * max(1.0, abs(b)):
                    return True
                if math.isfinite(a) != math.isfinite(b):
                    return True
        return False

    out = []
    for c in failing:
        movers = [name for name in names if depends(name, c.name)]
        if not movers:
            out.append(Advice(c.name, c.equation, None, None, None, math.nan, reachable=False))
        for name in movers:
            v0 = float(getattr(gains, name))
            r = threshold_along(cond_holds(name, c.name), v0)
            if r is None:
                out.append(Advice(c.name, c.equation, name, None, None, v0, reachable=False))
            else:
                out.append(Advice(c.name, c.equation, name, r[1], r[0], v0))
    for name in names:
        v0 = float(getattr(gains, name))

        def whole(v, name=name):
            w = verdict_at(name, v)
            return None if w is None else w.feasible

        r = threshold_along(whole, v0)
        if r is None:
            out.append(Advice("verdict", "", name, None, None, v0, reachable=False))
        else:
            out.append(Advice("verdict", "", name, r[1], r[0], v0))
    return out
