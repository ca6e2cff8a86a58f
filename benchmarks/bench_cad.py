"""Benchmark: time to build all parts of one configuration, on one core.

Plain script: ``python benchmarks/bench_cad.py [CONFIG] [--repeats N]``. It pins the process to one
CPU (manifold3d has no Python switch for its thread pool; the affinity mask limits it, and the
OMP/TBB variables are set before import for builds that honour them) and prints the median and
spread of

* geometry: every registered part's manifold, evaluated (the 1 s target), and the same with every
  grid plate extruding its own label-free body (the reference measured in the same run; the four
  plates share one, ``grid.plate_body``),
* geometry of plug + socket alone,
* the full build as ``poempel cad`` runs it minus writing: geometry + all checks + insertion sweep,
* writing the files (STL, JSON, assembly steps; atomic).
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("TBB_NUM_THREADS", "1")
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

import argparse  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

TARGET_S = 1.0
"""Reference: building every part of one configuration should take at most 1 s."""


def _timeit(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def _report(label: str, times: list[float], target: float | None = None) -> None:
    med = statistics.median(times)
    spread = (max(times) - min(times)) / 2
    ratio = f"   {med / target:5.2f} × the {target:g} s target" if target else ""
    print(f"{label:<46} median {med * 1e3:8.1f} ms  ± {spread * 1e3:6.1f} ms (n={len(times)}){ratio}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="3A0077")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    from poempel_cad import build, grid
    from poempel_cad.config import decode

    cfg = decode(args.config)
    specs = build.discover_parts()
    names = build.resolve_parts(None, cfg)

    def geometry(parts):
        grid.plate_body.cache_clear()              # each run builds as a fresh `poempel cad` does
        for n in parts:
            specs[n].build(cfg).num_tri()          # num_tri forces manifold3d's lazy evaluation

    geometry(names)                                # warm-up (imports, caches)
    print(f"POEMPEL CAD benchmark, configuration {cfg.code}, {len(names)} parts, one core "
          f"(affinity {sorted(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else 'n/a'})")
    shared = _timeit(lambda: geometry(names), args.repeats)
    _report("geometry, all parts", shared, TARGET_S)

    def geometry_unshared(parts):                  # the reference: every plate extrudes its own body
        for n in parts:
            grid.plate_body.cache_clear()
            specs[n].build(cfg).num_tri()

    unshared = _timeit(lambda: geometry_unshared(names), args.repeats)
    _report("  reference: plates not sharing their body", unshared, TARGET_S)
    print(f"{'  shared plate body, speed-up':<46} {statistics.median(unshared) / statistics.median(shared):5.2f} ×")
    _report("geometry, plug + socket", _timeit(lambda: geometry(["plug", "socket"]), args.repeats), TARGET_S)
    for n in names:
        _report(f"  geometry, {n}", _timeit(lambda n=n: geometry([n]), args.repeats))
    reps = max(1, min(args.repeats, 3))
    results = []

    def build_fresh(parts=None):
        grid.plate_body.cache_clear()
        results.append(build.build_config(cfg, parts))

    _report("build + checks + sweep, plug + socket", _timeit(lambda: build_fresh(["plug", "socket"]), reps), TARGET_S)
    _report("build + checks + sweep, all parts", _timeit(build_fresh, reps), TARGET_S)
    full = results[-1]
    with tempfile.TemporaryDirectory() as tmp:
        _report("writing the files (STL + JSON + assembly.md)",
                _timeit(lambda: build.write_build(full, tmp), args.repeats))


if __name__ == "__main__":
    main()
