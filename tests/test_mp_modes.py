"""Modes of the demonstrations: split_modes and the ModeSwitchingReplanner."""
import math

import numpy as np
import pytest

from faprodmp import FAProDMP, ForceEventReplanner, ModeSwitchingReplanner, split_modes


def _min_jerk(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _mode(goal_m, contact_s, duration_s, seed, n=6):
    """FA-ProDMP (1 position, 1 force) on demos that reach ``goal_m`` and push from ``contact_s``."""
    rng = np.random.default_rng(seed)
    T = np.arange(int(round(duration_s / 1e-3)) + 1) * 1e-3
    Y = []
    for _ in range(n):
        g = goal_m + rng.normal(0, 2e-4)
        tc = contact_s + rng.normal(0, 0.01)
        pos = g * _min_jerk(np.clip(T / (0.9 * duration_s), 0, 1))
        frc = 8.0 * np.clip((T - tc) / 0.1, 0, 1) + rng.normal(0, 0.1) * T
        Y.append(np.column_stack([pos, frc]))
    model = FAProDMP(1, 1, n_basis=12).fit(T, np.stack(Y))
    return model, T


@pytest.fixture(scope="module")
def modes():
    """A near mode (goal 20 mm, contact at 0.4 s, 1 s long) and a far one (40 mm, 0.9 s, 1.4 s)."""
    return _mode(0.02, 0.4, 1.0, 0), _mode(0.04, 0.9, 1.4, 1)


def _replanners(modes):
    return [ForceEventReplanner(m, T=T, refractory_s=0.05) for m, T in modes]


# ---------------------------------------------------------------------------------- split_modes
def test_two_separate_goals_are_two_modes_numbered_by_first_member():
    rng = np.random.default_rng(0)
    X = np.r_[rng.normal(0.04, 1e-4, (5, 3)), rng.normal(0.0, 1e-4, (4, 3))]
    order = rng.permutation(9)
    labels = split_modes(X[order])
    truth = (order >= 5).astype(int)  # the second cluster
    assert labels[0] == 0 and set(labels) == {0, 1}
    assert np.array_equal(labels, truth) or np.array_equal(labels, 1 - truth)


def test_one_gaussian_is_not_split_and_its_split_explains_two_over_pi():
    """Cutting a Gaussian at its mean explains 2/π of its variance (half-means at ±σ√(2/π));
    a split is accepted only above ``min_explained``."""
    x = np.random.default_rng(1).normal(0, 1, (4000, 1))
    assert set(split_modes(x)) == {0}
    assert split_modes(x, min_explained=2 / math.pi - 0.02).max() >= 1  # split (its halves may be too)
    assert set(split_modes(x, min_explained=2 / math.pi + 0.02)) == {0}


def test_a_lone_demonstration_is_no_mode():
    X = np.r_[np.zeros((7, 2)), [[0.05, 0.0]]]
    assert set(split_modes(X)) == {0}
    assert set(split_modes(X, min_size=1)) == {0, 1}


def test_split_modes_refuses_bad_features():
    with pytest.raises(ValueError, match="shape"):
        split_modes(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        split_modes([[0.0], [np.nan]])


# ---------------------------------------------------------------------- ModeSwitchingReplanner
def _run(rp, force_of_t, t_end, dt=1e-3):
    out = []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        pos, _, _ = rp.step(t, np.array([force_of_t(t)]))
        out.append(float(pos[0]))
    return np.array(out)


def test_weighing_adds_each_modes_gaussian_log_density(modes):
    """One weighing adds, for every mode j, the log of the mean of N(f; mean_j(t'), std_j(t')² +
    noise_j) over its phases t' every 10 ms within check_s of t, from its prior."""
    rp = ModeSwitchingReplanner(_replanners(modes), weights=[2, 1])
    before = rp.log_weights.copy()
    t, f = 0.55, 3.0
    rp.weigh(t, np.array([f]))
    for j, (m, _) in enumerate(modes):
        n = round(rp.check_s / 0.01)  # the replanners' refractory time, 0.05 s
        ts = t + np.arange(-n, n + 1) * 0.01
        mu, sd = m.mean(ts)[:, 1], m.std(ts)[:, 1]
        var = sd**2 + m.force_noise[0]
        density = np.exp(-0.5 * (f - mu) ** 2 / var) / np.sqrt(2 * math.pi * var)
        assert rp.log_weights[j] - before[j] == pytest.approx(math.log(density.mean()), rel=1e-9, abs=1e-9)
    np.testing.assert_allclose(np.exp(before), [2 / 3, 1 / 3])


def test_the_mode_whose_force_comes_is_kept_and_runs_as_a_single_replanner(modes):
    """Fed the near mode's own expected force, the near mode is never left, and every command is
    the one a single replanner of that mode gives."""
    (m0, T0), _ = modes
    f0 = lambda t: float(m0.mean([min(t, T0[-1])])[0, 1])  # noqa: E731
    rp = ModeSwitchingReplanner(_replanners(modes), weights=[2, 1])
    single = ForceEventReplanner(m0, T=T0, refractory_s=0.05)
    got, ref = _run(rp, f0, 1.0), _run(single, f0, 1.0)
    assert rp.switches == [] and rp.active == 0
    np.testing.assert_array_equal(got, ref)


def test_a_missing_contact_switches_to_the_far_mode_which_reaches_its_goal(modes):
    """At the far part the near mode's expected contact (0.4 s) does not come: the weights move to
    the far mode before its own contact (0.9 s), the command stays continuous, and the plan ends
    at the far mode's goal."""
    (m0, T0), (m1, T1) = modes
    far = lambda t: float(m1.mean([min(t, T1[-1])])[0, 1])  # noqa: E731
    rp = ModeSwitchingReplanner(_replanners(modes), weights=[2, 1])
    cmd = _run(rp, far, 1.4)
    assert [(s.old, s.new) for s in rp.switches] == [(0, 1)]
    t_sw = rp.switches[0].t
    assert 0.4 < t_sw < 0.9
    # continuity: no jump larger than the plans move in a step (the far plan's peak speed)
    v_max = float(np.abs(m1.mean(T1, 1)[:, 0]).max())
    assert np.abs(np.diff(cmd)).max() < 2 * v_max * 1e-3
    # the far mode took over at the phase where its mean passes the command
    k = rp.modes[1].index(t_sw + rp.shift_s[1])
    p_far, here = m1.mean(T1)[:, 0], cmd[int(round(t_sw / 1e-3))]
    assert abs(p_far[k] - here) == pytest.approx(np.abs(p_far - here).min(), abs=1e-12)
    assert rp.positions[-1, 0] == pytest.approx(p_far[-1], abs=2e-4)
    assert rp.T[-1] == pytest.approx(T1[-1] - rp.shift_s[1])


def test_contact_where_the_executed_mode_expects_it_ends_the_weighing(modes):
    """The near mode meets its part at 0.4 s as expected: from then on (both forces above 2 N)
    nothing is weighed, so the zero force after it (a click, a light hold) leaves the mode alone."""
    (m0, T0), _ = modes
    near = lambda t: float(m0.mean([t])[0, 1]) if t < 0.6 else 0.0  # noqa: E731
    rp = ModeSwitchingReplanner(_replanners(modes), weights=[2, 1])
    _run(rp, near, 1.0)
    t_contact = float(T0[np.flatnonzero(m0.mean(T0)[:, 1] > 2.0)[0]])
    assert rp.confirmed_at is not None and t_contact <= rp.confirmed_at < t_contact + 0.1
    assert rp.switches == [] and rp.active == 0
    frozen = rp.log_weights.copy()
    rp.step(0.8, np.array([0.0]))
    np.testing.assert_array_equal(rp.log_weights, frozen)


def test_mode_switching_replanner_refuses_bad_input(modes):
    rps = _replanners(modes)
    with pytest.raises(ValueError, match="weights"):
        ModeSwitchingReplanner(rps, weights=[1, 0])
    with pytest.raises(ValueError, match="at least one"):
        ModeSwitchingReplanner([])
    with pytest.raises(ValueError, match="check_s"):
        ModeSwitchingReplanner(rps, check_s=0.0)
    with pytest.raises(ValueError, match="contact_n"):
        ModeSwitchingReplanner(rps, contact_n=0.0)
    with pytest.raises(ValueError, match="switch_odds"):
        ModeSwitchingReplanner(rps, switch_odds=0.5)


def test_the_mode_that_expects_contact_soonest_runs_first(modes):
    """Whatever the weights, the near mode (contact at 0.4 s) is executed first; between modes that
    expect contact at once, the heavier."""
    assert ModeSwitchingReplanner(_replanners(modes), weights=[1, 3]).active == 0
    assert ModeSwitchingReplanner(_replanners(modes[::-1]), weights=[3, 1]).active == 1
    same = [modes[0], modes[0]]
    assert ModeSwitchingReplanner(_replanners(same), weights=[1, 3]).active == 1


def test_no_weighing_while_every_mode_expects_free_space(modes):
    """Before 0.4 s both modes expect no force: a zero force moves no weight."""
    rp = ModeSwitchingReplanner(_replanners(modes))
    before = rp.log_weights.copy()
    _run(rp, lambda t: 0.0, 0.3)
    np.testing.assert_array_equal(rp.log_weights, before)
