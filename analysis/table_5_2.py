"""Table 5.2: P+- = int tau^T tau for the three Section 5.4.2 manoeuvres under PD+.

Protocol (docs/findings.md): PD+ (3.15) with kp = 1, kd = 2, regulation to the identity,
30 s, no noise, no disturbance, solve_ivp DOP853 at rtol = atol = 1e-9 (the default), simulated
once toward each equilibrium.

* Sim 1: roll 180 deg, w0 = [0.01, 0, 0].
* Sim 2: pitch 90 deg, w0 = [0.01, 0, 0].
* Sim 3: roll, pitch, yaw = (30, -130, 150) deg, w0 = [-0.01, 0.04, 0.02] (the
  table lost the minus sign; the caption of Figure 5.10 keeps it).
"""

from __future__ import annotations

from toolbox.attitude.quaternion import from_euler
from toolbox.control.gains import PDPlusGains
from toolbox.control.law import Controller
from toolbox.sim.simulate import ClosedLoop, simulate

from ._common import provenance, row

CASES = {
    "sim 1": {"euler": (180.0, 0.0, 0.0), "w0": (0.01, 0.0, 0.0), "thesis": (0.3358, 0.2923),
              "e_f": (8.12e-3, 6.09e-3)},
    "sim 2": {"euler": (0.0, 90.0, 0.0), "w0": (0.01, 0.0, 0.0), "thesis": (0.1402, 0.2221),
              "e_f": (5.10e-3, 5.18e-3)},
    "sim 3": {"euler": (30.0, -130.0, 150.0), "w0": (-0.01, 0.04, 0.02), "thesis": (0.3015, 0.3109),
              "e_f": (7.82e-3, 9.39e-3)},
}
RULES = ("shortest", "statistical", "optimal", "energy", "rollout")
E_F_NOTE = ("optimal rule (5.33)-(5.34) with Q = R = I (the thesis does not state Q and R; nothing tuned); "
            "(5.33)-(5.34) re-derived: H = I + tf^3/12 J^-1 R^-1 J^-1 Q, e_f = H^-1 [e0 + tf/2 w0], the OCR's "
            "1/6 and tf w0 drop the kinematics' 1/2 (toolbox/selection/optimal.py); "
            "search (analysis/table_5_2_search.py, docs/findings.md): no reading reproduces the printed norms; "
            "the closest, eps reading with Q = 1.135 I (or diag(1.161, 1.157, 0.945)), is 4.2 % (3.7 %) off "
            "at worst (3.0 % with a free horizon, tf = 34.4 s), and it ties sim 2 (5.27e-3 both) where the thesis "
            "prints 5.10e-3 / 5.18e-3; "
            "the angle reading is at best 47.1 % off; the OCR's 1/6, tf w0 at best 22.6 %")

NOTES = {
    ("sim 2", -1): "thesis prints 0.2221; an exact rollout gives 0.2205 (also found independently, docs/findings.md); "
    "the 0.7% gap is not explained by tolerance or the w0 sign and is reported, not tuned away",
}


def rollouts(kp: float = 1.0, kd: float = 2.0, t_final: float = 30.0) -> dict:
    """{case: {+1: P+, -1: P-}} from exact rollouts toward both equilibria."""
    loop = ClosedLoop(controller=Controller("pd+", PDPlusGains(kp, kd)))
    out = {}
    for name, case in CASES.items():
        q0 = from_euler(*case["euler"], degrees=True)
        out[name] = {s: simulate(loop, q0, case["w0"], t_final, sign=s).J_p for s in (1, -1)}
    return out


def run(quick: bool = False) -> dict:
    from toolbox.selection import optimal_rule, select_equilibrium

    P = rollouts()
    rows = []
    for name, case in CASES.items():
        q0 = from_euler(*case["euler"], degrees=True)
        for s, thesis in zip((1, -1), case["thesis"]):
            label = f"{name} P{'+' if s > 0 else '-'}"
            rows.append(row(label, thesis, P[name][s], NOTES.get((name, s), "")))
        cheaper = 1 if P[name][1] < P[name][-1] else -1
        thesis_cheaper = 1 if case["thesis"][0] < case["thesis"][1] else -1
        rows.append(
            row(f"{name} cheaper equilibrium", thesis_cheaper, cheaper, "sign of the cheaper rollout (+1 / -1)")
        )
        for reading in ("eps", "angle"):
            ev = optimal_rule(q0, case["w0"], kp=1.0, kd=2.0, t_final=30.0, error_reading=reading).evidence
            for s, key, thesis in ((1, "e_f_plus_norm", case["e_f"][0]), (-1, "e_f_minus_norm", case["e_f"][1])):
                rows.append(row(f"{name} |e_f{'+' if s > 0 else '-'}| ({reading} reading)", thesis, ev[key],
                                E_F_NOTE))
        for rule in RULES:
            pick = select_equilibrium(q0, case["w0"], method=rule).choice
            rows.append(row(f"{name} choice by {rule}", None, pick,
                            "picks the cheaper equilibrium" if pick == cheaper else "MISSES the cheaper equilibrium"))
    return {
        "id": "table-5.2",
        "title": "Table 5.2: P+- of PD+ (kp = 1, kd = 2, 30 s) toward both equilibria",
        "rows": rows,
        "provenance": provenance(solver="DOP853", rtol=1e-9, atol=1e-9, kp=1.0, kd=2.0, t_final=30.0),
    }
