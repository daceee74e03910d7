"""Tables 4.2 and 4.3: hybrid sliding surface, hybrid PD+ and the supervisor (Section 4.4.2).

q0 = [-0.3772, -0.4329, 0.6645, 0.4783] (normalised), w0 = [0.1, -0.3, 0.2]; PD+ kp = 4, kd = 5;
sliding kq = 1, kw = 2, gamma = 1; supervisor PD+ (4, 5) and sliding (0.5, 1, 1) with the
partition (4.22) and hysteresis (4.23); sigma = 0.1 for the hybrid laws (not stated in 4.4.2).

Table 4.2: noise-free (RK45 at 1e-9, located jumps).  Table 4.3: Section 2.8.1 noise
(sigma_q = 0.05, sigma_w = 0.01; the default per-component box, uniform in [-sigma/2, sigma/2])
over one orbit (5896 s) with the compiled RK4 at 0.01 s, over several noise seeds (mean and
spread), which puts PD+'s J_p within 0.2 %, and once more with the noise uniform in the ball
sigma B^n (``distribution="ball"``), which puts it 87 % above.  The thesis used one realisation
of its own noise generator, so exact agreement is impossible; only the noise-driven part of J_p
depends on it.

What the noise adds to J_p once a loop has settled is the noise its law passes straight into the
torque (:func:`feedthrough_jp_rate`).  On the stated gains it predicts the thesis's PD+ increment
(Table 4.3 minus 4.2) to 0.5 %, and Table 3.3's static and exponential PD+ increments to 5 %; for
the sliding law it predicts 1.66x the thesis's increment and for the supervisor 0.77x: the thesis's
sliding law, settled, passed a different share of the same noise into the torque.  The two printed
sliding increments also contradict each other: the supervisor settles in the hybrid-sliding law with kq
and kw halved, and for any law whose noise torque is affine in kq and kw the thesis's hybrid-sliding
increment (5.819) caps the supervisor's at 1.972 given (4.19)'s gain-free share, 0.157
(:func:`supervisor_increment_bound`); the printed 3.483 would need that share to be 1.743.  The
printed noise-free supervisor row breaks the sliding law's energy balance over its tail after the PD+
phase (:func:`supervisor_tail_balance`), as the printed sliding row breaks it over the whole run.

The orbital perturbation torques of Section 2.8.1 (gravity gradient, drag at the centre-of-mass
offset; orbit perturbed by J2 and drag, ~1e-6 N m) are applied in a second noise-free run of each
law (``disturbances=True``, the default outside quick mode): they move the one-orbit functionals by
~1e-7 relative.  Quick mode leaves those rows out: their adaptive runs evaluate the orbit in Python
at every stage and took 20 s of quick mode's 33 s per law.  The noisy runs (compiled RK4) do not
carry them; at that size they are far below the noise.
"""

from __future__ import annotations

import functools
from typing import Optional

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec
from toolbox.sim.hybrid import check_solution
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude
from toolbox.errors import ToolboxInputError
from toolbox.sim.noise import MeasurementNoise
from toolbox.validate import nonnegative

from ._common import mean_sd, provenance, row, thesis_q
from .table_3_2 import INERTIA

Q0 = thesis_q([-0.3772, -0.4329, 0.6645, 0.4783])
W0 = np.array([0.1, -0.3, 0.2])
LAWS = {
    "Sliding surface": ("hybrid-sliding", dict(kq=1, kw=2, gamma=1, sigma=0.1)),
    "PD+": ("hybrid-pd+", dict(kp=4, kd=5, sigma=0.1)),
    "Supervisor": ("supervisor", {}),
}
THESIS_42 = {"Sliding surface": (4.040, 0.774, 5.021), "PD+": (3.861, 0.556, 4.439), "Supervisor": (4.002, 0.556, 4.438)}
THESIS_43 = {"Sliding surface": (4.058, 0.7776, 10.840), "PD+": (3.874, 0.561, 22.780),
             "Supervisor": (4.024, 0.533, 7.921)}
KEYS = ("J_q", "J_w", "J_p")
ORBIT = 5896.0  # s, the one-orbit horizon of Table 4.3


def sliding_energy_balance(J_q: float, J_w: float, q0=Q0, w0=W0, kq: float = 1.0, kw: float = 2.0,
                           gamma: float = 1.0, body=None) -> tuple[float, float]:
    """(left side, V(0)) of the energy balance of a jump-free sliding run (4.15) that settles at eta~ = h.

    Along (4.15) with constant h, V = 1/2 s^T J s + kq (1 - h eta~) has dV/dt = -kw s^T s - kq gamma |eps~|^2/4,
    and s = w + gamma h eps~/2 with eps~^T w = -2 d(eta~)/dt gives
    ``kw (J_w + 2 gamma h (eta~(0) - h) + gamma^2 J_q/4) + kq gamma J_q/4 = V(0)`` on any path
    (h = sign eta~(0), the initial h of the hybrid law).
    """
    J = (body or RigidBody()).J_B
    q0, w0 = np.asarray(q0, float), np.asarray(w0, float)
    h = 1.0 if q0[0] >= 0 else -1.0
    s0 = w0 + gamma * h * q0[1:4] / 2.0
    V0 = 0.5 * s0 @ J @ s0 + kq * (1.0 - h * q0[0])
    lhs = kw * (J_w + 2.0 * gamma * h * (q0[0] - h) + gamma**2 * J_q / 4.0) + kq * gamma * J_q / 4.0
    return float(lhs), float(V0)


def feedthrough_jp_rate(law: str, gains, noise: MeasurementNoise = MeasurementNoise(), inertia=INERTIA) -> float:
    """d(J_p)/dt that measurement noise keeps up once a loop has settled: the variance of the noise the law
    passes straight into the torque, summed over the axes.

    At the equilibrium eta~ = h, with the measured eps~ = n_eps and omega = n_w, the noise part of the
    torque per axis is ``-a h n_eps - b_i n_w``: PD+ ((3.15), (4.9)): a = kp/2, b = kd; sliding ((4.19);
    ``law`` "sliding", ``gains`` with kq, kw, gamma): a = (kq + kw gamma)/2 from kq T^T e and kw s_h, and
    b_i = kw + gamma J_i/4, because J d/dt(omega_r) of the feed-forward holds -gamma J_i n_w/4.  So the rate
    is sum_i (a^2 var_eps + b_i^2 var_w).  It leaves out the torque of the noise-driven state, smaller by
    about the ratio of the step to the loop's time constants (the one-orbit runs agree to 1 %).
    """
    if law not in ("pd+", "sliding"):
        raise ToolboxInputError("law", f"unknown law {law!r}; expected 'pd+' or 'sliding'")
    var_e, var_w = noise.variances()
    if law == "sliding":
        a = (gains.kq + gains.kw * gains.gamma) / 2.0
        b = [gains.kw + gains.gamma * J / 4.0 for J in inertia]
    else:
        a, b = gains.kp / 2.0, [gains.kd] * len(inertia)
    return float(sum(a * a * var_e + bi * bi * var_w for bi in b))


def gain_free_jp_rate(gamma: float, noise: MeasurementNoise = MeasurementNoise(), inertia=INERTIA) -> float:
    """The part of the sliding law's :func:`feedthrough_jp_rate` that no kq or kw scales: the feed-forward
    J d/dt(omega_r) of (4.19), whose noise part at eta~ = h is -gamma J_i n_w/4 per axis, so
    ``sum_i (gamma J_i/4)^2 var_w``."""
    _, var_w = noise.variances()
    return float(sum((gamma * J / 4.0) ** 2 * var_w for J in inertia))


def scaled_gains_increment_bound(full: float, gain_free: float, t: float = 0.5) -> float:
    """Largest noise-driven J_p increment of a law at t kq, t kw (gamma unchanged, 0 <= t <= 1), given its
    increment ``full`` at kq, kw and ``gain_free`` at kq = kw = 0.

    For any law whose noise torque is affine in the gains, kq X + kw Y + Z with X, Y, Z independent of
    kq and kw (the feed-through of (4.19) is of this form), the increment is T E|tau_n|^2, and
    t -> ||t (kq X + kw Y) + Z|| (the L2 norm) is convex, so
    ``sqrt(R(t)) <= t sqrt(R(1)) + (1 - t) sqrt(R(0))``; equality when Z is a non-negative multiple of
    kq X + kw Y.
    """
    full, gain_free, t = nonnegative(full, "full"), nonnegative(gain_free, "gain_free"), nonnegative(t, "t")
    if t > 1.0:
        raise ToolboxInputError("t", f"must lie in [0, 1], got {t!r}")
    return float((t * np.sqrt(full) + (1.0 - t) * np.sqrt(gain_free)) ** 2)


def gain_free_share_needed(full: float, scaled: float, t: float = 0.5) -> float:
    """Smallest gain-free increment R(0) for which :func:`scaled_gains_increment_bound` admits ``scaled`` at
    t kq, t kw given ``full`` at kq, kw: ``(max(0, sqrt(scaled) - t sqrt(full)) / (1 - t))^2``."""
    full, scaled, t = nonnegative(full, "full"), nonnegative(scaled, "scaled"), nonnegative(t, "t")
    if t >= 1.0:
        raise ToolboxInputError("t", f"must lie in [0, 1), got {t!r}")
    return float((max(0.0, np.sqrt(scaled) - t * np.sqrt(full)) / (1.0 - t)) ** 2)


def supervisor_increment_bound() -> dict:
    """The thesis's Table 4.3 supervisor increment against what its own hybrid-sliding increment allows.

    The supervisor settles in its sliding law (0.5, 1, 1): the hybrid-sliding gains (1, 2, 1) with kq and
    kw scaled by t = 1/2.  With (4.19)'s gain-free share, :func:`scaled_gains_increment_bound` caps the
    supervisor's increment; :func:`gain_free_share_needed` is the share the printed increment would need.
    """
    sl = law_spec(*LAWS["Sliding surface"]).gains
    sup = law_spec(*LAWS["Supervisor"]).gains.sliding
    t = sup.kq / sl.kq
    if not (np.isclose(sup.kw / sl.kw, t) and np.isclose(sup.gamma, sl.gamma) and 0.0 < t < 1.0):
        raise ValueError("the supervisor's sliding gains are not the hybrid-sliding gains scaled in kq, kw")
    full = THESIS_43["Sliding surface"][2] - THESIS_42["Sliding surface"][2]
    scaled = THESIS_43["Supervisor"][2] - THESIS_42["Supervisor"][2]
    free = gain_free_jp_rate(sl.gamma) * ORBIT  # Table 4.3 covers one orbit
    return {"t": float(t), "sliding": full, "supervisor": scaled, "gain_free": free,
            "bound": scaled_gains_increment_bound(full, free, t), "needed": gain_free_share_needed(full, scaled, t)}


def noise_driven_changes(name: str, seeds=range(8), t_final: float = ORBIT) -> dict:
    """What the default noise changes in each functional of the ``name`` run of :data:`LAWS`: the mean and
    sample sd over ``seeds`` of (noisy run) - (noise-free run), and the thesis's Table 4.3 minus 4.2
    (None unless ``t_final`` is the orbit of Table 4.3, 5896 s)."""
    if name not in LAWS:
        raise ToolboxInputError("name", f"unknown law {name!r}; expected one of {list(LAWS)}")
    body = RigidBody()
    spec = law_spec(*LAWS[name])
    ref = simulate_hybrid_attitude(body, spec, Q0, W0, t_final, max_step=0.25)
    d = np.array([[getattr(tr, k) - getattr(ref, k) for k in KEYS]
                  for tr in (simulate_hybrid_attitude(body, spec, Q0, W0, t_final, noise=MeasurementNoise(seed=s),
                                                      record_every=1000) for s in seeds)])
    return {k: {"mean": float(d[:, i].mean()), "sd": float(d[:, i].std(ddof=1)) if len(d) > 1 else float("nan"),
                "thesis": THESIS_43[name][i] - THESIS_42[name][i] if t_final == ORBIT else None}
            for i, k in enumerate(KEYS)}


def _settled_gains(name: str, spec):
    """(law, gains) acting once the ``name`` run of :data:`LAWS` has settled: the supervisor's sliding
    region at eta~ = -1 (p = 0, Figure 4.1), which ours ends in."""
    if name == "Supervisor":
        return "sliding", spec.gains.sliding
    return ("sliding" if name == "Sliding surface" else "pd+"), spec.gains


def _sliding_note() -> str:
    lhs, V0 = sliding_energy_balance(*THESIS_42["Sliding surface"][:2])
    return (f"; the printed J_q, J_w give {lhs:.3f} in the energy balance of a jump-free run of (4.15) against "
            f"V(0) = {V0:.3f} ({100 * (lhs / V0 - 1):+.0f} %): no jump-free path of the stated "
            "loop has them (ours meets the balance to 1e-6). Tried: horizon 100 s or 5896 s (settled), T_e^T e_q "
            "read as eps~, without the feed-forward terms, S(w) J w_r, +S(Jw) w_r (J_q 2.2-3.5, J_p 3.6-11.8); "
            "h(0) = +1 instead of sign eta~(0) (no jump: 4.725 / 1.864 / 3.239); gains on the balance's line, "
            "kq = 0.8, kw = 1.43 (J_q, J_w within 0.5 %, but J_p 3.795 against 5.021); all three gains fitted to "
            "the row, kq = 0.632, kw = 1.124, gamma = 1.423 (fit_sliding_gains: the row exactly, and the Table 4.3 "
            "noise increment predicted 4 % low, 5.58 against 5.82), but the same factors on Table 4.1's gains put "
            "it 163 % rms off (29 % with the stated ones), so no one misprint of the gains explains the sliding "
            "runs. Same defect as Table 4.1 (analysis.section_4_4_1.FINDINGS); cause not found")


def fit_sliding_gains(x0=(1.0, 2.0, 1.0)) -> dict:
    """(kq, kw, gamma) for which the jump-free sliding run of Section 4.4.2 (toward eta~ = h = -1, noise-free,
    100 s) gives Table 4.2's printed sliding row, by least squares on the relative differences, and the
    one-orbit J_p increment that :func:`feedthrough_jp_rate` then predicts for Table 4.3."""
    from scipy.optimize import least_squares

    from toolbox.control.gains import SlidingGains
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop, simulate

    th = np.array(THESIS_42["Sliding surface"])

    def residual(p):
        tr = simulate(ClosedLoop(controller=Controller("sliding", SlidingGains(*p))), Q0, W0, 100.0, sign=-1)
        return np.array([tr.J_q, tr.J_w, tr.J_p]) / th - 1.0

    fit = least_squares(residual, x0, bounds=([0.05] * 3, [20.0] * 3))
    kq, kw, gamma = (float(v) for v in fit.x)
    return {"kq": kq, "kw": kw, "gamma": gamma, "max_rel": float(np.max(np.abs(fit.fun))),
            "increment_43": feedthrough_jp_rate("sliding", SlidingGains(kq, kw, gamma)) * ORBIT}


_SUPERVISOR = ("; the thesis's supervisor J_w and J_p equal its PD+ row to 3 digits (0.556, 4.438 against 4.439), so "
               "its switch to the sliding mode came where nothing more accrued; ours (partition (4.22), hysteresis "
               "(4.23) as we read them) switches while the errors still accrue (J_q 3.77 against PD+'s 3.86). No "
               "single switch between its two laws, at any time in 0-30 s and in either order, gives the printed row: "
               "the closest, sliding for 0.08 s then PD+, is 1.9 % off (3.928 / 0.567 / 4.357; "
               "closest_single_switch)")


def _supervisor_note(ours_totals) -> str:
    """:data:`_SUPERVISOR` and the energy balance of the sliding tail that the printed row leaves, beside
    that of ``ours_totals``, our noise-free (J_q, J_w)."""
    b, b80 = supervisor_tail_balance(), supervisor_tail_balance(eta_switch=law_spec("supervisor").gains.partition[0])
    ours = supervisor_tail_balance(totals=ours_totals)
    return (_SUPERVISOR + "; and the printed row breaks the energy balance of the supervisor's sliding tail: PD+ "
            f"until eta~ = chi(Lambda_1) = {b['eta_switch']:g} (t = {b['t_s']:.2f} s; this engine reproduces the thesis's "
            f"PD+ row to 0.2 %) leaves the tail J_q {b['J_q_tail']:.3f}, J_w {b['J_w_tail']:.3f}, which must "
            f"dissipate {b['lhs']:.3f} against V(t_s) = {b['V']:.3f} ({100 * b['rel']:+.0f} %; "
            f"{100 * b80['rel']:+.0f} % at Lambda_1 = {b80['eta_switch']:g}); our row meets it to "
            f"{abs(ours['rel']):.0e}, and the printed row meets it only for a switch at eta~ = -0.395 (t = 0.93 s), "
            "inside region 1 where (4.22) has no boundary (supervisor_tail_balance): the same defect as the "
            "sliding row")


_SUPERVISOR_43 = ("; under the default noise the thesis's supervisor J_w falls 0.023 below its Table 4.2 value, while "
                  "the noise moves ours by +0.0035 (sd 0.0011 over 8 seeds, noise_driven_changes), 25 sd away, and "
                  "its J_q rises 0.022 against our -0.0014 (sd 0.0040): the thesis's noisy supervisor run took another "
                  "transient than its noise-free one, beyond what the stated noise does; otherwise J_q and J_w carry "
                  "the Table 4.2 supervisor offset")


def _supervisor_loops() -> dict:
    """The supervisor's two laws as Chapter 3 closed loops, by name: "pd+" (kp = 4, kd = 5) and "sliding"
    (kq = 0.5, kw = 1, gamma = 1).  Without jumps the hybrid laws are the Chapter 3 laws with s = h."""
    from toolbox.control.law import Controller
    from toolbox.sim.simulate import ClosedLoop

    g = law_spec("supervisor").gains
    return {"pd+": ClosedLoop(controller=Controller("pd+", g.pd)),
            "sliding": ClosedLoop(controller=Controller("sliding", g.sliding))}


@functools.lru_cache(maxsize=1)
def _pd_phase_eta() -> tuple:
    """(t, eta~) of the supervisor's PD+ law from the Section 4.4.2 state on a 0.01 s grid over 60 s
    (read-only arrays, computed once: every :func:`supervisor_tail_balance` starts from this run)."""
    from toolbox.sim.simulate import simulate

    grid = np.linspace(0.0, 60.0, 6001)
    eta = simulate(_supervisor_loops()["pd+"], Q0, W0, grid[-1], sign=-1, t_eval=grid).x[:, 0].copy()
    grid.setflags(write=False)
    eta.setflags(write=False)
    return grid, eta


def supervisor_tail_balance(totals=None, eta_switch: Optional[float] = None) -> dict:
    """The sliding-law energy balance (:func:`sliding_energy_balance`) of the supervisor's sliding tail, when the
    supervisor's (J_q, J_w) are ``totals`` (default: the thesis's Table 4.2 row).

    The supervisor starts in region 1 (PD+, kp = 4, kd = 5, h = -1) and leaves it for region 0 (sliding,
    kq = 0.5, kw = 1, gamma = 1) when eta~ reaches ``eta_switch`` (default chi(Lambda_1) = -0.85 of (4.23)).
    The PD+ phase is the Chapter 3 engine's run up to that crossing (located by root finding); it is the
    start of the thesis's Table 4.2 PD+ run, which this engine reproduces to 0.2 %.  What ``totals`` leave
    for the tail must satisfy the balance from the switch state: ``rel`` is left side / V(t_s) - 1, zero
    (to the solver's tolerance) for our own supervisor run.
    """
    from scipy.optimize import brentq

    from toolbox.sim.simulate import simulate

    g = law_spec("supervisor").gains
    eta_switch = g.hysteresis[0] if eta_switch is None else float(eta_switch)
    totals = THESIS_42["Supervisor"][:2] if totals is None else totals
    loop = _supervisor_loops()["pd+"]
    grid, eta = _pd_phase_eta()
    below = np.flatnonzero(eta <= eta_switch)
    if not below.size or below[0] == 0:
        raise ToolboxInputError("eta_switch", f"the PD+ phase from eta~(0) = {eta[0]:.4f} does not cross {eta_switch} "
                                "from above within 60 s")
    end = lambda t: simulate(loop, Q0, W0, t, sign=-1).x[-1]  # noqa: E731
    t_s = brentq(lambda t: end(t)[0] - eta_switch, max(grid[below[0] - 1], 1e-9), grid[below[0]], xtol=1e-12)
    x = end(t_s)
    J_q2, J_w2 = float(totals[0] - x[11]), float(totals[1] - x[12])
    sl = g.sliding
    lhs, V = sliding_energy_balance(J_q2, J_w2, q0=x[0:4], w0=x[4:7], kq=sl.kq, kw=sl.kw, gamma=sl.gamma)
    return {"t_s": float(t_s), "eta_switch": eta_switch, "J_q_tail": J_q2, "J_w_tail": J_w2, "lhs": lhs, "V": V,
            "rel": lhs / V - 1.0}


def single_switch(first: str, t_s: float, settle: float = 100.0) -> dict:
    """(J_q, J_w, J_p) of the Section 4.4.2 manoeuvre under one of the supervisor's two laws until ``t_s`` and the
    other for ``settle`` s after: ``first`` "pd+" (kp = 4, kd = 5) or "sliding" (kq = 0.5, kw = 1, gamma = 1), both
    toward the supervisor's eta~ = -1 (h = -1 in regions 0 and 1, Figure 4.1), noise-free (the engine's default
    adaptive solver).

    Without jumps the hybrid laws are the Chapter 3 laws with s = h, so the Chapter 3 engine runs them.
    """
    from toolbox.sim.simulate import simulate

    loops = _supervisor_loops()
    second = loops["sliding" if first == "pd+" else "pd+"]
    if t_s <= 0.0:
        return dict(zip(KEYS, (float(v) for v in simulate(second, Q0, W0, settle, sign=-1).x[-1, 11:14])))
    a = simulate(loops[first], Q0, W0, t_s, sign=-1).x[-1]
    b = simulate(second, a[0:4], a[4:7], settle, sign=-1).x[-1]
    return dict(zip(KEYS, (float(a[11 + i] + b[11 + i]) for i in range(3))))


def closest_single_switch(times=None) -> dict:
    """The single switch (:func:`single_switch`, both orders, ``times`` in s) whose (J_q, J_w, J_p) comes closest to
    the thesis's Table 4.2 supervisor row, by the largest relative difference of the three."""
    times = np.concatenate((np.arange(0.0, 2.0, 0.01), np.arange(2.0, 30.5, 0.5))) if times is None else times
    th = np.array(THESIS_42["Supervisor"])
    best = None
    for first in ("pd+", "sliding"):
        for t_s in times:
            J = single_switch(first, float(t_s))
            dev = float(np.max(np.abs(np.array([J[k] for k in KEYS]) / th - 1.0)))
            if best is None or dev < best["max_rel"]:
                best = {"first": first, "t_s": float(t_s), **J, "max_rel": dev}
    return best


def _reason(label: str, supervisor_note: str = "") -> str:
    """Why a Table 4.2/4.3 row other than the sliding Table 4.2 rows differs by more than 5 %
    (``supervisor_note``: :func:`_supervisor_note` of the run, for the supervisor's rows)."""
    if label.startswith("Table 4.2 Sliding") or "noise-driven" in label:
        return ""  # the energy-balance note, or the feed-through prediction, is already there
    if "Supervisor" in label:
        why = supervisor_note
        if label.startswith("Table 4.3") and "ball" not in label and "J_p" not in label:
            why += _SUPERVISOR_43
    elif "Sliding" in label:
        why = "; carries the Table 4.2 sliding-surface offset (energy balance, see the Table 4.2 rows)"
    else:
        why = ""
    if label.startswith("Table 4.3") and "J_p" in label:
        why += ("; the ball-uniform noise has twice the quaternion-noise variance of the default box noise, with "
                "which PD+ comes within 0.2 %" if "ball" in label
                else "; box noise, the thesis's own realisation cannot be recreated; the noise-driven part: row "
                "'noise-driven J_p increment'" + ("" if "PD+" in label else ", where the printed sliding and "
                                                  "supervisor increments are shown to contradict each other"))
    return why


def _feedthrough_row(name: str, spec, increment: float, noisy_t_final: float) -> dict:
    """What the noise adds to J_p (Table 4.3 minus 4.2), ours against the thesis's, with the
    :func:`feedthrough_jp_rate` prediction in the note."""
    law, gains = _settled_gains(name, spec)
    pred = feedthrough_jp_rate(law, gains) * noisy_t_final
    th = round(THESIS_43[name][2] - THESIS_42[name][2], 3) if noisy_t_final == ORBIT else None
    note = (f"our noisy mean minus our noise-free run; the noise the settled law ({law}) passes straight into the "
            f"torque predicts {pred:.3f}")
    if th is not None:
        note += f"; the thesis's increment is {th / pred:.2f}x that prediction"
        if law != "pd+":
            note += ("; the same prediction puts this table's PD+ and Table 3.3's static and exponential PD+ within "
                     "0-5 % of the thesis's increments, so the noise is not what differs: the thesis's settled "
                     "sliding law passed a different share of it into the torque")
            b = supervisor_increment_bound()
            note += (f"; the thesis's sliding increment ({b['sliding']:.3f} at kq = 1, kw = 2) and its supervisor's "
                     f"({b['supervisor']:.3f}, at t = {b['t']:g} times those kq, kw, the same gamma) contradict "
                     "each other: for any law whose noise torque is affine in kq and kw, sqrt of the increment is "
                     "convex in t, so with (4.19)'s gain-free share (the feed-forward J d/dt(omega_r), "
                     f"{b['gain_free']:.3f}) the supervisor's is at most {b['bound']:.3f} "
                     f"(scaled_gains_increment_bound); the printed pair needs a gain-free share of {b['needed']:.3f}, "
                     f"{b['needed'] / b['gain_free']:.0f}x (4.19)'s")
    return row(f"Table 4.3 {name} noise-driven J_p increment (minus Table 4.2)", th, increment, note)


def run(t_final: float = ORBIT, noisy_t_final: float = ORBIT, seeds=(0, 1, 2), noise: bool = True,
        record_every: int = 100, quick: bool = False, disturbances: Optional[bool] = None, laws=None) -> dict:
    """Tables 4.2 (noise-free) and 4.3 (noise, one orbit); ``quick``: one seed, no orbital-torque rows.

    ``disturbances``: the orbital-torque runs (default: outside quick mode).

    ``laws``: names of :data:`LAWS` to run (default all, in that order); each law's rows depend on
    its own runs only, so a subset gives those rows unchanged.
    """
    if quick:
        seeds = tuple(seeds)[:1]
    if disturbances is None:
        disturbances = not quick
    names = list(LAWS) if laws is None else list(laws)
    unknown = [n for n in names if n not in LAWS]
    if unknown:
        raise ToolboxInputError("laws", f"unknown law {unknown[0]!r}; expected some of {list(LAWS)}")
    body = RigidBody()
    rows, runs = [], {}
    for name in names:
        law, gains = LAWS[name]
        spec = law_spec(law, gains)
        tr = simulate_hybrid_attitude(body, spec, Q0, W0, t_final, max_step=0.25)
        assert check_solution(tr.system, tr.solution).ok
        runs[(name, "noise-free")] = tr
        for k, key in enumerate(KEYS):
            why = _sliding_note() if name == "Sliding surface" else ""
            rows.append(row(f"Table 4.2 {name} {key}", THESIS_42[name][k], getattr(tr, key),
                            f"{tr.jumps} jumps {list(tr.jump_kinds)}{why}"))
        if disturbances:
            from ._section_3_5 import orbital_disturbance

            trd = simulate_hybrid_attitude(body, spec, Q0, W0, t_final, max_step=0.25,
                                           disturbance=orbital_disturbance(t_final))
            assert check_solution(trd.system, trd.solution).ok
            runs[(name, "orbital torques")] = trd
            for k, key in enumerate(KEYS):
                why = _sliding_note() if name == "Sliding surface" else ""
                rows.append(row(f"Table 4.2 {name} {key} (with orbital torques)", THESIS_42[name][k],
                                getattr(trd, key), "Section 2.8.1 gravity gradient + drag at r_c, J2/drag orbit; "
                                f"{trd.jumps} jumps{why}"))
        if not noise:
            continue
        vals = {key: [] for key in KEYS}
        jumps = []
        for seed in seeds:
            trn = simulate_hybrid_attitude(body, spec, Q0, W0, noisy_t_final, noise=MeasurementNoise(seed=seed),
                                           record_every=record_every)
            assert check_solution(trn.system, trn.solution).ok
            runs[(name, seed)] = trn
            for key in KEYS:
                vals[key].append(getattr(trn, key))
            jumps.append(trn.jumps)
        for k, key in enumerate(KEYS):
            m, sd = mean_sd(vals[key])
            th = THESIS_43[name][k] if noisy_t_final == ORBIT else None
            rows.append(row(f"Table 4.3 {name} {key}", th, m,
                            f"box noise, mean of {len(seeds)} seeds, sd {sd:.3g}; jumps per run {jumps}; "
                            f"t_f = {noisy_t_final} s"))
        rows.append(_feedthrough_row(name, spec, mean_sd(vals["J_p"])[0] - tr.J_p, noisy_t_final))
        # the same with the noise uniform in the ball sigma B^n (MeasurementNoise "ball"; the other reading)
        trb = simulate_hybrid_attitude(body, spec, Q0, W0, noisy_t_final,
                                       noise=MeasurementNoise(seed=seeds[0], distribution="ball"),
                                       record_every=record_every)
        assert check_solution(trb.system, trb.solution).ok
        runs[(name, "ball noise")] = trb
        for k, key in enumerate(KEYS):
            th = THESIS_43[name][k] if noisy_t_final == ORBIT else None
            rows.append(row(f"Table 4.3 {name} {key}, ball noise", th, getattr(trb, key),
                            f"noise uniform in the ball sigma B^n, seed {seeds[0]}; {trb.jumps} jumps"))
    sup = runs.get(("Supervisor", "noise-free"))
    sup_note = _supervisor_note((sup.J_q, sup.J_w)) if sup is not None and t_final >= 100.0 else _SUPERVISOR
    for r in rows:
        if r["rel_diff"] is not None and abs(r["rel_diff"]) > 0.05:
            r["note"] += _reason(r["label"], sup_note)
    note = ("Noise-free PD+ reproduces Table 4.2 to 0.2 % and, with noise, Table 4.3's J_q/J_w to 1 %. The hybrid "
            "sliding run differs (J_q 3.51 vs 4.04); no simple reading of the gains recovers 4.040/0.774/5.021. The "
            "supervisor follows (4.22)-(4.23) and ends in the sliding region near eta = -1. With the default noise "
            "per component U(-sigma/2, sigma/2) (inside sigma B^n, as Section 2.8.1 states; 5896 s, seed 0) J_p "
            "ranks Supervisor < Sliding < PD+ as in Table 4.3 (7.1 / 14.1 / 22.75 vs 7.9 / 10.8 / 22.8): PD+ is "
            "within 0.2 %, so the thesis's noise was most likely that. Uniform in the ball sigma B^n (3 seeds, "
            "spread < 0.1 %) gives 10.1 / 24.3 / 42.6, a noise-driven part 1.6-3.4x the thesis's.")
    return {"name": "table-4.2-4.3", "rows": rows, "runs": runs, "note": note,
            "provenance": provenance(t_final=t_final, noisy_t_final=noisy_t_final, seeds=list(seeds))}


def fig_4_6(result, axes=None):
    """Attitude error, angular-velocity error and power for the three laws (noise-free)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    for name in LAWS:
        tr = result["runs"][(name, "noise-free")]
        m = tr.t <= 30.0
        axes[0].plot(tr.t[m], np.linalg.norm(tr.q_err[m, 1:4], axis=1), label=name)
        axes[1].plot(tr.t[m], np.linalg.norm(tr.e_w[m], axis=1), label=name)
        axes[2].plot(tr.t[m], np.sum(tr.tau[m] ** 2, axis=1), label=name)
    axes[0].set_ylabel(r"$|\tilde\epsilon|$")
    axes[1].set_ylabel(r"$|e_\omega|$ (rad/s)")
    axes[2].set_ylabel(r"$\tau^T\tau$ (N$^2$m$^2$)")
    axes[2].set_xlabel("Time (s)")
    for ax in axes:
        ax.legend()
    return axes


def fig_4_8(result, seed=None, t_max=30.0, axes=None):
    """Control torque of the three laws with noise (first t_max seconds)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    for ax, name in zip(axes, LAWS):
        # the default-noise runs are keyed by seed (the others: "noise-free", "orbital torques", "ball noise")
        keys = [k for k in result["runs"] if k[0] == name and not isinstance(k[1], str)]
        tr = result["runs"][keys[0] if seed is None else (name, seed)]
        m = tr.t <= t_max
        for i, lab in enumerate((r"$\tau_x$", r"$\tau_y$", r"$\tau_z$")):
            ax.plot(tr.t[m], tr.tau[m, i], label=lab)
        ax.set_ylabel(f"{name}\ntorque (N m)")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("Time (s)")
    return axes
