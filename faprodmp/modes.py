"""Modes of the demonstrations: one FA-ProDMP per mode, and events that choose which one runs.

One Gaussian over the weights of demonstrations that reach two different goals puts its mean
between them ("mode averaging", the paper's explanation of why ProMP and ProDMP fail when the
setup changes). When the goals differ by more than the demonstrations scatter around each, the
demonstrations are split into modes (:func:`split_modes`), one model is learned per mode, and a
:class:`ModeSwitchingReplanner` executes the most probable one. Every force event conditions every
mode on the same observation, and the modes' weights are updated by how probable that observation
was under each (a mixture's posterior, as in Ewerton et al. 2015, "Learning multiple collaborative
tasks with a mixture of interaction primitives", ICRA).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .replan import ForceEventReplanner, ReplanEvent

#: Fraction of the features' scatter that a split must explain (between-mode over total sum of
#: squares). Splitting one Gaussian at its mean explains 2/π ≈ 0.64 of it, a uniform distribution
#: 0.75; two modes whose means lie 6 standard deviations apart explain 0.9.
MIN_EXPLAINED = 0.9


def _two_means(X: np.ndarray) -> np.ndarray:
    """Labels 0/1 of Lloyd's 2-means started from the two points farthest apart (deterministic)."""
    d2 = ((X[:, None, :] - X[None, :, :]) ** 2).sum(axis=-1)
    i, j = np.unravel_index(int(np.argmax(d2)), d2.shape)
    centres = X[[i, j]].copy()
    labels = np.full(len(X), -1)
    for _ in range(100):
        new = np.argmin(((X[:, None, :] - centres[None]) ** 2).sum(axis=-1), axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        for c in (0, 1):
            if np.any(labels == c):
                centres[c] = X[labels == c].mean(axis=0)
    return labels


def split_modes(features, min_size: int = 2, min_explained: float = MIN_EXPLAINED) -> np.ndarray:
    """Split demonstrations into modes by their features, e.g. their final positions.

    Divisive 2-means: a group is split in two while both halves keep ``min_size`` members and the
    split explains at least ``min_explained`` of the group's scatter (between-half over total sum of
    squares). Scatter that one Gaussian describes is not split (it explains about 0.64).

    Parameters
    ----------
    features : array_like, shape (n, d)
        One row per demonstration, in one unit (e.g. m).
    min_size : int, default 2
        Fewest demonstrations of a mode (a distribution needs two).
    min_explained : float in (0, 1), default 0.9

    Returns
    -------
    ndarray of int, shape (n,)
        Mode of each demonstration, numbered in the order of their first member.
    """
    X = np.asarray(features, dtype=float)
    if X.ndim != 2 or len(X) < 1:
        raise ValueError(f"features must have shape (n, d) with n >= 1, got {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("features must be finite")
    if not 0.0 < min_explained < 1.0 or int(min_size) < 1:
        raise ValueError(f"need 0 < min_explained < 1 and min_size >= 1, got {min_explained} and {min_size}")
    groups = [np.arange(len(X))]
    done = []
    while groups:
        g = groups.pop()
        Xg = X[g]
        total = float(((Xg - Xg.mean(axis=0)) ** 2).sum())
        if len(g) < 2 * min_size or total <= 0.0:
            done.append(g)
            continue
        lab = _two_means(Xg)
        halves = [g[lab == c] for c in (0, 1)]
        within = sum(float(((X[h] - X[h].mean(axis=0)) ** 2).sum()) for h in halves)
        if min(len(h) for h in halves) < min_size or 1.0 - within / total < min_explained:
            done.append(g)
        else:
            groups += halves
    labels = np.empty(len(X), dtype=int)
    for c, g in enumerate(sorted(done, key=lambda g: int(g.min()))):
        labels[g] = c
    return labels


@dataclass(frozen=True)
class ModeSwitch:
    """The executed mode changed.

    Attributes
    ----------
    t : float, s
        On the plans' clock.
    old, new : int
        Modes before and after.
    log_weights : ndarray, shape (n_modes,)
        The modes' log weights that chose the new one.
    """

    t: float
    old: int
    new: int
    log_weights: np.ndarray


class ModeSwitchingReplanner:
    """Executes the most probable of several :class:`ForceEventReplanner` s, one per mode.

    * **Replanning.** The executed mode replans on its force events as a single replanner does.
    * **Weighing.** Every ``check_s`` of the plans' clock, and at once when the executed plan is
      about to replan, while some mode expects contact (an expected force above ``contact_n``) or
      contact is measured, each mode's log weight grows by the log density of the measured (low-passed)
      force under that mode's demonstrations at this time: the mean and variance of its prior
      expected force there, plus its force observation noise, averaged over the phases within
      ``check_s`` (:meth:`weigh`). It is the prior, not the executed
      plan's conditioned force, so that a plan's own events do not vouch for it; samples
      ``check_s`` apart of a force low-passed at a few hertz are close to independent.
    * **Switching.** When another mode becomes ``switch_odds`` times heavier, it takes over. It goes on from the phase at
      which its mean passes the current command (its own clock is shifted, :attr:`shift_s`). The
      executed plan's positions and velocities are copied into it, and it is re-anchored on the
      current state (:meth:`ForceEventReplanner.observe` with no observation), so the switch is a
      replanning event and its blend starts from what the robot is doing.
    * **Confirmation.** Once the measured force and the executed mode's expected force both exceed
      ``contact_n``, the part has been met where that mode expects it, and the weighing stops
      (:attr:`confirmed_at`). After a click the force falls while a farther mode expects none, so
      weighing on would let that mode push a seated plug on.

    * **The first mode** is the one that expects contact soonest (the heaviest among equals). If
      its part is not there, the missing force tells the modes apart before anything is touched;
      starting with a farther mode would drive into a nearer part at approach speed, and the
      weights would only turn once it pushes.

    What the weights decide on is *when* the force comes: a mode whose demonstrations met the part
    earlier expects a force that a farther part does not give yet, and the reverse.

    Parameters
    ----------
    replanners : sequence of ForceEventReplanner
        One per mode, each on its own time grid starting at the same time (the plans share one
        clock).
    weights : array_like, shape (n_modes,), optional
        Prior weights, e.g. the modes' numbers of demonstrations; default equal.
    check_s : float, optional, s
        Time between two weighings; default the first replanner's refractory time.
    contact_n : float, default 2.0, N
        Force magnitude that counts as contact (the training set's contact landmark).
    switch_odds : float, default 19
        How many times as probable as the executed mode another must be to take over (19: a
        posterior of 95 % between two modes). Near a contact the force tells the modes apart by a
        few newtons against (2 N)² of noise, and a switch on the first hint sends a plan after a
        farther part while its own is about to be met.

    Attributes
    ----------
    active : int
        The executed mode.
    log_weights : ndarray, shape (n_modes,)
    shift_s : ndarray, shape (n_modes,), s
        Each mode's clock minus the shared one.
    confirmed_at : float or None, s
        Shared-clock time of the confirmation.
    events : list of ReplanEvent
        The executed plan's replanning events, switches included.
    switches : list of ModeSwitch
    """

    def __init__(self, replanners, weights=None, check_s: float | None = None, contact_n: float = 2.0,
                 switch_odds: float = 19.0):
        self.modes = list(replanners)
        if not self.modes or not all(isinstance(r, ForceEventReplanner) for r in self.modes):
            raise ValueError("ModeSwitchingReplanner needs at least one ForceEventReplanner")
        if len({float(r.T[0]) for r in self.modes}) != 1:
            raise ValueError("every mode's time grid must start at the same time")
        if len({(r.model.n_pos, r.model.n_force) for r in self.modes}) != 1:
            raise ValueError("every mode needs the same position and force dims")
        w = np.ones(len(self.modes)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(self.modes),) or not np.all(w > 0) or not np.all(np.isfinite(w)):
            raise ValueError(f"weights must be {len(self.modes)} positive numbers, got {weights!r}")
        self.check_s = float(self.modes[0].refractory_s if check_s is None else check_s)
        if not self.check_s > 0.0:
            raise ValueError(f"check_s must be > 0 s, got {check_s}")
        if not contact_n > 0.0:
            raise ValueError(f"contact_n must be > 0 N, got {contact_n}")
        self.contact_n = float(contact_n)
        if not switch_odds >= 1.0:
            raise ValueError(f"switch_odds must be >= 1, got {switch_odds}")
        self.log_switch_odds = math.log(switch_odds)
        self._log_prior = np.log(w / w.sum())
        D = self.modes[0].model.n_pos
        # each mode's prior expected force and its variance (with the observation noise) on its grid
        means = [r.model.mean(r.T) for r in self.modes]
        self._p_mean = [m[:, :D] for m in means]
        self._f_mean = [m[:, D:] for m in means]
        self._f_var = [r.model.std(r.T)[:, D:] ** 2 + r.force_noise for r in self.modes]
        # executed first: the mode that expects contact soonest (the heaviest among equals)
        first = []
        for r, f in zip(self.modes, self._f_mean):
            over = np.flatnonzero((f * f).sum(axis=1) > self.contact_n ** 2)
            first.append(float(r.T[over[0]]) if len(over) else np.inf)
        self._first = min(range(len(self.modes)), key=lambda j: (first[j], -self._log_prior[j], j))
        self.reset()

    def reset(self) -> None:
        """Back to the prior weights and plans, no events."""
        for r in self.modes:
            r.reset()
        self.log_weights = self._log_prior.copy()
        self.active = self._first
        self.shift_s = np.zeros(len(self.modes))
        self._T = self.executed.T
        self.events: list[ReplanEvent] = []
        self.switches: list[ModeSwitch] = []
        self._t_check = -np.inf
        self.confirmed_at = None

    # the executed mode's plan, as a ForceEventReplanner exposes it, on the shared clock
    @property
    def executed(self) -> ForceEventReplanner:
        """The replanner of the executed mode."""
        return self.modes[self.active]

    @property
    def T(self) -> np.ndarray:
        """The executed plan's grid on the shared clock, s."""
        return self._T

    @property
    def positions(self) -> np.ndarray:
        return self.executed.positions

    @property
    def velocities(self) -> np.ndarray:
        return self.executed.velocities

    @property
    def forces(self) -> np.ndarray:
        return self.executed.forces

    @property
    def force_seen(self):
        return self.executed.force_seen

    @property
    def model(self):
        return self.executed.model

    def conditioned_model(self):
        """The executed mode's model after the events so far."""
        return self.executed.conditioned_model()

    def index(self, t: float) -> int:
        """Index of the shared clock's ``t`` in the executed plan."""
        return self.executed.index(t + self.shift_s[self.active])

    def weigh(self, t: float, f_seen: np.ndarray) -> None:
        """Add each mode's log density of the force ``f_seen`` (N) at the shared clock's ``t`` (s).

        The density is averaged over the mode's phases within ``check_s`` of ``t`` (every 10 ms): the
        plug meets a part a little after the plan does, since it lags its command under the
        impedance spring, and the sharp rise of a contact-aligned mean force would otherwise read a
        contact that is 0.1 s late as evidence against the mode.
        """
        f = np.asarray(f_seen, dtype=float)
        for j, r in enumerate(self.modes):
            k = r.index(t + self.shift_s[j])
            half = int(round(self.check_s / r.dt))
            ks = np.arange(max(k - half, 0), min(k + half, len(r.T) - 1) + 1, max(1, int(round(0.01 / r.dt))))
            var = self._f_var[j][ks]
            log_p = -0.5 * ((f - self._f_mean[j][ks]) ** 2 / var + np.log(2.0 * np.pi * var)).sum(axis=1)
            top = float(log_p.max())
            self.log_weights[j] += top + math.log(float(np.mean(np.exp(log_p - top))))

    def step(self, t: float, f_measured: np.ndarray, state=None, position=None):
        """One control step at the shared clock's ``t``; as :meth:`ForceEventReplanner.step`."""
        switched = False
        a = self.executed
        if (self.confirmed_at is None and a.force_seen is not None and (t >= self._t_check or self._event_due(t))
                and self._contact_in_question(t)):
            self._t_check = t + self.check_s
            self.weigh(t, self.executed.force_seen)
            best = int(np.argmax(self.log_weights))
            if self.log_weights[best] - self.log_weights[self.active] > self.log_switch_odds:
                self._switch(t, best, state)
                switched = True
        a = self.executed
        ts = t + self.shift_s[self.active]
        if self.confirmed_at is None and a.force_seen is not None:
            f_hat = a.forces[a.index(ts)]
            if min(np.dot(f_hat, f_hat), np.dot(a.force_seen, a.force_seen)) > self.contact_n ** 2:
                self.confirmed_at = float(t)
        pos, vel, fired = a.step(ts, f_measured, state, position)
        if fired:
            self.events.append(a.events[-1])
        return pos, vel, fired or switched

    def _contact_in_question(self, t: float) -> bool:
        """Whether a mode expects contact now or contact is measured: where every mode expects free
        space and none is felt, the modes predict the same, and their densities differ only by
        their spreads."""
        if float(np.dot(self.executed.force_seen, self.executed.force_seen)) > self.contact_n ** 2:
            return True
        for j, r in enumerate(self.modes):
            f = self._f_mean[j][r.index(t + self.shift_s[j])]
            if float(np.dot(f, f)) > self.contact_n ** 2:
                return True
        return False

    def _event_due(self, t: float) -> bool:
        """Whether the executed plan is about to replan on the force it saw last (then the modes are
        weighed first, so that a part met where another mode expects it is not pushed on first)."""
        a = self.executed
        ts = t + self.shift_s[self.active]
        if ts - a._t_last < a.refractory_s:
            return False
        return float(np.abs(a.forces[a.index(ts)] - a.force_seen).sum()) > a.delta_n

    def _switch(self, t: float, new: int, state) -> None:
        a, r = self.executed, self.modes[new]
        sa = self.shift_s[self.active]
        ka = a.index(t + sa)
        D = a.model.n_pos
        st = (a.positions[ka].copy(), a.velocities[ka].copy()) if state is None else state
        # the new mode goes on from the phase at which its demonstrations passed where the plug's
        # command is now: anchored at another phase, its plan would start centimetres away and the
        # boundary terms would take seconds to fade (tau / (alpha / 2) is about 0.5 s)
        kr = int(np.argmin(((self._p_mean[new] - st[0]) ** 2).sum(axis=1)))
        self.shift_s[new] = float(r.T[kr]) - t
        tt = r.T[kr:] - self.shift_s[new] + sa
        for c in range(D):  # the executed plan on the new mode's grid (each holds its end beyond it)
            r.Y[kr:, c] = np.interp(tt, a.T, a.Y[:, c])
            r.Yd[kr:, c] = np.interp(tt, a.T, a.Yd[:, c])
        # re-anchored only: the weighing has used the force already, and conditioning on where the
        # other mode's plan put the plug would pull this mode's goal towards the other's
        self.events.append(r.observe(float(r.T[kr]), a.force_seen, dims=[], state=st, condition_position=False))
        self.switches.append(ModeSwitch(float(t), self.active, new, self.log_weights.copy()))
        self.active = new
        self._T = r.T - self.shift_s[new]
