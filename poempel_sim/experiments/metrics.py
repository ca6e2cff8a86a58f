"""Per-execution metrics of Table I and their aggregation."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from poempel_sim.episode_types import EpisodeResult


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
    position_error_cm : float, cm
        Final distance of the plug from the target seated pose.
    success : bool
        Seated in the target groove, read from the simulator state (and no divergence).
    peak_force_n : float, N
        Peak norm of the measured force.
    n_replans : int
        Replanning events (0 for open-loop methods).
    time_to_insertion_s : float or None, s
        First click of the target groove.
    diverged : bool
    replan_times_s : list of float, s
    """

    method: str
    experiment: str
    config: str
    seed: int
    index: int
    position_error_cm: float
    success: bool
    peak_force_n: float
    n_replans: int
    time_to_insertion_s: float | None
    diverged: bool = False
    replan_times_s: list | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def execution_metrics(result: EpisodeResult, policy, *, method: str, experiment: str, seed: int,
                      index: int) -> ExecutionMetrics:
    """Metrics of an episode run by ``policy`` (its ``events`` give the replanning events)."""
    events = list(getattr(policy, "events", []) or [])
    return ExecutionMetrics(method=method, experiment=experiment, config=result.config, seed=int(seed),
                            index=int(index), position_error_cm=float(result.position_error_m) * 100.0,
                            success=bool(result.success), peak_force_n=float(result.peak_force_n),
                            n_replans=len(events), time_to_insertion_s=result.time_to_insertion_s,
                            diverged=bool(result.diverged),
                            replan_times_s=[float(e.t) for e in events])


def drawn_demo_fields(policy, demos) -> dict:
    """The demonstration a CIC or DMP policy drew (index and its setup); empty for the others."""
    i = getattr(policy, "info", {}).get("demo")
    return {} if i is None else {"drawn_demo": int(i), "drawn_demo_config": demos[i].config}


def summarize(rows: list[dict]) -> dict:
    """Aggregate execution dicts of one method and experiment.

    Returns
    -------
    dict with n, n_success, success_rate, position_error_cm_mean/std, peak_force_n_mean/max,
    n_replans_mean, time_to_insertion_s_mean (over successful insertions; None if none).
    """
    n = len(rows)
    if n == 0:
        return {"n": 0, "n_success": 0, "success_rate": float("nan")}
    err = np.array([r["position_error_cm"] for r in rows], float)
    peak = np.array([r["peak_force_n"] for r in rows], float)
    tti = [r["time_to_insertion_s"] for r in rows if r["time_to_insertion_s"] is not None]
    ns = int(sum(bool(r["success"]) for r in rows))
    return {"n": n, "n_success": ns, "success_rate": ns / n,
            "position_error_cm_mean": float(err.mean()), "position_error_cm_std": float(err.std()),
            "peak_force_n_mean": float(peak.mean()), "peak_force_n_max": float(peak.max()),
            "n_replans_mean": float(np.mean([r["n_replans"] for r in rows])),
            "time_to_insertion_s_mean": float(np.mean(tti)) if tti else None,
            "n_diverged": int(sum(bool(r.get("diverged")) for r in rows))}


def cell(summary: dict) -> str:
    """Table I cell: mean position error in cm and successes: ``0.12 ✓7/7`` when every execution is
    seated in the target groove, ``0.12 ✗0/7`` when none is, ``0.12 3/7`` in between."""
    if not summary or summary.get("n", 0) == 0:
        return "not yet run"
    k, n = summary["n_success"], summary["n"]
    mark = "✓" if k == n else "✗" if k == 0 else ""
    return f"{summary['position_error_cm_mean']:.2f} {mark}{k}/{n}"
