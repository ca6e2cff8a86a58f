"""Demonstrations collected once per training setup (:mod:`poempel_sim.experiments.demomemo`): the
same demonstrations, rows and generator state as collecting every time, on the 1-D model."""
import numpy as np
import pytest

from poempel_sim.experiments import protocol, toy1d
from poempel_sim.experiments import sweep as S
from poempel_sim.experiments.demomemo import DemonstrationMemo
from poempel_sim.experiments.geometry import toy_socket_target
from poempel_sim.experiments.operator import DemonstrationError, collect_demonstrations

SMALL = S.SweepSettings(n_demos=2, n_exec=1, duration_s=15.0)


def _counting(calls):
    def run(config, policy, seed, **kw):
        calls.append(config)
        return toy1d.run_episode(config, policy, seed, **kw)
    return run


def _assert_same_demos(a, b):
    assert [(d.config, d.seed, d.success) for d in a] == [(d.config, d.seed, d.success) for d in b]
    for x, y in zip(a, b):
        for name in ("t_s", "pos_m", "quat", "wrench_n"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))


def test_a_shared_training_is_collected_once_and_gives_the_same_rows():
    # the force experiment of D60077 trains on 360077 and F60077, as that of 360077 does
    kw = dict(methods=("CIC",), n_demos=2, n_exec=1, duration_s=15.0)
    memo, calls = DemonstrationMemo(), []
    protocol.run_experiment("force", "360077", 0, _counting(calls), toy_socket_target, demo_memo=memo, **kw)
    assert memo.collected == 2 and memo.reused == 0
    del calls[:]
    shared = protocol.run_experiment("force", "D60077", 0, _counting(calls), toy_socket_target, demo_memo=memo, **kw)
    assert memo.collected == 2 and memo.reused == 2
    assert set(calls) == {"D60077"}  # only the executions were simulated, no demonstration
    plain = protocol.run_experiment("force", "D60077", 0, toy1d.run_episode, toy_socket_target, **kw)
    assert shared.rows == plain.rows
    assert shared.extras["demo_success"] == plain.extras["demo_success"]
    assert shared.extras["demos_discarded"] == plain.extras["demos_discarded"]
    _assert_same_demos(shared.demos, plain.demos)


def test_the_generator_is_left_where_the_collection_left_it():
    memo = DemonstrationMemo()
    args = ("360077", 2)
    r1, r2, r3 = (np.random.default_rng(5) for _ in range(3))
    seeds1, seeds2, seeds3 = [], [], []
    d1 = memo.collect(*args, r1, toy1d.run_episode, toy_socket_target, discarded=seeds1)
    d2 = memo.collect(*args, r2, toy1d.run_episode, toy_socket_target, discarded=seeds2)
    d3 = collect_demonstrations(*args, r3, toy1d.run_episode, toy_socket_target, discarded=seeds3)
    assert (memo.collected, memo.reused) == (1, 1)
    assert r1.bit_generator.state == r2.bit_generator.state == r3.bit_generator.state
    assert seeds1 == seeds2 == seeds3
    _assert_same_demos(d2, d3)
    assert d2[0].pos_m is not d1[0].pos_m  # the caller's own copy
    d2[0].pos_m[:] = 0.0  # and changing it changes nothing the memo gives later
    _assert_same_demos(memo.collect(*args, np.random.default_rng(5), toy1d.run_episode, toy_socket_target), d3)
    # another generator state is another collection
    memo.collect(*args, np.random.default_rng(6), toy1d.run_episode, toy_socket_target)
    assert memo.collected == 2


def test_a_failed_collection_fails_again_with_its_message_and_without_simulating():
    # the 1-D model cannot teach the firm plug of layout 0 (docs/experiments.md, "The quick 1-D model")
    memo, calls = DemonstrationMemo(), []
    with pytest.raises(DemonstrationError) as first:
        memo.collect("FA0077", 1, np.random.default_rng(0), _counting(calls), toy_socket_target)
    n = len(calls)
    assert n == 3  # 3 n attempts
    with pytest.raises(DemonstrationError) as again:
        memo.collect("FA0077", 1, np.random.default_rng(0), _counting(calls), toy_socket_target)
    assert len(calls) == n
    assert str(again.value) == str(first.value)
    assert str(first.value) == "only 0 of 1 demonstrations of FA0077 succeeded in 3 attempts"


def test_the_sweep_runs_the_variants_that_share_training_in_one_job():
    tasks = [{"variant": v, "experiment": e, "seed": 0, "settings": S.SweepSettings()}
             for v in S.all_variants() for e in S.ADAPTATION_EXPERIMENTS]
    groups = S._share_training(tasks)
    assert sum(len(g) for g in groups) == len(tasks)
    for g in groups:
        designs = {(protocol.design(t["experiment"], t["variant"]).train, t["experiment"]) for t in g}
        assert len(designs) == 1
    # the force experiment trains on a variant's other digits at the soft and the firm level: the
    # four levels of the documented list that share the other digits share the training
    assert sorted(len(g) for g in groups) == [1] * 64 + [4] * 16
    assert [len(g) for g in groups][:16] == [4] * 16  # the long jobs first


def test_the_sweep_with_shared_demonstrations_gives_each_tasks_own_rows(tmp_path):
    variants, methods = ["360077", "D60077"], ("CIC",)
    swept, alone = [], []
    res = S.run_sweep(variants, tmp_path, _counting(swept), toy_socket_target, seeds=(0,), experiments=("force",),
                      methods=methods, settings=SMALL, workers=1)
    assert res.computed == 2
    for v in variants:
        own = S.run_task({"variant": v, "experiment": "force", "seed": 0, "methods": list(methods),
                          "settings": SMALL, "run_fn": _counting(alone), "target_fn": toy_socket_target})
        assert res.rows[(v, "force")] == own["rows"]
    # the firm plug's demonstrations (F60077 is no test setup here): once in the sweep, twice alone
    assert 0 < 2 * swept.count("F60077") == alone.count("F60077")
