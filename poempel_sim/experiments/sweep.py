"""Evaluation on generated variants: variant selection, per-(variant, seed, method) cache, local
processes or a Dask cluster, and the reports (a table per variant, success rates, a heatmap).

Variant selection (:func:`select_variants`)
-------------------------------------------
``"all"``
    The deterministic list :func:`all_variants`, 64 configurations: every stiffness level P (16) ×
    every groove layout (4), with the second-to-last groove as target (so that pushing through is
    a failure too; the first of layout 0's two); the orientation family is
    ``FAMILIES[(P + layout) % 4]`` and the grid position ``GRID_SAMPLE[(4 P + layout) % 8]``, so
    every level, layout, family and sampled grid position appears, and every (layout, family) pair
    four times.
FILE
    A path to a text file with one configuration per line (blank lines and ``#`` comments skipped).
PATTERN
    Six characters of hex digits and ``?`` wildcards (``"3A00??"``), expanded over every valid
    configuration (at most ``MAX_PATTERN_VARIANTS``); or any other string as a regular expression,
    matched case-insensitively against the whole code of every variant in ``"all"``.

A bad selection raises a one-line ``ValueError`` naming it.

Cache
-----
``<out>/cache/<settings>/<variant>/<experiment>/seed<seed>/<method>.json``, written atomically, where
``<settings>`` hashes everything that changes the numbers (hyper-parameters, operator model,
numbers of demonstrations and executions, episode duration, the episode function and the target
function). A rerun computes only the (variant, experiment, seed) tasks with a method file missing,
and only the missing methods (each method has its own generator, so the numbers are the same). A
user's method (``--method``, :mod:`.contenders`) is cached as ``<name>@<version>.json``, the
version being a digest of its module's source and of the user's modules that it imports.

Jobs
----
Tasks whose demonstrations are the same (the force experiments of the four stiffness levels of one
layout, orientation and grid position) run as one job, through one
:class:`.demomemo.DemonstrationMemo`, so each collection is simulated once; the longest jobs start
first. On local processes each task is cached as soon as it is done (:func:`.pool.stream_jobs`), so
an interrupted job loses only the task it was running. On a Dask cluster a job's tasks are cached
when the job ends, so there an interrupted job runs again whole.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import traceback
from dataclasses import asdict, dataclass, field
from itertools import product
from pathlib import Path
from typing import Callable

import numpy as np

from poempel_cad.config import GROOVE_LAYOUTS_MM, decode
from poempel_sim.blas import PINNED_CORE, kernel

from .contenders import ContenderError, check_names, load
from .demomemo import DemonstrationMemo
from .pool import stream_jobs
from .hyper import HYPER, MethodHyperParams
from .methods import METHODS
from .metrics import BASELINES, bar_text, cell, error_ratios, ratio_cells, summarize
from .operator import DemonstrationError, OperatorParams
from .protocol import EXPERIMENT_TITLES, design, run_experiment
from .sources import code_version, fn_identity
from .table import atomic_write_json, atomic_write_text, render_markdown

#: Orientation families as (H digit, O digit): plug tilt matching the socket tilt, one family per
#: tilt (0°, 30°, 60°, 90°) with different socket yaws. (Until the socket holder's bore was raised to
#: 46 mm only vertical and 30° setups were reachable, and the 30° tilt stood in for three families.)
FAMILIES = ((0x0, 0x0), (0x1, 0x5), (0x2, 0xE), (0x3, 0x3))
FAMILY_NAMES = ("vertical", "tilt 30° yaw 90°", "tilt 60° yaw 270°", "horizontal yaw 0°")
#: Grid positions (column, row) sampled by ``all`` (all reachable in every family, and with the
#: position experiment's horizontal holders at the row and the next one).
GRID_SAMPLE = ((7, 7), (3, 5), (11, 9), (5, 11), (9, 3), (2, 8), (11, 6), (8, 12))
MAX_PATTERN_VARIANTS = 4096
ADAPTATION_EXPERIMENTS = ("force", "position")
CODE_VERSION = 7
"""Bump when a change that :data:`RESULT_MODULES`' digest cannot see changes results (part of the
cache key, with that digest): :func:`run_task` itself, say, or a data file. Until session 15 this
number was the only version of the code. 6: a diverged demonstration is a discarded attempt, so
tasks that used to end on one now run. 7: the controller's null-space projector (damping 1e-3)."""
#: The modules whose code makes a task's numbers; with everything of POEMPEL's that they import
#: (the methods, the operator, the scene, the parts), their code is part of the cache key
#: (:func:`.sources.code_version`). Tables and figures are drawn from the cache and are not in it.
RESULT_MODULES = ("poempel_sim.experiments.protocol",)
#: How long ``--scheduler`` waits to reach the Dask scheduler, s (Dask's own default is 30 s; a
#: scheduler on the local network answers within milliseconds, so a wrong address fails fast).
SCHEDULER_CONNECT_S = 10.0


def family_of(variant: str) -> str:
    """The orientation family of a variant (its H and O digits): a name of :data:`FAMILY_NAMES`,
    or ``"H<h> O<o>"`` for a combination outside :data:`FAMILIES`."""
    h, o = int(variant[2], 16), int(variant[3], 16)
    return FAMILY_NAMES[FAMILIES.index((h, o))] if (h, o) in FAMILIES else f"H{h:X} O{o:X}"


def all_variants() -> list[str]:
    """The documented deterministic list of 64 variants (see the module docstring)."""
    out = []
    for p, layout in product(range(16), range(4)):
        target = max(0, len(GROOVE_LAYOUTS_MM[layout]) - 2)
        h, o = FAMILIES[(p + layout) % 4]
        x, y = GRID_SAMPLE[(4 * p + layout) % 8]
        out.append(f"{p:X}{(layout << 2) | target:X}{h:X}{o:X}{x:X}{y:X}")
    return out


def _expand_wildcards(pattern: str) -> list[str]:
    n_q = pattern.count("?")
    if 16 ** n_q > 16 * MAX_PATTERN_VARIANTS:
        raise ValueError(f"variant pattern '{pattern}' has {n_q} wildcards; at most "
                         f"{MAX_PATTERN_VARIANTS} variants may be selected")
    out = []
    for digits in product("0123456789ABCDEF", repeat=n_q):
        it = iter(digits)
        code = "".join(next(it) if c == "?" else c.upper() for c in pattern)
        try:
            decode(code)
        except ValueError:
            continue
        out.append(code)
    if len(out) > MAX_PATTERN_VARIANTS:
        raise ValueError(f"variant pattern '{pattern}' selects {len(out)} variants; at most "
                         f"{MAX_PATTERN_VARIANTS} allowed")
    return out


def select_variants(spec: str) -> list[str]:
    """Variants of ``"all"``, a FILE or a PATTERN (see the module docstring), in order, unique.

    Raises
    ------
    ValueError
        One line naming the bad selection.
    """
    spec = (spec or "").strip()
    if not spec:
        raise ValueError("empty variant selection; give 'all', a file of configurations or a pattern like 3A00??")
    if spec.lower() == "all":
        out = all_variants()
    elif os.path.isdir(spec):
        raise ValueError(f"--variants {spec}: is a directory; give a text file with one configuration per line")
    elif os.path.isfile(spec):
        out = []
        try:
            text = Path(spec).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"--variants {spec}: not a UTF-8 text file; give one configuration per line") from None
        if not any(ln.split("#", 1)[0].strip() for ln in text.splitlines()):
            raise ValueError(f"--variants {spec}: the file lists no configuration; put one per line, e.g. 3A0077")
        for i, line in enumerate(text.splitlines(), 1):
            s = line.split("#", 1)[0].strip()
            if s:
                try:
                    out.append(decode(s).code)
                except ValueError as e:
                    raise ValueError(f"{spec} line {i}: {e}") from None
    elif re.fullmatch(r"[0-9A-Fa-f?]{6}", spec):
        out = _expand_wildcards(spec)
    elif os.sep in spec or spec.lower().endswith((".txt", ".lst", ".list")):
        raise ValueError(f"--variants {spec}: no such file")
    else:
        try:
            rx = re.compile(spec, re.IGNORECASE)
        except re.error as e:
            raise ValueError(f"variant selection '{spec}' is not 'all', an existing file, a 6-character "
                             f"pattern of hex digits and ?, or a valid regular expression ({e})") from None
        out = [v for v in all_variants() if rx.fullmatch(v)]
    out = list(dict.fromkeys(out))
    if not out:
        raise ValueError(f"variant selection '{spec}' matches no valid configuration")
    return out


@dataclass(frozen=True)
class SweepSettings:
    """Everything that changes the numbers of one (variant, experiment, seed, method)."""

    n_demos: int = 7
    n_exec: int = 7
    duration_s: float = 20.0
    hp: MethodHyperParams = HYPER
    operator: OperatorParams = OperatorParams()

    def digest(self, run_fn, target_fn) -> str:
        blob = json.dumps({"settings": asdict(self), "run_fn": fn_identity(run_fn),
                           "target_fn": fn_identity(target_fn), "code": CODE_VERSION,
                           "code_version": code_version(RESULT_MODULES)},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def cache_path(out_dir, digest: str, variant: str, experiment: str, seed: int, method: str) -> Path:
    return Path(out_dir) / "cache" / digest / variant / experiment / f"seed{seed}" / f"{method}.json"


@functools.lru_cache(maxsize=None)
def _load_contender(spec: str, version: str):
    """A user's method, imported once per worker process and version (not once per task: its
    module may be slow to import); ``version`` is only part of the key, so an edited file is
    imported again."""
    return load(spec)


def stream_tasks(tasks: list, emit: Callable) -> None:
    """Tasks that share their training setups (:func:`_share_training`), one after the other in one
    worker, each collection of demonstrations simulated once (:class:`.demomemo.DemonstrationMemo`).
    Calls ``emit`` with each task's result (as :func:`run_task`) as soon as that task is done."""
    memo = DemonstrationMemo()
    for t in tasks:
        emit(run_task(t, memo))


def run_tasks(tasks: list) -> list:
    """:func:`stream_tasks`, returning the results together (the Dask path)."""
    out: list = []
    stream_tasks(tasks, out.append)
    return out


def training_key(experiment: str, variant: str, seed: int, n_demos: int) -> tuple:
    """What fixes a task's demonstrations: two tasks with the same key collect the same ones."""
    d = design(experiment, variant, n_demos)
    return (experiment, int(seed), d.train, d.start)


def _share_training(tasks: list) -> list:
    """The tasks in groups of those whose demonstrations are the same (:func:`training_key`),
    largest group first, so that no worker is left with a long group at the end. In the 64
    documented variants, each force experiment shares its training with three others."""
    groups: dict = {}
    for t in tasks:
        key = training_key(t["experiment"], t["variant"], t["seed"], t["settings"].n_demos)
        groups.setdefault(key, []).append(t)
    return sorted(groups.values(), key=len, reverse=True)


def task_work(task: dict, share: int = 1) -> float:
    """What a task costs, in episodes, for the progress line's estimate of the time left.

    Its executions (test setups × executions per method × methods) plus its part of the
    demonstrations (training setups × demonstrations, over the ``share`` tasks of its job that
    collect them once). A position task has two test setups and its own demonstrations, a force
    task one test setup and a quarter of its group's: 84 against 38.5 episodes at the defaults.
    The memos and the discarded attempts are not foreseen, so this is an estimate (session 26's
    sweep spent 2.7 times as long on a position task as on a force task); counting tasks alone,
    the line read "ETA 18 min" with 43 min to go once the force tasks were done (session 27).
    """
    s = task["settings"]
    d = design(task["experiment"], task["variant"], s.n_demos)
    n_methods = len(task["methods"]) + len(task.get("contenders", ()))
    return len(d.test) * s.n_exec * n_methods + sum(n for _, n in d.train) / share


class TaskFailed(RuntimeError):
    """A sweep task raised an error that is not a property of its variant (a defect of the code, a
    failed mesh decomposition): ``args`` are the one-line message naming the task and the error,
    and the worker's traceback (text)."""

    @property
    def traceback_text(self) -> str:
        return self.args[1] if len(self.args) > 1 else ""


def run_task(task: dict, demo_memo: DemonstrationMemo | None = None) -> dict:
    """One (variant, experiment, seed) for some methods; runs in a worker. Returns rows per method."""
    from poempel_sim.episode_types import SimulationDiverged
    from poempel_sim.scene import SetupRefused
    s: SweepSettings = task["settings"]
    contenders = []
    for c in task.get("contenders", ()):
        if isinstance(c, tuple):  # a user's method travels as (spec, version) and is loaded here
            try:
                c = _load_contender(*c)
            except ValueError as e:
                raise ContenderError(str(e)) from None
        contenders.append(c)
    # the worker's kernels, which a Dask worker's environment may set otherwise than this process's
    head = {"task": {k: task[k] for k in ("variant", "experiment", "seed")}, "blas": kernel()}
    try:
        run = run_experiment(task["experiment"], task["variant"], task["seed"], task["run_fn"], task["target_fn"],
                             methods=task["methods"], n_demos=s.n_demos, n_exec=s.n_exec,
                             duration_s=s.duration_s, hp=s.hp, operator=s.operator,
                             reuse_open_loop=task.get("reuse_open_loop", True), contenders=contenders,
                             demo_memo=demo_memo)
    except ContenderError:
        raise  # the user's method is broken: stop the sweep, cache nothing for this task
    except (DemonstrationError, SetupRefused, SimulationDiverged) as e:
        # the operator could not produce the demonstrations in 3n attempts (not seated, or
        # diverged) or the scene refused a setup: properties of the variant, so the task has no
        # executions and the reason is kept in the cache (a diverged execution is a recorded
        # failure, metrics.run_execution)
        return {**head, "rows": {m: [] for m in [*task["methods"], *(c.name for c in contenders)]},
                "demo_success": [], "demos_discarded": 0, "error": str(e).splitlines()[0]}
    except Exception as e:
        # anything else (a defect of the code, a failed mesh decomposition) is not a property of the
        # variant: caching it as "no executions" hid a sweep whose every task failed (session 30)
        t = head["task"]
        first = (str(e).strip().splitlines() or [""])[0][:300]
        raise TaskFailed(f"task {t['variant']} {t['experiment']} seed {t['seed']} failed with "
                         f"{type(e).__name__}: {first}", traceback.format_exc()) from None
    return {**head, "rows": run.rows, "demo_success": run.extras["demo_success"],
            "demos_discarded": run.extras.get("demos_discarded", 0),
            "executions_reused": run.extras.get("executions_reused", {})}


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    variants : list of str
    digest : str
        Settings hash (cache folder).
    computed, cached : int
        Method results computed now and found in the cache.
    rows : dict (variant, experiment) -> method -> list of execution dicts
    paths : dict name -> Path of the reports
    """

    variants: list
    digest: str
    computed: int = 0
    cached: int = 0
    rows: dict = field(default_factory=dict)
    paths: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    """(variant, experiment, seed) -> why that task has no executions (one line)."""
    other_digests: list = field(default_factory=list)
    """The cache's other folders: results of other settings or other code, which this run did not
    use (an edit of the code that makes the numbers starts a new folder)."""
    blas: dict = field(default_factory=dict)
    """BLAS kernels (:func:`poempel_sim.blas.kernel`) -> how many method results were computed on
    them ("unrecorded" for a result cached before they were recorded)."""


def _store(out_dir, digest, res: dict, keys: dict) -> int:
    t = res["task"]
    for m, rows in res["rows"].items():
        atomic_write_json(cache_path(out_dir, digest, t["variant"], t["experiment"], t["seed"], keys[m]),
                          {"task": t, "method": m, "rows": rows, "demo_success": res["demo_success"],
                           "demos_discarded": res.get("demos_discarded", 0), "error": res.get("error"),
                           "executions_reused": res.get("executions_reused", {}).get(m, 0),
                           "blas": res.get("blas")})
    return len(res["rows"])


def run_sweep(variants: list[str], out_dir, run_fn: Callable, target_fn: Callable, *, seeds=(0,),
              experiments=ADAPTATION_EXPERIMENTS, methods=METHODS, settings: SweepSettings = SweepSettings(),
              workers: int | None = None, scheduler: str | None = None, progress=None,
              reuse_open_loop: bool = True, contenders=()) -> SweepResult:
    """Run (or resume) the adaptation experiments on every variant and seed, then write the reports.

    Parameters
    ----------
    variants : list of str
    out_dir : path
    run_fn, target_fn : callable
        Episode function and socket-target function (module-level, so that they pickle).
    seeds : sequence of int
    experiments : sequence of {"force", "position", "replay"}
    methods : sequence of str
    settings : SweepSettings
    workers : int, optional
        Local processes (spawn); default ``os.cpu_count()``; 1 runs in this process.
    scheduler : str, optional
        Address of a running Dask distributed scheduler; the tasks then run there.
    progress : callable(done, total, text, fraction), optional
        Called as each task is stored: tasks done and to do in this run, the task's name, and the
        fraction of this run's work done (:func:`task_work`), from which a time left can be told.
    reuse_open_loop : bool
        :class:`.openloop.OpenLoopMemo` (default; the same rows, fewer simulations) or not.
    contenders : sequence of :class:`.contenders.Contender`
        Methods brought by the user, reported after ``methods``. Each is cached under its name and
        version (``<name>@<version>.json``), and travels to the workers as its spec (or pickled,
        when it was made in code). A contender that fails stops the sweep with a
        :class:`.contenders.ContenderError`.
    """
    check_names(contenders)
    for c in contenders:
        if not c.version:
            raise ValueError(f"method {c.name!r} has no version, by which the sweep caches its results; "
                             "load it with contenders.load, or give Contender(..., version=...)")
    keys = {m: m for m in methods} | {c.name: f"{c.name}@{c.version}" for c in contenders}
    names = list(methods) + [c.name for c in contenders]
    digest = settings.digest(run_fn, target_fn)
    res = SweepResult(list(variants), digest)
    if (Path(out_dir) / "cache").is_dir():
        res.other_digests = sorted(p.name for p in (Path(out_dir) / "cache").iterdir() if p.is_dir() and p.name != digest)
    tasks = []
    for v, e, s in product(variants, experiments, seeds):
        missing = [m for m in names if not cache_path(out_dir, digest, v, e, s, keys[m]).exists()]
        res.cached += len(names) - len(missing)
        if missing:
            tasks.append({"variant": v, "experiment": e, "seed": int(s),
                          "methods": [m for m in methods if m in missing],
                          "contenders": [(c.spec, c.version) if c.spec else c
                                         for c in contenders if c.name in missing],
                          "settings": settings, "run_fn": run_fn, "target_fn": target_fn,
                          "reuse_open_loop": bool(reuse_open_loop)})
    total = len(tasks)
    done = 0
    jobs = _share_training(tasks)
    work = {(t["variant"], t["experiment"], t["seed"]): task_work(t, len(job)) for job in jobs for t in job}
    total_work, work_done = sum(work.values()), 0.0

    def _finish(r):
        nonlocal done, work_done
        res.computed += _store(out_dir, digest, r, keys)
        done += 1
        t = r["task"]
        work_done += work[(t["variant"], t["experiment"], t["seed"])]
        if progress:
            progress(done, total, f"{t['variant']} {t['experiment']} seed {t['seed']}",
                     min(1.0, work_done / total_work))

    if tasks:
        if scheduler:
            try:
                from dask.distributed import Client, as_completed
            except ImportError:
                raise ValueError("--scheduler needs dask.distributed: pip install 'poempel[dask]'") from None
            try:
                client = Client(scheduler, timeout=SCHEDULER_CONNECT_S)
            except Exception as e:  # refused, timed out, not a Dask scheduler
                msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise ValueError(f"cannot reach the Dask scheduler at {scheduler!r} ({msg[:200]}); start it "
                                 "with `dask scheduler`, or drop --scheduler to run locally") from None
            with client:
                futures = client.map(run_tasks, jobs, pure=False)
                for fut in as_completed(futures):
                    for r in fut.result():
                        _finish(r)
        else:  # a failing method or an interrupt starts no further task
            stream_jobs(stream_tasks, jobs, workers, _finish)
    for v, e, s in product(variants, experiments, seeds):
        for m in names:
            data = json.loads(cache_path(out_dir, digest, v, e, s, keys[m]).read_text())
            res.rows.setdefault((v, e), {}).setdefault(m, []).extend(data["rows"])
            if data.get("error"):
                res.errors[(v, e, s)] = data["error"]
            blas = data.get("blas") or "unrecorded"
            res.blas[blas] = res.blas.get(blas, 0) + 1
    res.paths = write_reports(res, out_dir, experiments, names, settings)
    return res


def write_reports(res: SweepResult, out_dir, experiments, methods, settings: SweepSettings) -> dict:
    """A table per variant, success rates per method (overall and per experiment), a heatmap."""
    from .figures import success_heatmap
    out = Path(out_dir)
    paths = {}
    per_variant = {}
    for v in res.variants:
        summ = {e: {m: summarize(res.rows[(v, e)][m]) for m in methods} for e in experiments}
        per_variant[v] = summ
        rows = [[EXPERIMENT_TITLES.get(e, e)] + [cell(summ[e][m]) for m in methods] for e in experiments]
        atomic_write_text(out / "variants" / f"{v}.md",
                          render_markdown(rows, methods, f"Variant {v}: mean position error (cm) and successes"))
    overall = {}
    for m in methods:
        allrows = [r for v in res.variants for e in experiments for r in res.rows[(v, e)][m]]
        overall[m] = summarize(allrows)
        overall[m]["per_experiment"] = {
            e: summarize([r for v in res.variants for r in res.rows[(v, e)][m]]) for e in experiments}
    lines = ["| Method | success rate | " + " | ".join(EXPERIMENT_TITLES.get(e, e) for e in experiments) + " |",
             "|---|---|" + "---|" * len(experiments)]
    for m in methods:
        o = overall[m]
        lines.append(f"| {m} | {o['n_success']}/{o['n']} ({100 * o['success_rate']:.0f} %) | " + " | ".join(
            f"{o['per_experiment'][e]['n_success']}/{o['per_experiment'][e]['n']}" for e in experiments) + " |")
    families = list(dict.fromkeys(family_of(v) for v in res.variants))
    for e in experiments:
        if e == "position":  # it replaces the variant's holders by its own horizontal ones
            continue
        lines += ["", f"{EXPERIMENT_TITLES.get(e, e)}, successes by orientation family:", "",
                  "| Family | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
        for fam in families:
            cells = []
            for m in methods:
                rr = [r for v in res.variants if family_of(v) == fam for r in res.rows[(v, e)][m]]
                cells.append(f"{sum(bool(r['success']) for r in rr)}/{len(rr)}")
            lines.append(f"| {fam} | " + " | ".join(cells) + " |")
    ratios = {e: error_ratios([{m: per_variant[v][e][m].get("position_error_cm_mean") for m in methods}
                               for v in res.variants], "variant") for e in experiments}
    if any(ratios.values()):
        lines += ["", "FA-ProDMP's mean position error over the best baseline's (the lowest of "
                  f"{', '.join(BASELINES)}), per variant, its seeds pooled:", "",
                  f"| Experiment | median | range | variants at most {bar_text()} | best baseline (variants) |",
                  "|---|---|---|---|---|"]
        lines += [f"| {EXPERIMENT_TITLES.get(e, e)} | " + " | ".join(ratio_cells(r, "variant")) + " |"
                  for e, r in ratios.items() if r]
    in_hold = {m: overall[m].get("n_seated_in_hold", 0) for m in methods}
    if any(in_hold.values()):
        lines += ["", "Seats whose click came after the plan had ended, while its last command was held "
                  "(counted as successes): " + ", ".join(
                      f"{m} {in_hold[m]} of {overall[m]['n_success']}" for m in methods) + "."]
    diverged = {m: overall[m].get("n_diverged", 0) for m in methods}
    if any(diverged.values()):
        lines += ["", "Executions whose simulation diverged (counted as failures): "
                  + ", ".join(f"{m} {k}" for m, k in diverged.items()) + "."]
    other_blas = {k: n for k, n in res.blas.items() if k not in (kernel(), "unrecorded")}
    if other_blas:
        lines += ["", f"Method results computed on other BLAS kernels than this process's ({kernel()}): "
                  + ", ".join(f"{n} on {k}" for k, n in sorted(other_blas.items()))
                  + ". Their last bits can differ, and with them a contact at a groove edge; start Dask workers "
                  f"with OPENBLAS_CORETYPE={PINNED_CORE} OPENBLAS_NUM_THREADS=1 (docs/experiments.md)."]
    if res.errors:
        lines += ["", f"{len(res.errors)} (variant, experiment, seed) tasks without executions:"]
        lines += [f"- {v} {e} seed {s}: {msg}" for (v, e, s), msg in sorted(res.errors.items())]
    paths["success_md"] = atomic_write_text(out / "success_rates.md", "\n".join(lines) + "\n")
    csv_lines = ["variant," + ",".join(methods)]
    rates = []
    for v in res.variants:
        r = []
        for m in methods:
            rr = [x for e in experiments for x in res.rows[(v, e)][m]]
            # no executions (every task of the variant without demonstrations): no rate, not 0
            r.append(sum(bool(x["success"]) for x in rr) / len(rr) if rr else float("nan"))
        rates.append(r)
        csv_lines.append(v + "," + ",".join("" if np.isnan(x) else f"{x:.3f}" for x in r))
    paths["success_csv"] = atomic_write_text(out / "success_by_variant.csv", "\n".join(csv_lines) + "\n")
    paths["json"] = atomic_write_json(out / "sweep.json", {
        "variants": res.variants, "settings_digest": res.digest, "code_version": code_version(RESULT_MODULES),
        "settings": asdict(settings),
        "experiments": list(experiments), "methods": list(methods), "overall": overall,
        "errors": {f"{v} {e} seed{s}": msg for (v, e, s), msg in res.errors.items()},
        "blas_per_result": dict(sorted(res.blas.items())),
        "error_ratio": {e: r for e, r in ratios.items() if r},
        "per_variant": per_variant})
    paths["heatmap"] = success_heatmap(res.variants, list(methods), np.array(rates), out / "success_heatmap.png")
    return paths
