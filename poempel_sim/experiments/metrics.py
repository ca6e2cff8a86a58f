"""Per-execution metrics of Table I and their aggregation."""
from __future__ import annotations

import statistics
from dataclasses import asdict, dataclass

import numpy as np

from poempel_sim.episode_types import EpisodeResult, SimulationDiverged


@dataclass
class ExecutionMetrics:
    """One execution of one method.

    Attributes
    ----------
    method, experiment, config : str
    seed : int
        Seed of the experiment this execution belongs to.
    index : int
        Execution number within the experiment.
    position_error_cm : float or None, cm
        Final distance of the plug from the target seated pose (None when the simulation diverged).
    success : bool
        Seated in the target groove, read from the simulator state (and no divergence).
    peak_force_n : float or None, N
        Peak norm of the measured force (None when the simulation diverged).
    n_replans : int
        Replanning events (0 for open-loop methods).
    time_to_insertion_s : float or None, s
        First click of the target groove.
    diverged : bool
    replan_times_s : list of float, s
    divergence_reason : str
        The simulator's one-line reason when ``diverged``.
    clicked_in_hold : bool or None
        The target groove's first click came after the plan had ended, while its last command was
        held (``settle_s``): the plug got there with the command standing still, which in this
        simulation is mostly friction creep over the last ridge (docs/diagnosis.md). None when
        the policy does not say when its plan ends (a user's method).
    """

    method: str
    experiment: str
    config: str
    seed: int
    index: int
    position_error_cm: float | None
    success: bool
    peak_force_n: float | None
    n_replans: int
    time_to_insertion_s: float | None
    diverged: bool = False
    replan_times_s: list | None = None
    divergence_reason: str = ""
    clicked_in_hold: bool | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def execution_metrics(result: EpisodeResult, policy, *, method: str, experiment: str, seed: int,
                      index: int) -> ExecutionMetrics:
    """Metrics of an episode run by ``policy`` (its ``events`` give the replanning events, its
    ``plan_end_s`` when its plan ended)."""
    times = replan_times_s(policy)
    plan_end, click = getattr(policy, "plan_end_s", None), result.time_to_insertion_s
    in_hold = None if plan_end is None else bool(click is not None and click > plan_end)
    return ExecutionMetrics(method=method, experiment=experiment, config=result.config, seed=int(seed),
                            index=int(index), position_error_cm=float(result.position_error_m) * 100.0,
                            success=bool(result.success), peak_force_n=float(result.peak_force_n),
                            n_replans=len(times), time_to_insertion_s=click,
                            diverged=bool(result.diverged), replan_times_s=times, clicked_in_hold=in_hold)


def replan_times_s(policy) -> list:
    """Episode times of the policy's replanning events, s (none for open-loop policies).

    A plan with phase stopping runs on its own clock, and its events carry that clock's time; the
    policy also records when each one happened (``event_times_s``), which is what this returns.
    """
    times = getattr(policy, "event_times_s", None)
    if times is not None:
        return [float(t) for t in times]
    return [float(ev.t) for ev in (getattr(policy, "events", []) or [])]


def trace(ep, policy, every: int = 10) -> dict:
    """Every ``every``-th sample of an episode for the figures: time (s), commanded and actual
    position (m), measured force (N), and the policy's replanning times (s)."""
    return {"t_s": ep.t_s[::every].tolist(), "cmd": ep.commanded_pos_m[::every].tolist(),
            "pos": ep.actual_pos_m[::every].tolist(), "force": ep.wrench_n[::every, :3].tolist(),
            "events_s": replan_times_s(policy)}


def distribution_data(policy, data) -> dict:
    """Prior and conditioned (after all events of one execution) mean and std of an FA-ProDMP policy.

    On every 10th step of the training grid ``data.T``, s, with the demonstrations beside them and
    the events' times on the plan's clock (the grid's own time).
    """
    prior, post = policy.replanner.model, policy.replanner.conditioned_model()
    T = data.T[::10]
    out = {"t_s": T.tolist(), "demo_pos": data.positions[:, ::10].tolist(),
           "demo_force": data.forces[:, ::10].tolist(), "event_s": [float(e.t) for e in policy.events]}
    for name, mdl in (("prior", prior), ("conditioned", post)):
        out[name] = {"mean": mdl.mean(T).tolist(), "std": mdl.std(T).tolist()}
    return out


def run_execution(run_fn, config: str, policy, episode_seed: int, duration_s: float, *, method: str,
                  experiment: str, seed: int, index: int) -> tuple[EpisodeResult | None, ExecutionMetrics]:
    """Run one execution and measure it; a diverged simulation is a failed execution, not an error.

    The MuJoCo runner raises :class:`SimulationDiverged` (an arm contact deeper than 1 mm, a NaN);
    a controller that drives the arm into the fixture has failed the task, so the execution is
    recorded as unsuccessful with ``diverged`` set and its reason, and the experiment goes on.

    Returns
    -------
    (EpisodeResult or None, ExecutionMetrics)
        The episode is None when it diverged.
    """
    try:
        ep = run_fn(config, policy, int(episode_seed), duration_s=duration_s)
    except SimulationDiverged as e:
        times = replan_times_s(policy)
        return None, ExecutionMetrics(method=method, experiment=experiment, config=str(config), seed=int(seed),
                                      index=int(index), position_error_cm=None, success=False,
                                      peak_force_n=None, n_replans=len(times), time_to_insertion_s=None,
                                      diverged=True, replan_times_s=times,
                                      divergence_reason=str(e).splitlines()[0])
    return ep, execution_metrics(ep, policy, method=method, experiment=experiment, seed=seed, index=index)


def drawn_demo_fields(policy, demos, pool=None) -> dict:
    """The demonstration a CIC or DMP policy drew (index into ``demos`` and its setup); empty for the
    others. ``pool``: the indices into ``demos`` of the list the policy drew from (default all)."""
    i = getattr(policy, "info", {}).get("demo")
    if i is None:
        return {}
    i = int(i) if pool is None else int(pool[i])
    return {"drawn_demo": i, "drawn_demo_config": demos[i].config}


def summarize(rows: list[dict]) -> dict:
    """Aggregate execution dicts of one method and experiment.

    Returns
    -------
    dict with n, n_success, success_rate, position_error_cm_mean/std, peak_force_n_mean/max,
    n_replans_mean, time_to_insertion_s_mean (over successful insertions; None if none), n_diverged,
    n_seated_in_hold (successes whose target click came while the plan's end was held).
    Position errors and peak forces are averaged over the executions that did not diverge (NaN when
    every one diverged); a diverged execution counts as a failure.
    """
    n = len(rows)
    if n == 0:
        return {"n": 0, "n_success": 0, "success_rate": float("nan")}
    err = np.array([r["position_error_cm"] for r in rows if r["position_error_cm"] is not None], float)
    peak = np.array([r["peak_force_n"] for r in rows if r["peak_force_n"] is not None], float)
    if err.size == 0:
        err = peak = np.array([np.nan])
    tti = [r["time_to_insertion_s"] for r in rows if r["time_to_insertion_s"] is not None]
    ns = int(sum(bool(r["success"]) for r in rows))
    return {"n": n, "n_success": ns, "success_rate": ns / n,
            "position_error_cm_mean": float(err.mean()), "position_error_cm_std": float(err.std()),
            "peak_force_n_mean": float(peak.mean()), "peak_force_n_max": float(peak.max()),
            "n_replans_mean": float(np.mean([r["n_replans"] for r in rows])),
            "time_to_insertion_s_mean": float(np.mean(tti)) if tti else None,
            "n_diverged": int(sum(bool(r.get("diverged")) for r in rows)),
            "n_seated_in_hold": int(sum(bool(r["success"]) and bool(r.get("clicked_in_hold")) for r in rows))}


def cell(summary: dict) -> str:
    """Table I cell: mean position error in cm and successes: ``0.12 ✓7/7`` when every execution is
    seated in the target groove, ``0.12 ✗0/7`` when none is, ``0.12 3/7`` in between, and
    ``diverged ✗0/7`` when every simulation diverged (no error to average)."""
    if not summary or summary.get("n", 0) == 0:
        return "not yet run"
    k, n = summary["n_success"], summary["n"]
    mark = "✓" if k == n else "✗" if k == 0 else ""
    err = summary["position_error_cm_mean"]
    return f"{'diverged' if np.isnan(err) else f'{err:.2f}'} {mark}{k}/{n}"


#: The methods FA-ProDMP is compared with (the paper's baselines).
BASELINES = ("CIC", "DMP", "ProMP", "ProDMP")
#: The bar set for Table I (docs/experiments.md): FA-ProDMP's mean error at most this fraction of the
#: best baseline's.
RATIO_BAR = 0.2


def error_ratios(mean_errors: list, unit: str) -> dict | None:
    """FA-ProDMP's mean position error over the best baseline's, case by case (a seed, a variant).

    ``mean_errors[i]`` maps method → mean position error (cm) of case ``i``; the best baseline is
    the one of :data:`BASELINES` with the lowest. A case without FA-ProDMP's error or any
    baseline's (no executions) is left out. Returns ``best_baseline`` and ``per_<unit>`` (one entry
    per case kept), their ``median``, ``min`` and ``max``, ``<unit>s_at_most_bar`` and ``bar``; None
    when no case is kept.
    """
    def known(x):
        return x is not None and x == x  # NaN: every execution diverged

    best, ratio = [], []
    for errs in mean_errors:
        base = [m for m in BASELINES if known(errs.get(m))]
        if not known(errs.get("FA-ProDMP")) or not base:
            continue
        b = min(base, key=errs.get)
        best.append(b)
        ratio.append(errs["FA-ProDMP"] / errs[b])
    if not ratio:
        return None
    return {"best_baseline": best, f"per_{unit}": ratio, "median": statistics.median(ratio), "min": min(ratio),
            "max": max(ratio), f"{unit}s_at_most_bar": sum(r <= RATIO_BAR for r in ratio), "bar": RATIO_BAR}


def ratio_cells(ratio: dict, unit: str) -> list:
    """Markdown cells of :func:`error_ratios`: median, range, cases at most the bar, best baselines."""
    best = ratio["best_baseline"]
    counts = ", ".join(f"{b} {best.count(b)}" for b in BASELINES if b in best)
    return [f"{ratio['median']:.2f}", f"{ratio['min']:.2f}–{ratio['max']:.2f}",
            f"{ratio[f'{unit}s_at_most_bar']}/{len(best)}", counts]


def bar_text(bar: float = RATIO_BAR) -> str:
    """The ratio bar as a table heads it: ``1/5`` for 0.2."""
    inv = 1.0 / bar if bar > 0 else 0.0
    return f"1/{round(inv):d}" if inv and abs(inv - round(inv)) < 1e-9 else f"{bar:g}"
