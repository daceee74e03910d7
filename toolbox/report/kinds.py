"""Reports of the scenario kinds beyond one attitude loop (Chapters 2 and 6-8)."""

from __future__ import annotations

from ._doc import Report, _Doc, _gain_rows, _gain_text, _header, _law_section, _summary_section, _value_text, figure_samples

_RELATIVE_MODELS = {"true-anomaly": "(2.52)", "leader-orbit": "(2.62)", "follower-body": "(2.73)"}
#: Samples a fixed-step run records for the figures (every step when it has fewer): at least
#: 1,000 per run, and so at least min(20 per second, 1,000).
_FIXED_STEP_SAMPLES = 2000
_TRANSLATION_EQUATIONS = {"sliding": "(6.19)-(6.21)", "pd+": "(6.19) with gamma = 0", "i2-exp": "(6.23)",
                          "scalar-exp": "(6.31)"}
#: the translational gains a pointing run uses ((6.19)-(6.21) has no exponential or I^2 gains)
_POINTING_GAINS = ("law", "K_p", "K_d", "gamma", "force_limit")

def _sparse(t) -> bool:
    """Fewer samples than min(20 per second, 1,000): the figures need a denser record."""
    return len(t) < min(20.0 * float(t[-1]), 1000.0)


def _relative_orbit_report(raw: dict, source: str) -> Report:
    from ..orbit.scenario import relative_orbit_run
    from ..plots import plot_relative_orbit

    traj, summary = relative_orbit_run(raw, n_samples=2001)
    model = summary["model"]
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "relative-orbit")
    _summary_section(rep, summary)
    rows = [("relative model", f"{model} {_RELATIVE_MODELS.get(model, '')}"),
            ("perturbations", ", ".join(summary["perturbations"]) or "none")]
    c = raw.get("controller")
    if c is not None:
        rows += [("law", "pd: F = -kp (rho - rho_d) - kd rho_dot, leader orbit frame"),
                 ("gain kp [N/m]", _value_text(float(c.get("kp", 0.1)))),
                 ("gain kd [N s/m]", _value_text(float(c.get("kd", 1.0)))),
                 ("rho_desired [m]", _value_text(list(c.get("rho_desired", traj.rho_L[0]))))]
    else:
        rows.append(("law", "none: free relative motion"))
    _law_section(rep, rows)
    rep.trajectories["relative orbit"] = traj
    rep.add_figure("relative_orbit.png", plot_relative_orbit(traj, c is not None, title=f"{model} model {_RELATIVE_MODELS.get(model, '')}"),
                   "Follower relative to the leader in the leader orbit frame (e_r, e_theta, e_h)"
                   + ("; running J_pos, J_vel, J_pow (2.125)." if c is not None else "."))
    return rep


def _synchronization_report(raw: dict, source: str) -> Report:
    from ..formation.scenario import synchronization_run
    from ..plots import plot_synchronization

    tr, summary = synchronization_run(raw)
    if _sparse(tr.t):  # a fixed-step run records every 10th step; its summary reads those samples
        tr, _ = synchronization_run(raw, samples=_FIXED_STEP_SAMPLES)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "synchronization")
    _summary_section(rep, summary)
    loop = tr.loop
    rows = [("law", summary["law"]), ("equations", str(summary.get("equations", "")))]
    for who in ("leader", "follower"):
        g = getattr(loop, f"{who}_gains", None)
        if g is not None:
            rows += [(f"{who} gain {k}", v) for k, v in _gain_rows(g)]
    rows.append(("follower mode", str(getattr(loop, "follower_mode", ""))))
    _law_section(rep, rows)
    rep.trajectories["synchronization"] = tr
    rep.add_figure("synchronization.png", plot_synchronization(tr, title=(
        f"{summary['law']}: {summary.get('equations', '')}; leader {_gain_text(loop.leader_gains)}, "
        f"follower {_gain_text(loop.follower_gains)}")),
                   "Synchronization errors (6.1)-(6.4), the leader's tracking error and both torques (cf. Figures 6.2-6.3).")
    return rep


def _formation_report(raw: dict, source: str) -> Report:
    from ..formation.scenario import formation_run
    from ..plots import plot_formation_rotation, plot_formation_translation

    runs, summary = formation_run(raw)
    if any(_sparse(run.t) for run in runs.values()):  # the summary keeps the scenario's own samples
        runs, _ = formation_run(raw, samples=_FIXED_STEP_SAMPLES)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, f"formation, mode {summary['mode']}")
    _summary_section(rep, summary)
    rows = []
    if "rotation" in runs:
        run = runs["rotation"]
        rows.append(("rotation equations", "leader (4.15)-(4.17), follower (6.13)-(6.15), Theorem 6.3"))
        rows += [(f"leader gain {k}", v) for k, v in _gain_rows(run.system.gl)]
        rows += [(f"follower gain {k}", v) for k, v in _gain_rows(run.system.gf)]
    if "translation" in runs:
        tr = runs["translation"]
        law = tr.gains.law.value
        rows.append(("translation law", f"{law} {_TRANSLATION_EQUATIONS.get(law, '')} on (2.62)"))
        rows += [(f"translation gain {k}", v) for k, v in _gain_rows(tr.gains) if k != "law"]
    _law_section(rep, rows)
    if "rotation" in runs:
        run = runs["rotation"]
        rep.trajectories["rotation"] = run
        rep.add_figure("formation_rotation.png", plot_formation_rotation(run, title=(
            f"leader (4.15)-(4.17) {_gain_text(run.system.gl)}; follower (6.13)-(6.15) {_gain_text(run.system.gf)}")),
                       "Leader and relative attitude errors, rate errors, h_l and h_f, running J_p; lines break at the "
                       "jumps (open circle before, filled after).")
    if "translation" in runs:
        tr = runs["translation"]
        law = tr.gains.law.value
        rep.trajectories["translation"] = tr
        rep.add_figure("formation_translation.png",
                       plot_formation_translation(tr, title=(
                           f"{law} {_TRANSLATION_EQUATIONS.get(law, '')}; "
                           + " ".join(f"{k}={v}" for k, v in _gain_rows(tr.gains) if k != "law"))),
                       "Position error, relative velocity, control force and running J_pow (2.125) in the leader orbit frame.")
    return rep


def _pointing_report(raw: dict, source: str) -> Report:
    from ..guidance.pointing import case_from_dict, simulate_pointing, simulate_scenario
    from ..plots import plot_pointing

    case, opts = case_from_dict(raw)
    t_final = opts.pop("t_final")
    needed = t_final / (figure_samples(t_final) - 1)
    if opts["sample"] <= needed:
        traj = simulate_pointing(case, t_final, **opts)
        summary = traj.summary()
        if "name" in raw:
            summary["name"] = str(raw["name"])
    else:  # the summary reads the scenario's own samples; the figures get a finer grid
        summary = simulate_scenario(raw)
        dense = dict(opts, sample=needed)
        if case.noise is not None or dense.get("solver") == "RK4":
            dense["sample"] = max(needed, dense["dt"])
        traj = simulate_pointing(case, t_final, **dense)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, f"pointing, {case.reference.value} reference")
    _summary_section(rep, summary)
    att = case.attitude
    ref_eq = "Section 7.1, (7.1)-(7.8)" if case.reference.value == "nadir" else "Section 7.2, (7.10)-(7.37)"
    rows = [("reference", f"{case.reference.value} ({ref_eq})")]
    if not case.hybrid:
        rows += [("attitude law", f"{att.law.value} {att.equation}, equilibrium {att.equilibrium}"),
                 *((f"attitude gain {k}", v) for k, v in _gain_rows(att.gains)),
                 ("torque limit [N m]", _value_text(att.torque_limit))]
    else:
        rows += [("attitude law", "hybrid-formation: leader (4.15)-(4.17), follower (6.13)-(6.15)"),
                 *((f"attitude gain {k}", v) for k, v in _gain_rows(att))]
    rows += [("translation law", "(6.19)-(6.21) with constant p_d (gamma = 0: PD+ of Section 7.3.1)"),
             *((f"translation gain {k}", v) for k, v in _gain_rows(case.translation) if k in _POINTING_GAINS)]
    _law_section(rep, rows)
    rep.trajectories["pointing"] = traj
    rep.add_figure("pointing.png", plot_pointing(traj, title=(
        f"{case.reference.value} pointing; attitude "
        + (f"{att.law.value} {att.equation} {_gain_text(att.gains)}" if not case.hybrid else "hybrid-formation")
        + "; translation " + " ".join(f"{k}={v}" for k, v in _gain_rows(case.translation)
                                      if k in _POINTING_GAINS and v != "inf"))),
                   "Leader and follower attitude and rate errors, footprint distance, relative position error and "
                   "force (cf. Figures 7.4-7.9).")
    return rep


def _reconfiguration_report(raw: dict, source: str) -> Report:
    from ..guidance.reconfiguration_scenario import reconfiguration_run
    from ..plots import plot_reconfiguration

    case, result, summary = reconfiguration_run(raw)
    rep = Report(_Doc(f"Design report: {raw.get('name', source)}"))
    _header(rep, raw, source, "reconfiguration")
    _summary_section(rep, summary)
    rows = [("control law", "(8.6)-(8.7), the sliding law (6.19)-(6.21) tracking the NSB reference"),
            ("avoidance task", f"{case.avoidance.value}, d = {case.d:g} m, k_o = {case.k_o:g} s/m (8.19)-(8.26)"),
            ("formation task", f"{case.rigid.value}"),
            ("task priority", " > ".join(case.priority)),
            ("saturation", f"{case.saturation.value}" + (f", f_max = {case.f_max:g} N" if case.saturation.value != "none" else "")),
            *((f"gain {k}", v) for k, v in _gain_rows(case.gains))]
    _law_section(rep, rows)
    rep.trajectories["reconfiguration"] = result
    rep.add_figure("reconfiguration.png", plot_reconfiguration(result),
                   "Paths in the leader orbit frame (start o, slot x), distances to the leader and of the closest pair "
                   "against d, and the followers' force norms (cf. Figures 8.3-8.9).")
    return rep


