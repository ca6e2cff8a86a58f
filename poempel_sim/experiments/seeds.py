"""Table I at many seeds (``poempel experiments --seeds``): how much of it is the draw.

One seed gives 7 executions per method and test setup, and each of them draws demonstrations,
sensor noise and operator variation from that seed. Whether FA-ProDMP seats 6 or 7 of 7, and
whether its error is a fifth of the best baseline's, changes from seed to seed. This module runs
the whole table at each of a list of seeds, each into its own folder (``seed<N>/``, the files of
``poempel experiments --seed N``, byte for byte), and then summarizes them:

- per experiment and method: the successes at each seed, their sum, the number of seeds at which
  all but at most one execution seated, and the mean position error;
- per experiment: FA-ProDMP's mean error over the best baseline's (the lowest of CIC, DMP, ProMP
  and ProDMP) at each seed, its median and range, and at how many seeds it is at most 1/5;
- a figure of both (``seeds_summary.png``).

The seeds run in parallel local processes; each seed's folder is published whole when its table
is done, so an interrupted run leaves complete folders only, and the summary is written last. A
rerun reads the seeds that an earlier run with the same settings finished and runs the rest.
"""
from __future__ import annotations

import json
import statistics
from pathlib import Path

from .methods import METHODS
from .metrics import BASELINES, RATIO_BAR, bar_text, error_ratios, ratio_cells
from .pool import run_jobs
from .protocol import EXPERIMENT_TITLES, EXPERIMENTS
from .sources import code_version
from .table import atomic_write_json, atomic_write_text

MAX_SEEDS = 1000


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0,1,2"``, ``"2000-2023"`` or a mix (``"0-2,10"``), in the order given.
    One-line ValueError on anything else, a repeated seed, or more than :data:`MAX_SEEDS`."""
    seeds = []
    for part in (p.strip() for p in text.split(",")):
        lo, dash, hi = part.partition("-")
        if not lo.isdigit() or (dash and not hi.isdigit()) or (dash and int(hi) < int(lo)):
            raise ValueError(f"--seeds {text!r} is invalid; give non-negative integers and ranges, e.g. 0,1,2 "
                             "or 2000-2023")
        seeds += list(range(int(lo), int(hi) + 1)) if dash else [int(lo)]
        if len(seeds) > MAX_SEEDS:
            raise ValueError(f"--seeds {text!r} gives more than {MAX_SEEDS} seeds")
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ValueError(f"--seeds {text!r} repeats seed {repeated[0]}; give each seed once")
    return seeds


def seed_folder(out_dir, seed: int) -> Path:
    """Where the table of ``seed`` is written."""
    return Path(out_dir) / f"seed{seed}"


#: The module that writes a seed's folder; its code and everything of POEMPEL's that it imports
#: (the experiments, the table, the figures) are part of each seed's stamp.
TABLE_MODULES = ("poempel_sim.experiments.cli",)


def _stamp(job: dict) -> dict:
    """What a seed's table was made from: its settings, the user's methods' versions and the
    experiment code's versions (:data:`.sweep.CODE_VERSION` and :func:`.sources.code_version` of
    :data:`TABLE_MODULES`), not the folder it went to."""
    from .sweep import CODE_VERSION
    return {**{k: v for k, v in job.items() if k != "out"}, "code": CODE_VERSION,
            "code_version": code_version(TABLE_MODULES)}


def _stamp_path(out_dir, seed: int) -> Path:
    return Path(out_dir) / ".seeds" / f"seed{seed}.json"


def is_done(job: dict) -> bool:
    """Whether the seed's folder holds a table made from the same settings (an earlier run's)."""
    stamp, table = _stamp_path(job["out"], job["seed"]), seed_folder(job["out"], job["seed"]) / "table1.json"
    try:
        return table.is_file() and json.loads(stamp.read_text()) == json.loads(json.dumps(_stamp(job)))
    except (OSError, ValueError):
        return False


def table_at_seed(job: dict) -> int:
    """Table I at one seed into its folder (runs in a worker process), then its stamp; returns the
    seed. The stamp is written after the folder is published, so an interrupted seed runs again."""
    from .cli import _experiments_impl
    try:
        _experiments_impl(job["config"], str(seed_folder(job["out"], job["seed"])), job["model"], job["seed"],
                          job["n_exec"], job["n_demos"], True, job["rows"], tuple(job["method_specs"]))
    except (ValueError, RuntimeError) as e:  # our one-line errors, each of one message: name the seed
        raise type(e)(f"seed {job['seed']}: {e}") from None
    atomic_write_json(_stamp_path(job["out"], job["seed"]), _stamp(job))
    return job["seed"]


def run_seeds(config: str, out_dir, model: str, seeds, n_exec: int = 7, n_demos: int = 7, rows: str | None = None,
              method_specs=(), workers: int | None = None, progress=None) -> dict:
    """Table I at each of ``seeds`` (``seed<N>/`` in ``out_dir``), then the summary; returns its paths.

    A seed whose folder an earlier run filled with the same settings, methods (their versions) and
    experiment code is read, not run again, so an interrupted run resumes. ``workers`` local
    processes (spawn; default ``os.cpu_count()``; 1 runs here). ``progress(done, total, text)`` is
    called after each seed. The first seed that fails stops the run (no further seed starts) and
    its exception propagates; the folders of the seeds already done stay.
    """
    from .contenders import check_names, load
    contenders = [load(spec) for spec in method_specs]  # a bad method fails here, before any seed runs
    check_names(contenders)
    versions = [c.version for c in contenders]
    jobs = [{"config": config, "out": str(out_dir), "model": model, "seed": int(s), "n_exec": n_exec,
             "n_demos": n_demos, "rows": rows, "method_specs": list(method_specs), "versions": versions}
            for s in seeds]
    done = 0

    def _finish(seed, text=""):
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, len(jobs), f"seed {seed}{text}")

    todo = []
    for j in jobs:
        if is_done(j):
            _finish(j["seed"], " (from an earlier run)")
        else:
            todo.append(j)
    run_jobs(table_at_seed, todo, workers, _finish)
    return write_summary(out_dir, seeds)


def summarize_seeds(tables: dict, executions: dict | None = None) -> dict:
    """The summary of ``tables`` (seed → the ``table1.json`` of that seed), as written to
    ``seeds_summary.json``: per experiment, per method and seed the successes and mean error, and
    per seed FA-ProDMP's error ratio to the best baseline. ``pooled_ratio`` is the same ratio of the
    methods' mean errors over all seeds (every seed has the same number of executions, so this is
    the mean over every execution): the best baseline is then one method for all seeds, not the
    luckiest at each.

    With ``executions`` (seed → experiment → the ``rows`` of its ``<experiment>_executions.json``)
    it adds, per seed, the **replay bound**: the mean error of CIC's executions that replayed a
    demonstration of their own test setup, over the best baseline's. A method that imitates the
    demonstrations and seats every execution, resting where its teacher's own demonstration left
    the plug, would reach about this ratio."""
    seeds = list(tables)
    methods = list(METHODS) + list(tables[seeds[0]]["meta"].get("contenders", []))
    out = {"seeds": seeds, "methods": methods, "experiments": {}}
    for e in EXPERIMENTS:
        per_seed = [tables[s]["summaries"].get(e) for s in seeds]
        if not all(per_seed):
            continue  # not run at these seeds
        rows = {}
        for m in methods:
            ss = [p[m] for p in per_seed]
            n = ss[0]["n"]
            rows[m] = {"n_per_seed": n, "successes": [s["n_success"] for s in ss],
                       "position_error_cm": [s["position_error_cm_mean"] for s in ss]}
            rows[m]["total"] = sum(rows[m]["successes"])
            rows[m]["seeds_all_but_one"] = sum(k >= n - 1 for k in rows[m]["successes"])
            # seats whose click came while the plan's end was held (tables before session 15: 0)
            rows[m]["seated_in_hold"] = [s.get("n_seated_in_hold", 0) for s in ss]
            rows[m]["total_in_hold"] = sum(rows[m]["seated_in_hold"])
            rows[m]["seeds_all_but_one_before_hold"] = sum(
                k - h >= n - 1 for k, h in zip(rows[m]["successes"], rows[m]["seated_in_hold"]))
            rows[m]["position_error_cm_mean"] = statistics.fmean(rows[m]["position_error_cm"])
        entry = {"title": EXPERIMENT_TITLES[e], "key": e, "methods": rows}
        ratio = error_ratios([{m: rows[m]["position_error_cm"][i] for m in rows} for i in range(len(seeds))],
                             "seed")
        if ratio is not None:
            entry["ratio"] = ratio
            pooled = error_ratios([{m: rows[m]["position_error_cm_mean"] for m in rows}], "pool")
            entry["pooled_ratio"] = {"ratio": pooled["per_pool"][0], "best_baseline": pooled["best_baseline"][0]}
            if executions is not None:
                entry["replay_bound"] = _replay_bound([executions[s].get(e, {}).get("CIC", []) for s in seeds],
                                                      [rows[b]["position_error_cm"][i]
                                                       for i, b in enumerate(ratio["best_baseline"])])
        out["experiments"][e] = entry
    return out


def _replay_bound(cic_rows: list, best_cm: list) -> dict:
    """Per seed: CIC's mean error (cm) over its draws of a demonstration of the test setup (None when
    it drew none), and that over the best baseline's mean error."""
    own = []
    for rows in cic_rows:
        errs = [r["position_error_cm"] for r in rows
                if r.get("drawn_demo_config") == r.get("config") and r.get("position_error_cm") is not None]
        own.append(statistics.fmean(errs) if errs else None)
    ratio = [None if o is None else o / b for o, b in zip(own, best_cm)]
    have = [r for r in ratio if r is not None]
    return {"own_demo_error_cm": own, "per_seed": ratio, "median": statistics.median(have) if have else None,
            "seeds_at_most_bar": sum(r <= RATIO_BAR for r in have), "seeds": len(have)}


def render_summary(summary: dict) -> str:
    """``seeds_summary.md``: the successes per seed, and the error ratio per experiment."""
    seeds, methods = summary["seeds"], summary["methods"]
    k = len(seeds)
    lines = [f"Table I at {k} seeds ({_seed_list(seeds)}): successes per seed, their sum, the seeds at which "
             "all but at most one execution seated, and the mean position error over every execution. "
             "\"In the hold\": of the seats, those whose click came after the plan had ended, while its "
             "last command was held; the last column counts the seeds with at most one failure "
             "without them.", "",
             "| Experiment | Method | successes per seed | total | seeds with ≤ 1 failure | mean error cm "
             "| in the hold | seeds with ≤ 1 failure before the hold |",
             "|---|---|---|---|---|---|---|---|"]
    for e in summary["experiments"].values():
        for m in methods:
            r = e["methods"][m]
            lines.append(f"| {e['title']} | {m} | {' '.join(map(str, r['successes']))} | "
                         f"{r['total']}/{r['n_per_seed'] * k} | {r['seeds_all_but_one']}/{k} | "
                         f"{r['position_error_cm_mean']:.3f} | {r['total_in_hold']} | "
                         f"{r['seeds_all_but_one_before_hold']}/{k} |")
    lines += ["", f"FA-ProDMP's mean position error over the best baseline's (the lowest of "
              f"{', '.join(BASELINES)} at that seed):", "",
              f"| Experiment | median | range | seeds at most {bar_text()} | best baseline (seeds) "
              "| replay bound: median, seeds at most the bar | over all seeds' executions |",
              "|---|---|---|---|---|---|---|"]
    for e in summary["experiments"].values():
        r = e.get("ratio")
        if r is None:
            continue
        rb = e.get("replay_bound")
        bound = "–" if not rb or rb["median"] is None else \
            f"{rb['median']:.2f}, {rb['seeds_at_most_bar']}/{rb['seeds']}"
        pr = e["pooled_ratio"]
        lines.append(f"| {e['title']} | " + " | ".join(ratio_cells(r, "seed")) + f" | {bound} | "
                     f"{pr['ratio']:.2f} ({pr['best_baseline']}) |")
    lines += ["", "The replay bound is the mean error of CIC's executions that replayed a demonstration of their "
              "own test setup, over the best baseline's: about what a method would reach that seats every "
              "execution where its teacher's demonstration left the plug (over the seeds at which CIC drew one). "
              "The last column is FA-ProDMP's mean error over every execution at these seeds, over the lowest "
              "such mean of a baseline (named)."]
    return "\n".join(lines) + "\n"


def _seed_list(seeds) -> str:
    """``0–23`` for a run of consecutive seeds, else the list."""
    if len(seeds) > 2 and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def write_summary(out_dir, seeds) -> dict:
    """Read each seed's ``table1.json`` and write ``seeds_summary.md``, ``.json`` and ``.png``."""
    from .figures import seeds_summary_figure
    out = Path(out_dir)
    tables = {s: json.loads((seed_folder(out, s) / "table1.json").read_text()) for s in seeds}
    executions = {s: {e: json.loads(p.read_text())["rows"] for e in EXPERIMENTS
                      if (p := seed_folder(out, s) / f"{e}_executions.json").is_file()} for s in seeds}
    summary = summarize_seeds(tables, executions)
    return {"md": atomic_write_text(out / "seeds_summary.md", render_summary(summary)),
            "json": atomic_write_json(out / "seeds_summary.json", summary),
            "png": seeds_summary_figure(summary, out / "seeds_summary.png")}
