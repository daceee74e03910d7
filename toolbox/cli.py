"""The ``toolbox`` command line.

Every command imports its heavy dependencies (NumPy, SciPy, Numba, CasADi,
cvxpy, Dask) inside its body, so ``toolbox --help`` starts in well under a
second.  A user mistake prints one line on stderr and exits with code 2.
"""

from __future__ import annotations

import json
import sys

import click

from .jsonable import jsonable as _jsonable

EXIT_USAGE = 2
EXIT_RUNTIME = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, the shell's code for a run stopped by Ctrl-C


def _one_line(text: str) -> str:
    """The message on one line (a multi-line message is joined with ' | ')."""
    return " | ".join(part.strip() for part in str(text).strip().splitlines() if part.strip()) or "(no message)"


def _fail(message: str, code: int):
    click.echo(f"error: {_one_line(message)}", err=True)
    sys.exit(code)


class _Interrupted(Exception):
    """Ctrl-C inside a command (click would print a blank line of its own for a KeyboardInterrupt)."""


class _OneLineGroup(click.Group):
    """Click group whose errors print one line on stderr: usage mistakes and ToolboxInputErrors exit 2,
    runtime failures (SimulationError, an unreachable scheduler) exit 1, Ctrl-C exits 130.  Any
    other exception is one line naming its type, exit 1; ``toolbox --debug ...`` shows tracebacks."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            raise _Interrupted() from None

    def main(self, args=None, prog_name=None, **extra):
        import warnings

        from .errors import RunError, SimulationError, ToolboxInputError

        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv[: next((i for i, a in enumerate(argv) if not a.startswith("-")), len(argv))]
        if not debug:  # overflow and invalid-value warnings would add lines; the failure itself is reported
            warnings.simplefilter("ignore", RuntimeWarning)
        try:
            rv = super().main(args=argv, prog_name=prog_name, standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except (_Interrupted, KeyboardInterrupt, click.Abort):
            if args is None:  # the command's own process: exit without the interpreter's final collection,
                import gc  # which over the compiled kernels took 0.3-0.4 s of the stop (0.04 s frozen)

                gc.freeze()
            _fail("interrupted; nothing was written", EXIT_INTERRUPTED)
        except click.UsageError as exc:
            _fail(exc.format_message(), EXIT_USAGE)
        except click.ClickException as exc:
            _fail(exc.format_message(), exc.exit_code)
        except ToolboxInputError as exc:
            if debug:
                raise
            _fail(str(exc), EXIT_USAGE)
        except RunError as exc:
            if debug:
                raise
            text = str(exc)
            if isinstance(exc, SimulationError) and "reduce" not in text and "raise" not in text:
                text += "; reduce [simulation] dt, the gains or the initial rates"
            _fail(text, EXIT_RUNTIME)
        except MemoryError:
            if debug:
                raise
            _fail("out of memory; reduce [simulation] t_final, raise dt or lower the runs", EXIT_RUNTIME)
        except Exception as exc:  # a bug, not a user mistake: one line unless --debug asks for the traceback
            if debug:
                raise
            _fail(f"internal {type(exc).__name__}: {exc} (toolbox --debug ... shows the traceback)", EXIT_RUNTIME)
        if isinstance(rv, int) and rv:
            sys.exit(rv)


def _echo_json(obj) -> None:
    click.echo(json.dumps(_jsonable(obj), indent=2))


@click.group(cls=_OneLineGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="spacecraft-formation-toolbox")
@click.option("--debug", is_flag=True, help="Show Python tracebacks and warnings instead of one-line errors.")
def main(debug):
    """Attitude control and leader-follower spacecraft formations (Schlanbusch's thesis).

    Pick a law and gains in a scenario file, simulate it, check it against the
    proofs, and reproduce the thesis's tables.
    """


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def simulate(file, as_json):
    """Simulate the scenario in FILE and print its summary (functionals (2.124) and final state)."""
    from .scenario import parse_toml, simulate_any

    raw = parse_toml(file)
    summary = simulate_any(raw, source=file)
    if as_json:
        _echo_json(summary)
        return
    from .report import format_table

    click.echo(f"scenario: {raw.get('name', file)} (kind {raw.get('kind', 'attitude')})")
    click.echo(format_table(["quantity", "value"], [(k, _pretty(v)) for k, v in summary.items()]))


def _pretty(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(f"{x:+.6g}" for x in v) + "]"
    if isinstance(v, dict):
        return ", ".join(f"{k}={_pretty(x)}" for k, x in v.items())
    return str(v)


@main.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", default="out/report", show_default=True, type=click.Path(file_okay=False),
              help="Directory for report.html, report.md and the figures.")
def report(file, out_dir):
    """Write the design report (HTML + Markdown with figures) for FILE or the embedded default."""
    from .io import check_out_dir
    from .report import write_report

    check_out_dir(out_dir, "--out")  # before any computation
    paths = write_report(file, out_dir)
    for p in paths:
        click.echo(f"wrote {p}")


@main.command()
@click.argument("study_id", required=False)
@click.option("--list", "list_ids", is_flag=True, help="List the study IDs.")
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
@click.option("--quick", is_flag=True, help="Smaller sample sizes (seeds, runs) for a fast look.")
def reproduce(study_id, list_ids, as_json, quick):
    """Reproduce a thesis table or figure: thesis value beside ours, with the relative difference."""
    from .reproduce import STUDIES, format_rows, run_study

    if list_ids or study_id is None:
        if study_id is None and not list_ids:
            raise click.UsageError("give a study ID or --list")
        if study_id is not None and study_id not in STUDIES:
            from .errors import ToolboxInputError

            raise ToolboxInputError("study", f"unknown study {study_id!r}; see `toolbox reproduce --list`")
        for sid, (module, title) in STUDIES.items():
            if study_id is None or sid == study_id:  # --list ID lists that study only
                click.echo(f"{sid:<20} {title}")
        return
    result = run_study(study_id, quick=quick)
    if as_json:
        _echo_json(result)
    else:
        click.echo(format_rows(result))


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--tight", is_flag=True, help="Also certify numerically (CasADi/IPOPT, cvxpy) over the operating region.")
@click.option("--json", "as_json", is_flag=True, help="Print the verdict as one JSON object.")
def check(file, tight, as_json):
    """Check the scenario's gains against the conditions of its law's theorem (Appendix B).

    Also checks that the verdict covers the scenario (initial state inside the proof's region,
    torque bound below torque_limit) and advises which gain to move.  Exit code 0 when the
    conditions hold and cover the scenario, 1 when they do not, 2 for input errors.
    """
    from .conditions import check_from_scenario
    from .scenario import parse_toml

    verdict = check_from_scenario(parse_toml(file), tight=tight)
    if as_json:
        _echo_json(verdict.to_dict())
    else:
        click.echo(str(verdict))
    # 0: the conditions hold and cover the scenario; 1: they do not (2: input errors, raised above)
    return 0 if verdict.passed else 1


@main.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option("--runs", type=int, help="Number of runs (overrides [campaign] runs).")
@click.option("--seed", type=int, help="Seed (overrides [campaign] seed).")
@click.option("--workers", type=int, help="Threads in-process, or Dask workers with --dask.")
@click.option("--dask", "use_dask", is_flag=True, help="Run on an embedded Dask LocalCluster.")
@click.option("--scheduler", help="Run on an existing Dask cluster, e.g. tcp://host:8786.")
@click.option("--out", "out_path", default="out/campaign.npz", show_default=True, type=click.Path(dir_okay=False),
              help="Per-run results (NPZ) with their provenance.")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False),
              help="Also write histograms and error-angle percentile bands (PNG) into this directory.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def campaign(file, runs, seed, workers, use_dask, scheduler, out_path, plot_dir, as_json):
    """Run a Monte Carlo campaign: FILE's [campaign] section, or the embedded default."""
    import copy
    from pathlib import Path

    from .batch import DEFAULT_CAMPAIGN, CampaignSpec, run_campaign
    from .errors import ToolboxInputError
    from .io import check_out_path
    from .scenario import parse_toml

    check_out_path(out_path, "--out")  # before any computation: the file written is exactly --out
    raw = parse_toml(file) if file else copy.deepcopy(DEFAULT_CAMPAIGN)
    for name, value in (("runs", runs), ("seed", seed), ("workers", workers)):
        if value is not None and value < (0 if name == "seed" else 1):
            raise ToolboxInputError(f"--{name}", f"must be {'>= 0' if name == 'seed' else '>= 1'}, got {value}")
    spec = CampaignSpec.from_dict(raw)
    res = run_campaign(spec, runs=runs, seed=seed, workers=workers, dask=use_dask, scheduler=scheduler,
                       progress=None if not as_json else False)
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    res.save(out_path)  # atomic: an interrupted save leaves the previous file
    out = res.to_json_dict()
    out["saved"] = str(out_path)
    if plot_dir is not None:
        from .plots.campaign import write_campaign_figures

        out["figures"] = [str(p) for p in write_campaign_figures(res, plot_dir)]
    if as_json:
        _echo_json(out)
        return
    from .report import format_table

    click.echo(f"{out['runs']} runs in {out['wall_s']:.2f} s ({out['runs_per_s']:.0f} runs/s; start-up "
               f"{out['startup_s']:.2f} s), seed {out['seed']}")
    rows = []
    for name, v in out["variants"].items():
        for f in ("J_p", "J_q", "J_w", "peak_torque", "peak_torque_axis", "settling_time"):
            if f not in v:
                continue
            st = v[f]
            rows.append((name, f, f"{st['mean']:.4g}", f"{st['p5']:.4g}", f"{st['p50']:.4g}", f"{st['p95']:.4g}",
                         f"{st['max']:.4g}"))
    click.echo(format_table(["variant", "quantity", "mean", "p5", "median", "p95", "max"], rows))
    for pair, w in out.get("win_rates", {}).items():
        click.echo(f"{pair}: " + ", ".join(f"{f} {100 * x['a_wins']:.1f}% / {100 * x['b_wins']:.1f}%"
                                           for f, x in w.items()))
    if "selector" in out:
        click.echo(f"equilibrium rule vs exact rollouts: {_pretty(out['selector'])}")
    click.echo(f"per-run results: {out_path}")
    for p in out.get("figures", []):
        click.echo(f"wrote {p}")


@main.command()
@click.argument("kind")
@click.option("--law", help="An attitude law (kind attitude): pd+, sliding, hybrid-pd+, ...")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), help="File to write (never overwritten).")
def init(kind, law, out_path):
    """Write a commented template scenario for KIND (and LAW), built from the examples."""
    from .templates import write_template

    click.echo(f"wrote {write_template(kind, law, out_path)}")


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--grid", type=int, help="Points per varied gain (overrides [tune] grid).")
@click.option("--runs", type=int, help="Runs of [campaign] per gain point (overrides [tune] runs).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False),
              help="Directory for the feasibility map and the Pareto front (PNG) and tune.json.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def tune(file, grid, runs, out_dir, as_json):
    """Tune FILE's gains over its [tune] grid: certified by the theorem, scored by simulation.

    Every gain point of the answer satisfies the theorem's conditions, covers the scenario and
    meets the [tune] constraints; the answer is the Pareto front of the objectives.  Exit 0 when
    the box holds a certified point, 1 when it holds none, 2 for input errors.
    """
    from .errors import ToolboxInputError
    from .scenario import parse_toml
    from .tune import tune as run_tune

    for name, value in (("grid", grid), ("runs", runs)):
        if value is not None and value < (2 if name == "grid" else 1):
            raise ToolboxInputError(f"--{name}", f"must be >= {2 if name == 'grid' else 1}, got {value}")
    if out_dir:
        from .io import check_out_dir

        check_out_dir(out_dir, "--out")  # before any computation
    res = run_tune(parse_toml(file), grid=grid, runs=runs, progress=None if not as_json else False)
    out = res.to_json_dict()
    if out_dir:
        from pathlib import Path

        from .plots.tune import plot_feasibility_map, plot_pareto_front

        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        import matplotlib.pyplot as plt

        for name, fn in (("feasibility_map.png", plot_feasibility_map), ("pareto_front.png", plot_pareto_front)):
            plt.close(fn(res, d / name))
        from .io import atomic_write

        text = json.dumps(_jsonable(out), indent=2)
        atomic_write(d / "tune.json", lambda tmp: tmp.write_text(text))
        out["written"] = [str(d / n) for n in ("feasibility_map.png", "pareto_front.png", "tune.json")]
    if as_json:
        _echo_json(out)
        return 0 if res.pareto else 1
    from .report import format_table

    who = f"law {res.law}" if res.kind == "attitude" else res.law
    click.echo(f"Theorem {res.theorem}, {who}: {len(res.points)} gain points, {out['feasible_points']} "
               f"certified and covering the scenario, {out['candidates']} also within the constraints; "
               f"{res.evaluated} simulated x {res.runs} runs in {res.wall_s:.1f} s")
    if not res.pareto:
        click.echo(f"no certified gains in the box: {res.message}")
        return 1
    objs = list(res.spec.objectives)
    cols = list(res.names) + objs + [m for m in ("peak_torque_axis", "peak_force_axis", "settling_time")
                                     if m in res.metrics and m not in objs] + ["certified"]
    rows = [[f"{r['gains'][k]:.4g}" for k in res.names] + [f"{r[m]:.4g}" for m in cols[len(res.names):-1]]
            + [r["certified"]] for r in res.pareto]
    click.echo(format_table(cols, rows))
    b = res.best
    click.echo("best: " + ", ".join(f"{k} = {v:.6g}" for k, v in b["gains"].items()))
    for p in out.get("written", []):
        click.echo(f"wrote {p}")
    return 0


def _floats(text: str, name: str, n: int | None = None) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise click.BadParameter(f"must be comma-separated numbers, got {text!r}", param_hint=name) from None
    if n is not None and len(vals) != n:
        raise click.BadParameter(f"needs {n} comma-separated numbers, got {len(vals)}", param_hint=name)
    return vals


@main.command()
@click.option("--q0", required=True, help="Initial attitude ETA,E1,E2,E3 (unit, scalar first).")
@click.option("--w0", required=True, help="Initial angular velocity W1,W2,W3 [rad/s].")
@click.option("--method", default="shortest", show_default=True,
              type=click.Choice(["shortest", "statistical", "optimal", "energy", "rollout"]))
@click.option("--inertia", default="4.35,4.33,3.664", show_default=True,
              help="Principal moments J1,J2,J3 or 9 row-major entries [kg m^2].")
@click.option("--kp", default=1.0, show_default=True, type=float, help="PD+ proportional gain.")
@click.option("--kd", default=2.0, show_default=True, type=float, help="PD+ derivative gain.")
@click.option("--t-final", "t_final", default=30.0, show_default=True, type=float, help="Horizon [s].")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def select(q0, w0, method, inertia, kp, kd, t_final, as_json):
    """Choose the equilibrium (+1 or -1) for a PD+ manoeuvre (Chapter 5 rules)."""
    import numpy as np

    from .attitude.dynamics import RigidBody
    from .control.gains import PDPlusGains
    from .selection import select_equilibrium

    from .budget import DEFAULT_MAX_STEPS, check_steps
    from .errors import ToolboxInputError
    from .validate import positive

    t_final = positive(t_final, "--t-final")
    if method == "rollout":  # two PD+ rollouts at the RK4 step of 0.01 s
        check_steps(t_final, 0.01, DEFAULT_MAX_STEPS, field="--t-final", what="each rollout",
                    hint="reduce --t-final")
    J = _floats(inertia, "--inertia")
    if len(J) == 9:
        J = np.array(J).reshape(3, 3)
    elif len(J) != 3:
        raise click.BadParameter("needs 3 principal moments or 9 matrix entries", param_hint="--inertia")
    try:
        body, gains = RigidBody(J), PDPlusGains(kp, kd)
    except ToolboxInputError as exc:
        raise ToolboxInputError(f"--{exc.field.split('.')[-1].replace('_', '-')}", exc.problem) from None
    res = select_equilibrium(_floats(q0, "--q0", 4), _floats(w0, "--w0", 3), body, gains, method, t_final=t_final)
    out = {"method": method, "choice": res.choice, "rule": res.method, **dict(res.evidence)}
    if method == "rollout":
        out["P_plus"], out["P_minus"] = res.evidence["P_plus"], res.evidence["P_minus"]
    if as_json:
        _echo_json(out)
    else:
        click.echo(f"{method}: choose the {'positive' if res.choice > 0 else 'negative'} equilibrium ({res.choice:+d})")
        for k, v in res.evidence.items():
            click.echo(f"  {k} = {v}")


if __name__ == "__main__":  # pragma: no cover
    main()
