"""ProDMP against closed forms and the ODE it solves."""
import numpy as np
import pytest

from faprodmp import ProDMP
from faprodmp.basis import forcing_basis

from mp_helpers import fitted_model

ALPHA = 25.0


def critically_damped(s, y0, yd0, g, tau, alpha):
    """Solution of y'' + alpha y' + alpha^2/4 y = alpha^2/4 g with y(0)=y0, y'(0)=tau*yd0.

    Derivation: with u = y - g, u'' + alpha u' + (alpha/2)^2 u = 0 has the double root -alpha/2,
    so u = (A + B s) e^{-alpha s/2}; u(0) = A = y0 - g; u'(0) = B - alpha/2 A = tau yd0, so
    B = tau yd0 + alpha/2 (y0 - g).
    """
    return g + (y0 - g + (yd0 * tau + 0.5 * alpha * (y0 - g)) * s) * np.exp(-0.5 * alpha * s)


def _model_with(weights, y0, yd0, t0=0.0, **kw):
    m = ProDMP(len(y0), **kw)
    m.weight_mean_ = np.asarray(weights, float)
    m.weight_cov_ = np.eye(m.n_weights)
    m.t0_, m.y0_, m.yd0_ = t0, np.asarray(y0, float), np.asarray(yd0, float)
    return m


@pytest.mark.parametrize("tau", [1.0, 2.5])
def test_zero_weights_is_critically_damped_response(tau):
    g = np.array([0.3, -1.2])
    y0, yd0 = np.array([0.5, 0.1]), np.array([-1.0, 2.0])
    m = _model_with(np.r_[np.zeros(20), g[0], np.zeros(20), g[1]], y0, yd0, tau=tau)
    T = np.linspace(0, 3 * tau, 777)
    Y = m.mean(T)
    for d in range(2):
        expected = critically_damped(T / tau, y0[d], yd0[d], g[d], tau, ALPHA)
        np.testing.assert_allclose(Y[:, d], expected, rtol=0, atol=1e-12)
    # velocity is the time derivative of the closed form
    h = 1e-6
    fd = (critically_damped((T + h) / tau, y0[0], yd0[0], g[0], tau, ALPHA)
          - critically_damped((T - h) / tau, y0[0], yd0[0], g[0], tau, ALPHA)) / (2 * h)
    np.testing.assert_allclose(m.mean(T, 1)[:, 0], fd, rtol=0, atol=1e-6)


def test_trajectory_satisfies_the_ode():
    """y'' = alpha (beta (g - y) - y') + x sum phi w, by central differences on a fine grid.

    Grid dt = 5e-5 s (also the basis quadrature step): the trapezoid and the central differences are
    both O(dt^2), so the residual, relative to max |y''|, is ~1e-7; we require < 1e-6.
    """
    rng = np.random.default_rng(1)
    K, tau, h = 20, 1.0, 5e-5
    w = rng.normal(0, 100, K + 1)
    m = _model_with(w, [0.3], [0.2], tau=tau, dt=h)
    s = np.arange(int(round(1.2 / h)) + 1) * h
    y = m.mean(s * tau)[:, 0]
    ypp = (y[2:] - 2 * y[1:-1] + y[:-2]) / h**2
    yp = (y[2:] - y[:-2]) / (2 * h)
    forcing = forcing_basis(s[1:-1], K, 2.0, 2.0) @ w[:K]
    rhs = ALPHA * (ALPHA / 4 * (w[K] - y[1:-1]) - yp) + forcing
    assert np.max(np.abs(ypp - rhs)) / np.max(np.abs(ypp)) < 1e-6


def test_velocity_is_derivative_of_position():
    m, T, _ = fitted_model()
    h = 1e-6
    Tm = T[1:-1] + 3.3e-4  # off the grid too
    fd = (m.mean(Tm + h) - m.mean(Tm - h)) / (2 * h)
    scale = np.abs(m.mean(T, 1)).max()
    assert np.abs(m.mean(Tm, 1) - fd).max() / scale < 1e-6


def test_fit_recovers_weights():
    rng = np.random.default_rng(2)
    m = ProDMP(2, n_basis=5, ridge=1e-14)
    T = np.arange(1001) * 1e-3
    W = rng.normal(0, 50, (4, m.n_weights))
    y0, yd0 = rng.normal(0, 0.1, (4, 2)), rng.normal(0, 0.5, (4, 2))
    Y = np.stack([m.trajectory(T, W[i], y0[i], yd0[i], 0.0) for i in range(4)])
    m.fit(T, Y, yd0=yd0)
    np.testing.assert_allclose(m.weights_, W, rtol=1e-6, atol=1e-6 * np.abs(W).max())
    np.testing.assert_allclose(m.weight_mean_, W.mean(0), atol=1e-6 * np.abs(W).max())
    np.testing.assert_allclose(m.weight_cov_, np.cov(m.weights_.T, ddof=1), rtol=1e-12, atol=1e-9)


def test_fit_k20_reproduces_trajectories():
    """K=20 (cond(H^T H) ~ 5e16): weights are not identifiable, but trajectories are reproduced.

    The reference's ridge of 1e-9 damps the least-determined directions, so on these deliberately
    wiggly synthetic trajectories (random weights of std 50) the error is ~3e-6 of the range.
    """
    m, T, Y = fitted_model(n_basis=20)
    for i in range(len(Y)):
        assert np.abs(m.reconstruct(i, T) - Y[i]).max() < 1e-5 * np.ptp(Y)


def test_boundary_conditions_exact():
    m, T, Y = fitted_model()
    for i in range(len(Y)):
        np.testing.assert_allclose(m.reconstruct(i, T[:1])[0], Y[i, 0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.mean([0.0])[0], m.y0_, rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.mean([0.0], 1)[0], m.yd0_, rtol=0, atol=1e-12)


@pytest.mark.parametrize("t", [0.0, 0.3141, 0.5, 0.87, 1.3])
def test_replanning_is_continuous(t):
    m, T, _ = fitted_model()
    y, yd = m.mean([t])[0], m.mean([t], 1)[0]
    r = m.replan(t, y, yd)
    assert np.abs(r.mean([t])[0] - y).max() < 1e-9
    assert np.abs(r.mean([t], 1)[0] - yd).max() < 1e-9
    # replanning from its own state continues the same plan
    Tl = np.linspace(t, 1.5, 50)
    np.testing.assert_allclose(r.mean(Tl), m.mean(Tl), atol=1e-9)
    # from a perturbed state, the new plan starts exactly at that state
    y2, yd2 = y + [0.01, -0.02], yd + [0.3, 0.1]
    r2 = m.replan(t, y2, yd2)
    assert np.abs(r2.mean([t])[0] - y2).max() < 1e-9
    assert np.abs(r2.mean([t], 1)[0] - yd2).max() < 1e-9


def test_no_overflow_on_long_horizon():
    rng = np.random.default_rng(3)
    m = _model_with(np.r_[rng.normal(0, 100, 20), 0.7], [0.0], [0.0], tau=1.0, dt=1e-2)
    T = np.linspace(0, 300.0, 200)  # e^(alpha s / 2) would be e^3750
    with np.errstate(over="raise", invalid="raise"):
        Y = m.mean(T)
        Yd = m.mean(T, 1)
    assert np.all(np.isfinite(Y)) and np.all(np.isfinite(Yd))
    assert abs(Y[-1, 0] - 0.7) < 1e-9  # settles on the goal once the phase has decayed
    r = m.replan(250.0, [1.0], [0.0])  # replanning late on the horizon, too
    assert np.all(np.isfinite(r.mean(np.linspace(250, 300, 20))))


def test_samples_converge_to_moments():
    m, _, _ = fitted_model(n_demos=8)
    T = np.array([0.1, 0.45, 0.8])
    n = 20000
    S = m.sample(T, np.random.default_rng(4), n_samples=n)  # (n, 3, 2)
    mu, C = m.mean(T), m.cov(T, full=True, floor=False)
    sd = np.sqrt(np.diag(C)).reshape(3, 2)
    # mean: 5 standard errors; covariance: 5 standard errors of a sample variance, sqrt(2/n) sigma^2
    assert np.all(np.abs(S.mean(0) - mu) < 5 * sd / np.sqrt(n))
    Cs = np.cov(S.reshape(n, -1).T)
    se = np.sqrt((np.outer(np.diag(C), np.diag(C)) + C**2) / n)
    assert np.all(np.abs(Cs - C) < 5 * se)
    # seeded: the same generator seed gives the same samples
    np.testing.assert_array_equal(m.sample(T, np.random.default_rng(7), 3), m.sample(T, np.random.default_rng(7), 3))


def test_cov_per_time_matches_full_and_floor_per_dim():
    m, _, _ = fitted_model()
    m = ProDMP(2, n_basis=8, cov_floor=[1e-6, 4.0])._with(
        **{k: getattr(m, k) for k in m._fitted_attrs})
    T = np.array([0.2, 0.6])
    C = m.cov(T)
    Cf = m.cov(T, full=True)
    for k in range(2):
        np.testing.assert_allclose(C[k], Cf[2 * k:2 * k + 2, 2 * k:2 * k + 2], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(np.diagonal(C - m.cov(T, floor=False), axis1=1, axis2=2),
                               [[1e-6, 4.0]] * 2, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("derivative", [0, 1])
def test_condition_via_point_on_subset(derivative):
    m, _, _ = fitted_model()
    t = 0.6
    target = m.mean([t], derivative)[0, 1] + 3 * m.std([t], derivative)[0, 1]
    c = m.condition(t, [target], dims=[1], derivative=derivative, noise=1e-12)
    assert abs(c.mean([t], derivative)[0, 1] - target) < 1e-6 * abs(target)
    assert c.std([t], derivative)[0, 1] < 0.05 * m.std([t], derivative)[0, 1] + 1e-5
    # boundary conditions untouched, the model is new
    np.testing.assert_allclose(c.mean([0.0])[0], m.mean([0.0])[0], atol=1e-12)
    assert c is not m and not np.shares_memory(c.weight_mean_, m.weight_mean_)


def test_condition_several_times_and_names():
    m, _, _ = fitted_model()
    m.names = ["a", "b"]
    vals = np.array([[0.1, 0.2], [0.0, -0.1]])
    c = m.condition([0.3, 0.7], vals, dims=["a", "b"], noise=1e-12)
    np.testing.assert_allclose(c.mean([0.3, 0.7]), vals, atol=1e-6)


def test_errors_are_clear():
    with pytest.raises(ValueError, match="need at least 2 demonstrations"):
        ProDMP(1).fit(np.linspace(0, 1, 10), np.zeros((1, 10, 1)))
    with pytest.raises(ValueError, match="not fitted"):
        ProDMP(1).mean([0.0])
    with pytest.raises(ValueError, match="cov_floor must be a scalar or have 2 entries"):
        ProDMP(2, cov_floor=[1.0, 2.0, 3.0])
    m, _, _ = fitted_model()
    with pytest.raises(ValueError, match="unknown dimension 'q'"):
        m.condition(0.5, [1.0], dims=["q"])


def test_initial_velocity_is_the_least_squares_slope():
    from faprodmp.prodmp import initial_velocity
    T = np.arange(200) * 1e-3
    a, b, c = 0.3, -2.0, 40.0
    # a line: exact; window 0: the first finite difference
    line = (a + b * T)[:, None]
    assert initial_velocity(T, line, 0.05)[0] == pytest.approx(b, rel=1e-12)
    quad = (c * T ** 2)[:, None]
    assert initial_velocity(T, quad, 0.0)[0] == pytest.approx(c * 1e-3, rel=1e-12)
    # a parabola over n equally spaced samples t_i = i h: slope = c (n - 1) h (closed form of
    # cov(t, t^2) / var(t) = c (t_max + t_min))
    n = 51  # 0.05 s window at 1 kHz, both ends included
    assert initial_velocity(T, quad, 0.05)[0] == pytest.approx(c * (n - 1) * 1e-3, rel=1e-9)
    # white noise of std sigma: the slope's std is sigma / sqrt(sum (t - mean t)^2)
    rng = np.random.default_rng(0)
    sigma = 0.3
    noise = rng.normal(0, sigma, (4000, len(T), 1))
    est = initial_velocity(T, noise, 0.05)[:, 0]
    t = T[:n] - T[:n].mean()
    assert est.std() == pytest.approx(sigma / np.sqrt(t @ t), rel=0.05)
    assert np.std(noise[:, 1, 0] - noise[:, 0, 0]) / 1e-3 > 20 * est.std()  # why not the difference
