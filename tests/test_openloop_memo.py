"""Open-loop executions simulated once: the memo's episodes equal fresh simulations bit for bit."""
import numpy as np
import pytest

from poempel_sim.episode_types import SimulationDiverged
from poempel_sim.experiments.backends import resolve
from poempel_sim.experiments.methods import PlanPolicy, ReplanPolicy
from poempel_sim.experiments.openloop import OpenLoopMemo

CONFIG = "3A0077"


@pytest.fixture(scope="module")
def pushing_plan():
    """1.2 s: from the pre-insertion pose down through the socket entry until the plug presses on
    the first detent, so the measured force has contact in it."""
    target = resolve("mujoco").target_fn(CONFIG)
    depth = np.concatenate([np.linspace(-0.002, 0.004, 800), np.full(200, 0.004)])
    plan = np.array([target.point_at_depth(d) for d in depth])
    from poempel_sim.scene import scene_info
    return PlanPolicy(plan, scene_info(CONFIG).tcp_quat, settle_s=0.2)


def _same(a, b):
    np.testing.assert_array_equal(a.wrench_n, b.wrench_n)
    np.testing.assert_array_equal(a.actual_pos_m, b.actual_pos_m)
    assert a.peak_force_n == b.peak_force_n
    assert a.seed == b.seed and a.seated_groove == b.seated_groove
    assert a.position_error_m == b.position_error_m
    assert [(c.time_s, c.groove) for c in a.clicks] == [(c.time_s, c.groove) for c in b.clicks]


def test_reused_episode_equals_a_fresh_simulation_with_that_seed(pushing_plan):
    run = resolve("mujoco").run_fn
    memo = OpenLoopMemo(run)
    first = memo(CONFIG, pushing_plan, 11, duration_s=1.5)
    again = memo(CONFIG, pushing_plan, 12, duration_s=1.5)
    assert (memo.simulated, memo.reused) == (1, 1)
    fresh = run(CONFIG, pushing_plan, 12, duration_s=1.5)
    _same(again, fresh)
    assert first.peak_force_n > 2.0  # the plan does touch the socket
    # another seed's noise: the measurements differ, the motion does not
    assert not np.array_equal(first.wrench_n, again.wrench_n)
    np.testing.assert_array_equal(first.actual_pos_m, again.actual_pos_m)


def test_other_setups_durations_and_closed_loop_policies_are_simulated(pushing_plan):
    calls = []

    def run_fn(config, policy, seed, *, duration_s=None, keep_true_wrench=False):
        calls.append((config, seed, duration_s, keep_true_wrench))
        return seed

    run_fn.resense = lambda result, seed: ("resensed", seed)
    memo = OpenLoopMemo(run_fn)
    memo("A", pushing_plan, 1, duration_s=2.0)
    memo("B", pushing_plan, 2, duration_s=2.0)
    memo("A", pushing_plan, 3, duration_s=3.0)
    assert memo("A", pushing_plan, 4, duration_s=2.0) == ("resensed", 4)
    closed = ReplanPolicy.__new__(ReplanPolicy)
    memo("A", closed, 5, duration_s=2.0)
    memo("A", closed, 6, duration_s=2.0)
    assert [c[1] for c in calls] == [1, 2, 3, 5, 6]
    assert [c[3] for c in calls] == [True, True, True, False, False]


def test_a_diverging_plan_diverges_for_every_seed_with_its_seed_in_the_message(pushing_plan):
    def run_fn(config, policy, seed, *, duration_s=None, keep_true_wrench=False):
        raise SimulationDiverged(f"episode {config} seed {seed} (cartesian) diverged at t = 0.5 s: NaN")

    run_fn.resense = lambda result, seed: result
    memo = OpenLoopMemo(run_fn)
    with pytest.raises(SimulationDiverged, match="seed 7 "):
        memo(CONFIG, pushing_plan, 7, duration_s=1.0)
    with pytest.raises(SimulationDiverged, match="seed 8 "):
        memo(CONFIG, pushing_plan, 8, duration_s=1.0)
    assert (memo.simulated, memo.reused) == (1, 1)


def test_episode_functions_without_resense_are_passed_through(pushing_plan):
    seeds = []

    def run_fn(config, policy, seed, *, duration_s=None):
        seeds.append(seed)
        return seed

    memo = OpenLoopMemo(run_fn)
    assert [memo(CONFIG, pushing_plan, s, duration_s=1.0) for s in (1, 2)] == [1, 2]
    assert memo.reused == 0


def test_protocol_simulates_each_mean_plan_once_per_test_setup():
    """ProMP and ProDMP execute their mean: of 3 executions per test setup, 2 come from the memo;
    FA-ProDMP reads the force and is simulated every time."""
    from poempel_sim.experiments import protocol, toy1d
    from poempel_sim.experiments.geometry import toy_socket_target
    simulated = []

    def run(config, policy, seed, *, duration_s=None, keep_true_wrench=False):
        if type(policy) is not PlanPolicy or keep_true_wrench:
            simulated.append(type(policy).__name__)
        return toy1d.run_episode(config, policy, seed, duration_s=duration_s)

    run.resense = lambda result, seed: result
    out = protocol.run_experiment("force", "D60077", 0, run, toy_socket_target,
                                  methods=("ProMP", "FA-ProDMP"), n_demos=2, n_exec=3)
    assert out.extras["executions_reused"] == {"ProMP": 2, "FA-ProDMP": 0}
    assert simulated.count("PlanPolicy") == 1 and simulated.count("ReplanPolicy") == 3
    plain = protocol.run_experiment("force", "D60077", 0, run, toy_socket_target, methods=("ProMP",),
                                    n_demos=2, n_exec=3, reuse_open_loop=False)
    assert plain.extras["executions_reused"] == {"ProMP": 0}


def test_a_replay_on_the_demonstrations_own_setup_goes_on_from_its_end_bit_for_bit():
    """CIC replays a demonstration on the setup it was recorded on: the same commands, so the same
    physics until the demonstration ended. The memo starts the replay there and simulates only its
    settle time; every array and outcome equals the replay simulated from the start, with its own
    seed's measurement."""
    import functools

    from poempel_sim.experiments.hyper import HYPER
    from poempel_sim.experiments.operator import record_demonstration
    be = resolve("mujoco")
    keep = functools.partial(be.run_fn, keep_true_wrench=True, keep_resume_point=True)
    demo = record_demonstration(CONFIG, 3, keep, be.target_fn)
    assert demo.success and len(demo.episode.clicks) >= 3  # it clicked through the grooves
    replay = PlanPolicy(demo.pos_m, demo.quat[-1], HYPER.settle_s)
    memo = OpenLoopMemo(be.run_fn, [demo])
    resumed = memo(CONFIG, replay, 21, duration_s=20.0)
    assert (memo.simulated, memo.resumed) == (1, 1)
    assert resumed.info["steps"] - len(demo.t_s) == round(HYPER.settle_s / 1e-3)
    fresh = be.run_fn(CONFIG, replay, 21, duration_s=20.0, keep_true_wrench=True)
    _same(resumed, fresh)
    for f in ("t_s", "commanded_pos_m", "commanded_quat", "actual_quat"):
        np.testing.assert_array_equal(getattr(resumed, f), getattr(fresh, f))
    np.testing.assert_array_equal(resumed.info["true_wrench_n"], fresh.info["true_wrench_n"])
    for k in ("steps", "final_depth_m", "max_penetration_m"):
        assert resumed.info[k] == fresh.info[k]
    assert resumed.target_groove == fresh.target_groove and resumed.success == fresh.success
    # another setup, or a plan that is not the demonstration's, is simulated from the start
    other = PlanPolicy(demo.pos_m[:-1], demo.quat[-1], HYPER.settle_s)
    memo(CONFIG, other, 22, duration_s=20.0)
    assert (memo.simulated, memo.resumed) == (2, 1)


def test_only_the_cartesian_controller_resumes_whichever_partial_selects_it():
    """``run_episode`` goes on from a demonstration's end only with the Python Cartesian controller,
    so the scene's episode function resumes exactly when the keywords bound to it select that one."""
    import functools

    from poempel_sim.experiments import toy1d
    from poempel_sim.experiments.openloop import resumes
    cartesian, fast = resolve("mujoco").run_fn, resolve("mujoco", controller="fast").run_fn
    assert resumes(cartesian) and resumes(functools.partial(cartesian, start_from=CONFIG))
    assert not resumes(fast) and not resumes(functools.partial(fast, start_from=CONFIG))
    assert resumes(functools.partial(fast, controller="cartesian"))  # the outer keyword is the call's
    assert not resumes(toy1d.run_episode)


def test_an_experiment_runs_with_the_in_mujoco_controller():
    """`poempel evaluate --controller fast`: the demonstrations are recorded without a resume point
    (which that controller cannot keep), and the CIC replay of one of them on its own setup seats the
    plug, as it does with the Python controller."""
    from poempel_sim.experiments import protocol
    be = resolve("mujoco", controller="fast")
    run = protocol.run_experiment("replay", CONFIG, 0, be.run_fn, be.target_fn, methods=("CIC",),
                                  n_demos=2, n_exec=1)
    assert all(run.extras["demo_success"]) and len(run.rows["CIC"]) == 1
    assert run.rows["CIC"][0]["success"]
