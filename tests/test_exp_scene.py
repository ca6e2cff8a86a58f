"""The operator and the five methods on the real MuJoCo scene (small: about 20 s in total)."""
import numpy as np
import pytest

from poempel_cad.config import decode
from poempel_sim.experiments import methods as M
from poempel_sim.experiments.backends import resolve
from poempel_sim.experiments.operator import collect_demonstrations

CONFIG = "3A0077"  # Table I's base: soft plug, four grooves, target = third click


@pytest.fixture(scope="module")
def scene():
    return resolve("mujoco")


@pytest.fixture(scope="module")
def demos(scene):
    discarded = []
    d = collect_demonstrations(CONFIG, 3, np.random.default_rng(0), scene.run_fn, scene.target_fn,
                               discarded=discarded)
    return d, discarded


def test_operator_reaches_the_target_click_on_the_scene(demos):
    d, discarded = demos
    assert len(discarded) <= 3
    for x in d:
        ep = x.episode
        assert x.success and ep.seated_groove == 2, (x.seed, ep.seated_groove)
        # it noticed exactly the three clicks, each after the simulator's snap
        assert len(x.felt_clicks_s) == 3
        snaps = [c.time_s for c in ep.clicks][:3]
        assert [c.groove for c in ep.clicks][:3] == [0, 1, 2]
        assert np.all(np.array(x.felt_clicks_s) > np.array(snaps))
        assert x.duration_s < 10.0  # it ended the demonstration itself


def test_sensor_noise_follows_the_episode_seed(scene, demos):
    d, _ = demos
    pol = lambda: M.make_policy("CIC", d, np.random.default_rng(1))  # noqa: E731
    a = scene.run_fn(CONFIG, pol(), 11, duration_s=1.0)
    b = scene.run_fn(CONFIG, pol(), 12, duration_s=1.0)
    c = scene.run_fn(CONFIG, pol(), 11, duration_s=1.0)
    assert not np.array_equal(a.wrench_n, b.wrench_n)
    np.testing.assert_array_equal(a.wrench_n, c.wrench_n)


@pytest.mark.parametrize("method", M.METHODS)
def test_method_runs_end_to_end_on_the_scene(scene, demos, method):
    d, _ = demos
    pol = M.make_policy(method, d, np.random.default_rng(3))
    ep = scene.run_fn(CONFIG, pol, 5, duration_s=15.0)
    assert not ep.diverged
    assert ep.t_s[-1] < 14.0  # the policy ended the episode itself
    if method == "CIC":  # replaying a demonstration's command on its own setup seats the plug again
        assert ep.success, (ep.seated_groove, ep.position_error_m)
    else:  # nearer the target than half the groove pitch (2.5 mm): 3 mm would pass the wrong groove
        half_pitch_m = 0.5e-3 * min(np.diff(decode(CONFIG).groove_depths_mm))
        assert ep.position_error_m < half_pitch_m, (method, ep.seated_groove, ep.position_error_m)


@pytest.mark.slow
def test_modes_seat_both_sockets_of_experiment_3_where_one_gaussian_averages(scene):
    """Experiment 3 on the scene, 7 demonstrations per socket and one execution at each: ProDMP's one Gaussian ends between
    the sockets (24 mm apart), while FA-ProDMP with a mode per socket seats the plug in both."""
    import dataclasses
    from poempel_sim.experiments import protocol
    from poempel_sim.experiments.hyper import HYPER
    hp = dataclasses.replace(HYPER, modes="end_pose")
    run = protocol.run_experiment("position", protocol.table_config("position"), 3, scene.run_fn, scene.target_fn,
                                  methods=("ProDMP", "FA-ProDMP"), n_demos=7, n_exec=1, hp=hp)
    fa, pro = run.rows["FA-ProDMP"], run.rows["ProDMP"]
    assert sorted(r["config"] for r in fa) == sorted(protocol.design("position", CONFIG).test)
    assert all(r["success"] for r in fa), [(r["config"], r["position_error_cm"]) for r in fa]
    assert not any(r["success"] for r in pro)
    # between the sockets: each more than a groove pitch (2.5 mm) from its own seat
    assert all(r["position_error_cm"] > 0.25 for r in pro), [r["position_error_cm"] for r in pro]
