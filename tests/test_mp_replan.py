"""ForceEventReplanner: event condition, dim selection, blending, continuity, log."""
import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from faprodmp import FAProDMP, ForceEventReplanner
from faprodmp.replan import select_dims


def _fa_model(seed=0, D=3, F=3, n=8):
    """FA-ProDMP on synthetic demos whose force depth correlates with the final position."""
    rng = np.random.default_rng(seed)
    T = np.linspace(0, 1, 1001)
    Y = []
    for _ in range(n):
        a = rng.normal(1, 0.3)
        pos = [0.3 + 0.05 * j - 0.02 * a * T**2 + 0.001 * rng.normal() * T for j in range(D)]
        frc = [-10 * a * np.sin(np.pi * T) ** 2 * (j + 1) / F + rng.normal(0, 0.5) * T for j in range(F)]
        Y.append(np.column_stack(pos + frc))
    return FAProDMP(D, F, n_basis=10).fit(T, np.stack(Y))


@pytest.fixture(scope="module")
def model():
    return _fa_model()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-20, 20), min_size=3, max_size=3), st.floats(0.1, 10))
def test_event_fires_iff_l1_deviation_exceeds_delta(offsets, delta):
    # the deviation is formed as |(f_plan + offset) - f_plan|, exact only to rounding of f_plan
    assume(abs(np.abs(np.array(offsets)).sum() - delta) > 1e-9)
    rp = ForceEventReplanner(_MODEL, delta_n=delta, refractory_s=0.0)
    k = 400
    f = rp.forces[k] + np.array(offsets)
    _, _, fired = rp.step(rp.T[k], f)
    assert fired == (np.abs(np.array(offsets)).sum() > delta)


_MODEL = _fa_model()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 100), min_size=1, max_size=8).filter(lambda v: sum(v) > 1e-6),
       st.floats(0.05, 1.0))
def test_chosen_dims_cover_the_ratio_and_are_the_largest(dev, ratio):
    dev = np.array(dev)
    dims = select_dims(dev, ratio)
    assert dev[dims].sum() >= ratio * dev.sum() * (1 - 1e-9)
    # minimal: without the last chosen dim, coverage would be short
    assert dev[dims[:-1]].sum() < ratio * dev.sum()
    # the chosen ones are the largest
    rest = np.setdiff1d(np.arange(len(dev)), dims)
    if len(rest):
        assert dev[dims].min() >= dev[rest].max()


def test_event_conditions_chosen_dims_logs_and_blends(model):
    rp = ForceEventReplanner(model, delta_n=1.0, gamma_per_s=20.0, t_mix_offset_s=0.075,
                             force_noise=1e-3)
    old_Y = rp.Y.copy()
    k = 450
    t = rp.T[k]
    f = rp.forces[k] + np.array([0.2, -0.3, -6.0])
    state = (rp.positions[k].copy(), rp.velocities[k].copy())
    p, v, fired = rp.step(t, f, state)
    assert fired
    ev = rp.events[-1]
    assert ev.dims == (2,) and ev.step == k and ev.t == t
    np.testing.assert_allclose(ev.deviations, [0.2, 0.3, 6.0], atol=1e-12)
    assert ev.total == pytest.approx(6.5)
    assert not np.allclose(ev.old_target, ev.new_target)
    # before the event the plan is untouched
    np.testing.assert_array_equal(rp.Y[:k], old_Y[:k])
    # the unblended conditioned plan, recomputed independently through the public API
    cond = model.condition(t, forces=[f[2]], force_dims=[2], force_noise=1e-3)
    y0 = np.r_[state[0], cond.mean([t])[0, 3:]]
    yd0 = np.r_[state[1], cond.mean([t], 1)[0, 3:]]
    new = cond.replan(t, y0, yd0).mean(rp.T[k:])
    np.testing.assert_allclose(rp.Y[k:], old_Y[k:] + rp._w[:len(new), None] * (new - old_Y[k:]), atol=1e-9)
    # blended trajectory between old and new
    lo, hi = np.minimum(old_Y[k:], new), np.maximum(old_Y[k:], new)
    assert np.all(rp.Y[k:] >= lo - 1e-12) and np.all(rp.Y[k:] <= hi + 1e-12)
    # converges to the new plan after the mix
    np.testing.assert_allclose(rp.Y[-1], new[-1], atol=1e-3 * np.abs(new[-1]).max())
    # continuity at the event: the commanded state was the plan, so no jump
    assert np.abs(p - state[0]).max() < 1e-9 and np.abs(v - state[1]).max() < 1e-9
    # blended velocity is the derivative of the blended position
    h = rp.dt
    fd = (rp.positions[k + 2:] - rp.positions[k:-2]) / (2 * h)
    assert np.abs(fd - rp.velocities[k + 1:-1]).max() < 1e-3 * np.abs(rp.velocities).max() + 1e-6


def test_refractory_time(model):
    rp = ForceEventReplanner(model, delta_n=1.0, refractory_s=0.2)
    fired = []
    for k in range(300, 700):
        fired.append(rp.step(rp.T[k], rp.forces[k] + 5.0)[2])
    times = np.array([e.t for e in rp.events])
    assert len(times) >= 2 and np.all(np.diff(times) >= 0.2 - 1e-12)
    assert sum(fired) == len(rp.events)


def test_no_event_keeps_plan_and_returns_mean(model):
    rp = ForceEventReplanner(model, delta_n=1.0)
    for k in range(0, len(rp.T), 50):
        p, v, fired = rp.step(rp.T[k], rp.forces[k] + 0.1)
        assert not fired
        np.testing.assert_allclose(p, model.mean([rp.T[k]])[0, :3], atol=1e-12)
    assert rp.events == []


def test_replanner_with_d_ne_f_and_perturbed_state():
    m = _fa_model(D=2, F=1)
    rp = ForceEventReplanner(m, delta_n=1.0, force_noise=4.0)
    k = 500
    state = (rp.positions[k] + 0.003, rp.velocities[k] - 0.01)
    old = rp.Y[k].copy()
    p, v, fired = rp.step(rp.T[k], rp.forces[k] - 3.0, state)
    assert fired and rp.events[0].dims == (0,)
    w0 = rp._w[0]
    # at the event the pose is the blend of the old plan and the new one, which starts at the state
    np.testing.assert_allclose(p, (1 - w0) * old[:2] + w0 * state[0], atol=1e-12)


def test_force_lowpass_is_the_first_order_step_response(model):
    """A force step through the replanner's low-pass follows 1 - exp(-2π f t) per control period."""
    f_hz = 3.0
    rp = ForceEventReplanner(model, delta_n=1e9, force_lowpass_hz=f_hz, record=True)
    k0 = 100
    rp.step(rp.T[k0], rp.forces[k0])  # starts the filter at the plan's force
    step = np.array([4.0, -2.0, 1.0])
    for k in range(k0 + 1, k0 + 301):
        rp.step(rp.T[k], rp.forces[k0] + step)
    # every sample of the filtered force against the continuous step response at t = n dt
    t = rp.dt * np.arange(1, 301)
    got = (np.array([m for _, _, m in rp.history[1:]]) - rp.forces[k0]) / step
    assert got.shape == (300, 3)
    np.testing.assert_allclose(got, np.repeat((1.0 - np.exp(-2.0 * np.pi * f_hz * t))[:, None], 3, axis=1),
                               rtol=1e-9)


def test_force_lowpass_delays_events_on_a_spike(model):
    """A one-step 50 N spike fires an unfiltered replanner, not one low-passed at 3 Hz.

    The filter's own lag behind the plan's changing force sets the threshold: δ is the lag-only
    deviation plus 4 N, more than the spike leaves after the filter: 3 dims × 50 N ·
    (1 - exp(-2π·3 Hz·1 ms)) = 2.8 N.
    """
    ks = range(300, 500)
    lagged = ForceEventReplanner(model, delta_n=1e9, force_lowpass_hz=3.0, record=True)
    for k in ks:
        lagged.step(lagged.T[k], lagged.forces[k])
    lag = max(np.abs(e - np.asarray(m)).sum() for _, e, m in lagged.history)
    delta = lag + 4.0
    assert delta < 50.0
    for lp, fires in ((None, True), (3.0, False)):
        rp = ForceEventReplanner(model, delta_n=delta, force_lowpass_hz=lp)
        fired = [rp.step(rp.T[k], rp.forces[k] + (50.0 if k == 400 else 0.0))[2] for k in ks]
        assert any(fired) is fires


def test_basis_bandwidth_is_one_spacing(model):
    from faprodmp import basis_bandwidth_hz
    assert basis_bandwidth_hz(model) == pytest.approx((model.n_basis - 1) / model.tau)
    with pytest.raises(ValueError, match="force_lowpass_hz"):
        ForceEventReplanner(model, force_lowpass_hz=0.0)


def test_window_event_equals_batch_conditioning_on_the_window(model):
    # the first event conditions on the window's measured forces at once: the same as conditioning
    # the model on those times through the public API, then replanning from the state
    rp = ForceEventReplanner(model, delta_n=1.0, force_noise=1e-3, window_s=0.1, window_points=5)
    k = 450
    rng = np.random.default_rng(3)
    for j in range(k - 150, k):  # below δ: no event, but the window remembers the forces
        rp.step(rp.T[j], rp.forces[j] + rng.uniform(-0.3, 0.3, 3))
    assert rp.events == []
    old_Y = rp.Y.copy()
    f = rp.forces[k] + np.array([0.2, -0.3, -6.0])
    state = (rp.positions[k].copy(), rp.velocities[k].copy())
    assert rp.step(rp.T[k], f, state)[2]
    ev = rp.events[-1]
    assert ev.steps == (k - 100, k - 75, k - 50, k - 25, k) and ev.dims == (2,)
    seen = rp._f_seen[list(ev.steps), 2]
    assert seen[-1] == f[2]
    cond = model.condition(rp.T[list(ev.steps)], forces=seen[:, None], force_dims=[2], force_noise=1e-3)
    t = rp.T[k]
    y0 = np.r_[state[0], cond.mean([t])[0, 3:]]
    yd0 = np.r_[state[1], cond.mean([t], 1)[0, 3:]]
    new = cond.replan(t, y0, yd0).mean(rp.T[k:])
    np.testing.assert_allclose(rp.Y[k:], old_Y[k:] + rp._w[:len(new), None] * (new - old_Y[k:]), atol=1e-9)


def test_window_of_a_later_event_starts_after_the_previous_event(model):
    rp = ForceEventReplanner(model, delta_n=1.0, refractory_s=0.05, window_s=0.5, window_points=6)
    for k in range(300, 420):
        rp.step(rp.T[k], rp.forces[k] + 5.0)
    first, second = rp.events[0], rp.events[1]
    assert first.steps[0] == 300  # nothing seen before the first step
    assert min(second.steps) > first.step and second.steps[-1] == second.step
    # one window point is the default: the event's step alone (the paper's rule)
    rp1 = ForceEventReplanner(model, delta_n=1.0)
    rp1.step(rp1.T[400], rp1.forces[400] + 5.0)
    assert rp1.events[0].steps == (400,)


def test_event_on_force_and_measured_position_equals_joint_conditioning(model):
    # with condition_position the first event conditions on the chosen force dims and on the given
    # measured position at once: the same as FAProDMP.condition on both, then replanning from the state
    rp = ForceEventReplanner(model, delta_n=1.0, force_noise=1e-3, condition_position=True,
                             position_noise=4e-6)
    k = 450
    t = rp.T[k]
    old_Y = rp.Y.copy()
    f = rp.forces[k] + np.array([0.2, -0.3, -6.0])
    measured = rp.positions[k] + np.array([0.0, 0.0, 0.004])  # 4 mm behind the plan
    state = (rp.positions[k].copy(), rp.velocities[k].copy())
    assert rp.step(t, f, state, position=measured)[2]
    cond = model.condition(t, positions=measured, forces=[f[2]], force_dims=[2], position_noise=4e-6,
                           force_noise=1e-3)
    y0 = np.r_[state[0], cond.mean([t])[0, 3:]]
    yd0 = np.r_[state[1], cond.mean([t], 1)[0, 3:]]
    new = cond.replan(t, y0, yd0).mean(rp.T[k:])
    ref = old_Y[k:] + rp._w[:len(new), None] * (new - old_Y[k:])
    # a (2 mm)² beside a (0.03 N)² observation makes the innovation covariance span ~7 decades, so
    # the two solves agree to ~1e-16 x 1e7 of the forces' scale (10 N): 1e-7 N; positions to 1 nm
    np.testing.assert_allclose(rp.Y[k:, :3], ref[:, :3], atol=1e-9)
    np.testing.assert_allclose(rp.Y[k:, 3:], ref[:, 3:], atol=1e-7)
    # the position observation moves the plan: force alone gives another one
    rf = ForceEventReplanner(model, delta_n=1.0, force_noise=1e-3)
    rf.step(t, f, state)
    assert np.abs(rf.positions[-1] - rp.positions[-1]).max() > 1e-4
    # without a measured position the commanded state's position is the observation
    rc = ForceEventReplanner(model, delta_n=1.0, force_noise=1e-3, condition_position=True)
    rc.step(t, f, state)
    cc = model.condition(t, positions=state[0], forces=[f[2]], force_dims=[2], force_noise=1e-3)
    y0c = np.r_[state[0], cc.mean([t])[0, 3:]]
    newc = cc.replan(t, y0c, np.r_[state[1], cc.mean([t], 1)[0, 3:]]).mean(rp.T[k:])
    refc = old_Y[k:] + rc._w[:len(newc), None] * (newc - old_Y[k:])
    np.testing.assert_allclose(rc.Y[k:, :3], refc[:, :3], atol=1e-9)


@pytest.mark.parametrize("v, f, f_hat, expected", [
    ([0.0, 0.0, 0.01], [0.0, 0.0, 20.0], [0.0, 0.0, 5.0], 1.0),     # still pushing: real time
    ([0.0, 0.0, -0.01], [0.0, 0.0, 4.0], [0.0, 0.0, 5.0], 1.0),     # backing off, less force than expected
    ([0.0, 0.0, -0.01], [0.0, 0.0, 7.0], [0.0, 0.0, 5.0], 0.5),     # excess = scale
    ([0.0, 0.0, -0.01], [0.0, 0.0, 11.0], [0.0, 0.0, 5.0], 0.1),    # excess = 3 scales: 1 / (1 + 9)
    ([0.0, -0.01, -0.01], [3.0, 0.0, 4.0], [0.0, 0.0, 3.0], 0.5),   # |f| = 5 N against 3 N, v.f < 0
    ([0.01, 0.0, 0.0], [0.0, 0.0, 30.0], [0.0, 0.0, 0.0], 1.0),     # moving across the force: v.f = 0
])
def test_phase_stop_rate_is_ijspeerts_factor_while_backing_off(v, f, f_hat, expected):
    from faprodmp import phase_stop_rate
    assert phase_stop_rate(np.array(v), np.array(f), np.array(f_hat), 2.0) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("shortfall, scale, expected", [
    (0.002, 0.002, 1.0 / 3.0),   # excess = scale, shortfall = its scale: 1 / (1 + 1 * (1 + 1))
    (0.004, 0.002, 1.0 / 6.0),   # twice the scale: 1 / (1 + 1 * (1 + 4))
    (-0.001, 0.002, 0.5),        # ahead of the plan's end: the excess alone
    (0.004, 0.0, 0.5),           # no scale: the shortfall is not used
])
def test_a_shortfall_strengthens_the_phase_stop(shortfall, scale, expected):
    from faprodmp import phase_stop_rate
    v, f, f_hat = np.array([0.0, 0.0, -0.01]), np.array([0.0, 0.0, 7.0]), np.array([0.0, 0.0, 5.0])
    assert phase_stop_rate(v, f, f_hat, 2.0, shortfall, scale) == pytest.approx(expected, rel=1e-12)


def test_a_shortfall_without_excess_or_while_pushing_keeps_real_time():
    from faprodmp import phase_stop_rate
    back, push = np.array([0.0, 0.0, -0.01]), np.array([0.0, 0.0, 0.01])
    f_hat = np.array([0.0, 0.0, 5.0])
    assert phase_stop_rate(back, np.array([0.0, 0.0, 4.0]), f_hat, 2.0, 0.01, 0.002) == 1.0
    assert phase_stop_rate(push, np.array([0.0, 0.0, 9.0]), f_hat, 2.0, 0.01, 0.002) == 1.0


def test_push_shortfall_is_the_distance_to_the_end_along_the_push():
    from faprodmp import push_shortfall
    end = np.array([0.10, 0.20, -0.010])
    # pushing down (-z) with 12 N and a lateral 5 N: the push direction is (5, 0, -12) / 13
    f = np.array([5.0, 0.0, -12.0])
    pos = np.array([0.10, 0.20, -0.007])
    assert push_shortfall(end, pos, f) == pytest.approx((0.0 * 5 + 0.003 * 12) / 13.0, rel=1e-12)
    assert push_shortfall(end, end + [0.0, 0.0, -0.001], [0.0, 0.0, -3.0]) == pytest.approx(-0.001, rel=1e-12)
    assert push_shortfall(end, end + [0.004, 0.0, 0.0], [0.0, 0.0, -3.0]) == pytest.approx(0.0, abs=1e-15)
    assert push_shortfall(end, pos, np.zeros(3)) == 0.0
