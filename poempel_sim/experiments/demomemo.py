"""Demonstrations collected once per training setup and generator state, and given again after.

The operator's demonstrations of a setup depend only on the setup, the number wanted, the state of
the generator their seeds are drawn from, and the episode, target and operator settings. Runs that
train on the same setups from the same seed therefore collect the same demonstrations:

* in the sweep, the force experiment of a variant trains on that variant at the soft and the firm
  level, so the variants that differ only in their stiffness level (four in the documented 64)
  share both training setups, and their collections are equal, attempt for attempt;
* in Table I, demonstration replay and the force row both start with the base setup's soft
  demonstrations, drawn from a generator in the same state;
* the hyper-parameter validation runs each candidate on the demonstrations of one seed.

:class:`DemonstrationMemo` collects each (setup, generator state, settings) once. Later requests get
copies of the same demonstrations and discarded seeds, and the generator is left in the state the
collection left it in, so everything drawn after is unchanged too. A collection that fails (too few
seated demonstrations, a setup the scene refuses) fails again with the same message and without
simulating. The results are byte-identical to collecting every time (``tests/test_demo_memo.py``).
"""
from __future__ import annotations

import copy
import json
from typing import Callable

import numpy as np

from .operator import DemonstrationError, OperatorParams, collect_demonstrations
from .sources import fn_identity


class DemonstrationMemo:
    """:func:`.operator.collect_demonstrations`, each distinct collection simulated once.

    Use one memo for runs that may share training setups (one sweep job, one Table I seed); its
    entries are kept in memory, a few MB per collection.

    Attributes
    ----------
    collected, reused : int
        Collections simulated, and collections given from the memo.
    """

    def __init__(self):
        self._entries: dict = {}
        self.collected = 0
        self.reused = 0

    def collect(self, config: str, n: int, rng: np.random.Generator, run_fn: Callable, target_fn: Callable,
                params: OperatorParams = OperatorParams(), duration_s: float = 20.0,
                max_attempts: int | None = None, discarded: list | None = None,
                operator_cls: type = None) -> list:
        """As :func:`.operator.collect_demonstrations`, from the memo when this collection was made before.

        Returns
        -------
        list of Demonstration
            The caller's own objects (copies of the memo's).

        Raises
        ------
        DemonstrationError, SetupRefused
            As the collection did, with the same message (any other error is not kept: it
            propagates with its traceback).
        """
        from poempel_sim.scene import SetupRefused
        key = json.dumps([str(config), int(n), rng.bit_generator.state, fn_identity(run_fn), fn_identity(target_fn),
                          repr(params), float(duration_s), max_attempts, fn_identity(operator_cls)],
                         sort_keys=True, default=str)
        hit = self._entries.get(key)
        if hit is None:
            seeds, demos, error = [], None, None
            try:
                demos = collect_demonstrations(config, n, rng, run_fn, target_fn, params, duration_s,
                                               max_attempts, seeds, operator_cls)
            except (DemonstrationError, SetupRefused) as e:  # properties of the setup: keep, to fail again
                error = e
            hit = self._entries[key] = (demos, seeds, rng.bit_generator.state, error)
            self.collected += 1
        else:
            self.reused += 1
            rng.bit_generator.state = hit[2]
        demos, seeds, _, error = hit
        if discarded is not None:
            discarded += seeds
        if error is not None:
            raise type(error)(*error.args)
        return copy.deepcopy(demos)
