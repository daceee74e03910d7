"""Section 5.1 cart study: the thesis's end-point errors beside the exact ones.

The thesis (Section 5.1, q = r = m = 1, p = 100, t0 = 0, tf = 10) prints
0.3009 (both ends, rest at 0), 0.3310 / 0.2708 (x10 = 10) and 0.2407 / 0.3611
(x10 = 10, x20 = -3).  The exact solution of (5.1)-(5.2) gives
|s p - x10 - x20 tf| / (1 + T), T = q tf^3 / (3 r m) = 1000/3; the printed values
are |s p - x10 - x20 tf| / (T - 1), i.e. larger by (T + 1)/(T - 1) = 1.00602
(a sign slip in (5.9)).  ``run()`` returns one row per printed number with the
exact value ("measured"), and one row per number showing that the slipped
formula reproduces the thesis to its 4 printed digits.
"""

from __future__ import annotations

from toolbox.selection.cart import CartProblem, cart_rule, cart_solution, simulate_cart

#: (label, x10, x20, sign, printed value) from the text after (5.10)
THESIS = [
    ("rest at 0, toward -p", 0.0, 0.0, -1, 0.3009),
    ("rest at 0, toward +p", 0.0, 0.0, +1, 0.3009),
    ("x10 = 10, toward -p", 10.0, 0.0, -1, 0.3310),
    ("x10 = 10, toward +p", 10.0, 0.0, +1, 0.2708),
    ("x10 = 10, x20 = -3, toward -p", 10.0, -3.0, -1, 0.2407),
    ("x10 = 10, x20 = -3, toward +p", 10.0, -3.0, +1, 0.3611),
]


def run(simulate: bool = True) -> dict:
    pr = CartProblem(q=1.0, r=1.0, m=1.0, p=100.0, t0=0.0, tf=10.0)
    T = pr.T
    factor = (T + 1.0) / (T - 1.0)
    rows = []
    for label, x10, x20, sign, printed in THESIS:
        exact = cart_solution(x10, x20, sign, pr)
        note = (f"exact solution of (5.1)-(5.2); the thesis value is larger by (T+1)/(T-1) = {factor:.6f} "
                f"(T = q tf^3/(3 r m) = {T:.4f}), a sign slip in (5.9)")
        if simulate:
            _, x, _ = simulate_cart(x10, x20, sign, pr)
            note += f"; simulated x1(tf) = {x[0, -1]:.10f} (closed form {exact.x1f:.10f})"
        rows.append({"label": label, "thesis": printed, "measured": exact.error,
                     "rel_diff": (exact.error - printed) / printed, "note": note})
        slipped = cart_solution(x10, x20, sign, pr, thesis_slip=True)
        rows.append({"label": label + " [slipped formula]", "thesis": printed, "measured": slipped.error,
                     "rel_diff": (slipped.error - printed) / printed,
                     "note": "error |s p - x10 - x20 tf|/(T - 1) of the slipped (5.9): reproduces the "
                             "printed value to its 4 digits"})
    choices = {}
    for x10, x20 in ((0.0, 0.0), (10.0, 0.0), (10.0, -3.0)):
        res = cart_rule(x10, x20, pr)
        choices[f"x10={x10:g}, x20={x20:g}"] = res.choice
    return {"rows": rows, "T": T, "slip_factor": factor, "choices": choices}


if __name__ == "__main__":
    out = run()
    for r in out["rows"]:
        print(f"{r['label']:<45s} thesis {r['thesis']:.4f}  measured {r['measured']:.6f}  rel {r['rel_diff']:+.2e}")
    print("choices:", out["choices"])
