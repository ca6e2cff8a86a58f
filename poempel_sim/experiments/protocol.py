"""The four experiments of Table I, as functions of a base configuration and a seed.

================  ==============================================================================
experiment        protocol (7 demonstrations per setup, 7 executions per method and test setup)
================  ==============================================================================
replay            1. Demonstration replay: train and test on the base setup (soft plug, vertical).
force             2. Vertical force adaptation: 7 demos on the soft plug (level ``SOFT_LEVEL``) and
                  7 on the firm plug (level ``FIRM_LEVEL``); test on the setup's own plug. Table I
                  tests on the firm plug.
position          3. Horizontal position adaptation: 7 demos at each of two grid rows, the setup's
                  row and the next one (``POSITION_OFFSET_ROWS`` = 1 pitch, 24 mm along Y), with
                  the socket horizontal along Y (``POSITION_HOLDERS``) so that the two sockets
                  are 24 mm apart along the insertion axis; every episode starts from one pose;
                  test at both positions.
power_plug        4. Electrical power plug: :mod:`.powerplug_row` (MuJoCo scene only).
================  ==============================================================================

Seeds: ``root = np.random.default_rng(seed)`` and ``root.spawn`` gives one generator for the
demonstrations and one per method, so a method's draws do not depend on which other methods run
(this is what makes the per-method cache of the sweep exact).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from poempel_cad.config import Config, decode

from . import methods as M
from .contenders import check_names, executions
from .demomemo import DemonstrationMemo
from .hyper import HYPER, MethodHyperParams
from .metrics import distribution_data, drawn_demo_fields, run_execution, trace
from .openloop import OpenLoopMemo, resumes
from .operator import OperatorParams, collect_demonstrations

#: Table I's base setup: level-3 plug (soft), four grooves 2.5 mm apart with the third as target (so
#: pushing through to the fourth is a failure too), vertical socket in the middle of the grid.
BASE_CONFIG = "3A0077"
SOFT_LEVEL = 3
#: Level F, the firmest: with the arm's 4000 N/m impedance the soft plug's demonstrations wind the
#: spring up about 1 mm and the firm plug's 3-4 mm (13-19 N against 3-7 N while pushing, measured on
#: the demonstrations). Level C (the first choice) gave its demonstrations only about 1 mm more
#: command depth than the soft plug's, less than the ±15 % timing spread of the operator moves the
#: command at a given phase, so the two kinds of demonstration barely differed in position.
FIRM_LEVEL = 15
POSITION_OFFSET_ROWS = 1
#: Holders of the position experiment: socket yawed 90° and horizontal (tilt 90°, opening towards
#: +y), plug holder at 90° (the flange stays above the plug), so the insertion axis is −y and the
#: two grid rows put the sockets 24 mm apart *along* it. Every episode of the experiment starts
#: from the nearer socket's pre-insertion pose (``Design.start``), as a robot returns to one home
#: pose between demonstrations: from there the farther socket is touched later, which is what the
#: force tells FA-ProDMP. (The first version used 30° inclinations, ``3A15xy``, because every
#: horizontal setup was refused: the plug holder's fan hit the grid plate. It moved the socket
#: 20.8 mm across the axis and 12 mm along it, and the averaged path touched neither socket.
#: The socket holder's bore now stands 46 mm above the plate, see ``SocketHolderParams``.)
POSITION_HOLDERS = {"holder_roll": 0, "plug_tilt": 3, "socket_yaw": 1, "socket_tilt": 3}
EXPERIMENTS = ("replay", "force", "position", "power_plug")
EXPERIMENT_TITLES = {
    "replay": "1. Demonstration replay",
    "force": "2. Vertical force adaptation",
    "position": "3. Horizontal position adaptation",
    "power_plug": "4. Electrical power plug",
}


@dataclass(frozen=True)
class Design:
    """Training setups (config, n demos) and test setups of one experiment."""

    key: str
    train: tuple
    test: tuple
    start: str | None = None
    """Configuration whose pre-insertion pose starts every episode (None: each setup its own)."""


def design(experiment: str, config: str | Config, n_demos: int = 7) -> Design:
    """The training and test setups of ``experiment`` for a configuration.

    For ``replay`` and ``position`` the configuration is the base; for ``force`` it is the *test*
    setup (its other digits with the soft and firm levels give the training setups).
    """
    cfg = decode(config) if isinstance(config, str) else config
    if experiment == "replay":
        return Design("replay", ((cfg.code, n_demos),), (cfg.code,))
    if experiment == "force":
        soft, firm = cfg.replace(stiffness_level=SOFT_LEVEL), cfg.replace(stiffness_level=FIRM_LEVEL)
        return Design("force", ((soft.code, n_demos), (firm.code, n_demos)), (cfg.code,))
    if experiment == "position":
        lo = max(0, min(cfg.grid_y, 15 - POSITION_OFFSET_ROWS))
        inc = cfg.replace(**POSITION_HOLDERS)
        a, b = inc.replace(grid_y=lo), inc.replace(grid_y=lo + POSITION_OFFSET_ROWS)
        return Design("position", ((a.code, n_demos), (b.code, n_demos)), (a.code, b.code), start=b.code)
    if experiment == "power_plug":  # its own base and levels: see powerplug_row
        from .powerplug_row import design as powerplug_design
        return powerplug_design(n_low=n_demos)
    raise ValueError(f"unknown experiment {experiment!r}; choose one of {', '.join(EXPERIMENTS)}")


def table_config(experiment: str, base: str | Config = BASE_CONFIG) -> str:
    """The configuration handed to :func:`design` for Table I (the force row tests the firm plug)."""
    cfg = decode(base) if isinstance(base, str) else base
    return cfg.replace(stiffness_level=FIRM_LEVEL).code if experiment == "force" else cfg.code


@dataclass
class ExperimentRun:
    """Results of one experiment for one seed.

    Attributes
    ----------
    rows : dict method -> list of execution-metric dicts
    demos : list of Demonstration
    traces : dict method -> list of dict (downsampled time series, only with ``keep_traces``;
        a diverged execution has none, so each carries its row's ``index``)
    extras : dict (e.g. prior and conditioned distributions for the figures)
    """

    experiment: str
    config: str
    seed: int
    rows: dict = field(default_factory=dict)
    demos: list = field(default_factory=list)
    traces: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)


def run_experiment(experiment: str, config: str | Config, seed: int, run_fn: Callable, target_fn: Callable,
                   *, methods=M.METHODS, n_demos: int = 7, n_exec: int = 7, duration_s: float = 20.0,
                   hp: MethodHyperParams = HYPER, operator: OperatorParams = OperatorParams(),
                   keep_traces: bool = False, reuse_open_loop: bool = True, contenders=(),
                   demo_memo: DemonstrationMemo | None = None) -> ExperimentRun:
    """Collect the demonstrations and run ``n_exec`` executions per method and test setup.

    Parameters
    ----------
    experiment : {"replay", "force", "position", "power_plug"}
    config : str or Config
        See :func:`design` (ignored for ``power_plug``, which has its own setups).
    seed : int
    run_fn : callable
        ``run_fn(config, policy, seed, duration_s=...) -> EpisodeResult`` (the MuJoCo runner or
        :func:`.toy1d.run_episode`).
    target_fn : callable
        ``target_fn(config) -> SocketTarget`` for the operator.
    methods : sequence of str
        Subset of :data:`~.methods.METHODS` to run (draws do not depend on the subset).
    reuse_open_loop : bool
        Simulate each open-loop plan once per test setup and measure its repeats with their own
        seeds (:class:`.openloop.OpenLoopMemo`; the rows are the same either way). False
        simulates every execution (the reference of ``benchmarks/bench_sweep.py``).
    contenders : sequence of :class:`.contenders.Contender`
        Methods brought by the user, run after the built-in ones on the same demonstrations and
        test setups; their rows and traces are keyed by their names.
    demo_memo : DemonstrationMemo, optional
        Collect the demonstrations through this memo, which gives a collection already made by
        another run from it (the same demonstrations; :mod:`.demomemo`). Default: collect them.
    """
    check_names(contenders)
    if experiment == "power_plug":
        from .powerplug_row import run_powerplug_experiment
        return run_powerplug_experiment(seed, n_low=n_demos, n_exec=n_exec, run_fn=run_fn, keep_traces=keep_traces,
                                        methods=methods, duration_s=duration_s, hp=hp,
                                        reuse_open_loop=reuse_open_loop, contenders=contenders)
    des = design(experiment, config, n_demos)
    if des.start is not None:
        run_fn = functools.partial(run_fn, start_from=des.start)
    root = np.random.default_rng(seed)
    demo_rng, *method_rngs = root.spawn(1 + len(M.METHODS))
    demos, discarded = [], []
    collect = collect_demonstrations if demo_memo is None else demo_memo.collect
    demo_fn = run_fn
    if reuse_open_loop and resumes(run_fn):
        # the same demonstrations, with what a CIC replay on their setup needs to go on from their end
        demo_fn = functools.partial(run_fn, keep_true_wrench=True, keep_resume_point=True)
    for cfg, n in des.train:
        demos += collect(cfg, n, demo_rng, demo_fn, target_fn, operator, duration_s, discarded=discarded)
    run = ExperimentRun(experiment, decode(config).code if isinstance(config, str) else config.code, seed,
                        demos=demos)
    run.extras["demo_success"] = [bool(d.success) for d in demos]
    run.extras["demos_discarded"] = len(discarded)
    data = M.training_set(demos, align=hp.align)
    for m in methods:
        rng = method_rngs[M.METHODS.index(m)]
        model = M.fit_model(m, data, hp, demos=demos) if m in ("ProMP", "ProDMP", "FA-ProDMP") else None
        rows, traces = [], []
        run_open = OpenLoopMemo(run_fn, demos) if reuse_open_loop else run_fn
        for test_cfg in des.test:
            for i in range(n_exec):
                policy = M.make_policy(m, demos if model is None else model, rng, hp, data=data)
                ep, metrics = run_execution(run_open, test_cfg, policy, int(rng.integers(2**31)), duration_s,
                                            method=m, experiment=experiment, seed=seed, index=len(rows))
                rows.append(metrics.to_dict() | drawn_demo_fields(policy, demos))
                if keep_traces and ep is not None:
                    traces.append(trace(ep, policy) | {"config": test_cfg, "index": rows[-1]["index"]})
                    if m == "FA-ProDMP" and "conditioned" not in run.extras and policy.n_replans:
                        run.extras["conditioned"] = distribution_data(policy, data)
        run.rows[m] = rows
        run.extras.setdefault("executions_reused", {})[m] = run_open.reused if reuse_open_loop else 0
        if keep_traces:
            run.traces[m] = traces
    for c in contenders:
        rows, traces = [], []
        for test_cfg, policy, ep, row in executions(c, demos, des.test, n_exec, run_fn, seed=seed,
                                                    experiment=experiment, duration_s=duration_s):
            rows.append(row)
            if keep_traces and ep is not None:
                traces.append(trace(ep, policy) | {"config": test_cfg, "index": rows[-1]["index"]})
        run.rows[c.name] = rows
        if keep_traces:
            run.traces[c.name] = traces
    return run
