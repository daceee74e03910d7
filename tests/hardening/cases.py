"""The bad-input corpus: every command and every scenario kind, each case with its exit code and field.

A case is ``(id, args, files, code, field)``: ``args`` of ``toolbox`` with ``{name}`` standing for the
file ``files[name]`` (TOML text or bytes) written to a temporary directory; ``code`` 2 for a user
mistake and 1 for a runtime failure; ``field`` the text the one error line must name.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

from .tomlw import dumps

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: one valid file per kind, and one per family of attitude law
BASES = ["pd_plus", "hybrid_pd_plus", "supervisor", "output_feedback", "relative_orbit_true_anomaly", "synchronization",
         "formation_translation", "formation_rotation", "pointing_nadir", "reconfiguration_static"]
COMMANDS = ("simulate", "check", "campaign", "report")


def load(name: str) -> dict:
    with open(EXAMPLES / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def leaves(d: dict):
    """(section, key, value) of every scalar or list inside a section table."""
    for sec, t in d.items():
        if isinstance(t, dict):
            for key, v in t.items():
                yield sec, key, v


def wrong_values(v):
    """Values of the wrong type for a key whose valid value is ``v``."""
    if isinstance(v, bool):
        return ["yes", 1.5]
    if isinstance(v, str):
        return [["x"], 5]
    if isinstance(v, (int, float)):
        return ["1", [1, "a"], {"x": 1}]
    if isinstance(v, list):
        return ["abc", 7, [[1.0], "a"]]
    if isinstance(v, dict):
        return [5, "table"]
    return []


def _mut(base: str, fn) -> str:
    d = copy.deepcopy(load(base))
    fn(d)
    return dumps(d)


def _set(sec, key, value):
    def f(d):
        d.setdefault(sec, {})[key] = value
    return f


def leaf_cases():
    """One wrong type per key of each base file, in ``simulate`` (the type checks are shared by every command)."""
    out = []
    for base in BASES:
        for i, (sec, key, v) in enumerate(leaves(load(base))):
            bad = wrong_values(v)
            if not bad:
                continue
            value = bad[i % len(bad)]
            out.append((f"{base}-{sec}.{key}={value!r}", ["simulate", "{s}"], {"s": _mut(base, _set(sec, key, value))},
                        2, key))
    return out


OTHER_KIND_SECTION = {"attitude": "avoidance", "relative-orbit": "initial", "synchronization": "followers",
                      "formation": "initial", "pointing": "avoidance", "reconfiguration": "spacecraft"}


def structure_cases():
    """Top-level mistakes of each kind, through every command."""
    out = []
    for base in ("pd_plus", "relative_orbit_true_anomaly", "synchronization", "formation_translation", "pointing_nadir",
                 "reconfiguration_static"):
        kind = load(base).get("kind", "attitude")
        other = OTHER_KIND_SECTION[kind]
        first = next(k for k, v in load(base).items() if isinstance(v, dict))
        muts = {
            "unknown-section": (lambda d: d.__setitem__("bogus", {"x": 1}), "bogus"),
            "other-kind-section": (lambda d, o=other: d.__setitem__(o, {"x": 1}), other),
            "kind-list": (lambda d, k=kind: d.__setitem__("kind", [k]), "kind"),
            "section-scalar": (lambda d, f=first: d.__setitem__(f, 5), first),
            "name-number": (lambda d: d.__setitem__("name", 3), "name"),
        }
        for mname, (fn, field) in muts.items():
            text = _mut(base, fn)
            for cmd in COMMANDS:
                args = [cmd, "{s}"] + (["--out", "{out}/r"] if cmd == "report" else [])
                if cmd == "campaign":
                    args += ["--out", "{out}/c.npz"]
                out.append((f"{cmd}-{base}-{mname}", args, {"s": text}, 2, field))
    return out


_T = "[simulation]\nt_final = 0.5\n"  # tiny horizons: valid-but-runtime cases stay fast

NAMED = [
    # files that are not scenarios
    ("empty-file", ["simulate", "{s}"], {"s": ""}, 2, "s.toml"),
    ("dev-null", ["simulate", "/dev/null"], {}, 2, "/dev/null"),
    ("dev-null-check", ["check", "/dev/null"], {}, 2, "/dev/null"),
    ("dev-null-campaign", ["campaign", "/dev/null", "--out", "{out}/c.npz"], {}, 2, "/dev/null"),
    ("binary", ["simulate", "{s}"], {"s": bytes(range(256))}, 2, "s.toml"),
    ("binary-check", ["check", "{s}"], {"s": b"\xff\xfe\x00kind"}, 2, "s.toml"),
    ("binary-report", ["report", "{s}", "--out", "{out}/r"], {"s": b"\x89PNG\r\n\x1a\n"}, 2, "s.toml"),
    ("bad-toml", ["simulate", "{s}"], {"s": "[controller\nlaw = 1"}, 2, "invalid TOML"),
    ("missing-file", ["simulate", "{out}/nope.toml"], {}, 2, "nope.toml"),
    ("missing-file-check", ["check", "{out}/nope.toml"], {}, 2, "nope.toml"),
    ("missing-file-campaign", ["campaign", "{out}/nope.toml"], {}, 2, "nope.toml"),
    ("missing-file-report", ["report", "{out}/nope.toml", "--out", "{out}/r"], {}, 2, "nope.toml"),
    ("directory", ["simulate", "{out}"], {}, 2, "directory"),
    # a list where a string belongs
    ("law-list", ["simulate", "{s}"], {"s": '[controller]\nlaw = ["pd+"]\n'}, 2, "controller.law"),
    ("law-list-check", ["check", "{s}"], {"s": '[controller]\nlaw = ["pd+"]\n'}, 2, "law"),
    ("law-list-campaign", ["campaign", "{s}"], {"s": '[controller]\nlaw = ["pd+"]\n'}, 2, "law"),
    ("equilibrium-list", ["simulate", "{s}"], {"s": '[controller]\nequilibrium = ["+"]\n'}, 2, "equilibrium"),
    ("kind-list", ["simulate", "{s}"], {"s": 'kind = ["attitude"]\n'}, 2, "kind"),
    ("kind-number", ["check", "{s}"], {"s": 'kind = 3\n'}, 2, "kind"),
    ("kind-unknown", ["simulate", "{s}"], {"s": 'kind = "orbit"\n'}, 2, "kind"),
    ("model-list", ["simulate", "{s}"], {"s": 'kind = "relative-orbit"\n[simulation]\nmodel = ["cw"]\n'}, 2, "model"),
    ("solver-list", ["simulate", "{s}"], {"s": '[simulation]\nsolver = ["RK4"]\n'}, 2, "solver"),
    ("reference-type-list", ["simulate", "{s}"], {"s": '[reference]\ntype = ["sinusoid"]\n'}, 2, "reference.type"),
    ("noise-distribution-list", ["simulate", "{s}"], {"s": '[noise]\ndistribution = ["ball"]\n'}, 2, "distribution"),
    # a scalar where a table or a vector belongs
    ("controller-scalar", ["simulate", "{s}"], {"s": "controller = 5\n"}, 2, "controller"),
    ("spacecraft-scalar", ["simulate", "{s}"], {"s": "spacecraft = 5\n"}, 2, "spacecraft"),
    ("spacecraft-scalar-check", ["check", "{s}"], {"s": "spacecraft = 5\n"}, 2, "spacecraft"),
    ("hysteresis-scalar", ["simulate", "{s}"], {"s": '[controller]\nlaw = "supervisor"\nhysteresis = -0.1\n'}, 2,
     "hysteresis"),
    ("j-bounds-scalar", ["check", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[bounds]\nj_bounds = 5\n'}, 2, "j_bounds"),
    ("j-bounds-scalar-simulate", ["simulate", "{s}"], {"s": '[bounds]\nj_bounds = 5\n'}, 2, "j_bounds"),
    ("inertia-scalar", ["simulate", "{s}"], {"s": "[spacecraft]\ninertia = 4.0\n"}, 2, "inertia"),
    ("followers-scalar", ["simulate", "{s}"], {"s": 'kind = "reconfiguration"\nfollowers = 5\n'}, 2, "followers"),
    ("followers-list-of-numbers", ["simulate", "{s}"], {"s": 'kind = "reconfiguration"\nfollowers = [1, 2]\n'}, 2,
     "followers"),
    # a string where a list belongs names the field, not the letters
    ("q-string", ["simulate", "{s}"], {"s": '[initial]\nq = "abcd"\n'}, 2, "initial.q"),
    ("w-string", ["simulate", "{s}"], {"s": '[initial]\nw = "abc"\n'}, 2, "initial.w"),
    ("inertia-string", ["simulate", "{s}"], {"s": '[spacecraft]\ninertia = "435"\n'}, 2, "inertia"),
    ("euler-string", ["simulate", "{s}"], {"s": '[initial]\neuler = "abc"\n'}, 2, "euler"),
    ("rho-string", ["simulate", "{s}"], {"s": 'kind = "relative-orbit"\n[follower]\nrho = "abc"\n'}, 2, "rho"),
    # physical consistency
    ("inertia-triangle", ["simulate", "{s}"], {"s": "[spacecraft]\ninertia = [1.0, 1.0, 5.0]\n"}, 2, "inertia"),
    ("inertia-triangle-check", ["check", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[spacecraft]\ninertia = [1.0, 1.0, 5.0]\n'},
     2, "inertia"),
    ("inertia-asymmetric", ["simulate", "{s}"],
     {"s": "[spacecraft]\ninertia = [[4.0, 1.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 4.0]]\n"}, 2, "inertia"),
    ("inertia-indefinite", ["simulate", "{s}"], {"s": "[spacecraft]\ninertia = [4.35, -4.33, 3.664]\n"}, 2, "inertia"),
    ("inertia-nan", ["simulate", "{s}"], {"s": "[spacecraft]\ninertia = [nan, 4.33, 3.664]\n"}, 2, "inertia"),
    ("mass-zero", ["simulate", "{s}"], {"s": "[spacecraft]\nmass = 0.0\n"}, 2, "mass"),
    ("mass-negative", ["simulate", "{s}"], {"s": "[spacecraft]\nmass = -1.0\n"}, 2, "mass"),
    ("mass-inf", ["simulate", "{s}"], {"s": "[spacecraft]\nmass = inf\n"}, 2, "mass"),
    ("q-not-unit", ["simulate", "{s}"], {"s": "[initial]\nq = [1.0, 1.0, 0.0, 0.0]\n"}, 2, "initial.q"),
    ("q-short", ["simulate", "{s}"], {"s": "[initial]\nq = [1.0, 0.0, 0.0]\n"}, 2, "initial.q"),
    ("kp-string", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pd+"\nkp = "1"\n'}, 2, "kp"),
    ("kp-bool", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pd+"\nkp = true\n'}, 2, "kp"),
    ("kp-negative", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pd+"\nkp = -1.0\n'}, 2, "kp"),
    ("kp-nan", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pd+"\nkp = nan\n'}, 2, "kp"),
    ("unknown-law", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pid"\n'}, 2, "controller.law"),
    ("unknown-key", ["simulate", "{s}"], {"s": '[controller]\nlaw = "pd+"\nki = 1.0\n'}, 2, "controller.ki"),
    ("t-final-negative", ["simulate", "{s}"], {"s": "[simulation]\nt_final = -5.0\n"}, 2, "t_final"),
    ("dt-string", ["simulate", "{s}"], {"s": '[simulation]\ndt = "0.01"\n'}, 2, "dt"),
    ("max-steps-string", ["simulate", "{s}"], {"s": '[simulation]\nmax_steps = "many"\n'}, 2, "max_steps"),
    ("max-steps-zero", ["simulate", "{s}"], {"s": "[simulation]\nmax_steps = 0\n"}, 2, "max_steps"),
    # budgets: refused before any run, naming the key
    ("t-final-1e9", ["simulate", "{s}"], {"s": "[simulation]\nt_final = 1e9\n"}, 2, "max_steps"),
    ("dt-1e-12", ["simulate", "{s}"], {"s": '[simulation]\nt_final = 30.0\ndt = 1e-12\nsolver = "RK4"\n'}, 2, "max_steps"),
    ("t-final-1e9-campaign", ["campaign", "{s}", "--out", "{out}/c.npz"], {"s": "[simulation]\nt_final = 1e9\n"}, 2,
     "max_steps"),
    ("t-final-1e9-report", ["report", "{s}", "--out", "{out}/r"], {"s": "[simulation]\nt_final = 1e9\n"}, 2, "max_steps"),
    ("t-final-1e9-check", ["check", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[simulation]\nt_final = 1e9\n'}, 2,
     "max_steps"),
    ("t-final-1e9-hybrid", ["simulate", "{s}"], {"s": '[controller]\nlaw = "hybrid-pd+"\n[simulation]\nt_final = 1e9\n'},
     2, "max_steps"),
    ("t-final-1e9-relative-orbit", ["simulate", "{s}"], {"s": 'kind = "relative-orbit"\n[simulation]\nt_final = 1e9\n'},
     2, "max_steps"),
    ("t-final-1e9-synchronization", ["simulate", "{s}"], {"s": 'kind = "synchronization"\n[simulation]\nt_final = 1e9\n'},
     2, "max_steps"),
    ("dt-1e-12-formation", ["simulate", "{s}"], {"s": 'kind = "formation"\n[simulation]\ndt = 1e-12\nt_final = 1.0\n'},
     2, "max_steps"),
    ("t-final-1e9-pointing", ["simulate", "{s}"], {"s": 'kind = "pointing"\n[simulation]\nt_final = 1e9\n'}, 2,
     "max_steps"),
    ("t-final-1e9-reconfiguration", ["simulate", "{s}"], {"s": 'kind = "reconfiguration"\n[simulation]\nt_final = 1e9\n'},
     2, "max_steps"),
    ("translational-budget", ["campaign", "{s}", "--out", "{out}/c.npz"],
     {"s": '[campaign]\nruns = 4\n[translational]\nt_final = 1e9\n'}, 2, "max_steps"),
    # runtime failures: one line, exit 1, what to change
    ("w-1e200", ["simulate", "{s}"], {"s": "[initial]\nw = [1e200, 0.0, 0.0]\n" + _T}, 1, "reduce"),
    ("w-1e200-rk4", ["simulate", "{s}"], {"s": '[initial]\nw = [1e200, 0.0, 0.0]\n[simulation]\nt_final = 0.5\nsolver = "RK4"\n'},
     1, "dt"),
    ("disturbance-1e308", ["simulate", "{s}"], {"s": "[disturbance]\nconstant = [1e308, 1e308, 0.0]\n" + _T}, 1,
     "disturbance"),
    ("exp-gain-overflow", ["simulate", "{s}"],
     {"s": '[controller]\nlaw = "pd+exp"\nk1 = 1e3\nk2 = 1e3\n[initial]\nw = [1.0, 0.0, 0.0]\n' + _T}, 1, "gains"),
    ("lp-1e9", ["simulate", "{s}"],
     {"s": '[controller]\nlaw = "output-feedback"\nlp = 1e9\nq_e0 = [1.0, 0.0, 0.0, 0.0]\n[initial]\n'
           'q = [0.0, 1.0, 0.0, 0.0]\n' + _T}, 1, "reduce the gains"),
    ("kp-1e300-campaign", ["campaign", "{s}", "--runs", "4", "--out", "{out}/c.npz"],
     {"s": '[controller]\nlaw = "pd+"\nkp = 1e300\nkd = 1e300\n[initial]\nq = [0.0, 1.0, 0.0, 0.0]\n'
           '[simulation]\nt_final = 0.5\nsolver = "RK4"\n[campaign]\nq = "initial"\nw = "initial"\n'}, 1, "dt"),
    ("rho-1e300", ["simulate", "{s}"],
     {"s": 'kind = "relative-orbit"\n[follower]\nrho = [1e300, 0.0, 0.0]\n[simulation]\nt_final = 10.0\n'}, 1,
     "initial state"),
    # campaigns
    ("campaign-bad-initial", ["campaign", "{s}", "--out", "{out}/c.npz"],
     {"s": '[initial]\nq = [2.0, 0.0, 0.0, 0.0]\n[campaign]\nq = "initial"\nw = "initial"\n'}, 2, "initial.q"),
    ("campaign-initial-string", ["campaign", "{s}", "--out", "{out}/c.npz"],
     {"s": '[initial]\nw = "fast"\n[campaign]\nq = "initial"\nw = "initial"\n'}, 2, "initial.w"),
    ("campaign-runs-string", ["campaign", "{s}", "--out", "{out}/c.npz"], {"s": '[campaign]\nruns = "10"\n'}, 2,
     "campaign.runs"),
    ("campaign-runs-memory", ["campaign", "{s}", "--out", "{out}/c.npz"], {"s": '[campaign]\nruns = 10000000000\n'}, 2,
     "campaign.runs"),
    ("campaign-runs-zero-option", ["campaign", "--runs", "0", "--out", "{out}/c.npz"], {}, 2, "--runs"),
    ("campaign-workers-zero", ["campaign", "--workers", "0", "--out", "{out}/c.npz"], {}, 2, "--workers"),
    ("campaign-seed-negative", ["campaign", "--seed", "-1", "--out", "{out}/c.npz"], {}, 2, "--seed"),
    ("campaign-runs-text", ["campaign", "--runs", "many"], {}, 2, "--runs"),
    ("campaign-kind", ["campaign", "{s}", "--out", "{out}/c.npz"], {"s": 'kind = "pointing"\n'}, 2, "kind"),
    ("campaign-scheduler-notaurl", ["campaign", "--scheduler", "notaurl", "--runs", "4", "--out", "{out}/c.npz"], {}, 2,
     "--scheduler"),
    ("campaign-out-under-file", ["campaign", "--runs", "4", "--out", "{s}/c.npz"], {"s": "x = 1\n"}, 2, "--out"),
    ("campaign-out-directory", ["campaign", "--runs", "4", "--out", "{out}"], {}, 2, "--out"),
    ("campaign-out-empty", ["campaign", "--runs", "4", "--out", ""], {}, 2, "--out"),
    # report
    ("report-out-is-file", ["report", "--out", "{s}"], {"s": "x = 1\n"}, 2, "--out"),
    ("report-out-under-file", ["report", "--out", "{s}/r"], {"s": "x = 1\n"}, 2, "--out"),
    ("report-bad-scenario", ["report", "{s}", "--out", "{out}/r"], {"s": '[controller]\nlaw = "pid"\n'}, 2,
     "controller.law"),
    ("report-kind-list", ["report", "{s}", "--out", "{out}/r"], {"s": 'kind = ["formation"]\n'}, 2, "kind"),
    # select
    ("select-t-final-negative", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--t-final", "-5"], {}, 2, "--t-final"),
    ("select-t-final-nan", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--t-final", "nan"], {}, 2, "--t-final"),
    ("select-rollout-budget", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--method", "rollout", "--t-final", "1e9"],
     {}, 2, "--t-final"),
    ("select-q0-short", ["select", "--q0", "1,0,0", "--w0", "0,0,0"], {}, 2, "--q0"),
    ("select-q0-text", ["select", "--q0", "a,b,c,d", "--w0", "0,0,0"], {}, 2, "--q0"),
    ("select-q0-not-unit", ["select", "--q0", "1,1,0,0", "--w0", "0,0,0"], {}, 2, "q"),
    ("select-w0-inf", ["select", "--q0", "1,0,0,0", "--w0", "inf,0,0"], {}, 2, "w"),
    ("select-inertia-triangle", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--inertia", "1,1,5"], {}, 2, "--inertia"),
    ("select-inertia-count", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--inertia", "1,2"], {}, 2, "--inertia"),
    ("select-kp-negative", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--kp", "-1"], {}, 2, "--kp"),
    ("select-kd-zero", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--kd", "0"], {}, 2, "--kd"),
    ("select-method", ["select", "--q0", "1,0,0,0", "--w0", "0,0,0", "--method", "best"], {}, 2, "--method"),
    ("select-missing-q0", ["select", "--w0", "0,0,0"], {}, 2, "--q0"),
    # reproduce
    ("reproduce-unknown", ["reproduce", "table-9.9"], {}, 2, "study"),
    ("reproduce-list-unknown", ["reproduce", "--list", "table-9.9"], {}, 2, "study"),
    ("reproduce-nothing", ["reproduce"], {}, 2, "--list"),
    # tune
    ("tune-no-section", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n'}, 2, "tune"),
    ("tune-no-controller", ["tune", "{s}"], {"s": '[tune]\nvary = { kp = [0.1, 1.0] }\n'}, 2, "controller"),
    ("tune-unknown-key", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[tune]\nvary = { kp = [0.1, 1.0] }\n'
                                                 'foo = 1\n'}, 2, "tune.foo"),
    ("tune-vary-not-a-gain", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[tune]\nvary = { kq = [0.1, 1.0] }\n'},
     2, "tune.vary.kq"),
    ("tune-range-reversed", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[tune]\nvary = { kp = [1.0, 0.1] }\n'},
     2, "tune.vary.kp"),
    ("tune-range-text", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[tune]\nvary = { kp = ["0.1", 1.0] }\n'},
     2, "tune.vary.kp[0]"),
    ("tune-objective-unknown", ["tune", "{s}"], {"s": '[controller]\nlaw = "pd+"\n[tune]\nvary = { kp = [0.1, 1.0] }\n'
                                                       'objectives = ["speed"]\n'}, 2, "tune.objectives[0]"),
    ("tune-no-theorem", ["tune", "{s}"], {"s": '[controller]\nlaw = "supervisor"\n[tune]\nvary = { kp = [0.1, 1.0] }\n'},
     2, "controller.law"),
    ("tune-grid-option", ["tune", str(EXAMPLES / "tune_pd_plus.toml"), "--grid", "1"], {}, 2, "--grid"),
    ("tune-out-under-file", ["tune", str(EXAMPLES / "tune_pd_plus.toml"), "--out", "{s}/x"], {"s": "x = 1\n"}, 2,
     "--out"),
    # init
    ("init-unknown-kind", ["init", "orbitz"], {}, 2, "KIND"),
    ("init-unknown-law", ["init", "attitude", "--law", "pd-"], {}, 2, "--law"),
    ("init-no-overwrite", ["init", "attitude", "--out", "{s}"], {"s": "x = 1\n"}, 2, "--out"),
    # the command line itself
    ("unknown-command", ["simulat"], {}, 2, "simulat"),
    ("unknown-option", ["simulate", "--fast", "{s}"], {"s": "x = 1\n"}, 2, "--fast"),
    ("simulate-no-file", ["simulate"], {}, 2, "FILE"),
    ("check-no-file", ["check"], {}, 2, "FILE"),
]


def all_cases():
    return NAMED + structure_cases() + leaf_cases()
