"""Table I, row 4: the electrical power plug (S digit 3) with low- and high-resistance sockets.

Protocol (the paper's fourth row)
---------------------------------
Train on ``n_low`` = 7 operator demonstrations with the low-resistance socket (level
:data:`LOW_LEVEL`) and ``n_high`` = 1 with the high-resistance socket (level :data:`HIGH_LEVEL`);
test every method of :data:`~.methods.METHODS` ``n_exec`` = 7 times on the high-resistance socket.
Nothing is tuned for this row: the methods use :data:`~.hyper.HYPER` unchanged and the scene runs with
the experiments' settings (:func:`.backends.scene_episode`: 4000 N/m impedance, 0.5 N force noise).

Seeds follow :func:`.protocol.run_experiment`: ``root = default_rng(seed)``, ``root.spawn(1 + 5)``
gives the demonstrations' generator (low demos first, then high) and one generator per method.

The resistance levels
---------------------
Measured on the scene (4000 N/m, command ramped at 8 mm/s): the commanded depth past the seated
pose at which the plug first seats is 0.5 mm for level 0, 0.7 (level 2), 1.4 (6), 0.5 (7), 0.9 (8),
1.5 (9), 2.3 (A), 3.2 (B), 4.1 (C) and 7.9 mm (F); the plug-in peak (pin tips over the contact-spring
bumps, plug face 6.5 mm before the floor) is 10, 11, 20, 22, 24, 27, 31, 35, 39 and 55 N. (Levels 7
and 8 are not harder in commanded depth than 6: their break-out throws the plug to the floor.)

Low = level 0 (≈10 N, the softest socket). High = level B (≈35 N analytic plug-in force), chosen
before any method was run by one rule: *the lowest level that none of 7 low-resistance
demonstrations seats when its commanded trajectory is replayed* (validation demonstrations, seeds
5000–5006, never those of the table; replays with sensor seeds 6000–6006). Level A: 3 of 7 replays
seated (the others 0.6–0.7 mm short of the 0.5 mm tolerance); level B: 0 of 7 (1.3–1.4 mm short);
C: 0 of 7. The operator seats level B by pushing deeper: its commanded overshoot is 3.2–3.4 mm
against 1.6–1.9 mm on the low socket (≈ 1.9×).

The operator adapter
--------------------
The :class:`~.operator.Operator` stops at the click of the target groove. A power plug has no
groove click: the force rises over the contact-spring bumps, drops to the sliding drag (30 % of
the peak, too little a drop for the click detector's 85 %) and rises again when the plug face hits
the socket floor. :class:`PowerPlugOperator` is the Operator with one change of perception: it
*feels the plug bottom out* -- the plug, which it sees within ``seat_gap_mm`` of the socket face,
stops moving (axial speed below ``stop_speed_mm_s`` for ``stop_hold_s``) while it keeps pushing
(felt axial force at least ``stop_min_force_n``). It reports that as the one "snap" to the
Operator's ``snap`` perception (``obs.n_clicks``), which then reacts after its reaction delay as for a
click. It reads only the robot's own pose, velocity and measured force, never the simulator's
seated event. The operator's constants for the plug (:data:`POWERPLUG_OPERATOR`) differ from the
POEMPEL ones only where the task differs: it hovers 20 mm before the pin tips reach the insert (above
the recess, instead of 6 mm before a bore entry), and it does not pull back after seating (the
POEMPEL settle pull would draw the pins 0.5 mm out of a low-resistance socket) -- it goes back to
where it felt the stop and holds.

:class:`SocketTarget` of the plug: entry = the ``plug_tcp`` (plug face) pose with the pin tips at
the insert face (19 mm before the seated pose), one "groove" at 19 mm (seated), from
:func:`poempel_sim.scene.scene_info`.
"""
from __future__ import annotations

if __name__ == "__main__":  # run as a script: the poempel command's BLAS set-up, before NumPy loads
    from poempel_sim.blas import pin_before_numpy
    pin_before_numpy()

import time
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from poempel_cad.config import Config, decode

from . import methods as M
from .contenders import check_names, executions
from .geometry import SocketTarget
from .hyper import HYPER, MethodHyperParams
from .metrics import distribution_data, drawn_demo_fields, run_execution, trace
from .openloop import OpenLoopMemo
from .operator import Demonstration, Operator, OperatorParams, collect_demonstrations, record_demonstration

EXPERIMENT = "power_plug"
#: The row's base configuration: power plug (S = 3), vertical socket in the middle of the grid; its
#: P digit is replaced by the resistance levels.
BASE_CONFIG = "030077"
#: Low-resistance socket (≈10 N plug-in force).
LOW_LEVEL = 0
#: High-resistance socket (≈35 N plug-in force; see the module doc).
HIGH_LEVEL = 11
#: Europlug pin length, m (poempel_cad.powerplug_params.EuroplugParams.pin_length_mm).
PIN_LENGTH_M = 0.019
#: The operator's constants for the power plug (see the module doc).
POWERPLUG_OPERATOR = OperatorParams(hover_mm=20.0, settle_pull_mm=0.0, hold_mm=0.0, perception="snap")


def powerplug_config(level: int, base: str | Config = BASE_CONFIG) -> str:
    """The power-plug configuration of ``base`` with resistance level ``level`` (0–15)."""
    cfg = decode(base) if isinstance(base, str) else base
    if not cfg.is_power_plug:
        raise ValueError(f"configuration {cfg.code} is not a power-plug setup (S digit must be 3)")
    return cfg.replace(stiffness_level=int(level)).code


def powerplug_target(config: str | Config) -> SocketTarget:
    """The plug's :class:`SocketTarget` on the scene (see the module doc)."""
    from poempel_sim.scene import scene_info
    info = scene_info(config)
    if len(info.groove_depths_m) != 1:
        raise ValueError(f"{info.config} is not a power-plug configuration")
    seated = info.target_seated_pos_m
    entry = seated - PIN_LENGTH_M * info.insertion_axis
    return SocketTarget(entry.copy(), info.insertion_axis.copy(), (PIN_LENGTH_M,), 0, info.tcp_quat.copy())


@dataclass(frozen=True)
class BottomOutParams:
    """How the operator perceives that the plug is seated (it bottomed out)."""

    seat_gap_mm: float = 1.0
    """The operator sees the plug face within this distance of the socket face, mm."""
    stop_speed_mm_s: float = 1.0
    """The plug counts as stopped below this axial speed, mm/s."""
    stop_hold_s: float = 0.02
    """… for this long, s."""
    stop_min_force_n: float = 2.0
    """… while the felt axial force is at least this (it is pushing against the stop), N."""


class PowerPlugOperator(Operator):
    """The :class:`~.operator.Operator`, perceiving "seated" as the plug bottoming out (module doc).

    Attributes
    ----------
    seated_felt_s : float or None
        When the bottom-out was perceived (before the reaction delay), s.
    """

    #: Unlike the :class:`~.operator.Operator` it extends, it reads the plug's axial speed
    #: (``ee_vel_m_s``) to tell that the plug has stopped, so the episode must compute it (the
    #: episode does not pass a base's False on to a subclass; this says it where it is read).
    reads_orientation_and_velocity = True

    def __init__(self, target: SocketTarget, rng: np.random.Generator,
                 params: OperatorParams = POWERPLUG_OPERATOR, dt_s: float = 1e-3,
                 seat: BottomOutParams = BottomOutParams()):
        if params.perception != "snap":
            params = replace(params, perception="snap")
        super().__init__(target, rng, params, dt_s)
        self.seat = seat
        self.seated_felt_s: float | None = None
        self._stopped_since: float | None = None

    def _perceive(self, obs) -> int:
        if self.seated_felt_s is None and self.phase == "push":
            tg, sp = self.target, self.seat
            gap = tg.target_depth_m - tg.depth_of(obs.ee_pos_m)
            v = float(np.dot(obs.ee_vel_m_s, tg.axis))
            f = self.detector.f if self.detector.f is not None else 0.0
            if gap <= sp.seat_gap_mm * 1e-3 and abs(v) <= sp.stop_speed_mm_s * 1e-3 and f >= sp.stop_min_force_n:
                if self._stopped_since is None:
                    self._stopped_since = obs.t_s
                if obs.t_s - self._stopped_since >= sp.stop_hold_s:
                    self.seated_felt_s = obs.t_s
            else:
                self._stopped_since = None
        return 0 if self.seated_felt_s is None else 1

    def __call__(self, obs):
        obs.n_clicks = self._perceive(obs)
        return super().__call__(obs)


def record_powerplug_demonstration(config: str | Config, seed: int, run_fn: Callable,
                                   target_fn: Callable = powerplug_target,
                                   params: OperatorParams = POWERPLUG_OPERATOR, duration_s: float = 20.0
                                   ) -> Demonstration:
    """One demonstration by :class:`PowerPlugOperator` (:func:`.operator.record_demonstration`)."""
    return record_demonstration(config, seed, run_fn, target_fn, params, duration_s, PowerPlugOperator)


def collect_powerplug_demonstrations(config: str | Config, n: int, rng: np.random.Generator, run_fn: Callable,
                                     target_fn: Callable = powerplug_target,
                                     params: OperatorParams = POWERPLUG_OPERATOR, duration_s: float = 20.0,
                                     max_attempts: int | None = None, discarded: list | None = None
                                     ) -> list[Demonstration]:
    """``n`` seated demonstrations by :class:`PowerPlugOperator` (failed attempts discarded and retried,
    :func:`.operator.collect_demonstrations`)."""
    return collect_demonstrations(config, n, rng, run_fn, target_fn, params, duration_s, max_attempts, discarded,
                                  PowerPlugOperator)


def design(n_low: int = 7, n_high: int = 1, low_level: int = LOW_LEVEL, high_level: int = HIGH_LEVEL,
           base: str | Config = BASE_CONFIG):
    """The row's training and test setups as a :class:`.protocol.Design`."""
    from .protocol import Design  # lazy: protocol may import this module
    low, high = powerplug_config(low_level, base), powerplug_config(high_level, base)
    return Design(EXPERIMENT, tuple((c, n) for c, n in ((low, n_low), (high, n_high)) if n > 0), (high,))


def _default_run_fn():
    from .backends import scene_episode
    return scene_episode


def _max_command_depth_mm(ep, target: SocketTarget) -> float:
    """Deepest commanded plug-face position past the seated pose, mm."""
    d = (ep.commanded_pos_m - target.entry_m) @ target.axis
    return float((d.max() - target.target_depth_m) * 1e3)


def run_powerplug_experiment(seed: int = 0, n_low: int = 7, n_high: int = 1, n_exec: int = 7,
                             low_level: int = LOW_LEVEL, high_level: int = HIGH_LEVEL,
                             run_fn: Callable | None = None, keep_traces: bool = False, *,
                             base: str | Config = BASE_CONFIG, methods=M.METHODS, duration_s: float = 20.0,
                             hp: MethodHyperParams = HYPER, operator: OperatorParams = POWERPLUG_OPERATOR,
                             target_fn: Callable = powerplug_target, progress: Callable | None = None,
                             reuse_open_loop: bool = True, single_demo_pool: str = "all", contenders=()):
    """Run row 4 of Table I (module doc) and return a :class:`.protocol.ExperimentRun`.

    Parameters
    ----------
    seed : int
    n_low, n_high : int
        Demonstrations with the low- and the high-resistance socket.
    n_exec : int
        Executions per method on the high-resistance socket.
    low_level, high_level : int
        Resistance levels 0–15 (P digit).
    run_fn : callable, optional
        ``run_fn(config, policy, seed, duration_s=...) -> EpisodeResult``; default the scene with the
        experiments' settings (:func:`.backends.scene_episode`).
    keep_traces : bool
        Keep downsampled time series per execution (``traces``) and the FA-ProDMP's prior and
        conditioned distributions (``extras["conditioned"]``).
    methods : sequence of str
        Subset of :data:`~.methods.METHODS` (draws do not depend on the subset).
    progress : callable, optional
        ``progress(text)`` after every episode.
    reuse_open_loop : bool
        See :func:`.protocol.run_experiment`.
    single_demo_pool : {"all", "low"}
        The demonstrations CIC and DMP draw from: all of them (the protocol of every row, and
        Table I's), or only the low-resistance ones, so that they never draw the one demonstration
        of the test socket. ``drawn_demo`` indexes all demonstrations either way. ``"low"`` is not
        the table's protocol; it measures how the single-demonstration baselines fare without the
        matching draw (docs/power-plug.md).
    contenders : sequence of :class:`.contenders.Contender`
        Methods brought by the user (see :func:`.protocol.run_experiment`), trained on all the
        demonstrations.

    Returns
    -------
    ExperimentRun
        ``experiment = "power_plug"``, ``config`` the test configuration; ``rows[method]`` the
        execution-metric dicts (:func:`.metrics.execution_metrics`, each with
        ``max_command_depth_mm`` added: deepest command past the seated pose); ``extras`` holds
        ``demo_success``, ``demos_discarded``, ``train`` ((config, n) pairs), ``test``, ``levels``,
        ``demo_peak_force_n``, ``demo_max_command_depth_mm``, ``single_demo_pool`` and ``timing_s``.
    """
    from .protocol import ExperimentRun  # lazy: protocol may import this module
    check_names(contenders)
    if single_demo_pool not in ("all", "low"):
        raise ValueError(f"single_demo_pool = {single_demo_pool!r}; choose 'all' or 'low'")
    if single_demo_pool == "low" and n_low < 1:
        raise ValueError("single_demo_pool = 'low' needs at least one low-resistance demonstration (n_low >= 1)")
    run_fn = _default_run_fn() if run_fn is None else run_fn
    des = design(n_low, n_high, low_level, high_level, base)
    train, high_cfg = des.train, des.test[0]
    low_cfg = powerplug_config(low_level, base)
    if not train:
        raise ValueError("need at least one demonstration")
    root = np.random.default_rng(seed)
    demo_rng, *method_rngs = root.spawn(1 + len(M.METHODS))
    t0 = time.perf_counter()
    demos, discarded = [], []
    for cfg, n in train:
        demos += collect_powerplug_demonstrations(cfg, n, demo_rng, run_fn, target_fn, operator, duration_s,
                                                  discarded=discarded)
        if progress:
            progress(f"{n} demonstrations of {cfg}")
    t_demos = time.perf_counter() - t0
    run = ExperimentRun(EXPERIMENT, high_cfg, seed, demos=demos)
    tg = {c: target_fn(c) for c in (low_cfg, high_cfg)}
    run.extras.update({
        "demo_success": [bool(d.success) for d in demos], "demos_discarded": len(discarded),
        "train": [list(x) for x in train], "test": [high_cfg],
        "levels": {"low": int(low_level), "high": int(high_level)},
        "demo_config": [d.config for d in demos],
        "demo_peak_force_n": [float(d.episode.peak_force_n) for d in demos],
        "demo_max_command_depth_mm": [_max_command_depth_mm(d.episode, tg[d.config]) for d in demos],
        "demo_duration_s": [d.duration_s for d in demos]})
    data = M.training_set(demos, align=hp.align)
    pool = [i for i, d in enumerate(demos) if single_demo_pool == "all" or d.config == low_cfg]
    run.extras["single_demo_pool"] = single_demo_pool
    timing = {"demos": t_demos}
    for m in methods:
        tm = time.perf_counter()
        rng = method_rngs[M.METHODS.index(m)]
        model = M.fit_model(m, data, hp, demos=demos) if m in ("ProMP", "ProDMP", "FA-ProDMP") else None
        rows, traces = [], []
        run_open = OpenLoopMemo(run_fn) if reuse_open_loop else run_fn
        for _ in range(n_exec):
            policy = M.make_policy(m, [demos[i] for i in pool] if model is None else model, rng, hp, data=data)
            ep, metrics = run_execution(run_open, high_cfg, policy, int(rng.integers(2**31)), duration_s,
                                        method=m, experiment=EXPERIMENT, seed=seed, index=len(rows))
            row = metrics.to_dict() | drawn_demo_fields(policy, demos, pool)
            row["max_command_depth_mm"] = None if ep is None else _max_command_depth_mm(ep, tg[high_cfg])
            rows.append(row)
            if keep_traces and ep is not None:
                traces.append(trace(ep, policy) | {"config": high_cfg, "index": rows[-1]["index"]})
                if m == "FA-ProDMP" and "conditioned" not in run.extras and policy.n_replans:
                    run.extras["conditioned"] = distribution_data(policy, data)
            if progress:
                progress(f"{m} {len(rows)}/{n_exec}")
        run.rows[m] = rows
        run.extras.setdefault("executions_reused", {})[m] = run_open.reused if reuse_open_loop else 0
        if keep_traces:
            run.traces[m] = traces
        timing[m] = time.perf_counter() - tm
    for c in contenders:
        tm = time.perf_counter()
        rows, traces = [], []
        for _, policy, ep, row in executions(c, demos, [high_cfg], n_exec, run_fn, seed=seed,
                                             experiment=EXPERIMENT, duration_s=duration_s):
            row["max_command_depth_mm"] = None if ep is None else _max_command_depth_mm(ep, tg[high_cfg])
            rows.append(row)
            if keep_traces and ep is not None:
                traces.append(trace(ep, policy) | {"config": high_cfg, "index": rows[-1]["index"]})
            if progress:
                progress(f"{c.name} {len(rows)}/{n_exec}")
        run.rows[c.name] = rows
        if keep_traces:
            run.traces[c.name] = traces
        timing[c.name] = time.perf_counter() - tm
    run.extras["timing_s"] = timing
    return run


def summary_lines(run) -> list[str]:
    """Markdown table of the row: method, successes, position error, peak force, replans, depth."""
    from .metrics import summarize
    lines = ["| method | successes | final position error cm (mean ± std) | peak force N (mean / max) | "
             "replanning events (mean) | deepest command past seat mm (mean) |", "|---|---|---|---|---|---|"]
    for m, rows in run.rows.items():
        s = summarize(rows)
        depths = [r["max_command_depth_mm"] for r in rows if r["max_command_depth_mm"] is not None]
        dmax = float(np.mean(depths)) if depths else float("nan")
        lines.append(f"| {m} | {s['n_success']}/{s['n']} | {s['position_error_cm_mean']:.3f} ± "
                     f"{s['position_error_cm_std']:.3f} | {s['peak_force_n_mean']:.1f} / {s['peak_force_n_max']:.1f} | "
                     f"{s['n_replans_mean']:.1f} | {dmax:.2f} |")
    return lines


def main(argv=None) -> None:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-low", type=int, default=7)
    ap.add_argument("--n-high", type=int, default=1)
    ap.add_argument("--n-exec", type=int, default=7)
    ap.add_argument("--low", type=lambda s: int(s, 16), default=LOW_LEVEL)
    ap.add_argument("--high", type=lambda s: int(s, 16), default=HIGH_LEVEL)
    ap.add_argument("--single-demo-pool", choices=("all", "low"), default="all",
                    help="the demonstrations CIC and DMP draw from (default all, Table I's protocol)")
    ap.add_argument("--out", default=None, help="write the executions as JSON here")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    run = run_powerplug_experiment(a.seed, a.n_low, a.n_high, a.n_exec, a.low, a.high,
                                   progress=lambda s: print(f"[{time.perf_counter() - t0:7.1f} s] {s}", flush=True),
                                   single_demo_pool=a.single_demo_pool)
    print("\n".join(summary_lines(run)))
    ex = run.extras
    print("demos:", list(zip(ex["demo_config"], [round(x, 1) for x in ex["demo_peak_force_n"]],
                             [round(x, 2) for x in ex["demo_max_command_depth_mm"]],
                             [round(x, 2) for x in ex["demo_duration_s"]])), "discarded", ex["demos_discarded"])
    print("timing s:", {k: round(v, 1) for k, v in ex["timing_s"].items()})
    if a.out:
        from .table import atomic_write_json
        atomic_write_json(a.out, {"rows": run.rows, "extras": ex, "seed": run.seed, "config": run.config})


if __name__ == "__main__":
    main()
