"""Event-based force replanning of a :class:`~faprodmp.FAProDMP` in closed loop.

Per control step the expected force of the current plan is compared with the measured one. When
:math:`\\sum_f |\\hat f_f - f_f| > \\delta` (and the refractory time has passed), the model is
conditioned on the measured force of the dims with the largest deviations that together cover
``coverage`` of the total, re-anchored on the current state, and the new plan is blended in:

.. math::
    \\Lambda = \\Lambda_{old}\\,\\sigma(-\\gamma(t' - t_{mix})) + \\Lambda_{cond}\\,\\sigma(\\gamma(t' - t_{mix})),
    \\quad t_{mix} = t + \\Delta t_{mix}.

Everything that does not depend on the measurement is precomputed on the control grid: the basis
rows, the boundary-condition coefficients and the sigmoid as functions of the step offset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .basis import boundary_terms
from .faprodmp import FAProDMP

_add_reduce = np.add.reduce


@dataclass(frozen=True)
class ReplanEvent:
    """One replanning event.

    Attributes
    ----------
    t : float, s
    step : int
        Index in the control grid.
    deviations : ndarray, shape (n_force,), N
        :math:`|\\hat f - f|` per force dim.
    total : float, N
        Their sum (L1).
    dims : tuple of int
        Force dims conditioned on, by decreasing deviation.
    measured : ndarray, shape (n_sel,), N
        Measured forces of those dims.
    old_target, new_target : ndarray, shape (n_pos,), m
        Planned final position before and after the event.
    old_force_target, new_force_target : ndarray, shape (n_force,), N
        Planned final force before and after the event.
    steps : tuple of int
        Control steps whose measured force was conditioned on (``window_points > 1``: the window's,
        ending with ``step``).
    """

    t: float
    step: int
    deviations: np.ndarray
    total: float
    dims: tuple
    measured: np.ndarray
    old_target: np.ndarray
    new_target: np.ndarray
    old_force_target: np.ndarray
    new_force_target: np.ndarray
    steps: tuple = ()


def select_dims(deviations: np.ndarray, coverage: float) -> np.ndarray:
    """Dims by decreasing deviation until their sum reaches ``coverage`` of the total.

    Parameters
    ----------
    deviations : ndarray, shape (F,), N
    coverage : float in (0, 1]

    Returns
    -------
    ndarray of int, the chosen dims (at least one).
    """
    order = np.argsort(-deviations, kind="stable")
    cum = np.cumsum(deviations[order])
    n = int(np.searchsorted(cum, coverage * cum[-1] * (1.0 - 1e-12))) + 1
    return order[:min(n, len(order))]


def sigmoid_blend(old: np.ndarray, new: np.ndarray, w: np.ndarray) -> np.ndarray:
    """:math:`(1 - w)\\,\\Lambda_{old} + w\\,\\Lambda_{new}` with ``w`` of shape (n,), arrays (n, d)."""
    return old + w[:, None] * (new - old)


class ForceEventReplanner:
    """Closed-loop executor of an :class:`~faprodmp.FAProDMP` with force-event replanning.

    Parameters
    ----------
    model : FAProDMP
        Fitted model (possibly already conditioned).
    T : ndarray, shape (n_steps,), optional, s
        Uniform control grid; default ``t0 + arange(round(tau/dt) + 1) * dt`` of the model.
    delta_n : float, default 5.0, N
        Event threshold on the L1 force deviation.
    coverage : float, default 0.5
        Fraction of the total deviation the chosen dims must cover.
    gamma_per_s : float, default 20.0, 1/s
        Steepness of the blending sigmoid.
    t_mix_offset_s : float, default 0.075, s
        :math:`t_{mix} = t_{event} + \\Delta t_{mix}`.
    refractory_s : float, default 0.2, s
        Minimum time between two events.
    force_noise : float or array, shape (n_force,), optional, N²
        Observation noise of the conditioning; default the model's (``(2 N)²``).
    accumulate : bool, default True
        Condition the already conditioned model (True) or the original one (False) at each event.
    record : bool, default False
        Keep the per-step expected and measured forces in ``history`` (costs time).
    force_lowpass_hz : float, optional, Hz
        Low-pass the measured force (first order, one control period per step) before comparing it
        with the plan and conditioning on it. Default ``None``: use it as given. The expected force
        of a K-basis model holds nothing faster than its basis spacing (:func:`basis_bandwidth_hz`),
        so contact chatter above that rate only makes events fire on noise.
    window_s : float, default 0.0, s
        Condition each event on the measured force of the chosen dims at the event's step and at
        steps ``window_s / (window_points - 1)`` apart before it, over the last ``window_s``, but none
        at or before the previous event's step, whose force the accumulated model has already seen
        (a shorter history gives fewer points). Default 0: the event's step only, as in the paper.
    window_points : int, default 1
        Most steps conditioned on per event.
    condition_position : bool, default False
        Also condition each event on a position at the event's step, all position dims with noise
        ``position_noise``, in the same update as the forces: the ``position`` given to
        :meth:`step` (a measured one), else the state's, else the plan's.
    position_noise : float or array, shape (n_pos,), optional, m²
        Observation noise of that position; default the model's (``(1 mm)²``).

    Attributes
    ----------
    events : list of ReplanEvent
    positions, velocities : ndarray, shape (n_steps, n_pos)
        Current plan, m and m/s (updated in place by events).
    forces : ndarray, shape (n_steps, n_force)
        Expected forces of the current plan, N.
    force_seen : ndarray, shape (n_force,), N, or None
        The measured force the last :meth:`step` compared with the plan (after the low-pass).
    """

    def __init__(self, model: FAProDMP, T=None, delta_n: float = 5.0, coverage: float = 0.5,
                 gamma_per_s: float = 20.0, t_mix_offset_s: float = 0.075, refractory_s: float = 0.2,
                 force_noise=None, accumulate: bool = True, record: bool = False,
                 force_lowpass_hz: float | None = None, window_s: float = 0.0, window_points: int = 1,
                 condition_position: bool = False, position_noise=None):
        if not isinstance(model, FAProDMP):
            raise ValueError(f"ForceEventReplanner needs an FAProDMP, got {type(model).__name__}")
        model._check_fitted()
        if not 0.0 < coverage <= 1.0:
            raise ValueError(f"coverage must be in (0, 1], got {coverage}")
        if delta_n < 0 or refractory_s < 0 or gamma_per_s <= 0:
            raise ValueError("need delta_n >= 0 N, refractory_s >= 0 s and gamma_per_s > 0 1/s")
        self.model = model
        self.delta_n, self.coverage = float(delta_n), float(coverage)
        self.gamma_per_s, self.t_mix_offset_s = float(gamma_per_s), float(t_mix_offset_s)
        self.refractory_s, self.accumulate, self.record = float(refractory_s), bool(accumulate), bool(record)
        fn = model.force_noise if force_noise is None else np.broadcast_to(
            np.asarray(force_noise, float), (model.n_force,))
        self.force_noise = np.array(fn, dtype=float)
        pn = model.position_noise if position_noise is None else np.broadcast_to(
            np.asarray(position_noise, float), (model.n_pos,))
        self.position_noise = np.array(pn, dtype=float)
        self.condition_position = bool(condition_position)
        if T is None:
            n = int(round(model.tau / model.dt)) + 1
            T = model.t0_ + np.arange(n) * model.dt
        T = np.asarray(T, dtype=float)
        if T.ndim != 1 or len(T) < 2:
            raise ValueError("T must be a 1-D grid of at least 2 times")
        dt = (T[-1] - T[0]) / (len(T) - 1)
        if not np.allclose(np.diff(T), dt, rtol=1e-6, atol=1e-12):
            raise ValueError("T must be uniformly spaced")
        self.T, self.dt = T, float(dt)
        if force_lowpass_hz is not None and not force_lowpass_hz > 0:
            raise ValueError(f"force_lowpass_hz must be > 0 Hz or None, got {force_lowpass_hz}")
        self.force_lowpass_hz = None if force_lowpass_hz is None else float(force_lowpass_hz)
        if not window_s >= 0 or int(window_points) < 1:
            raise ValueError(f"need window_s >= 0 s and window_points >= 1, got {window_s} and {window_points}")
        self.window_s, self.window_points = float(window_s), int(window_points)
        self._a = 1.0 if force_lowpass_hz is None else 1.0 - math.exp(-2.0 * math.pi * force_lowpass_hz * self.dt)
        self._precompute()
        self.reset()

    # ------------------------------------------------------------------ setup
    def _precompute(self) -> None:
        m = self.model
        b = m._basis
        self._s = b.scaled_time(self.T)
        self._Phi, self._dPhi = b.at(self._s)  # (n, K1)
        self._Phi = np.ascontiguousarray(self._Phi)
        self._dPhi = np.ascontiguousarray(self._dPhi)
        n = len(self.T)
        ds = self.dt / m.tau
        self._xi = np.stack(boundary_terms(np.arange(n) * ds, m.alpha))  # (4, n): xi1, xi2, dxi1, dxi2
        lag = np.arange(n) * self.dt - self.t_mix_offset_s
        self._w = 1.0 / (1.0 + np.exp(-self.gamma_per_s * lag))  # sigmoid by step offset
        self._dw = self.gamma_per_s * self._w * (1.0 - self._w)  # its time derivative, 1/s
        self._inv_dt = 1.0 / self.dt
        self._last = n - 1
        self._D, self._F, self._K1 = m.n_pos, m.n_force, m.n_weights_per_dim

    def reset(self) -> None:
        """Back to the model's plan, no events."""
        m = self.model
        self._mu = m.weight_mean_.copy()
        self._Sigma = m.weight_cov_.copy()
        s0 = float(m._basis.scaled_time(m.t0_))
        Phi0, dPhi0 = m._basis.at(np.array([s0]))
        self._anchor = (s0, Phi0[0].copy(), dPhi0[0].copy(), m.y0_.copy(), m.yd0_.copy())
        self._prior = (self._mu.copy(), self._Sigma.copy(), self._anchor)
        self.Y = np.ascontiguousarray(m.mean(self.T))
        self.Yd = np.ascontiguousarray(m.mean(self.T, 1))
        self.positions = self.Y[:, :self._D]
        self.forces = self.Y[:, self._D:]
        self.velocities = self.Yd[:, :self._D]
        self.events: list[ReplanEvent] = []
        self.history: list[tuple] = []
        self._t_last = -math.inf
        self._dev = np.empty(self._F)
        self._f = None  # low-passed force, N
        self.force_seen = None  # the force the last step compared with the plan (low-passed), N
        self._k_last = -1  # step of the previous event
        # measured (low-passed) force per control step, N; only kept when a window is used
        self._f_seen = np.full((len(self.T), self._F), np.nan) if self.window_points > 1 else None

    # ------------------------------------------------------------------ hot path
    def index(self, t: float) -> int:
        """Control-grid index of time ``t`` (nearest, clipped)."""
        k = int((t - self.T[0]) * self._inv_dt + 0.5)
        return 0 if k < 0 else (self._last if k > self._last else k)

    def step(self, t: float, f_measured: np.ndarray, state=None, position=None):
        """One control step.

        Parameters
        ----------
        t : float, s
        f_measured : ndarray, shape (n_force,), N
            Measured force (low-passed here first when ``force_lowpass_hz`` is set).
        state : tuple (position (n_pos,) m, velocity (n_pos,) m/s), optional
            Current commanded (or actual) state, used as the new boundary condition at an event;
            default the plan's.
        position : ndarray, shape (n_pos,), optional, m
            Measured position to condition on at an event (``condition_position``); default the
            state's position.

        Returns
        -------
        position : ndarray, shape (n_pos,), m
        velocity : ndarray, shape (n_pos,), m/s
            Desired pose at ``t`` (views into the plan; copy to keep).
        fired : bool
            Whether a replanning event fired at this step.
        """
        k = int((t - self.T[0]) * self._inv_dt + 0.5)
        if k < 0:
            k = 0
        elif k > self._last:
            k = self._last
        dev = self._dev
        if self._a < 1.0:
            if self._f is None:
                self._f = np.array(f_measured, dtype=float)
            else:  # f += a (f_measured - f), in place
                np.subtract(f_measured, self._f, out=dev)
                dev *= self._a
                self._f += dev
            f_measured = self._f
        self.force_seen = f_measured
        if self._f_seen is not None:
            self._f_seen[k] = f_measured
        np.subtract(self.forces[k], f_measured, out=dev)
        np.abs(dev, out=dev)
        total = _add_reduce(dev)  # dev.sum() without the method's wrapper
        if self.record:
            self.history.append((t, self.forces[k].copy(), np.array(f_measured, dtype=float)))
        fired = False
        if total > self.delta_n and t - self._t_last >= self.refractory_s and k < self._last:
            self._event(t, k, f_measured, state, total, position)
            fired = True
        return self.positions[k], self.velocities[k], fired

    # ------------------------------------------------------------------ event
    def observe(self, t: float, f_seen: np.ndarray, dims=None, state=None, position=None,
                condition_position: bool | None = None) -> ReplanEvent:
        """Replan now on the given force dims, whatever the deviation and the refractory time.

        For a plan that takes over from another one (:class:`faprodmp.ModeSwitchingReplanner`):
        copy the executed plan into :attr:`positions` and :attr:`velocities` first, and the
        event blends from it to this model's conditioned plan.

        Parameters
        ----------
        t : float, s
        f_seen : ndarray, shape (n_force,), N
            The measured force, already low-passed; it also becomes this replanner's low-pass
            state.
        dims : sequence of int, optional
            Force dims to condition on; default those of the largest deviations from this plan's
            expected force that cover ``coverage`` of their sum, as at an event.
        state, position
            As for :meth:`step`.
        condition_position : bool, optional
            Whether to condition on a position too; default this replanner's setting.

        Returns
        -------
        ReplanEvent
        """
        k = self.index(t)
        f = np.array(f_seen, dtype=float)
        self._f = f.copy() if self._a < 1.0 else None
        self.force_seen = f
        if self._f_seen is not None:
            self._f_seen[k] = f
        np.abs(self.forces[k] - f, out=self._dev)
        self._event(t, k, f, state, float(self._dev.sum()), position,
                    dims=None if dims is None else np.asarray(dims, dtype=int).reshape(-1),
                    condition_position=condition_position)
        return self.events[-1]

    def _event(self, t: float, k: int, f_measured, state, total: float, position=None, dims=None,
               condition_position: bool | None = None) -> None:
        D, K1, tau = self._D, self._K1, self.model.tau
        dev = self._dev.copy()
        if dims is None:
            dims = select_dims(dev, self.coverage)
        f_sel = np.asarray(f_measured, dtype=float)[dims]
        mu, Sigma, anchor = (self._mu, self._Sigma, self._anchor) if self.accumulate else self._prior
        s0, Phi0, dPhi0, y0, yd0 = anchor
        # observation groups (step, model dims, values, noise): the chosen force dims at each of the
        # window's steps (the last is k) and, with condition_position, the positions beside them at k
        steps, f_obs = self._window(k, f_sel, dims)
        m = len(dims)
        groups = [(kj, D + dims, f_obs[i * m:(i + 1) * m], self.force_noise[dims])
                  for i, kj in enumerate(steps)]
        if self.condition_position if condition_position is None else condition_position:
            py0 = position if position is not None else (self.positions[k] if state is None else state[0])
            kj, cols, vals, noise = groups[-1]
            groups[-1] = (kj, np.r_[cols, np.arange(D)], np.r_[vals, np.asarray(py0, float).reshape(D)],
                          np.r_[noise, self.position_noise])
        n_obs = sum(len(g[1]) for g in groups)
        SHt = np.empty((mu.size, n_obs))
        H = []
        pred = np.empty(n_obs)
        Mu = mu.reshape(-1, K1)
        o = 0
        for kj, cols, _, _ in groups:
            xi1, xi2, dxi1, dxi2 = _xi_scalar(float(self._s[kj]) - s0, self.model.alpha)
            h = self._Phi[kj] - xi1 * Phi0 - xi2 * dPhi0
            H.append(h)
            for j, c in enumerate(cols):
                SHt[:, o + j] = Sigma[:, c * K1:(c + 1) * K1] @ h
            pred[o:o + len(cols)] = xi1 * y0[cols] + xi2 * tau * yd0[cols] + Mu[cols] @ h
            o += len(cols)
        S = np.empty((n_obs, n_obs))
        o = 0
        for h, (_, cols, _, _) in zip(H, groups):
            for j, c in enumerate(cols):
                S[o + j] = h @ SHt[c * K1:(c + 1) * K1]
            o += len(cols)
        S[np.diag_indices(n_obs)] += np.concatenate([g[3] for g in groups])
        y_obs = np.concatenate([g[2] for g in groups])
        hv = self._dPhi[k] - dxi1 * Phi0 - dxi2 * dPhi0  # xi terms and h are those of step k, the last
        Kt = np.linalg.solve(S, SHt.T)  # (n_obs, p)
        mu_new = mu + (y_obs - pred) @ Kt
        Sigma_new = Sigma - SHt @ Kt
        Theta = mu_new.reshape(-1, K1)  # (n_dims, K1)
        # new anchor at step k: current state for positions, conditioned forces continue
        fF = xi1 * y0[D:] + xi2 * tau * yd0[D:] + Theta[D:] @ h
        fdF = (dxi1 * y0[D:] + dxi2 * tau * yd0[D:] + Theta[D:] @ hv) / tau
        if state is None:
            py, pyd = self.positions[k], self.velocities[k]
        else:
            py, pyd = state
        y_new = np.concatenate([np.asarray(py, float).reshape(D), fF])
        yd_new = np.concatenate([np.asarray(pyd, float).reshape(D), fdF])
        Phik, dPhik = self._Phi[k], self._dPhi[k]
        # conditioned trajectory over the remaining steps, anchored at step k
        M = self._last + 1 - k
        c0 = y_new - Theta @ Phik  # (n_dims,)
        c1 = tau * yd_new - Theta @ dPhik
        X = self._xi[:, :M]
        ThT = Theta.T
        Yc = self._Phi[k:] @ ThT + X[0][:, None] * c0 + X[1][:, None] * c1
        Ydc = (self._dPhi[k:] @ ThT + X[2][:, None] * c0 + X[3][:, None] * c1) / tau
        old_target, old_ft = self.positions[-1].copy(), self.forces[-1].copy()
        # blend (in place); the velocity includes the sigmoid's derivative so it stays d/dt of position
        w, dw = self._w[:M, None], self._dw[:M, None]
        Yo, Ydo = self.Y[k:], self.Yd[k:]
        diff = Yc - Yo
        Ydo += w * (Ydc - Ydo) + dw * diff
        Yo += w * diff
        self._mu, self._Sigma = mu_new, Sigma_new
        self._anchor = (float(self._s[k]), Phik, dPhik, y_new, yd_new)
        self._t_last, self._k_last = t, k
        self.events.append(ReplanEvent(t=float(t), step=k, deviations=dev, total=float(total),
                                       dims=tuple(int(d) for d in dims), measured=f_sel,
                                       old_target=old_target, new_target=self.positions[-1].copy(),
                                       old_force_target=old_ft, new_force_target=self.forces[-1].copy(),
                                       steps=tuple(steps)))

    def _window(self, k: int, f_sel: np.ndarray, dims: np.ndarray) -> tuple[list, np.ndarray]:
        """Steps (ending with ``k``) and measured forces of the chosen dims to condition an event on."""
        if self._f_seen is None:
            return [k], f_sel
        # every window_s / (window_points - 1) back from k, while inside the window, after the
        # previous event (accumulated) and seen; a short history gives fewer points, never crowded
        # ones (points a few steps apart would condition on the force's noisy slope)
        stride = max(1, int(round(self.window_s / self.dt / (self.window_points - 1))))
        k0 = k - int(round(self.window_s / self.dt))
        if self.accumulate:
            k0 = max(k0, self._k_last + 1)
        back = [k - i * stride for i in range(1, self.window_points)]
        steps = [j for j in reversed(back) if j >= max(k0, 0) and not np.isnan(self._f_seen[j, 0])] + [k]
        f_obs = np.concatenate([self._f_seen[j, dims] for j in steps[:-1]] + [f_sel])
        return steps, f_obs

    def conditioned_model(self) -> FAProDMP:
        """The model after the events so far (weights and anchor; the blend is not included)."""
        s0, _, _, y0, yd0 = self._anchor
        m = self.model
        return m._with(weight_mean_=self._mu.copy(), weight_cov_=self._Sigma.copy(),
                       t0_=float(s0 * m.tau + m.delay), y0_=y0.copy(), yd0_=yd0.copy())


def phase_stop_rate(velocity, f_measured, f_expected, scale_n: float, shortfall_m: float = 0.0,
                    shortfall_scale_m: float = 0.0) -> float:
    """How fast a plan's clock should run, as a fraction of real time, so that it does not let go early.

    Phase stopping (Ijspeert et al. 2013, "Dynamical movement primitives: learning attractor models
    for motor behaviors", Neural Computation 25(2), section 2.3) slows a primitive's phase while
    the robot lags its plan. Here the clock slows only while the plan is letting go of a push that
    the part still resists harder than the plan expects:

    * the planned velocity runs against the measured force, ``velocity · f_measured < 0`` (the
      force is the one the robot exerts, so the plan is backing off), and
    * the measured force exceeds the expected one, ``e = |f_measured| - |f_expected| > 0``.

    Then the rate is ``1 / (1 + (e / scale_n)**2 * (1 + (d / shortfall_scale_m)**2))``, half speed
    at ``e = scale_n`` when the plug is where the plan ends; otherwise 1. ``d`` is ``shortfall_m``
    (:func:`push_shortfall`), how far the part still is from the plan's end along the push: the
    same excess holds the push harder while the part has not arrived where the demonstrated parts
    did. With ``shortfall_scale_m = 0`` the shortfall is not used. A time-indexed plan learned from
    demonstrations backs off where the demonstrated parts gave way; a stiffer part has not given
    way yet, and the plan holds its push until it does.

    Parameters
    ----------
    velocity : ndarray, shape (n_pos,), m/s
        Planned velocity now.
    f_measured, f_expected : ndarray, shape (n_force,), N
        Measured (low-passed) and expected force now, in the frame of ``velocity``.
    scale_n : float, N
        Excess force that halves the clock's speed.
    shortfall_m : float, m
        Distance still to go to the plan's end along the push (negative or 0: arrived).
    shortfall_scale_m : float, m
        Shortfall that doubles the excess's effect (0: shortfall not used).
    """
    if float(np.dot(velocity, f_measured)) >= 0.0:
        return 1.0
    excess = math.sqrt(float(np.dot(f_measured, f_measured))) - math.sqrt(float(np.dot(f_expected, f_expected)))
    if excess <= 0.0:
        return 1.0
    e = excess / scale_n
    q = e * e
    if shortfall_scale_m > 0.0 and shortfall_m > 0.0:
        q *= 1.0 + (shortfall_m / shortfall_scale_m) ** 2
    return 1.0 / (1.0 + q)


def push_shortfall(end_position, position, f_measured) -> float:
    """How far ``position`` lies behind ``end_position`` along the measured force's direction, m.

    The force is the one the robot exerts, so its direction is the push. Positive: the part has
    not yet reached the plan's end; 0 without a force.

    Parameters
    ----------
    end_position, position : ndarray, shape (n_pos,), m
        The plan's final position and the measured position of the pushed part.
    f_measured : ndarray, shape (n_pos,), N
    """
    f = np.asarray(f_measured, float)
    norm = math.sqrt(float(np.dot(f, f)))
    if norm == 0.0:
        return 0.0
    return float(np.dot(np.asarray(end_position, float) - np.asarray(position, float), f)) / norm


def basis_bandwidth_hz(model) -> float:
    """The rate one basis spacing resolves, Hz: ``(K - 1) / tau`` for centres evenly spaced in time.

    A natural ``force_lowpass_hz`` for :class:`ForceEventReplanner`: the model's expected force
    cannot follow anything faster.
    """
    return (model.n_basis - 1) / model.tau


def _xi_scalar(delta: float, alpha: float) -> tuple[float, float, float, float]:
    e = math.exp(-0.5 * alpha * delta)
    return ((1.0 + 0.5 * alpha * delta) * e, delta * e, -0.25 * alpha * alpha * delta * e,
            (1.0 - 0.5 * alpha * delta) * e)
