r"""Public entry points: :func:`check`, :func:`certify`, :func:`design`, :func:`verify`,
:func:`check_from_scenario`.  Theorems are named by strings: "3.5", "C3.1", "3.9", "3.10",
"3.11", "C3.2", "3.12", "4.1", "4.2", "4.3", "6.1", "6.2", "6.4", "6.5", "8".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import replace

from ..control.gains import ExpGains, PDPlusGains, SlidingGains
from ..control.schema import controller_from_dict, gains_from_table, law_schema
from ..errors import ToolboxInputError
from . import chapter3 as c3
from . import chapter4 as c4
from . import chapter8 as c8
from .certify_chapter6 import CERTIFIABLE_6, certify_chapter6
from .params import bounds_from_dict
from .params import Bounds, CascadeGains, NSBGains
from .design import design
from .theorems import LAW_THEOREM, THEOREMS, check, theorem_id as _theorem
from .verdict import Verdict

#: scenario kinds whose laws have a theorem that ``check`` evaluates
CHECKED_KINDS = ("attitude", "synchronization", "formation", "reconfiguration")

__all__ = ["THEOREMS", "LAW_THEOREM", "check", "certify", "design", "verify", "check_from_scenario"]

def _with_tight(v: Verdict, lam_tight, certs, delta_tight=None, conservatism=None, extra_notes=(), linearized=None):
    conds = []
    for c in v.conditions:
        if c.lambda_max is not None and lam_tight is not None:
            c = replace(c, lambda_max_tight=max(lam_tight, c.lambda_max))
        conds.append(c)
    return replace(v, conditions=tuple(conds), certificates=tuple(certs), delta_tight=delta_tight,
                   conservatism=conservatism, notes=tuple(v.notes) + tuple(extra_notes), linearized=linearized)


def _linearized(t, gains, bounds):
    from .linearized import LAW_OF_THEOREM, linearized_certificate

    return linearized_certificate(t, gains, bounds) if t in LAW_OF_THEOREM else None


def _tight_region_ok(delta_t, c_m, c_M, b: Bounds, *, region=True):
    """The practical-stability consequences evaluated with the tight residual (same rules as the closed form)."""
    if delta_t is None:
        return True
    if not (delta_t is not None and math.isfinite(delta_t)):
        return False
    R = math.sqrt(c_M / c_m) * delta_t
    ok = R < math.sqrt(2.0) and (not region or R < b.delta_w)
    if b.residual is not None:
        ok = ok and delta_t <= b.residual
    return ok


#: closed-form conditions whose role the tight certificates take over (so the tight
#: feasibility does not need them): the triangulation threshold (3.10), the lambda intervals,
#: and the consequences re-evaluated with the tight residual.
_TIGHT_REPLACES = {"kp above triangulation threshold", "lambda interval (triangulated)", "lambda interval (Schur)",
                   "Y positive definite", "ultimate bound inside operating region", "ultimate bound keeps eta sign",
                   "residual below target", "Q positive definite", "flow decrease matrix positive"}


def certify(theorem, gains, bounds: Bounds, *, seed: int = 0, n_samples: int = 3000, n_starts: int = 6) -> Verdict:
    """Tight level: worst case over the compact operating region (CasADi/IPOPT multistart +
    seeded sampling, cvxpy LMI for the constant P of (B.132)/(B.207)).  Available for
    3.5, 3.9, C3.1, 3.10, 3.11, C3.2, 3.12, 4.1, 4.2, 4.3, and 6.1-6.5
    (:func:`toolbox.conditions.certify_chapter6.certify_chapter6`).

    The verdict carries the certificates, ``lambda_max_tight`` on the lambda-bounding
    conditions (the closed-form lambda_max is a valid lower bound of it; if a solver reports a
    smaller value the certificate's recheck fails and the closed form is kept), ``delta_tight``
    and ``conservatism`` (ratios tight/closed of the admissible lambda range and closed/tight of
    the residual; ``tight_feasible``: the theorem's conditions with the tight worst cases in place
    of the closed-form thresholds, which admits every closed-form-feasible gain set and more).
    For the Chapter 3 state-feedback laws (3.5, C3.1, 3.9, 3.10; and the flows of 4.1, 4.2) it
    also carries ``linearized`` (:func:`toolbox.conditions.linearized.linearized_certificate`).
    """
    t = _theorem(theorem)
    if t == "8":
        return c8.certify_8(gains, bounds, seed=seed, n_samples=n_samples)
    if t in CERTIFIABLE_6:  # Chapter 6: toolbox.conditions.certify_chapter6
        return certify_chapter6(t, gains, bounds, seed=seed, n_samples=n_samples, n_starts=n_starts)
    v = check(t, gains, bounds)
    b = bounds
    kw = dict(seed=seed, n_samples=n_samples, n_starts=n_starts)
    lin = _linearized(t, gains, bounds)
    others_ok = all(c.holds for c in v.conditions if c.required and c.name not in _TIGHT_REPLACES)
    if t in ("3.5", "4.2"):
        if t == "3.5":
            cert_, dt = c3.certify_3_5(gains, bounds, seed=seed, n_starts=n_starts)
            certs, q_ok = [cert_], True
            sg = gains
        else:
            certs, dt = c4.certify_4_2(gains, bounds, **kw)
            q_ok = certs[0].certified and certs[0].margin > 0
            sg = SlidingGains(gains.kq, gains.kw, gains.gamma)
        cons = {"residual_ratio": (v.delta / dt) if dt else 1.0}
        c6, c7 = 0.5 * min(sg.kq, b.j_m), 0.5 * max(sg.kq, b.j_M)
        cons["tight_feasible"] = bool(others_ok and q_ok and all(c.certified for c in certs)
                                      and _tight_region_ok(dt, c6, c7, b, region=False))
        return _with_tight(v, None, certs, dt, cons, linearized=lin)
    if t in ("3.9", "C3.1", "3.10", "4.1"):
        if t == "4.1":
            cl, cp, lam_t, pm_t = c4.certify_4_1(gains, bounds, **kw)
            v39 = c3.theorem_3_9(PDPlusGains(gains.kp, gains.kd), bounds)
            lam_c = next(c.lambda_max for c in v39.conditions if c.name == "lambda interval (Schur)")
            lam_used = v39.lam
        else:
            cl, cp, lam_t, pm_t = c3.certify_3_9(gains, bounds, lam=v.lam, **kw)
            name = "lambda interval (triangulated)" if t == "3.10" else "lambda interval (Schur)"
            lam_c = next(c.lambda_max for c in v.conditions if c.name == name)
            lam_used = v.lam
    elif t in ("3.11", "C3.2", "3.12"):
        cl, cp, lam_t, pm_t = c3.certify_3_11(gains, bounds, lam=v.lam, **kw)
        lam_c = min(next(c.lambda_max for c in v.conditions if c.name == "lambda interval nonempty"), 1.0)
        lam_used = v.lam
    elif t == "4.3":
        cl, cp, lam_t, pm_t = c4.certify_4_3(gains, bounds, lam=v.lam, **kw)
        lam_c = min(next(c.lambda_max for c in v.conditions if c.lambda_max is not None and "Q" in c.name
                         or c.name == "lambda interval nonempty"), 1.0)
        lam_used = v.lam
    else:
        raise ToolboxInputError("theorem", f"certify is implemented for 3.5, 3.9, C3.1, 3.10, 3.11, C3.2, 3.12, "
                                           f"4.1, 4.2, 4.3; got {t}")
    certs = [cl, cp]
    notes = []
    if t in ("3.11", "C3.2", "3.12", "4.3"):
        lmi = c4.lmi_P_4_3(gains.kp, gains.lp, bounds)
        certs.append(lmi)
    if not cl.certified:
        notes.append(f"lambda certificate not certified ({cl.status}); lambda_max_tight is the sampled estimate")
    if lam_t < lam_c * (1 - 1e-6):
        notes.append(f"tight lambda {lam_t:.6g} below closed form {lam_c:.6g}: inconsistent, closed form kept")
    delta_t = 2 * bounds.disturbance / pm_t if pm_t > 0 else math.inf
    cons = {
        "lambda_ratio": (max(lam_t, lam_c) / lam_c) if lam_c > 0 else math.inf,
        "residual_ratio": (v.delta / delta_t) if (delta_t and math.isfinite(delta_t) and delta_t > 0) else math.nan,
        "lambda_max_closed": lam_c,
        "lambda_max_tight": max(lam_t, lam_c),
    }
    if t in ("3.9", "C3.1", "3.10", "4.1"):
        alpha_hi = float(gains.alpha(2.0)) if t == "3.10" else (math.exp(2 * gains.k1) if isinstance(gains, ExpGains)
                                                                else 1.0)
        lam_y = lam_used if (lam_used is not None and math.isfinite(lam_used) and lam_used > 0) else 0.5 * lam_t
        c_m, c_M = c3.pd_lyapunov_bounds(gains.kp, gains.kp * alpha_hi, lam_y, bounds)
        cons["tight_feasible"] = bool(others_ok and cl.certified and cp.certified and pm_t > 0 and lam_t > 0
                                      and _tight_region_ok(delta_t if bounds.disturbance > 0 else None, c_m, c_M, b))
    return _with_tight(v, max(lam_t, lam_c), certs, delta_t, cons, notes, linearized=lin)


# ---------------------------------------------------------------------------
#: Chapter 6 / 8 gains of the checker (no simulated law of their own in [controller]):
#: their keys are the dataclass fields
_CHECK_ONLY = (CascadeGains, NSBGains)


def gains_from_dict(theorem, ctrl: dict):
    """The theorem's gains dataclass from a [controller] table (unknown keys raise).

    For the attitude laws the gains are those of ``ctrl["law"]`` (the simulator's class, keys
    from :data:`toolbox.control.schema.LAWS`); the Chapter 6 / 8 theorems take
    :class:`CascadeGains` / :class:`NSBGains`, whose keys are their fields.
    """
    t = _theorem(theorem)
    cls = THEOREMS[t][1]
    if cls in _CHECK_ONLY:
        keys = {f.name for f in dataclasses.fields(cls)}
        for k in ctrl:
            if k not in keys and k not in ("law", "theorem"):
                raise ToolboxInputError(f"controller.{k}", f"not a gain of Theorem {t}; expected {sorted(keys)}")
        args = {k: v for k, v in ctrl.items() if k in keys}
        try:
            return cls(**args)
        except ToolboxInputError as e:
            raise ToolboxInputError(f"controller.{e.field}", e.problem) from None
    law = ctrl.get("law", "pd+")
    controller_from_dict(ctrl)  # every key of the law is validated, as simulate does
    return gains_from_table(law, ctrl)


def _verdict(theorem, gains, bounds, tight):
    if tight:
        try:
            return certify(theorem, gains, bounds)
        except ToolboxInputError as e:
            if e.field != "theorem":
                raise
            v = check(theorem, gains, bounds)
            return replace(v, notes=tuple(v.notes) + (f"no tight certificate for Theorem {theorem}",))
    return check(theorem, gains, bounds)


def check_from_scenario(scenario_dict: dict, tight: bool = False) -> Verdict:
    """What ``toolbox check FILE [--tight]`` calls: the parsed scenario, the same file that
    ``simulate``, ``campaign`` and ``report`` read.

    ``kind = "attitude"`` (default): the whole scenario is validated as ``simulate`` does, the
    gains are the law's own class (:data:`toolbox.control.schema.LAWS`) and the theorem is the
    law's (``[controller] theorem`` overrides it; the theorem must take that law's gains).
    ``kind = "synchronization"`` / ``"formation"`` go to their Chapter 6 theorem
    (:func:`toolbox.conditions.chapter6.cascade_from_scenario`).  ``[bounds]`` is validated
    (negative beta, Delta <= 0, unknown keys, ... raise ToolboxInputError naming the field).
    ``tight=True`` runs :func:`certify` where it exists (else the closed-form verdict with a note).
    """
    if not isinstance(scenario_dict, dict):
        raise ToolboxInputError("scenario", "must be a table")
    kind = scenario_dict.get("kind", "attitude")
    bd = scenario_dict.get("bounds", {}) or {}
    if kind != "attitude":
        from .chapter6 import cascade_from_scenario
        from ..scenario import KINDS

        if kind not in KINDS:
            raise ToolboxInputError("kind", f"unknown scenario kind {kind!r}; expected one of {sorted(KINDS)}")
        if kind not in CHECKED_KINDS:
            raise ToolboxInputError("kind", f"toolbox check has no theorem for {kind!r} scenarios; it checks "
                                            f"{', '.join(CHECKED_KINDS)} scenarios")
        if kind == "reconfiguration":
            return c8.check_reconfiguration(scenario_dict, tight)
        theorem, gains, inertia = cascade_from_scenario(scenario_dict)
        bounds = bounds_from_dict(bd, inertia)
        return with_coverage_and_advice(_verdict(theorem, gains, bounds, tight), theorem, gains, bounds)
    from ..scenario import scenario_from_dict

    sc = scenario_from_dict(scenario_dict, source="check")  # the file is valid for simulate (all sections)
    law, _, theorem = scenario_theorem(scenario_dict)
    ctrl = scenario_dict["controller"]
    gains = gains_from_table(law, ctrl)
    bounds = bounds_from_dict(bd, (scenario_dict.get("spacecraft") or {}).get("inertia"))
    try:
        v = _verdict(theorem, gains, bounds, tight)
    except ToolboxInputError as e:
        if e.field == "gains":
            raise ToolboxInputError("controller.theorem", f"Theorem {theorem} does not apply to law {law!r}: "
                                                          f"{e.problem}") from None
        raise
    return with_coverage_and_advice(v, theorem, gains, bounds, sc)


def scenario_theorem(scenario_dict: dict) -> tuple:
    """(law, its LawSchema, theorem id) of an attitude scenario: ``[controller] theorem`` or the law's own.

    Raises ToolboxInputError naming ``controller``, ``controller.law`` (no theorem) or
    ``controller.theorem`` (unknown).
    """
    ctrl = scenario_dict.get("controller")
    if not isinstance(ctrl, dict):
        raise ToolboxInputError("controller", "missing [controller] table")
    law = ctrl.get("law", "pd+")
    schema = law_schema(law)
    theorem = ctrl.get("theorem", schema.theorem)
    if theorem is None:
        raise ToolboxInputError("controller.law", f"law {law!r} has no stability theorem to check; laws with one: "
                                                  f"{list(LAW_THEOREM)}")
    try:
        return law, schema, _theorem(theorem)
    except ToolboxInputError as e:
        raise ToolboxInputError("controller.theorem", e.problem) from None


def with_coverage_and_advice(v: Verdict, theorem, gains, bounds: Bounds, sc=None) -> Verdict:
    """``v`` with the coverage of the attitude scenario ``sc`` (None: not evaluated) and the advice.

    The advice moves one gain at a time against the closed-form check
    (:func:`toolbox.conditions.advice.advise`); the coverage is
    :func:`toolbox.conditions.coverage.coverage`.
    """
    from .advice import advise
    from .coverage import coverage, initial_state_from_scenario

    state = initial_state_from_scenario(sc) if sc is not None else None
    cov = coverage(v, state, gamma=float(getattr(gains, "gamma", 0.0) or 0.0),
                   unknown_disturbance=bounds.disturbance > 0)
    adv = advise(lambda g: check(theorem, g, bounds), gains, v)
    return replace(v, coverage=cov, advice=tuple(adv))


from .verify import verify  # noqa: E402  (simulation-based check, imports the simulator lazily)
