"""Run rows of Table I with the scenes' friction impedance or the operator changed (diagnosis only).

Every scene uses MuJoCo's default ``impratio`` of 1, whose friction creeps under a slow push
(docs/simulation.md, "Rate dependence"). This script sets ``snapfit_physics.IMPRATIO`` in each of
its processes before any scene is built, then runs the protocol of each row with FA-ProDMP alone,
once per candidate setting (a JSON object of ``MethodHyperParams`` fields over ``HYPER``), with
the same demonstrations and draws as ``poempel experiments --seed N`` would use. It writes nothing
and caches nothing: the sweep's cache and the seeds' stamps do not record ``IMPRATIO``, so do not
mix these runs with theirs. Session 17's eleventh validation under static friction
(docs/diagnosis.md, "Static friction tried") was run this way, for example::

    python docs/static_friction_check.py --impratio 100 --rows force --seeds 3000-3023 \\
        --candidate '{"event_position": "none", "n_basis": 30}' --workers 2

``--every-method`` runs all five methods and prints the row's error ratio (FA-ProDMP's mean error
over the best baseline's, ``metrics.error_ratios``). Session 18's groove-fit diagnosis (docs/diagnosis.md, "Groove fit tried") ran it
with ``--impratio 1`` after changing ``groove_land_mm`` in ``poempel_cad/params.py``::

    python docs/static_friction_check.py --impratio 1 --rows force,replay --seeds 1002-1005 \\
        --every-method --workers 2

``--operator`` changes the simulated operator instead (a JSON object of ``OperatorParams``
fields). Session 29's run with the issue's reaction delay (docs/diagnosis.md, "The issue's
reaction delay") was::

    python docs/static_friction_check.py --impratio 1 --rows replay,force,position --seeds 0-2 \\
        --every-method --operator '{"reaction_s": [0.15, 0.25]}' --workers 2
"""
from __future__ import annotations

from poempel_sim.blas import pin_before_numpy

pin_before_numpy()  # the poempel command's BLAS set-up (poempel_sim.blas), before NumPy loads

import argparse
import dataclasses
import json
import multiprocessing as mp_ctx
import time


def _init(impratio: float) -> None:
    from poempel_sim import snapfit_physics as sp
    sp.IMPRATIO = impratio


def _run(job: tuple) -> str:
    row, seed, overrides, every_method, operator = job
    from poempel_sim.experiments import protocol
    from poempel_sim.experiments.backends import resolve
    from poempel_sim.experiments.hyper import HYPER
    from poempel_sim.experiments.methods import METHODS
    from poempel_sim.experiments.metrics import error_ratios, summarize
    from poempel_sim.experiments.operator import OperatorParams
    be = resolve("mujoco")
    hp = dataclasses.replace(HYPER, **overrides)
    op = dataclasses.replace(OperatorParams(), **{k: tuple(v) if isinstance(v, list) else v
                                                  for k, v in operator.items()})
    t0 = time.perf_counter()
    run = protocol.run_experiment(row, protocol.table_config(row), seed, be.run_fn, be.target_fn,
                                  methods=METHODS if every_method else ("FA-ProDMP",), hp=hp, operator=op)
    cells, means = [], {}
    for m, rows in run.rows.items():
        sm = summarize(rows)
        means[m] = sm["position_error_cm_mean"]
        cells.append(f"{m} {sm['n_success']}/{sm['n']}, mean error {means[m]:.4f} cm")
    if every_method:
        ratio = error_ratios([means], "seed")
        cells.append(f"error ratio {ratio['per_seed'][0]:.3f} (best baseline {ratio['best_baseline'][0]})" if ratio else "error ratio -")
    what = json.dumps(overrides) + (f" operator {json.dumps(operator)}" if operator else "")
    return (f"{row:10s} seed {seed}  {what:50s} {'; '.join(cells)}; "
            f"{run.extras.get('demos_discarded', 0)} demonstrations discarded, {time.perf_counter() - t0:.0f} s")


def main(argv=None) -> None:
    from poempel_sim.experiments.protocol import EXPERIMENTS
    from poempel_sim.experiments.seeds import parse_seeds
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--impratio", type=float, default=100.0, help="MuJoCo impratio of every scene (>= 1)")
    ap.add_argument("--rows", default="force", help=f"comma-separated, of {', '.join(EXPERIMENTS)}")
    ap.add_argument("--seeds", default="1002", help="e.g. 1000,1001 or 3000-3023")
    ap.add_argument("--candidate", action="append", default=None,
                    help="JSON object of hyper-parameter overrides (repeatable; default: HYPER itself)")
    ap.add_argument("--operator", default="{}",
                    help="JSON object of OperatorParams overrides, e.g. '{\"reaction_s\": [0.15, 0.25]}'")
    ap.add_argument("--every-method", action="store_true",
                    help="run all five methods and print the error ratio (default: FA-ProDMP alone)")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    if not a.impratio >= 1.0:
        raise SystemExit(f"--impratio {a.impratio} must be at least 1 (MuJoCo's default)")
    rows = [r for r in a.rows.split(",") if r]
    bad = [r for r in rows if r not in EXPERIMENTS]
    if bad:
        raise SystemExit(f"unknown row {bad[0]!r}; choose from {', '.join(EXPERIMENTS)}")
    try:
        seeds = parse_seeds(a.seeds)
        cands = [json.loads(c) for c in (a.candidate or ["{}"])]
        operator = json.loads(a.operator)
    except ValueError as e:
        raise SystemExit(f"bad --seeds, --candidate or --operator: {e}") from None
    from poempel_sim.experiments.hyper import MethodHyperParams
    from poempel_sim.experiments.operator import OperatorParams
    for option, obj, cls in [*(("--candidate", c, MethodHyperParams) for c in cands),
                             ("--operator", operator, OperatorParams)]:
        fields = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(obj) - fields) if isinstance(obj, dict) else ["(not a JSON object)"]
        if unknown:
            raise SystemExit(f"{option} {json.dumps(obj)}: unknown field {unknown[0]}; fields: {', '.join(sorted(fields))}")
    jobs = [(r, s, c, a.every_method, operator) for c in cands for r in rows for s in seeds]
    ctx = mp_ctx.get_context("spawn")
    with ctx.Pool(max(1, a.workers), initializer=_init, initargs=(a.impratio,)) as pool:
        for k, line in enumerate(pool.imap(_run, jobs), 1):
            print(f"[{k}/{len(jobs)}] impratio {a.impratio:g}  {line}", flush=True)


if __name__ == "__main__":
    main()
