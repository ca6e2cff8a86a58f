"""Each of the five methods runs end to end on one small setup of the 1-D model."""
from types import SimpleNamespace

import numpy as np
import pytest

from poempel_sim.experiments import methods as M
from poempel_sim.experiments import protocol, toy1d
from poempel_sim.experiments.geometry import toy_socket_target
from poempel_sim.experiments.metrics import cell, summarize
from poempel_sim.experiments.operator import collect_demonstrations


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations("360077", 4, np.random.default_rng(0), toy1d.run_episode, toy_socket_target)


@pytest.mark.parametrize("method", M.METHODS)
def test_method_runs_end_to_end(method, demos):
    pol = M.make_policy(method, demos, np.random.default_rng(3))
    ep = toy1d.run_episode("360077", pol, 0, duration_s=20.0)
    assert not ep.diverged
    # the 1-D model is only a smoke test here (the operator's settling pull is smoothed away by the
    # primitives' K = 20 basis on it); success on demonstration replay is tested on the MuJoCo scene
    # (tests/test_exp_scene.py)
    assert ep.position_error_m < 3e-3, (method, ep.seated_groove, ep.position_error_m)
    assert ep.t_s[-1] < 19.0  # the policy ended the episode itself
    if method == "CIC":  # its own demonstration's command on its own setup seats the plug again
        assert ep.success, (ep.seated_groove, ep.position_error_m)
    if method != "FA-ProDMP":  # only FA-ProDMP replans
        assert pol.n_replans == 0


def test_unknown_method_is_one_line_error(demos):
    with pytest.raises(ValueError, match=r"^unknown method 'GMM'; choose one of CIC, DMP"):
        M.make_policy("GMM", demos, np.random.default_rng(0))


def test_same_seed_same_draw(demos):
    a = M.make_policy("ProMP", demos, np.random.default_rng(7)).plan_pos_m
    b = M.make_policy("ProMP", demos, np.random.default_rng(7)).plan_pos_m
    np.testing.assert_array_equal(a, b)


def test_force_experiment_small(tmp_path):
    run = protocol.run_experiment("force", "D60077", 0, toy1d.run_episode, toy_socket_target,
                                  methods=("ProDMP", "FA-ProDMP"), n_demos=3, n_exec=2)
    s = {m: summarize(r) for m, r in run.rows.items()}
    assert s["FA-ProDMP"]["n"] == 2 and s["FA-ProDMP"]["n_replans_mean"] > 0
    assert cell(s["ProDMP"]).endswith(f"{s['ProDMP']['n_success']}/2")


def test_method_draws_independent_of_subset():
    kw = dict(n_demos=2, n_exec=1)
    a = protocol.run_experiment("replay", "360077", 4, toy1d.run_episode, toy_socket_target,
                                methods=("ProMP",), **kw)
    b = protocol.run_experiment("replay", "360077", 4, toy1d.run_episode, toy_socket_target,
                                methods=("CIC", "ProMP"), **kw)
    assert a.rows["ProMP"] == b.rows["ProMP"]


def test_contact_alignment_puts_every_contact_at_the_mean_phase(demos):
    """The landmark warp maps each demo's first contact onto the mean normalised contact time."""
    tc = [M.contact_time_s(d) for d in demos]
    assert all(t is not None and 0 < t < d.duration_s for t, d in zip(tc, demos))
    data = M.training_set(demos, align="contact")
    uc = np.mean([t / d.duration_s for t, d in zip(tc, demos)])
    u = data.T / data.T[-1]
    for i, (d, t_c) in enumerate(zip(demos, tc)):
        td = M._warp(d, u, t_c, uc)
        assert M._warp(d, np.array([uc]), t_c, uc)[0] == pytest.approx(t_c, abs=1e-12)
        assert td[0] == 0.0 and td[-1] == pytest.approx(d.duration_s, abs=1e-12)
        assert np.all(np.diff(td) > 0)
        # the resampled force at the grid point nearest the landmark is the demo's force there
        k = int(np.argmin(np.abs(u - uc)))
        ts = d.t_s - d.t_s[0]
        np.testing.assert_allclose(data.forces[i, k], [np.interp(td[k], ts, d.wrench_n[:, j]) for j in range(3)],
                                   atol=1e-12)
        assert abs(td[k] - t_c) <= 1e-3
        # start and end of each demo are kept
        np.testing.assert_allclose(data.positions[i, 0], d.pos_m[0], atol=1e-12)
        np.testing.assert_allclose(data.positions[i, -1], d.pos_m[-1], atol=1e-12)


def test_duration_alignment_is_plain_normalisation(demos):
    data = M.training_set(demos, align="duration")
    d = demos[0]
    u = data.T / data.T[-1]
    ts = (d.t_s - d.t_s[0]) / d.duration_s
    np.testing.assert_allclose(data.positions[0, :, 2], np.interp(u, ts, d.pos_m[:, 2]), atol=1e-12)
    with pytest.raises(ValueError, match="align"):
        M.training_set(demos, align="dtw")


def test_frozen_hyper_parameters_are_the_validated_choice():
    """HYPER holds the values of the candidate the validation chose, and nothing else differs."""
    import dataclasses
    from poempel_sim.experiments.hyper import HYPER
    from poempel_sim.experiments.validation import _DEFAULTS, CANDIDATES, CHOSEN
    assert dataclasses.replace(HYPER, **(_DEFAULTS | CANDIDATES[CHOSEN])) == HYPER
    assert len(set(map(str, CANDIDATES.values()))) == len(CANDIDATES)


@pytest.mark.parametrize("argv", [["heldout"], ["heldout", "x"], ["heldout", "3-1"], ["heldout-force"], ["abc"],
                                  ["3", "no-such-candidate"]])
def test_validation_cli_bad_arguments_are_one_line(argv):
    from poempel_sim.experiments.validation import main
    with pytest.raises(SystemExit) as e:
        main(argv)
    msg = str(e.value)
    assert "\n" not in msg and ("usage" in msg or "no candidate matches" in msg)


def test_heldout_force_runs_experiment_2_alone_at_each_seed_of_a_range(monkeypatch):
    """The tenth validation's form, ``heldout-force 3000-3002 CANDIDATE``: experiment 2 only, once
    per seed of the range, with the candidate named (the runs themselves are the MuJoCo scene's)."""
    from poempel_sim.experiments import backends, validation
    calls = []
    monkeypatch.setattr(backends, "resolve", lambda name: SimpleNamespace(run_fn="run", target_fn="target"))
    monkeypatch.setattr(validation, "validate_heldout",
                        lambda run_fn, target_fn, seed, candidates, experiments: calls.append(
                            (seed, tuple(candidates), experiments)))
    validation.main(["heldout-force", "3000-3002", "shortfall 1 mm"])
    chosen = tuple(k for k in validation.CANDIDATES if "shortfall 1 mm" in k)
    assert calls == [(s, chosen, ("force",)) for s in (3000, 3001, 3002)]
    calls.clear()
    validation.main(["heldout", "1000,1006", "shortfall 1 mm"])
    assert calls == [(s, chosen, validation.HELDOUT_EXPERIMENTS) for s in (1000, 1006)]


def test_position_experiment_starts_every_episode_at_one_pose():
    """Experiment 3's demonstrations and executions at both socket positions start from the nearer
    socket's pre-insertion pose (one home pose, as on the robot): every episode gets ``start_from``."""
    des = protocol.design("position", "3A0077")
    assert des.start == des.test[1] and des.train[1][0] == des.test[1]
    calls = []

    def run(config, policy, seed, **kw):
        calls.append((config, kw.get("start_from")))
        return toy1d.run_episode(config, policy, seed, **kw)

    protocol.run_experiment("position", "3A0077", 0, run, toy_socket_target, methods=("CIC",), n_demos=1,
                            n_exec=1)
    assert {c for c, _ in calls} == set(des.test) and len(calls) >= 4
    assert all(s == des.start for _, s in calls)


def test_time_base_is_a_hyper_parameter(demos):
    """``MethodHyperParams.align`` reaches the training set a policy fits from demonstrations."""
    import dataclasses
    from poempel_sim.experiments.hyper import HYPER
    hp = dataclasses.replace(HYPER, align="duration")
    a = M.make_policy("ProMP", demos, np.random.default_rng(7), hp).plan_pos_m
    data = M.training_set(demos, align="duration")
    model = M.fit_model("ProMP", data, hp)
    b = M.make_policy("ProMP", model, np.random.default_rng(7), hp, data=data).plan_pos_m
    np.testing.assert_array_equal(a, b)


def test_setup_contact_keeps_the_contact_time_of_each_setup():
    """Two setups touched at different times (2.0 ± 0.2 s and 3.0 ± 0.2 s, 5 s demonstrations):
    ``setup_contact`` puts every contact at its own setup's mean phase (0.4 and 0.6), ``contact`` puts
    all of them at the overall mean (0.5)."""
    from poempel_sim.experiments.operator import Demonstration
    t = np.arange(5001) * 1e-3
    demos = []
    for config, tcs in (("3A3777", (1.8, 2.2)), ("3A3778", (2.8, 3.2))):
        for tc in tcs:
            w = np.zeros((len(t), 6))
            w[t >= tc, 2] = -5.0
            demos.append(Demonstration(config, 0, t, np.zeros((len(t), 3)), np.tile([1.0, 0, 0, 0], (len(t), 1)),
                                       w, True, []))

    def contact_phases(data):
        return [float(data.T[np.argmax(np.abs(f[:, 2]) > M.CONTACT_LANDMARK_N)] / data.T[-1]) for f in data.forces]

    np.testing.assert_allclose(contact_phases(M.training_set(demos, align="setup_contact")),
                               [0.4, 0.4, 0.6, 0.6], atol=2e-4)
    np.testing.assert_allclose(contact_phases(M.training_set(demos, align="contact")), [0.5] * 4, atol=2e-4)


def _ramp_demos(spec):
    """Demonstrations (1 kHz) per (config, contact time s, duration s): the force along z steps to
    -5 N at contact, and the position along y ramps at 8 mm/s from contact on (the push)."""
    from poempel_sim.experiments.operator import Demonstration
    demos = []
    for config, tc, dur in spec:
        t = np.arange(int(round(dur * 1e3)) + 1) * 1e-3
        w = np.zeros((len(t), 6))
        w[t >= tc, 2] = -5.0
        p = np.zeros((len(t), 3))
        p[:, 1] = np.maximum(t - tc, 0.0) * 8e-3
        demos.append(Demonstration(config, 0, t, p, np.tile([1.0, 0, 0, 0], (len(t), 1)), w, True, []))
    return demos


def test_time_base_keeps_seconds_and_holds_the_end():
    """``align="time"``: a grid as long as the longest demonstration; each one sampled at its own
    time, holding its last sample after its end."""
    demos = _ramp_demos([("3A3777", 2.0, 4.0), ("3A3777", 1.0, 5.0)])
    data = M.training_set(demos, align="time")
    assert data.T[-1] == pytest.approx(5.0)
    k4 = int(round(4.0 / 1e-3))
    np.testing.assert_allclose(data.positions[0, :k4 + 1, 1], demos[0].pos_m[:, 1], atol=1e-12)
    np.testing.assert_allclose(data.positions[0, k4:, 1], 2.0 * 8e-3)  # held after its end
    np.testing.assert_allclose(data.positions[1, :, 1], demos[1].pos_m[:, 1], atol=1e-12)


def test_setup_time_moves_contacts_to_their_setup_mean_and_keeps_the_push_speed():
    """``align="setup_time"``: contacts at 1.8/2.2 s (one setup) and 2.9 s (another) land on 2.0 s
    and 2.9 s of the grid; after contact every push still advances 8 mm/s of grid time."""
    demos = _ramp_demos([("3A3777", 1.8, 4.0), ("3A3777", 2.2, 4.0), ("3A3778", 2.9, 5.0)])
    data = M.training_set(demos, align="setup_time")
    contact = [float(data.T[np.argmax(np.abs(f[:, 2]) > M.CONTACT_LANDMARK_N)]) for f in data.forces]
    np.testing.assert_allclose(contact, [2.0, 2.0, 2.9], atol=1.5e-3)
    # longest after the shift: the 1.8 s demonstration ends at 4.0 - 1.8 + 2.0 = 4.2 s; the 2.9 s one at 5.0 s
    assert data.T[-1] == pytest.approx(5.0)
    for y, tc, end in zip(data.positions[:, :, 1], contact, (4.2, 3.8, 5.0)):
        k0, k1 = int(round((tc + 0.1) / 1e-3)), int(round(min(end, tc + 1.0) / 1e-3))
        slope = np.polyfit(data.T[k0:k1], y[k0:k1], 1)[0]
        assert slope == pytest.approx(8e-3, rel=1e-6)


class _PlanProbe:
    """A stand-in replanner: a straight plan along +x at 0.1 m/s that turns back along -x at
    ``t_turn_s``, expecting ``f_hat_n`` along +x; it records the times it is stepped at."""

    def __init__(self, T_end_s: float, t_turn_s: float, f_hat_n: float, fire_at_s: float | None = None):
        self.T = np.arange(int(round(T_end_s / M.DT_S)) + 1) * M.DT_S
        sign = np.where(self.T < t_turn_s, 1.0, -1.0)
        self.velocities = np.column_stack([0.1 * sign, 0 * self.T, 0 * self.T])
        self.positions = np.cumsum(self.velocities, axis=0) * M.DT_S
        self.forces = np.column_stack([np.full_like(self.T, f_hat_n), 0 * self.T, 0 * self.T])
        self.model, self.events, self.seen, self.force_seen = None, [], [], None
        self.fire_at_s = fire_at_s

    def index(self, t):
        return min(int(t / M.DT_S + 0.5), len(self.T) - 1)

    def step(self, t, f, position=None):
        self.seen.append(t)
        self.force_seen = np.asarray(f, float)
        fired = self.fire_at_s is not None and not self.events and t >= self.fire_at_s
        if fired:
            self.events.append(SimpleNamespace(t=t))
        return self.positions[self.index(t)], self.velocities[self.index(t)], fired


def _run_policy(policy, f_n: float, n_max: int = 100_000) -> int:
    """Steps until ``policy`` says done, with a constant measured force ``f_n`` along +x."""
    for k in range(n_max):
        obs = SimpleNamespace(t_s=k * M.DT_S, step=k, wrench_n=np.array([f_n, 0, 0, 0, 0, 0]),
                              ee_pos_m=np.zeros(3))
        if policy(obs)[2]:
            return k
    raise AssertionError("the policy never ended")


@pytest.mark.parametrize("excess_over_scale", [0.0, 1.0, 3.0])
def test_phase_stopping_holds_the_push_while_the_part_resists(excess_over_scale):
    """The clock runs on real time while the plan pushes (0.1 s) and at 1 / (1 + (e / scale)²) of
    it while the plan backs off against e more force than expected: 1, 1/2 and 1/10 here."""
    scale, f_hat, T_end, t_turn, settle = 2.0, 5.0, 0.2, 0.1, 0.05
    probe = _PlanProbe(T_end, t_turn, f_hat)
    pol = M.ReplanPolicy(probe, np.array([1.0, 0, 0, 0]), settle, phase_stop_n=scale)
    n = _run_policy(pol, f_hat + excess_over_scale * scale)
    rate = 1.0 / (1.0 + excess_over_scale ** 2)
    dt_clock = np.diff(probe.seen)
    np.testing.assert_allclose(dt_clock[np.array(probe.seen[:-1]) < t_turn - 1e-9], M.DT_S, rtol=1e-9)
    np.testing.assert_allclose(dt_clock[np.array(probe.seen[:-1]) > t_turn + M.DT_S], rate * M.DT_S, rtol=1e-9)
    expected_steps = t_turn / M.DT_S + (T_end - t_turn) / (rate * M.DT_S) + settle / M.DT_S
    assert abs(n - expected_steps) <= 2  # the turn's step and the end's step round by one each
    # the hold of the plan's end begins when the slowed clock passes it, in episode time
    assert pol.plan_end_s == pytest.approx(t_turn + (T_end - t_turn) / rate, abs=2 * M.DT_S)


def test_without_phase_stopping_the_plan_runs_on_real_time():
    probe = _PlanProbe(0.2, 0.1, 5.0)
    pol = M.ReplanPolicy(probe, np.array([1.0, 0, 0, 0]), 0.05)
    n = _run_policy(pol, 50.0)
    np.testing.assert_array_equal(probe.seen, np.arange(len(probe.seen)) * M.DT_S)
    assert n == round((0.2 + 0.05) / M.DT_S)
    assert pol.plan_end_s == pytest.approx(0.2)


def test_phase_stop_must_not_be_negative():
    with pytest.raises(ValueError, match="phase_stop_n"):
        M.ReplanPolicy(_PlanProbe(0.2, 0.1, 5.0), np.array([1.0, 0, 0, 0]), 0.05, phase_stop_n=-1.0)
    with pytest.raises(ValueError, match="phase_stop_m"):
        M.ReplanPolicy(_PlanProbe(0.2, 0.1, 5.0), np.array([1.0, 0, 0, 0]), 0.05, phase_stop_n=2.0,
                       phase_stop_m=-1e-3)


def test_a_part_short_of_the_plan_end_slows_the_clock_more():
    """The measured part stays d behind the probe's plan end, pushed along +x. With an excess of one
    force scale and d of one length scale the clock runs at 1 / (1 + 1 * (1 + 1)) = 1/3 while the
    plan backs off; with the part at the plan's end, at 1/2."""
    scale, f_hat = 2.0, 5.0
    for d, rate in ((0.002, 1.0 / 3.0), (0.0, 0.5)):
        probe = _PlanProbe(0.2, 0.1, f_hat)
        pol = M.ReplanPolicy(probe, np.array([1.0, 0, 0, 0]), 0.05, phase_stop_n=scale, phase_stop_m=0.002)
        for k in range(1000):
            obs = SimpleNamespace(t_s=k * M.DT_S, step=k, wrench_n=np.array([f_hat + scale, 0, 0, 0, 0, 0]),
                                  ee_pos_m=probe.positions[-1] - [d, 0.0, 0.0])
            if pol(obs)[2]:
                break
        seen = np.array(probe.seen)
        back = seen[:-1] > 0.1 + M.DT_S
        np.testing.assert_allclose(np.diff(seen)[back], rate * M.DT_S, rtol=1e-9)


def test_events_are_reported_at_episode_time_when_the_clock_slows():
    """An event at plan time 0.15 s, half a clock speed after the turn at 0.1 s, happens at episode
    time 0.1 + 0.05 / (1/2) = 0.2 s; the metrics report that time."""
    from poempel_sim.experiments.metrics import replan_times_s
    probe = _PlanProbe(0.2, 0.1, 5.0, fire_at_s=0.15)
    pol = M.ReplanPolicy(probe, np.array([1.0, 0, 0, 0]), 0.05, phase_stop_n=2.0)
    _run_policy(pol, 5.0 + 2.0)  # excess = one scale: half speed while the plan backs off
    assert probe.events[0].t == pytest.approx(0.15, abs=M.DT_S)
    assert replan_times_s(pol) == pol.event_times_s
    assert pol.event_times_s[0] == pytest.approx(0.2, abs=2 * M.DT_S)


@pytest.fixture(scope="module")
def two_socket_demos():
    """Experiment 3's two sockets on the 1-D model, 3 demonstrations each, from the one start pose."""
    import functools
    des = protocol.design("position", "3A0077")
    run = functools.partial(toy1d.run_episode, start_from=des.start)
    rng = np.random.default_rng(0)
    return [d for cfg, _ in des.train for d in collect_demonstrations(cfg, 3, rng, run, toy_socket_target)]


def test_modes_of_the_end_pose_are_the_sockets_with_one_basis_spacing(two_socket_demos):
    """``modes = "end_pose"`` learns one FA-ProDMP per socket (the sockets lie 24 mm apart), each
    with K scaled by its duration over the shortest one's, and the policy weighs them by their
    numbers of demonstrations."""
    import dataclasses
    from poempel_sim.experiments.hyper import HYPER
    hp = dataclasses.replace(HYPER, modes="end_pose")
    demos = two_socket_demos
    ms = M.fit_model("FA-ProDMP", M.training_set(demos), hp, demos=demos)
    assert isinstance(ms, M.ModeSet)
    configs = [d.config for d in demos]
    assert [configs[i] for i in np.flatnonzero(ms.labels == 0)] == [configs[0]] * 3
    assert [configs[i] for i in np.flatnonzero(ms.labels == 1)] == [configs[3]] * 3
    taus = [float(d.T[-1]) for d in ms.data]
    assert [m.n_basis for m in ms.models] == [round(HYPER.n_basis * t / min(taus)) for t in taus]
    for data, m in zip(ms.data, ms.models):
        assert data.positions.shape[0] == 3 and m.tau == pytest.approx(data.T[-1])
    pol = M.make_policy("FA-ProDMP", ms, np.random.default_rng(0), hp, data=M.training_set(demos))
    np.testing.assert_allclose(np.exp(pol.replanner.log_weights), [0.5, 0.5])


def test_one_mode_is_the_one_gaussian(demos):
    """On one setup the demonstrations are one mode, and ``"end_pose"`` is the paper's model."""
    import dataclasses
    from poempel_sim.experiments.hyper import HYPER
    data = M.training_set(demos)
    one = M.fit_model("FA-ProDMP", data, dataclasses.replace(HYPER, modes="one"))
    pose = M.fit_model("FA-ProDMP", data, dataclasses.replace(HYPER, modes="end_pose"), demos=demos)
    assert type(pose) is type(one)
    np.testing.assert_array_equal(pose.weight_mean_, one.weight_mean_)
    np.testing.assert_array_equal(pose.weight_cov_, one.weight_cov_)
    with pytest.raises(ValueError, match="needs the demonstrations"):
        M.fit_model("FA-ProDMP", data, dataclasses.replace(HYPER, modes="end_pose"))
    with pytest.raises(ValueError, match="modes must be one of"):
        M.fit_model("FA-ProDMP", data, dataclasses.replace(HYPER, modes="gmm"), demos=demos)


def test_toy_episodes_of_experiment_3_start_in_front_of_a_socket_not_against_its_face():
    """Seen from ``TOY_HOME_M`` the horizontal sockets' face planes lie behind the start, and the
    toy's face is an infinite wall: the episodes start ``TOY_PRE_INSERTION_M`` in front of the
    start socket's entry (or their own, without ``start_from``), touching nothing, so the measured
    force is the sensor's noise alone."""
    from poempel_sim.experiments.geometry import TOY_PRE_INSERTION_M, TOY_QUAT, toy_pre_insertion_m
    des = protocol.design("position", "3A0077")
    sigma = toy1d.ToyParams().sensor_noise_n

    def hold(obs):  # command the plug where it is, for 20 ms
        return obs.ee_pos_m, np.array(TOY_QUAT), obs.step >= 20

    for cfg in des.test:
        tg = toy_socket_target(cfg)
        for start, expected in ((des.start, toy_pre_insertion_m(des.start)), (None, toy_pre_insertion_m(cfg))):
            ep = toy1d.run_episode(cfg, hold, 0, duration_s=0.1, start_from=start)
            np.testing.assert_allclose(ep.actual_pos_m[0], expected, atol=1e-12)
            assert float((expected - tg.entry_m) @ tg.axis) <= -TOY_PRE_INSERTION_M + 1e-12
            assert np.abs(ep.wrench_n[:, :3]).max() < 5 * sigma
