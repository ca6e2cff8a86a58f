"""``poempel experiments`` (Table I and figures) and ``poempel evaluate`` (the variant sweep)."""
from __future__ import annotations

from pathlib import Path

import click

from poempel_cad.cli import OUTPUT_DIR
from poempel_sim.progress import Progress


#: Rows a model other than the MuJoCo scene leaves out unless ``--rows`` names them, and why.
#: The 1-D model cannot teach the firm plug (level F) of Table I's force row: its ridge jumps past
#: the target groove, so the operator never seats it (docs/experiments.md, "The quick 1-D model").
SCENE_ONLY_BY_DEFAULT = {
    "force": "not run on model {model}: it cannot teach the firm plug; --rows force tries",
    "power_plug": "needs the MuJoCo scene (model {model})",
}


def _parse_rows(text: str | None, model_name: str) -> tuple:
    """The experiments to run: ``None`` is every row the model can run (on the 1-D model not the
    force row, whose firm plug it cannot teach, nor the power plug, which needs the MuJoCo
    scene); otherwise a comma-separated subset of :data:`.protocol.EXPERIMENTS`."""
    from .protocol import EXPERIMENTS
    if text is None:
        return tuple(e for e in EXPERIMENTS if model_name == "mujoco" or e not in SCENE_ONLY_BY_DEFAULT)
    rows = [r.strip() for r in text.split(",") if r.strip()]
    bad = [r for r in rows if r not in EXPERIMENTS]
    if not rows or bad:
        raise ValueError(f"--rows {text!r} is invalid; give a comma-separated subset of {','.join(EXPERIMENTS)}")
    if "power_plug" in rows and model_name != "mujoco":
        raise ValueError(f"the power_plug row needs the MuJoCo scene, not model {model_name}; use --model mujoco")
    return tuple(e for e in EXPERIMENTS if e in rows)


def _row_notes(todo: tuple, model_name: str) -> dict:
    """Why each row of Table I outside ``todo`` is empty: left out by ``--rows``, or, on a model
    other than the scene, one it cannot run (the power plug) or leaves out by default (the force
    row)."""
    from .protocol import EXPERIMENTS
    notes = {e: "not run (--rows)" for e in EXPERIMENTS if e not in todo}
    if model_name != "mujoco":
        defaulted = tuple(todo) == _parse_rows(None, model_name)
        notes.update({e: why.format(model=model_name) for e, why in SCENE_ONLY_BY_DEFAULT.items()
                      if e not in todo and (e == "power_plug" or defaulted)})
    return notes


def _experiments_impl(config: str, out: str, model: str, seed: int, n_exec: int, n_demos: int,
                      quiet: bool, rows: str | None = None, method_specs=()) -> dict:
    """Table I and its figures into ``out``, published only once every experiment has run."""
    from . import protocol
    from .backends import resolve
    from .contenders import check_names, load
    from .table import staged_directory

    be = resolve(model)
    base = protocol.decode(config).code  # one-line ValueError on a bad configuration
    todo = _parse_rows(rows, be.name)
    contenders = [load(s) for s in method_specs]
    check_names(contenders)
    with staged_directory(out) as stage:
        paths = _run_and_write(base, be, stage, seed, n_exec, n_demos, quiet, todo, contenders)
    return {k: None if p is None else Path(out) / Path(p).relative_to(stage) for k, p in paths.items()}


def _run_and_write(base: str, be, out_dir: Path, seed: int, n_exec: int, n_demos: int,
                   quiet: bool, todo: tuple | None = None, contenders=()) -> dict:
    """Run the experiments ``todo`` of Table I (default: every row ``be`` can run) on backend ``be``,
    with the built-in methods and ``contenders``, and write the results into ``out_dir``."""
    from . import figures, protocol
    from .demomemo import DemonstrationMemo
    from .hyper import HYPER
    from .methods import METHODS
    from .metrics import summarize
    from .operator import write_demonstrations
    from .table import atomic_write_json, write_table1

    summaries, runs = {}, {}
    todo = _parse_rows(None, be.name) if todo is None else todo
    methods = METHODS + tuple(c.name for c in contenders)
    memo = DemonstrationMemo()  # replay's demonstrations are the force row's soft ones
    with Progress(len(todo), "experiments", enabled=not quiet) as bar:
        for e in todo:
            bar.note(e)
            r = protocol.run_experiment(e, protocol.table_config(e, base), seed, be.run_fn, be.target_fn,
                                        n_demos=n_demos, n_exec=n_exec, keep_traces=True,
                                        contenders=contenders, demo_memo=memo)
            runs[e] = r
            summaries[e] = {m: summarize(rows) for m, rows in r.rows.items()}
            atomic_write_json(out_dir / f"{e}_executions.json", {"rows": r.rows, "demo_success": r.extras["demo_success"],
                                                                 "demos_discarded": r.extras.get("demos_discarded", 0)})
            atomic_write_json(out_dir / f"{e}_traces.json", {"traces": r.traces,
                                                             "conditioned": r.extras.get("conditioned")})
            write_demonstrations(r.demos, out_dir / "demos" / e)
            bar.update(1, e)
    from dataclasses import asdict

    from .backends import SCENE_CONTROLLER, SCENE_FORCE_NOISE_N, SCENE_K_TRANS_N_PER_M
    from .operator import OperatorParams
    from .sources import code_version
    from .sweep import RESULT_MODULES
    meta = {"model": be.name, "config": base, "seed": seed, "n_exec": n_exec, "n_demos": n_demos,
            "code_version": code_version(RESULT_MODULES),
            "hyper_parameters": HYPER.__dict__, "operator": asdict(OperatorParams()),
            "scene": {"controller": SCENE_CONTROLLER, "k_trans_n_per_m": SCENE_K_TRANS_N_PER_M,
                      "force_noise_n": SCENE_FORCE_NOISE_N},
            "demos_discarded": {e: r.extras.get("demos_discarded", 0) for e, r in runs.items()},
            "setups": {e: {"train": [list(x) for x in protocol.design(e, protocol.table_config(e, base), n_demos).train],
                           "test": list(protocol.design(e, protocol.table_config(e, base), n_demos).test)}
                       for e in todo}}
    if contenders:
        meta["contenders"] = [c.name for c in contenders]
    notes = _row_notes(todo, be.name)
    paths = write_table1(summaries, out_dir, meta, methods=methods, notes=notes)
    paths["details"] = write_details(summaries, runs, out_dir / "table1_details.md", methods)
    if "force" in runs:
        tgt = be.target_fn(protocol.table_config("force", base))
        paths["fig_conditioned"] = figures.conditioned_distributions(runs["force"].extras, tgt.axis,
                                                                     out_dir / "fig_conditioned_distributions.png",
                                                                     entry=tgt.entry_m)
        paths["fig_force"] = figures.force_with_events(runs["force"].traces, tgt.axis,
                                                       out_dir / "fig_force_events.png")
    if "position" in runs:
        paths["fig_position"] = figures.position_with_events(runs["position"].traces,
                                                             out_dir / "fig_position_replanning.png")
    return paths


def write_details(summaries: dict, runs: dict, path, methods=None) -> Path:
    """Peak forces, replanning events and demonstrations per experiment and method (Markdown);
    ``methods`` (default the built-in five) orders the rows."""
    from . import protocol
    from .methods import METHODS
    from .table import atomic_write_text
    lines = ["| Experiment | Method | successes | of them clicked during the hold | position error cm (mean ± std) "
             "| peak force N (mean / max) | replanning events (mean) |", "|---|---|---|---|---|---|---|"]
    for e, per in summaries.items():
        for m in METHODS if methods is None else methods:
            s = per.get(m)
            if not s:
                continue
            diverged = f" ({s['n_diverged']} diverged)" if s.get("n_diverged") else ""
            lines.append(f"| {protocol.EXPERIMENT_TITLES[e]} | {m} | {s['n_success']}/{s['n']}{diverged} | "
                         f"{s.get('n_seated_in_hold', 0)} | "
                         f"{s['position_error_cm_mean']:.3f} ± {s['position_error_cm_std']:.3f} | "
                         f"{s['peak_force_n_mean']:.1f} / {s['peak_force_n_max']:.1f} | {s['n_replans_mean']:.1f} |")
    lines.append("")
    for e, r in runs.items():
        for m in ("CIC", "DMP"):
            rows = [x for x in r.rows.get(m, []) if "drawn_demo_config" in x]
            if not rows:
                continue
            match = [x for x in rows if x["drawn_demo_config"] == x["config"]]
            other = [x for x in rows if x["drawn_demo_config"] != x["config"]]
            lines.append(f"- {protocol.EXPERIMENT_TITLES[e]}, {m}: seated {sum(x['success'] for x in match)}/"
                         f"{len(match)} with a demonstration of the test setup drawn, "
                         f"{sum(x['success'] for x in other)}/{len(other)} with one of another setup.")
    for e, r in runs.items():
        peaks = [d.episode.peak_force_n for d in r.demos]
        lines.append(f"- {protocol.EXPERIMENT_TITLES[e]}: {len(r.demos)} demonstrations kept (all seated in the "
                     f"target groove), {r.extras.get('demos_discarded', 0)} discarded attempts; demonstration "
                     f"peak force {min(peaks):.1f}–{max(peaks):.1f} N.")
    return atomic_write_text(path, "\n".join(lines) + "\n")


class Interrupted(click.ClickException):
    """Ctrl-C or SIGTERM during a long run: one line saying what was kept, with the exit status a
    shell gives for the signal (130 for Ctrl-C, 143 for SIGTERM)."""

    def __init__(self, stop: KeyboardInterrupt, kept: str):
        from poempel_sim.signals import Terminated, exit_status
        super().__init__(f"{'terminated (SIGTERM)' if isinstance(stop, Terminated) else 'interrupted'}: {kept}")
        self.exit_code = exit_status(stop)


@click.command("experiments")
@click.option("--config", default="3A0077", show_default=True,
              help="Base configuration of Table I (soft plug, vertical).")
@click.option("--out", default="results_out/experiments", show_default=True, type=OUTPUT_DIR)
@click.option("--model", type=click.Choice(["auto", "mujoco", "toy1d"]), default="auto", show_default=True,
              help="Episode model: the MuJoCo scene, the quick 1-D model, or the scene when available.")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0))
@click.option("--executions", "n_exec", default=7, show_default=True, type=click.IntRange(1))
@click.option("--demos", "n_demos", default=7, show_default=True, type=click.IntRange(2))
@click.option("--rows", default=None, metavar="LIST",
              help="Comma-separated experiments to run (replay,force,position,power_plug); default every "
                   "row the model can run (on toy1d: replay,position).")
@click.option("--method", "method_specs", multiple=True, metavar="NAME=MODULE:FUNCTION",
              help="Add your own method as a column: FUNCTION(demos) returns draw(rng) -> policy "
                   "(MODULE may be a path/file.py; see docs/experiments.md). Repeatable.")
@click.option("--seeds", "seed_spec", default=None, metavar="LIST",
              help="Run the table at each of these seeds (e.g. 2000-2023 or 0,1,2), each into OUT/seed<N>/, "
                   "and summarize them in OUT/seeds_summary.md (.json, .png). Instead of --seed.")
@click.option("--workers", type=click.IntRange(1), default=None,
              help="With --seeds: local worker processes (default: CPU count).")
@click.option("--quiet", is_flag=True, help="No progress output.")
@click.pass_context
def experiments_cmd(ctx, config, out, model, seed, n_exec, n_demos, rows, method_specs, seed_spec, workers, quiet):
    """Run the experiments of Table I; write the table (Markdown, CSV, JSON) and the figures (PNG)."""
    from poempel_sim.episode_types import SimulationDiverged
    from .contenders import ContenderError
    from .operator import DemonstrationError
    from .pool import WorkerLost
    unwritten = "no table written" if seed_spec is None else \
        "no summary written (the seeds already done stay in their seed<N> folders)"
    try:
        if seed_spec is None:
            if workers is not None:
                raise ValueError("--workers runs seeds in parallel; give it with --seeds")
            paths = _experiments_impl(config, out, model, seed, n_exec, n_demos, quiet, rows, method_specs)
        else:
            paths = _seeds_impl(ctx, config, out, model, seed_spec, n_exec, n_demos, rows, method_specs, workers,
                                quiet)
    except ValueError as e:
        raise click.ClickException(str(e)) from None
    except ContenderError as e:
        raise click.ClickException(f"{e}; {unwritten}") from None
    except WorkerLost as e:
        raise click.ClickException(f"{e}; {unwritten}") from None
    except (DemonstrationError, SimulationDiverged) as e:
        hint = " (the 1-D model cannot teach every setup; use --model mujoco)" if model == "toy1d" else ""
        raise click.ClickException(f"{e}{hint}; {unwritten}") from None
    click.echo(Path(paths["md"]).read_text())
    for k, p in paths.items():
        if p is not None:
            click.echo(f"wrote {p}")


def _seeds_impl(ctx, config, out, model, seed_spec, n_exec, n_demos, rows, method_specs, workers, quiet) -> dict:
    """``--seeds``: the table at every seed, then the summary (:mod:`.seeds`)."""
    from . import protocol
    from .backends import resolve
    from .seeds import parse_seeds, run_seeds
    if ctx.get_parameter_source("seed") is not click.core.ParameterSource.DEFAULT:
        raise ValueError("give --seed or --seeds, not both")
    seeds = parse_seeds(seed_spec)
    be = resolve(model)
    base = protocol.decode(config).code
    _parse_rows(rows, be.name)
    finished = [0]

    def progress(done, total, text):
        finished[0] = done
        bar.update(1, text)

    with Progress(len(seeds), "experiments --seeds", enabled=not quiet) as bar:
        try:
            return run_seeds(base, out, model, seeds, n_exec, n_demos, rows, method_specs, workers, progress)
        except KeyboardInterrupt as stop:
            bar.close()
            raise Interrupted(stop, f"{finished[0]} of {len(seeds)} seeds are done in {out}; run the same "
                                    "command again to run the others") from None


@click.command("evaluate")
@click.option("--variants", "spec", default="all", show_default=True,
              help="'all' (64 documented variants), a FILE of configurations, or a PATTERN "
                   "(e.g. 3A00?? with ? wildcards, or a regular expression over 'all').")
@click.option("--workers", type=click.IntRange(1), default=None, help="Local worker processes (default: CPU count).")
@click.option("--scheduler", default=None, help="Address of a Dask distributed scheduler (tcp://host:8786).")
@click.option("--out", default="results_out/evaluate", show_default=True, type=OUTPUT_DIR)
@click.option("--model", type=click.Choice(["auto", "mujoco", "toy1d"]), default="auto", show_default=True)
@click.option("--seeds", default="0", show_default=True,
              help="Experiment seeds: comma-separated, with ranges (0,1,2 or 0-9).")
@click.option("--executions", "n_exec", default=7, show_default=True, type=click.IntRange(1))
@click.option("--demos", "n_demos", default=7, show_default=True, type=click.IntRange(2))
@click.option("--controller", type=click.Choice(["cartesian", "fast"]), default="cartesian", show_default=True,
              help="Scene controller: the Python Cartesian impedance, or the in-MuJoCo spring-damper "
                   "(about 1.6x faster on the scene, no null-space term).")
@click.option("--method", "method_specs", multiple=True, metavar="NAME=MODULE:FUNCTION",
              help="Add your own method (as for `poempel experiments --method`). Repeatable.")
@click.option("--quiet", is_flag=True)
def evaluate_cmd(spec, workers, scheduler, out, model, seeds, n_exec, n_demos, controller, method_specs, quiet):
    """Run the adaptation experiments on every selected variant (resumable, parallel)."""
    from .backends import resolve
    from .contenders import ContenderError, check_names, load
    from .pool import WorkerLost
    from .seeds import parse_seeds
    from .sweep import SweepSettings, TaskFailed, run_sweep, select_variants
    from .table import atomic_write_text
    try:
        variants = select_variants(spec)
        seed_list = parse_seeds(seeds)
        be = resolve(model, controller=controller)
        contenders = [load(s) for s in method_specs]
        check_names(contenders)
    except ValueError as e:
        raise click.ClickException(str(e)) from None
    bar = Progress(1, "evaluate", enabled=not quiet)

    finished = [0, None]

    def progress(done, total, text, fraction):
        finished[:] = [done, total]
        bar.total = total
        bar.update(1, text, fraction)

    try:
        res = run_sweep(variants, out, be.run_fn, be.target_fn, seeds=seed_list, workers=workers,
                        scheduler=scheduler, settings=SweepSettings(n_demos=n_demos, n_exec=n_exec),
                        progress=progress, contenders=contenders)
    except KeyboardInterrupt as stop:
        bar.close()
        of = f" of {finished[1]}" if finished[1] else ""
        raise Interrupted(stop, f"{finished[0]}{of} tasks finished in this run and are cached in {out}; run the "
                                "same command again to resume") from None
    except ValueError as e:
        raise click.ClickException(str(e)) from None
    except WorkerLost as e:
        bar.close()
        raise click.ClickException(str(e)) from None
    except ContenderError as e:
        bar.close()
        raise click.ClickException(f"{e}; the sweep stopped (finished tasks stay cached)") from None
    except TaskFailed as e:
        bar.close()
        where = atomic_write_text(Path(out) / "task_failure.txt", f"{e.args[0]}\n\n{e.traceback_text}")
        raise click.ClickException(f"{e.args[0]}; the sweep stopped (finished tasks stay cached, so run the same "
                                   f"command again once it is mended); the traceback is in {where}") from None
    (Path(out) / "task_failure.txt").unlink(missing_ok=True)  # an earlier run's, now mended
    unused = (f" (the cache's {len(res.other_digests)} other folder(s) hold results of other settings or "
              "code, not used)") if res.other_digests and not res.cached else ""
    bar.close(f"{len(variants)} variants on {be.name}: {res.computed} method results computed, "
              f"{res.cached} from the cache{unused}")
    click.echo(Path(res.paths["success_md"]).read_text())
    for k, p in res.paths.items():
        click.echo(f"wrote {p}")


COMMANDS = [experiments_cmd, evaluate_cmd]
