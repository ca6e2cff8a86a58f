"""Experiment 2's error ratio measured to where the teacher seated the plug (diagnosis only).

Table I measures each execution's final position error to the nominal seated pose, the groove
depth. A seated plug rests anywhere in the groove's free play, and so do the teacher's: the
operator's demonstrations end 0.17-0.35 mm short of the groove depth (seeds 1002 and 1003). This script
runs experiment 2 as ``poempel experiments --seed N`` does (same demonstrations and draws, all five
methods) and prints each method's mean error twice: to the nominal pose, as the table does, and to
the mean final plug position of the test setup's own demonstrations. It caches nothing.
Session 18 ran it at seeds 0, 1002-1005 and 1008-1013 (docs/diagnosis.md, "Groove fit
tried")::

    python docs/teacher_seat_check.py --seeds 0,1002-1005,1008-1013 --workers 2

With ``--figure PATH`` it also draws where every execution's plug ends along the socket axis,
relative to the nominal seat, per method and with the teacher's demonstrations of the test setup,
over the groove's free play and its seated window (PNG, written atomically), and prints where
the plugs of each method end. Session 19 drew ``docs/img/experiments_rest_positions.png`` at
Table I's seeds and ``experiments_rest_positions_2000.png`` at 2000-2023::

    python docs/teacher_seat_check.py --seeds 0-2 --workers 2 --figure docs/img/experiments_rest_positions.png
"""
from __future__ import annotations

from poempel_sim.blas import pin_before_numpy

pin_before_numpy()  # the poempel command's BLAS set-up (poempel_sim.blas), before NumPy loads

import argparse
import multiprocessing as mp_ctx

import numpy as np


def _run(seed: int) -> tuple[str, dict]:
    """Experiment 2 at ``seed``: the printed line, and each execution's final plug position along the
    socket axis from the nominal seat (mm, positive deeper) with its success, per method, plus
    the test setup's demonstrations (key ``"teacher"``)."""
    from poempel_sim.experiments import protocol
    from poempel_sim.experiments.backends import resolve
    from poempel_sim.experiments.metrics import error_ratios
    be = resolve("mujoco")
    config = protocol.table_config("force")
    run = protocol.run_experiment("force", config, seed, be.run_fn, be.target_fn, keep_traces=True)
    target = be.target_fn(config)

    def along_axis_mm(pos_m) -> float:
        return float(np.dot(np.asarray(pos_m) - target.seated_pos_m, target.axis)) * 1e3
    demo_end_m: dict = {}
    for d in run.demos:
        demo_end_m.setdefault(d.config, []).append(d.episode.actual_pos_m[-1])
    teacher_m = {cfg: np.mean(ends, axis=0) for cfg, ends in demo_end_m.items()}
    rest = {"teacher": [(along_axis_mm(d.episode.actual_pos_m[-1]), bool(d.success))
                        for d in run.demos if d.config == config]}
    nominal, teacher = {}, {}
    for m, rows in run.rows.items():
        final_m = {t["index"]: np.array(t["pos"][-1]) for t in run.traces[m]}
        kept = [r for r in rows if r["position_error_cm"] is not None and r["index"] in final_m]
        rest[m] = [(along_axis_mm(final_m[r["index"]]), bool(r["success"])) for r in kept]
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
    return f"seed {seed}: " + "; ".join(cells), rest


def _pooled(rest_by_seed: dict, method: str) -> tuple[np.ndarray, np.ndarray]:
    """Final positions along the axis (mm) and successes of ``method`` over all seeds."""
    pts = [p for rest in rest_by_seed.values() for p in rest.get(method, [])]
    return np.array([y for y, _ in pts], float), np.array([ok for _, ok in pts], bool)


def rest_summary(rest_by_seed: dict) -> list:
    """One line per method (and the teacher): how many plugs seated, where the seated ones rest
    along the socket axis and where the others end, mm from the nominal seat (all seeds pooled)."""
    lines = []
    for m in next(iter(rest_by_seed.values())):
        y, ok = _pooled(rest_by_seed, m)
        seated = y[ok]
        line = f"{m}: seated {len(seated)}/{len(y)}"
        if len(seated):
            line += (f", resting {seated.min():+.3f} to {seated.max():+.3f} mm from the seat "
                     f"(mean |offset| {np.mean(np.abs(seated)):.3f} mm)")
        if not ok.all():
            line += f"; the others end {y[~ok].min():+.3f} to {y[~ok].max():+.3f} mm from it"
        lines.append(line)
    return lines


def draw_rest_positions(rest_by_seed: dict, path) -> None:
    """Strip plot of :func:`_run`'s final plug positions, all seeds pooled, written atomically to
    ``path`` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from poempel_cad import socket as cad_socket
    from poempel_cad.export import savefig_atomic
    from poempel_cad.params import PlugParams, SocketParams
    play_mm = cad_socket.free_play_mm(SocketParams(), PlugParams())
    window_mm = 0.5 * cad_socket.groove_span_mm(SocketParams())
    labels = list(next(iter(rest_by_seed.values())))
    labels = [m for m in labels if m != "teacher"] + ["teacher"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.axhspan(-window_mm, window_mm, color="0.93", label=f"seated window (±{window_mm:.2f} mm, pads out)")
    ax.axhspan(-play_mm, play_mm, color="tab:green", alpha=0.15, label=f"free play (±{play_mm:.3f} mm)")
    ax.axhline(0.0, color="k", lw=0.8)
    rng = np.random.default_rng(0)  # horizontal jitter of the markers only
    for i, m in enumerate(labels):
        y, ok = _pooled(rest_by_seed, m)
        if not len(y):
            continue
        x = i + rng.uniform(-0.18, 0.18, len(y))
        ax.scatter(x[ok], y[ok], s=14, color="tab:blue")
        ax.scatter(x[~ok], y[~ok], s=14, marker="x", color="tab:red")
        text = f"seated {ok.sum()}/{len(y)}"
        if ok.any():
            text += f"\nmean |offset|\n{np.mean(np.abs(y[ok])):.2f} mm"
        ax.annotate(text, (i, 1.05), ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(labels)), [("teacher\n(test setup)" if m == "teacher" else m) for m in labels])
    ax.set_ylim(-2.6, 1.6)
    ax.set_ylabel("final plug position from the nominal seat [mm]\n(positive: deeper)")
    seeds = list(rest_by_seed)
    span = (f"{seeds[0]}–{seeds[-1]}" if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1))
            else ", ".join(str(s) for s in seeds))
    ax.set_title(f"Experiment 2: where each execution's plug ends (seeds {span}; |offset|: seated plugs)",
                 fontsize=10)
    ax.scatter([], [], s=14, color="tab:blue", label="seated")
    ax.scatter([], [], s=14, marker="x", color="tab:red", label="not seated")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    savefig_atomic(fig, path, dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    from poempel_sim.experiments.seeds import parse_seeds
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0", help="e.g. 0,1002 or 1002-1005")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--figure", default=None, help="also draw the final plug positions into this PNG")
    a = ap.parse_args(argv)
    try:
        seeds = parse_seeds(a.seeds)
    except ValueError as e:
        raise SystemExit(f"bad --seeds: {e}") from None
    if a.workers < 1:
        raise SystemExit(f"--workers {a.workers} must be at least 1")
    if a.figure is not None and not str(a.figure).lower().endswith(".png"):
        raise SystemExit(f"--figure {a.figure}: give a path ending in .png")
    rest_by_seed = {}
    with mp_ctx.get_context("spawn").Pool(min(a.workers, len(seeds))) as pool:
        for seed, (line, rest) in zip(seeds, pool.imap(_run, seeds)):
            print(line, flush=True)
            rest_by_seed[seed] = rest
    if a.figure is not None:
        for line in rest_summary(rest_by_seed):
            print(line)
        draw_rest_positions(rest_by_seed, a.figure)
        print(f"wrote {a.figure}")


if __name__ == "__main__":
    main()
