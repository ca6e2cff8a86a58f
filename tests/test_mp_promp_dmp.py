"""ProMP and DMP: properties."""
import numpy as np
import pytest

from faprodmp import DMP, ProMP


def _promp_demos(seed=0, n=12):
    rng = np.random.default_rng(seed)
    T = np.linspace(0, 1, 201)
    Y = np.stack([np.column_stack([np.sin(2 * np.pi * T + rng.normal(0, 0.2)) + rng.normal(0, 0.1),
                                   T**2 * rng.normal(1, 0.2)]) for _ in range(n)])
    return T, Y


def test_promp_fit_mean_is_demo_mean():
    T, Y = _promp_demos()
    m = ProMP(2, n_basis=15).fit(T, Y)
    # the mean of the weights gives the mean of the per-demo fits
    fits = np.stack([m.trajectory(T, w) for w in m.weights_])
    np.testing.assert_allclose(m.mean(T), fits.mean(0), atol=1e-12)
    assert np.abs(m.mean(T) - Y.mean(0)).max() < 0.05


def test_promp_conditioning_via_point():
    T, Y = _promp_demos()
    m = ProMP(2, n_basis=15).fit(T, Y)
    t, y = 0.4, 1.1
    c = m.condition(t, [y], dims=[0], noise=1e-8)
    assert abs(c.mean([t])[0, 0] - y) < 1e-3
    assert c.std([t])[0, 0] < 0.05 * m.std([t])[0, 0]
    assert c.std([t])[0, 0] < m.std([t])[0, 0]


def test_promp_velocity_and_samples():
    T, Y = _promp_demos()
    m = ProMP(2, n_basis=15).fit(T, Y)
    h = 1e-6
    np.testing.assert_allclose(m.mean(T[1:-1], 1), (m.mean(T[1:-1] + h) - m.mean(T[1:-1] - h)) / (2 * h),
                               atol=1e-5)
    n = 20000
    S = m.sample([0.3, 0.7], np.random.default_rng(0), n)
    sd = m.std([0.3, 0.7]) * 0 + np.sqrt(np.diagonal(m.cov([0.3, 0.7], floor=False), axis1=1, axis2=2))
    assert np.all(np.abs(S.mean(0) - m.mean([0.3, 0.7])) < 5 * sd / np.sqrt(n))
    var = S.var(0, ddof=1)
    assert np.all(np.abs(var - sd**2) < 5 * np.sqrt(2 / n) * sd**2)


def _dmp_demo():
    T = np.linspace(0, 1, 1001)
    Y = np.column_stack([0.1 + 0.3 * (1 - np.cos(np.pi * T)) / 2 + 0.02 * np.sin(3 * np.pi * T) ** 2,
                         -0.2 * T**2 * (3 - 2 * T)])
    return T, Y


def test_dmp_reproduces_demo_and_reaches_goal():
    T, Y = _dmp_demo()
    d = DMP(2).imitate(T, Y)
    _, Yr, _ = d.open_loop(T)
    assert np.sqrt(np.mean((Yr - Y) ** 2)) < 1e-4
    _, Yl, Ydl = d.open_loop(run_t=3.0)
    np.testing.assert_allclose(Yl[-1], Y[-1], atol=1e-4)
    assert np.abs(Ydl[-1]).max() < 1e-3


def test_dmp_changed_goal_reached():
    T, Y = _dmp_demo()
    d = DMP(2).imitate(T, Y)
    g = np.array([0.55, 0.1])
    d.configure(goal_y=g)
    _, Yl, _ = d.open_loop(run_t=3.0)
    np.testing.assert_allclose(Yl[-1], g, atol=1e-4)


def test_dmp_step_by_step_matches_open_loop_and_rejects_perturbation():
    T, Y = _dmp_demo()
    d = DMP(2).imitate(T, Y)
    Tg, Yr, Ydr = d.open_loop()
    d.reset()
    y, yd = d.start_y.copy(), d.start_yd.copy()
    out = [y]
    for _ in range(len(Tg) - 1):
        y, yd = d.step(y, yd)
        out.append(y)
    np.testing.assert_allclose(np.stack(out), Yr, atol=1e-9)
    # a push mid-way decays back toward the goal
    d.reset()
    y, yd = d.start_y.copy(), d.start_yd.copy()
    for k in range(3000):
        if k == 500:
            y = y + 0.05
        y, yd = d.step(y, yd)
    np.testing.assert_allclose(y, d.goal_y, atol=1e-4)


def test_dmp_start_velocity_is_the_least_squares_slope_of_the_first_50_ms():
    """Closed form: on a uniform grid over [0, w] the least-squares slope of y = a t² + b t is
    b + a w (t² minus its line is symmetric about w/2); w = 0 is the first difference, b + a dt."""
    T = np.arange(0.0, 1.0 + 5e-4, 1e-3)
    a, b = 3.0, -0.4
    Y = (a * T**2 + b * T)[:, None]
    np.testing.assert_allclose(DMP(1).imitate(T, Y).start_yd, [b + a * 0.05], rtol=1e-9)
    np.testing.assert_allclose(DMP(1, velocity_window_s=0.0).imitate(T, Y).start_yd, [b + a * 1e-3], rtol=1e-9)
    # white noise σ: the slope's std is σ / sqrt(Σ(t - t̄)²) over the 51 samples, against
    # sqrt(2) σ / dt for the first difference (closed forms), here 9.5 mm/s against 1.41 m/s
    sigma, rng = 1e-3, np.random.default_rng(0)
    n = 51
    ls_std = sigma / np.sqrt(n * (n**2 - 1) / 12 * 1e-6)
    est = np.array([[DMP(1, velocity_window_s=w).imitate(T, Y + sigma * rng.standard_normal(Y.shape)).start_yd[0]
                     for w in (0.05, 0.0)] for _ in range(300)])
    np.testing.assert_allclose(est.std(axis=0), [ls_std, np.sqrt(2) * sigma / 1e-3], rtol=0.15)


def test_dmp_errors():
    with pytest.raises(ValueError, match="not fitted"):
        DMP(1).open_loop()
