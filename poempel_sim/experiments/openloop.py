"""Open-loop executions simulated once per plan: the same physics, measured with each seed's noise.

An open-loop method (CIC, DMP, and ProMP and ProDMP executing their mean) sends a command that
does not depend on what the sensor measures, and the sensor model does not act on the physics. Two
executions of one plan on one setup are therefore the same episode except for the measured wrench:
ProMP's and ProDMP's seven executions of their mean are one motion seven times, and CIC and DMP
repeat a motion whenever they draw a demonstration again. :class:`OpenLoopMemo` simulates each
distinct (setup, plan) once, keeps the wrench before the sensor model, and gives every later
execution the same episode measured with its own seed
(:func:`poempel_sim.episode.resense`). The rows are bit-identical to simulating every execution
(``tests/test_openloop_memo.py``); in the sweep this skips about a third of the executions.

FA-ProDMP reads the measured force, so its executions are always simulated.

A CIC execution that replays a demonstration on the setup it was recorded on sends, step for step,
the commands the operator sent, so its physics is the demonstration's until the demonstration
ended; the replay then holds the last command for its settle time. Given the demonstrations
(``OpenLoopMemo(run_fn, demos=...)``, recorded with ``keep_resume_point``), the memo starts such
an execution where its demonstration stopped (``run_episode(resume_from=...)``) and simulates only
the hold: in the documented sweep 525 of the 1274 CIC executions, each about 5 s of physics
shorter. The rows are bit-identical again (``tests/test_openloop_memo.py``).
"""
from __future__ import annotations

import functools
import hashlib

import numpy as np

from poempel_sim.episode_types import SimulationDiverged

from .methods import PlanPolicy


def unwrap(fn, bound: dict | None = None):
    """The function under any ``functools.partial`` around ``fn``. Given a dict ``bound``, also
    collects into it the keywords that the partials bind, an outer partial's winning as in a call."""
    while isinstance(fn, functools.partial):
        if bound is not None:
            for k, v in fn.keywords.items():
                bound.setdefault(k, v)
        fn = fn.func
    return fn


def resumes(run_fn) -> bool:
    """Whether ``run_fn``'s episodes can go on from where a demonstration stopped
    (``resume_from``).

    The episode function under any ``functools.partial`` declares it with an attribute ``resumes``:
    a bool, or a predicate of the keywords that the partials bind. The predicate form is what lets
    the scene say that it resumes with one controller only, whichever partial selects it."""
    bound: dict = {}
    flag = getattr(unwrap(run_fn, bound), "resumes", False)
    return bool(flag(bound)) if callable(flag) else bool(flag)


def _digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=float).tobytes()).hexdigest()


def _plan_key(config: str, policy, duration_s) -> tuple | None:
    """What fixes an open-loop episode besides the seed (None: the policy is not open loop)."""
    if type(policy) is not PlanPolicy:
        return None
    # the last three entries are also the key of the demonstration a CIC plan may replay
    return (duration_s, policy.n_end, policy.plan_pos_m.shape, str(config), _digest(policy.plan_pos_m),
            policy.quat.tobytes())


class OpenLoopMemo:
    """``run_fn`` wrapper that simulates each open-loop plan once per setup (see the module doc).

    Parameters
    ----------
    run_fn : callable
        ``run_fn(config, policy, seed, duration_s=...) -> EpisodeResult``. The memo is used only
        when the episode function (under any ``functools.partial``) has a ``resense(result,
        seed)`` attribute and accepts ``keep_true_wrench=True``; otherwise every call is passed on.
    demos : sequence of Demonstration
        The experiment's demonstrations. Used when the episode function also has ``resumes =
        True`` (it accepts ``resume_from``) and a demonstration's episode kept its resume point.

    Attributes
    ----------
    simulated, reused : int
        Open-loop episodes simulated and episodes given from the memo.
    resumed : int
        Of the simulated ones, those that went on from the end of their demonstration.
    """

    def __init__(self, run_fn, demos=()):
        self.run_fn = run_fn
        self._resense = getattr(unwrap(run_fn), "resense", None)
        self._episodes: dict = {}
        self._prefixes: dict = {}
        if self._resense is not None and resumes(run_fn):
            for d in demos:
                ep = getattr(d, "episode", None)
                if ep is None or "resume_point" not in ep.info or not len(ep.commanded_quat):
                    continue
                q = ep.commanded_quat
                if np.all(q == q[-1]):  # a plan has one orientation; the operator's is constant
                    self._prefixes[(str(d.config), _digest(ep.commanded_pos_m), q[-1].tobytes())] = ep
        self.simulated = 0
        self.reused = 0
        self.resumed = 0

    def __call__(self, config, policy, seed, *, duration_s=None):
        key = _plan_key(config, policy, duration_s) if self._resense is not None else None
        if key is None:
            return self.run_fn(config, policy, seed, duration_s=duration_s)
        hit = self._episodes.get(key)
        if hit is None:
            self.simulated += 1
            kw = {"keep_true_wrench": True}
            prefix = self._prefixes.get(key[-3:])
            if prefix is not None:  # a replay of this demonstration on its own setup: go on from its end
                kw["resume_from"] = prefix
                self.resumed += 1
            try:
                ep = self.run_fn(config, policy, seed, duration_s=duration_s, **kw)
            except SimulationDiverged as e:
                self._episodes[key] = (int(seed), str(e))
                raise
            self._episodes[key] = ep
            return ep
        self.reused += 1
        if isinstance(hit, tuple):  # the plan diverges whatever the seed; say so with this seed
            first_seed, msg = hit
            raise SimulationDiverged(msg.replace(f" seed {first_seed} ", f" seed {int(seed)} ", 1))
        return self._resense(hit, int(seed))
