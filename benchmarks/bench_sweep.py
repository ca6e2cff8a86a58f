"""Benchmark: how long ``poempel evaluate --variants all`` takes on the MuJoCo scene, on this machine.

Runs a subset of the 64 documented variants through the real sweep (the adaptation experiments
``force`` and ``position`` with the issue's 7 demonstrations per setup and 7 executions per method
and test setup, local worker processes, a fresh cache), counts the episodes it simulated
(demonstrations including the discarded attempts, and executions) and extrapolates to all 64
variants: ``total = wall / n_subset * 64``. The subset is made of whole groups of variants that share
their force experiment's demonstrations (:func:`subset`), so that it collects them as often per
variant as the full sweep does. It also prints the success rates over the subset. ``--variants 64``
runs the full sweep itself.

Reference, measured in the same run: the same subset with every execution simulated
(``reuse_open_loop=False``), against the default, which simulates each open-loop plan once per
setup (:mod:`poempel_sim.experiments.openloop`). It prints both times, their ratio and whether the
rows are identical (they must be). ``--no-reference`` skips it.

    python benchmarks/bench_sweep.py [--variants N] [--workers W] [--controller cartesian|fast]
                                     [--out DIR] [--no-reference]

Target: the full sweep within 60 minutes on 2 cores.
"""
from __future__ import annotations

from poempel_sim.blas import pin_before_numpy

pin_before_numpy()  # one BLAS thread and kernel set, as the poempel command has (poempel_sim.blas)

import argparse  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from poempel_sim.experiments import sweep as S  # noqa: E402
from poempel_sim.experiments.backends import resolve  # noqa: E402
from poempel_sim.progress import Progress  # noqa: E402

TARGET_MIN = 60.0


def subset(n: int) -> list[str]:
    """About ``n`` variants of the documented list, as whole groups of the variants whose force
    experiment shares its demonstrations (:func:`~poempel_sim.experiments.sweep._share_training`:
    the four stiffness levels of one layout, orientation and grid position), the groups spread
    over the list so that families mix. Whole groups make the subset collect demonstrations as
    often per variant as the full sweep does, so the extrapolation holds for that part too. They
    are returned in the documented list's order, the order ``poempel evaluate --variants all``
    gives the sweep, so that ``--variants 64`` runs, and draws its heatmap, as that command does."""
    tasks = [{"variant": v, "experiment": "force", "seed": 0, "settings": S.SweepSettings()} for v in S.all_variants()]
    groups = sorted((sorted(t["variant"] for t in g) for g in S._share_training(tasks)),
                    key=lambda g: S.all_variants().index(g[0]))
    k = max(1, min(len(groups), round(n / len(groups[0]))))
    chosen = {v for i in range(k) for v in groups[i * len(groups) // k]}
    return [v for v in S.all_variants() if v in chosen]


def _rows_json(res) -> str:
    return json.dumps({" ".join(k): v for k, v in res.rows.items()}, sort_keys=True)


def _timed_sweep(label: str, variants, out, be, workers: int, **kw):
    """``run_sweep`` with a progress line on stderr (a full sweep takes most of an hour); returns
    the result and its wall time, s."""
    with Progress(1, label) as bar:
        def progress(done, total, text, fraction):
            bar.total = total
            bar.update(1, text, fraction)

        t0 = time.perf_counter()
        res = S.run_sweep(variants, out, be.run_fn, be.target_fn, workers=workers, progress=progress, **kw)
        return res, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=8, help="about this many, in whole groups of 4 (64: the full sweep)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--controller", choices=("cartesian", "fast"), default="cartesian")
    ap.add_argument("--out", default=None, help="cache/report folder (default: a temporary one)")
    ap.add_argument("--no-reference", action="store_true", help="skip the run that simulates every execution")
    a = ap.parse_args()
    be = resolve("mujoco", controller=a.controller)
    variants = subset(a.variants)
    out = a.out or tempfile.mkdtemp(prefix="bench_sweep_")
    ref_wall = None
    if not a.no_reference:
        ref_out = tempfile.mkdtemp(prefix="bench_sweep_ref_")
        ref, ref_wall = _timed_sweep("reference sweep", variants, ref_out, be, a.workers, reuse_open_loop=False)
    res, wall = _timed_sweep("sweep", variants, out, be, a.workers)
    n_exec = sum(len(rows) for per in res.rows.values() for rows in per.values())
    n_reused, demos = 0, {}
    for f in Path(out, "cache", res.digest).rglob("*.json"):
        d = json.loads(f.read_text())
        n_reused += int(d.get("executions_reused", 0))
        if f.name == "FA-ProDMP.json":  # a collection shared by several tasks was simulated once
            t = d["task"]
            key = S.training_key(t["experiment"], t["variant"], t["seed"], S.SweepSettings().n_demos)
            demos[key] = len(d["demo_success"]) + int(d.get("demos_discarded", 0))
    n_demo = sum(demos.values())
    n_ep = n_exec - n_reused + n_demo  # episodes simulated
    total_min = wall / len(variants) * len(S.all_variants()) / 60.0
    print(f"controller {a.controller}, {a.workers} workers, variants {', '.join(variants)}")
    print(f"subset: {wall:.0f} s wall for {n_ep} simulated episodes ({n_demo} demonstrations incl. "
          f"discarded, {n_exec - n_reused} executions; {n_reused} more executions measured from the "
          f"open-loop memo): {wall / n_ep * a.workers:.2f} s per simulated episode per worker, "
          f"{wall / len(variants):.0f} s per variant")
    print(f"estimate for --variants all ({len(S.all_variants())} variants): {total_min:.0f} min "
          f"on {a.workers} workers (target {TARGET_MIN:.0f} min: "
          f"{'met' if total_min <= TARGET_MIN else 'NOT met'})")
    if ref_wall is not None:
        same = _rows_json(ref) == _rows_json(res)
        print(f"reference (every execution simulated): {ref_wall:.0f} s wall, estimate "
              f"{ref_wall / len(variants) * len(S.all_variants()) / 60.0:.0f} min; open-loop reuse: "
              f"{wall:.0f} s, ratio {wall / ref_wall:.2f}; rows identical: {same}")
    print(Path(res.paths["success_md"]).read_text())
    print(f"reports in {out}")


if __name__ == "__main__":
    main()
