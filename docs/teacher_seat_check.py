"""Experiment 2's error ratio measured to where the teacher seated the plug (diagnosis only).

Table I measures each execution's final position error to the nominal seated pose, the groove
depth. A seated plug rests anywhere in the groove's free play, and so do the teacher's: the
operator's demonstrations end 0.17-0.35 mm short of the groove depth (seeds 1002 and 1003). This script
runs experiment 2 as ``poempel experiments --seed N`` does (same demonstrations and draws, all five
methods) and prints each method's mean error twice: to the nominal pose, as the table does, and to
the mean final plug position of the test setup's own demonstrations. It writes and caches
nothing. Session 18 ran it at seeds 0, 1002-1005 and 1008-1013 (docs/experiments.md, "Groove fit
tried")::

    python docs/teacher_seat_check.py --seeds 0,1002-1005,1008-1013 --workers 2
"""
from __future__ import annotations

import argparse
import multiprocessing as mp_ctx

import numpy as np


def _run(seed: int) -> str:
    from poempel_sim.experiments import protocol
    from poempel_sim.experiments.backends import resolve
    from poempel_sim.experiments.metrics import error_ratios
    be = resolve("mujoco")
    run = protocol.run_experiment("force", protocol.table_config("force"), seed, be.run_fn, be.target_fn,
                                  keep_traces=True)
    demo_end_m: dict = {}
    for d in run.demos:
        demo_end_m.setdefault(d.config, []).append(d.episode.actual_pos_m[-1])
    teacher_m = {cfg: np.mean(ends, axis=0) for cfg, ends in demo_end_m.items()}
    nominal, teacher = {}, {}
    for m, rows in run.rows.items():
        final_m = {t["index"]: np.array(t["pos"][-1]) for t in run.traces[m]}
        kept = [r for r in rows if r["position_error_cm"] is not None and r["index"] in final_m]
        if not kept:
            continue  # every execution diverged: no error to average (error_ratios leaves it out)
        nominal[m] = float(np.mean([r["position_error_cm"] for r in kept]))
        teacher[m] = float(np.mean([np.linalg.norm(final_m[r["index"]] - teacher_m[r["config"]]) * 100.0
                                    for r in kept]))
    cells = []
    for label, errs in (("to the groove depth", nominal), ("to the teacher's seat", teacher)):
        ratio = error_ratios([errs], "seed")
        if ratio is None:
            cells.append(f"{label}: no ratio (FA-ProDMP or every baseline diverged)")
            continue
        cells.append(f"{label}: FA-ProDMP {errs['FA-ProDMP']:.4f} cm, best baseline "
                     f"{ratio['best_baseline'][0]} {errs[ratio['best_baseline'][0]]:.4f} cm, "
                     f"ratio {ratio['per_seed'][0]:.3f}")
    return f"seed {seed}: " + "; ".join(cells)


def main(argv=None) -> None:
    from poempel_sim.experiments.seeds import parse_seeds
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0", help="e.g. 0,1002 or 1002-1005")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    try:
        seeds = parse_seeds(a.seeds)
    except ValueError as e:
        raise SystemExit(f"bad --seeds: {e}") from None
    if a.workers < 1:
        raise SystemExit(f"--workers {a.workers} must be at least 1")
    with mp_ctx.get_context("spawn").Pool(min(a.workers, len(seeds))) as pool:
        for line in pool.imap(_run, seeds):
            print(line, flush=True)


if __name__ == "__main__":
    main()
