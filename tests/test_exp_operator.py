"""The operator model on the quick 1-D model: it reaches and stops at the target click."""
import numpy as np
import pytest

from poempel_sim.experiments import toy1d
from poempel_sim.experiments.geometry import toy_socket_target
from poempel_sim.episode_types import SimulationDiverged
from poempel_sim.experiments.operator import (ClickDetector, DemonstrationDiverged, DemonstrationError, Operator,
                                              OperatorParams, collect_demonstrations, record_demonstration)


@pytest.mark.parametrize("config", ["360077", "3A0077", "D60077"])
def test_operator_stops_at_target_click(config):
    demos = collect_demonstrations(config, 3, np.random.default_rng(1), toy1d.run_episode, toy_socket_target)
    for d in demos:
        assert d.success, (config, d.seed, d.episode.seated_groove)
        # the simulator clicked the target groove and the operator ended the demonstration itself
        assert d.episode.time_to_insertion_s is not None
        assert d.duration_s < 19.0


def test_operator_hears_snaps_after_its_reaction_time():
    d = record_demonstration("360077", 5, toy1d.run_episode, toy_socket_target)
    clicks = [c.time_s for c in d.episode.clicks][:3]  # later ones: the ridge settling in its groove
    assert len(d.felt_clicks_s) == 3 == len(clicks)
    assert d.success
    # aware of each snap 50-100 ms after it happened
    lag = np.array(d.felt_clicks_s) - np.array(clicks)
    assert np.all(lag > 0.045) and np.all(lag < 0.105)


def test_operator_can_count_clicks_from_force_only():
    p = OperatorParams(perception="force")
    d = record_demonstration("360077", 5, toy1d.run_episode, toy_socket_target, p)
    clicks = [c.time_s for c in d.episode.clicks][:3]
    assert len(d.felt_clicks_s) == 3 == len(clicks)
    lag = np.array(d.felt_clicks_s) - np.array(clicks)  # reaction plus the filter's lag
    assert np.all(lag > 0.045) and np.all(lag < 0.2)
    assert d.success


def test_snap_perception_needs_snap_counts():
    class NoSnaps:
        def __call__(self, cfg, policy, seed, **kw):
            def strip(obs):
                del obs.n_clicks
                return policy(obs)
            return toy1d.run_episode(cfg, strip, seed, **kw)
    with pytest.raises(ValueError, match="n_clicks"):
        record_demonstration("360077", 5, NoSnaps(), toy_socket_target, OperatorParams(perception="snap"))


def test_failed_demonstrations_are_discarded_and_redrawn():
    discarded = []
    p = OperatorParams(max_push_mm=6.0)  # gives up before the third groove (11 mm): always fails
    with pytest.raises(RuntimeError, match="0 of 2 demonstrations"):
        collect_demonstrations("360077", 2, np.random.default_rng(0), toy1d.run_episode, toy_socket_target,
                               p, discarded=discarded)
    assert len(discarded) == 6


class DivergesFirst:
    """The 1-D runner, except that its first ``n`` episodes raise ``SimulationDiverged`` as the
    MuJoCo runner does (an arm contact deeper than 1 mm)."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def __call__(self, cfg, policy, seed, **kw):
        self.calls += 1
        if self.calls <= self.n:
            raise SimulationDiverged(f"episode {cfg} seed {seed} (cartesian) diverged at t = 1.000 s: "
                                     "contact penetration 1.20 mm exceeds 1 mm (link6 / grid)")
        return toy1d.run_episode(cfg, policy, seed, **kw)


def test_a_diverged_demonstration_is_a_discarded_attempt():
    discarded = []
    demos = collect_demonstrations("360077", 2, np.random.default_rng(3), DivergesFirst(1), toy_socket_target,
                                   discarded=discarded)
    first_seed = int(np.random.default_rng(3).integers(2**31))
    assert discarded == [first_seed]
    assert all(d.success for d in demos) and first_seed not in [d.seed for d in demos]
    # the attempts after the diverged one are the ones an undisturbed collection makes second and third
    clean = collect_demonstrations("360077", 3, np.random.default_rng(3), toy1d.run_episode, toy_socket_target)
    assert [d.seed for d in demos] == [d.seed for d in clean[1:]]


def test_every_attempt_diverging_is_a_one_line_error_with_the_reason():
    with pytest.raises(DemonstrationError) as e:
        collect_demonstrations("360077", 2, np.random.default_rng(0), DivergesFirst(99), toy_socket_target)
    msg = str(e.value)
    assert "\n" not in msg and "0 of 2 demonstrations" in msg and "6 diverged" in msg and "link6 / grid" in msg


def test_record_demonstration_reports_divergence_as_its_own_error():
    with pytest.raises(DemonstrationDiverged, match="seed 5: episode 360077"):
        record_demonstration("360077", 5, DivergesFirst(1), toy_socket_target)


def test_demonstrations_vary_but_are_seeded():
    a = collect_demonstrations("360077", 3, np.random.default_rng(2), toy1d.run_episode, toy_socket_target)
    b = collect_demonstrations("360077", 3, np.random.default_rng(2), toy1d.run_episode, toy_socket_target)
    assert [x.duration_s for x in a] == [x.duration_s for x in b]
    np.testing.assert_array_equal(a[0].pos_m, b[0].pos_m)
    durations = [x.duration_s for x in a]
    assert max(durations) - min(durations) > 0.05


def test_operator_draws_within_documented_ranges():
    tg = toy_socket_target("360077")
    p = OperatorParams()
    for s in range(20):
        op = Operator(tg, np.random.default_rng(s), p)
        assert 0.05 <= op.reaction_s <= 0.10
        assert 0.008 / 1.15 <= op.speed_m_s <= 0.008 / 0.85
        assert op.speed_m_s * op.scale == pytest.approx(0.008)
        assert 0.85 <= op.scale <= 1.15


def test_click_detector_needs_rise_between_drops():
    det = ClickDetector(1e-3, 1e6, 0.75, 1.5, 1.0)  # no filtering
    sig = [0] * 5 + list(np.linspace(0, 8, 20)) + [3.0] * 5 + [0.0] * 5 + [0.0] * 5 + list(np.linspace(0, 8, 20)) + [0.5]
    hits = [i for i, f in enumerate(sig) if det.update(f)]
    assert len(hits) == 2


def test_demonstration_csv_has_authors_columns(tmp_path):
    d = record_demonstration("360077", 0, toy1d.run_episode, toy_socket_target)
    path = d.episode.to_authors_csv(tmp_path / "demo.csv")
    head = path.read_text().splitlines()[0]
    assert head.startswith(",ee_pos_x,ee_pos_y,ee_pos_z,ee_quat_a")
    assert len(path.read_text().splitlines()) == len(d.t_s) + 1
