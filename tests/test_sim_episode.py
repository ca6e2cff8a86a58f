"""run_episode on the real scene: holding, a straight insertion with clicks, both controller paths,
divergence and the authors' CSV round trip."""
from __future__ import annotations

import numpy as np
import pytest

from poempel_cad import socket as socket_mod
from poempel_cad.build import PLUG_PARAMS, SOCKET_PARAMS
from poempel_cad.config import DEFAULT_CONFIG
from poempel_sim import episode as E
from poempel_sim import scene as S
from poempel_sim.episode_types import EpisodeResult, SimulationDiverged
from poempel_sim.experiments.backends import SCENE_FORCE_NOISE_N
from poempel_sim.experiments.operator import OperatorParams


@pytest.fixture(scope="module")
def insertion():
    """The straight insertion of the default configuration (the crest commanded 1 mm past the target
    groove in 3 s), through both controllers. (Commanded past the *last* groove, 15 mm, the click jump
    carries the plug beyond the last groove onto the bore below it, where friction holds it unseated.)"""
    out = {}
    target = S.scene_info(DEFAULT_CONFIG).target_depth_m
    for c in ("cartesian", "fast"):
        policy = E.StraightInsertion(DEFAULT_CONFIG, tcp_past_entry_m=target + 1e-3, push_s=3.0)
        out[c] = E.run_episode(DEFAULT_CONFIG, policy, controller=c, duration_s=policy.duration_s)
    return out


@pytest.mark.parametrize("controller", ["cartesian", "fast"])
def test_hold_at_pre_insertion_pose(controller):
    info = S.scene_info(DEFAULT_CONFIG)
    r = E.run_episode(DEFAULT_CONFIG, seed=0, duration_s=0.5, controller=controller)
    assert isinstance(r, EpisodeResult) and len(r.t_s) == 500
    drift = np.linalg.norm(r.actual_pos_m - info.pre_insertion_pos_m, axis=1).max()
    assert drift < 1e-6
    assert np.abs(r.wrench_n[:, :3]).max() < 0.05   # N: no contact, tool weight removed
    assert r.clicks == [] and r.seated_groove is None and not r.diverged
    np.testing.assert_allclose(r.commanded_pos_m, np.broadcast_to(info.pre_insertion_pos_m, (500, 3)))


def test_straight_insertion_clicks_and_seats(insertion):
    r = insertion["cartesian"]
    # commanded 1 mm past the target groove (the third click of 3A0077): clicks 1, 2, 3 and seated there
    assert [c.groove for c in r.clicks][:3] == [0, 1, 2]
    assert [c.groove for c in r.clicks] == sorted(c.groove for c in r.clicks)
    assert r.seated_groove == r.target_groove == 2 and r.success
    assert r.peak_force_n > 2.0
    assert r.info["max_penetration_m"] < E.MAX_PENETRATION_M
    # the measured force along the insertion axis pushes into the socket (Franka sign: what the
    # tool exerts on the environment)
    info = S.scene_info(DEFAULT_CONFIG)
    f_axis = r.wrench_n[:, :3] @ info.insertion_axis
    assert f_axis.max() > 2.0


def test_both_controller_paths_agree(insertion, capsys):
    """Up to the first click (approach, entrance, sliding) the same motion within the groove's free
    play (0.295 mm), both click into groove 1 within the operator's shortest reaction delay (50 ms),
    and the peak force within the experiments' force noise (0.5 N). The fast path has no null space,
    torque-rate limit or Coriolis compensation; after the first click the click timing differs by
    tens of ms and the runs diverge, so later peaks are not compared. tests/test_sim_control.py
    explains the bounds and has the detailed comparison."""
    a, b = insertion["cartesian"], insertion["fast"]
    assert a.clicks and b.clicks and a.clicks[0].groove == b.clicks[0].groove == 0
    upto = a.t_s <= max(a.clicks[0].time_s, b.clicks[0].time_s)
    dpos = np.linalg.norm(a.actual_pos_m[upto] - b.actual_pos_m[upto], axis=1).max()
    pa, pb = (np.linalg.norm(r.wrench_n[upto, :3], axis=1).max() for r in (a, b))
    with capsys.disabled():
        print(f"\n[paths] up to the first click: max |Δpos| {dpos * 1e3:.3f} mm, peak force {pa:.2f} / {pb:.2f} N; "
              f"clicks {[round(c.time_s, 3) for c in a.clicks]} / {[round(c.time_s, 3) for c in b.clicks]}, "
              f"steps/s {a.info['steps_per_s']:.0f} / {b.info['steps_per_s']:.0f}")
    assert dpos < socket_mod.free_play_mm(SOCKET_PARAMS, PLUG_PARAMS) * 1e-3
    assert abs(a.clicks[0].time_s - b.clicks[0].time_s) < OperatorParams().reaction_s[0]
    assert abs(pa - pb) < SCENE_FORCE_NOISE_N


def test_policy_sees_observations_and_can_stop():
    info = S.scene_info(DEFAULT_CONFIG)
    seen = []

    def policy(obs):
        seen.append((obs.step, obs.t_s))
        assert obs.ee_pos_m.shape == (3,) and obs.wrench_n.shape == (6,)
        return info.pre_insertion_pos_m, info.tcp_quat, obs.step >= 99

    r = E.run_episode(DEFAULT_CONFIG, policy, duration_s=1.0, record_every=10)
    assert len(seen) == 100 and seen[0] == (0, 0.0)
    assert len(r.t_s) == 10


def test_a_policy_may_skip_orientation_and_velocity():
    # a policy that declares it reads neither gets NaN there, and the episode is the same
    info = S.scene_info(DEFAULT_CONFIG)
    seen = {}

    class Push:
        def __init__(self, lean):
            self.reads_orientation_and_velocity = not lean

        def __call__(self, obs):
            seen.setdefault(self.reads_orientation_and_velocity, []).append(
                (obs.ee_quat.copy(), obs.ee_vel_m_s.copy()))
            return info.pre_insertion_pos_m + [0.0, 0.0, -0.02 * min(obs.t_s, 0.2)], info.tcp_quat

    full = E.run_episode(DEFAULT_CONFIG, Push(lean=False), seed=3, duration_s=0.3)
    lean = E.run_episode(DEFAULT_CONFIG, Push(lean=True), seed=3, duration_s=0.3)
    for name in ("actual_pos_m", "actual_quat", "commanded_pos_m", "wrench_n"):
        np.testing.assert_array_equal(getattr(full, name), getattr(lean, name))
    assert all(np.isnan(q).all() and np.isnan(v).all() for q, v in seen[False])
    q_full, v_full = seen[True][150]
    assert np.isfinite(q_full).all() and abs(np.linalg.norm(q_full) - 1.0) < 1e-12
    # the velocity it saw is the motion of the recorded position (central difference, 1 kHz)
    dx = (full.actual_pos_m[150] - full.actual_pos_m[148]) / 2e-3
    np.testing.assert_allclose(v_full, dx, atol=2e-4)


def test_the_lean_declaration_is_not_inherited():
    # a subclass may read more than its base, so it is given everything unless it declares otherwise
    from poempel_sim.experiments.methods import PlanPolicy
    info = S.scene_info(DEFAULT_CONFIG)
    seen = []

    class Watching(PlanPolicy):
        def __call__(self, obs):
            seen.append(obs.ee_vel_m_s.copy())
            return super().__call__(obs)

    plan = np.repeat(info.pre_insertion_pos_m[None], 200, axis=0)
    E.run_episode(DEFAULT_CONFIG, Watching(plan, info.tcp_quat, settle_s=0.0), seed=0, duration_s=0.05)
    assert seen and all(np.isfinite(v).all() for v in seen)
    assert E._reads_orientation_and_velocity(PlanPolicy(plan, info.tcp_quat, settle_s=0.0)) is False
    assert E._reads_orientation_and_velocity(Watching(plan, info.tcp_quat, settle_s=0.0)) is True
    assert E._reads_orientation_and_velocity(lambda obs: None) is True


def test_no_lean_policy_reads_what_it_is_not_given():
    """Every policy class of the package that declares ``reads_orientation_and_velocity = False``
    reads neither ``obs.ee_quat`` nor ``obs.ee_vel_m_s`` anywhere in its own code
    or its bases' (session 26: the power-plug operator inherited the operator's False, read the
    velocity as NaN, and never felt the plug bottom out)."""
    import ast
    import importlib
    import inspect
    import textwrap
    import pkgutil
    import poempel_sim
    lean = []
    for mod_info in pkgutil.walk_packages(poempel_sim.__path__, "poempel_sim."):
        mod = importlib.import_module(mod_info.name)
        for _, cls in inspect.getmembers(mod, inspect.isclass):
            if cls.__module__ == mod.__name__ and cls.__dict__.get("reads_orientation_and_velocity", True) is False:
                lean.append(cls)
    assert len(lean) >= 3  # the operator, the plan and the replanning policy
    for cls in lean:
        for base in cls.__mro__:
            if base.__module__.startswith("poempel_sim"):
                tree = ast.parse(textwrap.dedent(inspect.getsource(base)))
                read = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
                assert not read & {"ee_quat", "ee_vel_m_s"}, f"{cls.__qualname__} reads what it is not given"
    # the check itself sees such a read: the power-plug operator, which is given both
    from poempel_sim.experiments.powerplug_row import PowerPlugOperator
    tree = ast.parse(textwrap.dedent(inspect.getsource(PowerPlugOperator)))
    assert "ee_vel_m_s" in {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert PowerPlugOperator.reads_orientation_and_velocity is True


def test_sensor_noise_is_seeded():
    from poempel_sim.sensing import SensorModelConfig
    sc = SensorModelConfig(noise_std=0.5)
    a = E.run_episode(DEFAULT_CONFIG, seed=1, duration_s=0.05, sensor_config=sc)
    b = E.run_episode(DEFAULT_CONFIG, seed=1, duration_s=0.05, sensor_config=sc)
    c = E.run_episode(DEFAULT_CONFIG, seed=2, duration_s=0.05, sensor_config=sc)
    np.testing.assert_array_equal(a.wrench_n, b.wrench_n)
    assert not np.array_equal(a.wrench_n, c.wrench_n)


def test_divergence_is_one_line():
    info = S.scene_info(DEFAULT_CONFIG)

    def bad(obs):
        return np.full(3, np.nan), info.tcp_quat

    with pytest.raises(SimulationDiverged) as e:
        E.run_episode(DEFAULT_CONFIG, bad, duration_s=0.05)
    assert "\n" not in str(e.value) and DEFAULT_CONFIG in str(e.value)


def test_bad_arguments_are_one_line():
    with pytest.raises(ValueError, match="controller"):
        E.run_episode(DEFAULT_CONFIG, controller="pid")
    with pytest.raises(ValueError, match="target_pos_m"):
        E.run_episode(DEFAULT_CONFIG, target_pos_m=np.zeros((5, 2)))
    with pytest.raises(ValueError, match="digit 1"):
        E.run_episode("Z00000")


def test_compiled_model_is_cached():
    a = E.compiled_scene(DEFAULT_CONFIG)
    b = E.compiled_scene(DEFAULT_CONFIG)
    assert a is b


def test_authors_csv_round_trip(insertion, tmp_path):
    io = pytest.importorskip("faprodmp.io")
    r = insertion["cartesian"]
    path = r.to_authors_csv(tmp_path / "demo.csv")
    t, Y = io.load_demo_csv(path)
    assert t[0] == 0.0 and t[-1] == 1.0 and len(t) == len(r.t_s)
    np.testing.assert_allclose(Y[:, :3], r.commanded_pos_m, atol=1e-12)
    assert len(r.t_s) == 4000
    np.testing.assert_allclose(Y[:, 3:], r.wrench_n[:, :3], atol=1e-9)


def test_power_plug_straight_insertion_seats_low_resistance():
    """Power plug, resistance level 0 (about 10 N plug-in force): a straight insertion under the
    Cartesian impedance controller, commanded 10 mm past the seated pose, seats the plug at full pin
    depth (±0.5 mm) with one "seated" event."""
    from poempel_sim import powerplug_physics as pph
    code = "030077"
    info = S.scene_info(code)
    policy = E.StraightInsertion(code, tcp_past_entry_m=0.010, push_s=3.0)
    r = E.run_episode(code, policy, controller="cartesian", duration_s=policy.duration_s)
    assert r.seated_groove == 0 == r.target_groove
    assert [c.groove for c in r.clicks] == [0]
    assert pph.seated(pph.full_depth_m() + r.info["final_depth_m"])
    assert abs(r.info["final_depth_m"]) <= 0.5e-3
    assert r.position_error_m < 1e-3
    assert r.peak_force_n > 5.0
    np.testing.assert_allclose(info.seated_pos_m[0], info.socket_pos_m)


def test_start_pose_is_held_and_shared_by_two_setups():
    """Two grid rows of a horizontal socket started from one pose: the arm starts and holds there
    (the pre-insertion pose of the nearer socket is 24 mm, one grid pitch, farther out along the
    axis of the other one)."""
    from poempel_cad.params import GridParams
    near, far = "3A3778", "3A3777"
    start = S.scene_info(near).pre_insertion_pos_m
    info = S.scene_info(far)
    out_along_axis = np.dot(start - info.pre_insertion_pos_m, -info.insertion_axis)
    assert out_along_axis == pytest.approx(GridParams().pitch_mm * 1e-3, abs=1e-9)
    r = E.run_episode(far, seed=0, duration_s=0.3, start_pos_m=start)
    assert np.linalg.norm(r.actual_pos_m - start, axis=1).max() < 1e-5
    np.testing.assert_allclose(r.commanded_pos_m[0], start)
    with pytest.raises(ValueError, match="start_pos_m") as e:
        E.run_episode(far, duration_s=0.01, start_pos_m=[0.0, np.nan, 0.0])
    assert "\n" not in str(e.value)
    with pytest.raises(S.SetupRefused, match="out of reach") as e:  # a property of the setup (sweeps keep it)
        E.run_episode(far, duration_s=0.01, start_pos_m=[3.0, 0.0, 0.0])
    assert "\n" not in str(e.value)
