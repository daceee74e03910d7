"""Section 4.4.1 and Table 4.1: continuous versus hybrid sliding-surface control.

q0 = [1, 0, 0, 0], w0 = a v with v = [3, -4, 5]/|.|, kq = 1, kw = 2 (kw = 1 for Fig. 4.5),
gamma = 1, sigma = 0.1, regulation, noise-free (RK45 at 1e-9 with located jumps).

* a = 1.5 (Fig. 4.2): the hybrid law never jumps; the criterion (4.40) stays above -sigma (Fig. 4.3).
* a = 3.5 (Fig. 4.4): it switches and settles at the negative equilibrium.
* a = 3.5, kw = 1 (Fig. 4.5).

The continuous law (3.17) fixes its equilibrium a priori.  Rule (4.39) reads
``e_q+ if k_eta eta~(t0) + k_etadot etadot~(t0) > 0`` with etadot~ = -1/2 eps~^T e_w; here
eps~(t0) = 0, so etadot~(t0) = 0 and (4.39) picks e_q+ whatever k_eta > 0, k_etadot.  The text,
however, says the negative equilibrium is preferred for Figs. 4.2 and 4.4 ("for large initial
angular velocity errors the equilibrium point giving the largest initial rotational error is in
general preferred") and that kw = 1 changes the preferred point (Fig. 4.5): we therefore report the
continuous law at the equilibrium the text implies (-, -, +) and also at the other one.
"""

from __future__ import annotations

import numpy as np

from toolbox.attitude.dynamics import RigidBody
from toolbox.control.hybrid import law_spec, sliding_switching_criterion
from toolbox.sim.hybrid import check_solution
from toolbox.sim.hybrid_attitude import simulate_hybrid_attitude

from ._common import provenance, row

FINDINGS = """Why Table 4.1 is not reproduced (cause in the thesis's set-up or tabulation, not found in ours).

Energy balance.  For the sliding law (3.17)/(4.15) with constant h, V = 1/2 s^T J s + kq (1 - h eta~)
obeys dV/dt = -kw s^T s - kq gamma |eps~|^2/4 exactly, and s = w + gamma h eps~/2 (regulation) gives
int s^T s = J_w + 2 gamma h (eta(0) - eta(T)) + gamma^2 J_q/4, because eps~^T w = -2 d(eta~)/dt.  So
every jump-free run that settles satisfies, whatever its path,

    kw (J_w + 2 gamma h (eta(0) - h) + gamma^2 J_q/4) + kq gamma J_q/4 = V(0) = 1/2 w0^T J w0 + kq (1 - h).

Here J_q = int |eps~|^2 and J_w = int |w|^2 (2.124), the reading under which Table 4.2's PD+ row
reproduces to 0.2 %.  Had the thesis printed J_q = int e_q^T e_q = int 2 (1 - h eta~) instead,
int |eps~|^2 would be at most that, so the left side could only be smaller, and the rows that fall
short (Fig. 4.2 hybrid, Fig. 4.5 continuous) would fall shorter.  Our runs satisfy it to 1e-4.  The printed (J_q, J_w) do not, with the stated gains, inertia and
w0 = a v: Fig. 4.2 hybrid (no jump, as the text says; h = +1) gives 3.40 against V(0) = 4.50
(-24 %); Fig. 4.2 continuous at the negative equilibrium 8.48 against 6.50 (+30 %); Fig. 4.4
continuous (-) 29.40 against 26.50 (+11 %); Fig. 4.5 continuous (+) 22.28 against 24.50 (-9 %).
No trajectory of the stated closed loop has the printed functionals, and no single inertia
fits the two Fig. 4.2 rows (they need w0^T J w0 / a^2 = 3.02 and 5.76 against v^T J v = 4.00).

Readings tried (independent re-implementation, RK45 at 1e-9, all 18 values): horizon 20, 30, 60 or
100 s (no change: every run has settled by 20 s); kq x2 (best, rms 23 %, max 43 %), kw x2, gamma x2
or x0.5, J x1.5 or x2; T_e^T e_q read as eps~ (no 1/2); without the J w_r_dot - S(Jw) w_r terms;
+S(Jw) w_r; S(w) J w_r; functionals int e_q^T e_q = 2(1 - h eta~), int s^T s, int |tau|; the gain
factors that fit Table 4.2's sliding row exactly (kq x0.632, kw x0.562, gamma x1.423,
analysis.table_4_2.fit_sliding_gains): rms 163 % (29 % with the stated gains).  None puts
all rows within 5 %.  Section 2.8.1 noise cannot explain the J_p excess: it grows with a^2 (about
+4 at a = 1.5, +22 to +32 at a = 3.5), that is with the initial kinetic energy, while white
measurement noise adds about 1e-3 per second with these gains.  Table 4.2's hybrid sliding row has
the same problem (see analysis.table_4_2), while PD+ reproduces to 0.2 %: the difference is
specific to the thesis's sliding-surface runs.  Cause not found."""


def energy_balance(J_q: float, J_w: float, a: float, kw: float, h: int, kq: float = 1.0, gamma: float = 1.0,
                   body=None) -> tuple[float, float]:
    """(left side, V(0)) of the jump-free energy balance of :data:`FINDINGS` for q0 = [1, 0, 0, 0], w0 = a v.

    ``kw (J_w + 2 gamma h (1 - h) + gamma^2 J_q/4) + kq gamma J_q/4`` against
    ``V(0) = 1/2 w0^T J w0 + kq (1 - h)``; from dV/dt = -kw s^T s - kq gamma |eps~|^2/4 along (3.17)/(4.15).
    """
    J = (body or RigidBody()).J_B
    w0 = a * V_DIR
    lhs = kw * (J_w + 2.0 * gamma * h * (1.0 - h) + gamma**2 * J_q / 4.0) + kq * gamma * J_q / 4.0
    return float(lhs), float(0.5 * w0 @ J @ w0 + kq * (1.0 - h))

V_DIR = np.array([3.0, -4.0, 5.0]) / np.linalg.norm([3.0, -4.0, 5.0])
CASES = {  # figure: (a, kw, equilibrium the text implies for the continuous law)
    "Fig. 4.2": (1.5, 2.0, -1),
    "Fig. 4.4": (3.5, 2.0, -1),
    "Fig. 4.5": (3.5, 1.0, +1),
}
THESIS = {  # Table 4.1: J_q, J_w, J_p
    ("continuous", "Fig. 4.2"): (2.80, 7.19, 9.50),
    ("hybrid", "Fig. 4.2"): (1.47, 1.15, 21.07),
    ("continuous", "Fig. 4.4"): (1.86, 18.00, 70.11),
    ("hybrid", "Fig. 4.4"): (1.69, 13.44, 76.89),
    ("continuous", "Fig. 4.5"): (4.52, 20.02, 83.16),
    ("hybrid", "Fig. 4.5"): (4.53, 19.44, 80.95),
}


def rule_4_39(q0, w0, k_eta: float = 1.0, k_etadot: float = 1.0) -> int:
    """(4.39): e_q+ if k_eta eta~(t0) + k_etadot etadot~(t0) >= 0, else e_q-.

    It is the Chapter 5 statistical rule in its Case 1 form (5.13), so it goes
    through the one selection interface with that case forced.
    """
    from toolbox.selection import select_equilibrium

    return select_equilibrium(q0, w0, method="statistical", k_eta=k_eta, k_eta_dot=k_etadot, case=1).choice


def simulate_case(a, kw, *, t_final=60.0, sigma=0.1, body=None):
    body = body or RigidBody()
    w0 = a * V_DIR
    hyb = simulate_hybrid_attitude(body, law_spec("hybrid-sliding", dict(kq=1, kw=kw, gamma=1, sigma=sigma)),
                                   [1, 0, 0, 0], w0, t_final)
    cont = {s: simulate_hybrid_attitude(body, law_spec("continuous", dict(kq=1, kw=kw, gamma=1)), [1, 0, 0, 0], w0,
                                        t_final, h0=s) for s in (1, -1)}
    return hyb, cont


def criterion_series(traj, kq=1.0, gamma=1.0):
    """(t, c(t)) of the switching criterion (4.40) along a run."""
    J = traj.system.J
    c = np.array([sliding_switching_criterion(x, t, kq, gamma, J, traj.system.ref) for t, x in zip(traj.t, traj.x)])
    return traj.t, c


def run(t_final: float = 60.0, sigma: float = 0.1) -> dict:
    rows, runs = [], {}
    for fig, (a, kw, s_text) in CASES.items():
        hyb, cont = simulate_case(a, kw, t_final=t_final, sigma=sigma)
        for tr in (hyb, *cont.values()):
            assert check_solution(tr.system, tr.solution).ok
        runs[fig] = {"hybrid": hyb, "continuous": cont}
        s_rule = rule_4_39([1.0, 0.0, 0.0, 0.0], a * V_DIR)  # eps~(t0) = 0, so etadot~(t0) = 0
        for name, tr in (("hybrid", hyb), ("continuous", cont[s_text])):
            th = THESIS[(name, fig)]
            extra = "" if name == "hybrid" else f"equilibrium {'+' if s_text > 0 else '-'} (text); (4.39) picks {'+' if s_rule > 0 else '-'}; "
            jump_free = name == "continuous" or hyb.jumps == 0
            if jump_free:
                h = s_text if name == "continuous" else 1
                lhs, V0 = energy_balance(th[0], th[1], a, kw, h)
                why = (f"the printed J_q, J_w break the energy balance of the stated loop: {lhs:.2f} against "
                       f"V(0) = {V0:.2f} ({100 * (lhs / V0 - 1):+.0f} %), ours meets it; no path gives them; "
                       "cause not found, readings tried in FINDINGS")
            else:
                why = ("the thesis's runs of this table break the energy balance of the stated loop where it can be "
                       "checked (jump-free rows, 9-30 %); not checkable across jumps; cause not found, readings tried "
                       "in FINDINGS")
            for k, key in enumerate(("J_q", "J_w", "J_p")):
                rows.append(row(f"Table 4.1 {name} ({fig}) {key}", th[k], getattr(tr, key), extra + why))
        other = cont[-s_text]
        rows.append(row(f"{fig} continuous other equilibrium J_p", None, other.J_p,
                        f"J_q = {other.J_q:.3f}, J_w = {other.J_w:.3f}"))
        rows.append(row(f"{fig} hybrid jumps", None, hyb.jumps, f"final h = {hyb.final_h}"))
    t, c = criterion_series(runs["Fig. 4.2"]["hybrid"])
    rows.append(row("Fig. 4.3 min criterion (4.40), w0 = 1.5 v", None, c.min(),
                    f"> -sigma = {-sigma}: never enters D (thesis: the threshold is never met)"))
    rows.append(row("Fig. 4.2 hybrid jumps (thesis: none)", 0, runs["Fig. 4.2"]["hybrid"].jumps))
    rows.append(row("Fig. 4.4 final h (thesis: negative equilibrium)", -1, runs["Fig. 4.4"]["hybrid"].final_h))
    note = ("Qualitative claims reproduce (no jump at 1.5 v, switch to the negative equilibrium at 3.5 v, "
            "hybrid lower J_q/J_w and higher J_p than continuous-negative at 1.5 v). The Table 4.1 magnitudes "
            "differ by 20-40 %; the same functionals reproduce Table 4.2 (PD+) to 0.2 %, so the difference is in "
            "the Section 4.4.1 set-up, which the text does not fully state.")
    return {"name": "section-4.4.1", "rows": rows, "runs": runs, "note": note, "findings": FINDINGS,
            "provenance": provenance(t_final=t_final, sigma=sigma)}


def fig_4_3(result, ax=None, sigma=0.1):
    """Switching criterion (4.40) over time for w0 = 1.5 v, with the threshold -sigma."""
    import matplotlib.pyplot as plt

    ax = ax or plt.figure(figsize=(6, 3)).gca()
    t, c = criterion_series(result["runs"]["Fig. 4.2"]["hybrid"])
    ax.plot(t, c, label=r"$c = h(k_q\tilde\eta - \frac{\gamma}{2}\tilde\epsilon^T J e_\omega)$")
    ax.axhline(-sigma, color="k", ls="--", label=r"$-\sigma$")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("criterion (4.40)")
    ax.legend()
    return ax


def fig_4_2(result, case="Fig. 4.2", axes=None):
    """Attitude error eta~, |e_w| and torque for hybrid vs continuous (text's equilibrium)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    a, kw, s = CASES[case]
    for name, tr in (("hybrid", result["runs"][case]["hybrid"]), ("continuous", result["runs"][case]["continuous"][s])):
        axes[0].plot(tr.t, tr.q_err[:, 0], label=name)
        axes[1].plot(tr.t, np.linalg.norm(tr.e_w, axis=1), label=name)
        axes[2].plot(tr.t, np.linalg.norm(tr.tau, axis=1), label=name)
    axes[0].set_ylabel(r"$\tilde\eta$")
    axes[1].set_ylabel(r"$|e_\omega|$ (rad/s)")
    axes[2].set_ylabel(r"$|\tau|$ (N m)")
    axes[2].set_xlabel("Time (s)")
    for ax in axes:
        ax.legend()
    return axes
