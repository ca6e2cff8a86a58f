"""The five methods of Table I, each a Policy factory: ``make_policy(method, model_or_demos, rng)``.

Every method is executed through the same Cartesian impedance controller of the episode runner; a
policy only produces the commanded pose per 1 ms step.

=========  ==========================================================================================
method     what is executed
=========  ==========================================================================================
CIC        the commanded trajectory of one demonstration drawn with ``rng``, replayed
DMP        a DMP fitted to one demonstration drawn with ``rng``, rolled out open loop
ProMP      the mean of a ProMP trained on all demonstrations (``HYPER.baseline_execution``; or a
           trajectory sampled with ``rng``)
ProDMP     the mean of a ProDMP trained on all demonstrations (likewise)
FA-ProDMP  the mean of an FA-ProDMP over [positions; forces] trained on all demonstrations, executed
           closed loop by :class:`faprodmp.ForceEventReplanner` on the measured force (and, with
           ``HYPER.event_position = "measured"``, the measured position at each event), on a clock
           with phase stopping on release (``HYPER.phase_stop_n``, :class:`ReplanPolicy`); with
           ``HYPER.modes = "end_pose"`` one such model per mode of the demonstrations' end poses,
           the most probable executed (:func:`fit_modes`, :class:`faprodmp.ModeSwitchingReplanner`)
=========  ==========================================================================================

The probabilistic primitives are trained on demonstrations brought to a common duration (their
mean), on the 1 kHz grid of that duration, as the authors resample every demonstration to a common
length, with one landmark: every first contact falls at the mean normalised contact time
(:func:`training_set`). Every plan holds its last command for ``settle_s`` and then ends the episode.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

import faprodmp as mp

from .hyper import HYPER, MethodHyperParams
from .operator import Demonstration

METHODS = ("CIC", "DMP", "ProMP", "ProDMP", "FA-ProDMP")
DT_S = 1e-3


@dataclass
class TrainingSet:
    """Demonstrations on a common time grid.

    Attributes
    ----------
    T : ndarray, shape (n,), s
        Grid ``0, dt, ..`` over the mean demonstration duration (real-time bases: the longest).
    positions : ndarray, shape (n_demos, n, 3), m
    forces : ndarray, shape (n_demos, n, 3), N
    quat : ndarray, shape (4,)
        Orientation to keep (the demonstrations' last commanded orientation).
    """

    T: np.ndarray
    positions: np.ndarray
    forces: np.ndarray
    quat: np.ndarray


#: Contact landmark of the time alignment: the first time the measured force magnitude exceeds this, N
#: (the sensor's noise is 0.5 N per channel before its 30 Hz low-pass).
CONTACT_LANDMARK_N = 2.0


def contact_time_s(d: Demonstration, threshold_n: float = CONTACT_LANDMARK_N) -> float | None:
    """Time from the start of ``d`` at which |force| first exceeds ``threshold_n``, s (None: never)."""
    over = np.flatnonzero(np.linalg.norm(d.wrench_n[:, :3], axis=1) > threshold_n)
    return float(d.t_s[over[0]] - d.t_s[0]) if len(over) else None


def _warp(d: Demonstration, u: np.ndarray, t_contact: float | None, u_contact: float | None) -> np.ndarray:
    """Each grid phase ``u`` (in [0, 1] of the common duration) mapped to the demo's own time, s."""
    if t_contact is None or u_contact is None:
        return u * d.duration_s
    return np.where(u <= u_contact, u / u_contact * t_contact,
                    t_contact + (u - u_contact) / (1.0 - u_contact) * (d.duration_s - t_contact))


#: Time bases of :func:`training_set`.
ALIGNMENTS = ("contact", "setup_contact", "duration", "time", "setup_time")


def _time_warps(demos: list[Demonstration], dt_s: float, align: str) -> tuple[np.ndarray, list]:
    """The common grid and, per demonstration, the grid mapped to the demonstration's own time, s."""
    if align in ("time", "setup_time"):
        # real time: a second of the grid is a second of every demonstration
        tc = [contact_time_s(d) for d in demos] if align == "setup_time" else None
        if tc is None or any(t is None or not 0.0 < t < d.duration_s for t, d in zip(tc, demos)):
            t_land, scale, shift = [0.0] * len(demos), [1.0] * len(demos), [0.0] * len(demos)
        else:
            mean_tc = {g: float(np.mean([t for t, e in zip(tc, demos) if e.config == g]))
                       for g in {d.config for d in demos}}
            t_land = [mean_tc[d.config] for d in demos]
            scale = [t / tl for t, tl in zip(tc, t_land)]  # before contact: stretched onto the landmark
            shift = [t - tl for t, tl in zip(tc, t_land)]  # after contact: shifted, not stretched
        end = max(d.duration_s - sh for d, sh in zip(demos, shift))
        T = np.arange(int(round(end / dt_s)) + 1) * dt_s
        warps = [np.where(T <= tl, T * sc, T + sh) for tl, sc, sh in zip(t_land, scale, shift)]
        return T, warps  # beyond its end each demonstration holds its last sample (np.interp)
    duration = float(np.mean([d.duration_s for d in demos]))
    T = np.arange(int(round(duration / dt_s)) + 1) * dt_s
    u = T / T[-1]
    tc = [contact_time_s(d) for d in demos] if align != "duration" else [None] * len(demos)
    if any(t is None or not 0.0 < t < d.duration_s for t, d in zip(tc, demos)):
        tc, uc = [None] * len(demos), [None] * len(demos)
    else:
        groups = [d.config if align == "setup_contact" else "" for d in demos]
        phase = {g: float(np.mean([t / d.duration_s for t, d, h in zip(tc, demos, groups) if h == g]))
                 for g in set(groups)}
        uc = [phase[g] for g in groups]
    return T, [_warp(d, u, t_c, u_c) for d, t_c, u_c in zip(demos, tc, uc)]


def training_set(demos: list[Demonstration], dt_s: float = DT_S, align: str = "contact") -> TrainingSet:
    """Every demonstration on one time grid.

    ``align="contact"`` (the default) puts every demonstration on the grid of the mean duration and
    warps time piecewise linearly with one landmark, the first contact (:func:`contact_time_s`):
    each demonstration's time before contact is stretched to the mean time before contact, and its
    time after contact to the mean time after. ``align="duration"`` normalises by the whole
    duration only, as the authors resample every demonstration to one length.
    Why the landmark: the operator's timing varies ±15 % over a 2-3 s approach, so with duration
    normalisation alone contact falls at normalised times ±0.3 s apart, and across demonstrations the
    force at a given time then tells more about *when* contact happened than about how hard the part
    was to push (REFERENCE §10, "timing shifts matter"). The landmark is read from the measured force,
    which every method sees; unless every demonstration has a contact after its start and before its
    end, it falls back to durations.

    ``align="setup_contact"`` uses the same landmark but maps each demonstration's contact to the
    mean contact phase of the demonstrations *of its own setup* (``Demonstration.config``): the
    operator's timing spread within a setup is removed, while a systematic difference between setups
    is kept. That difference is what experiment 3 is about: from one start pose the farther socket
    is touched later, and ``"contact"`` would warp exactly that away. With one setup it is
    ``"contact"``.

    The real-time bases keep a second a second. Every normalised base above stretches a
    demonstration by its own duration, and in experiment 3 the farther socket's demonstrations are
    about 1.5 s longer, so the normalised grid shrinks the difference of the contact times (Table
    I's seed: 1.6 s in real time, 0.7 s on the grid of the mean duration). ``align="time"`` samples
    every demonstration at its own time on a grid as long as the longest, each holding its last
    sample after its end. ``align="setup_time"`` also
    moves each demonstration's first contact onto the mean contact time of its setup, by
    stretching the time before contact and shifting, not stretching, the time after it (the push
    keeps its real speed); without a contact in every demonstration it is ``"time"``.
    """
    if len(demos) < 1:
        raise ValueError("need at least one demonstration")
    if align not in ALIGNMENTS:
        raise ValueError(f"align must be one of {', '.join(ALIGNMENTS)}, got {align!r}")
    T, warps = _time_warps(demos, dt_s, align)
    P, F = [], []
    for d, td in zip(demos, warps):
        ts = d.t_s - d.t_s[0]
        P.append(np.column_stack([np.interp(td, ts, d.pos_m[:, j]) for j in range(3)]))
        F.append(np.column_stack([np.interp(td, ts, d.wrench_n[:, j]) for j in range(3)]))
    q = np.asarray(demos[0].quat[-1], float)
    return TrainingSet(T, np.stack(P), np.stack(F), q / np.linalg.norm(q))


class PlanPolicy:
    """Replays a planned position trajectory at 1 kHz, holds its end for ``settle_s``, then ends.

    Attributes
    ----------
    plan_pos_m : ndarray, shape (n, 3), m
    events : list
        Always empty (open loop); present so that every policy reports replanning events.
    """

    #: Reads neither ``ee_quat`` nor ``ee_vel_m_s``; the episode leaves them NaN and skips their cost.
    reads_orientation_and_velocity = False

    def __init__(self, plan_pos_m: np.ndarray, quat: np.ndarray, settle_s: float, dt_s: float = DT_S,
                 info: dict | None = None):
        self.plan_pos_m = np.asarray(plan_pos_m, float)
        self.quat = np.asarray(quat, float)
        self.dt_s = float(dt_s)
        self.n_end = len(self.plan_pos_m) - 1 + int(round(settle_s / dt_s))
        self.events: list = []
        self.info = info or {}

    @property
    def n_replans(self) -> int:
        return len(self.events)

    @property
    def plan_end_s(self) -> float:
        """Episode time at which the plan ends and the hold of its last command begins, s."""
        return (len(self.plan_pos_m) - 1) * self.dt_s

    def __call__(self, obs):
        k = min(obs.step, len(self.plan_pos_m) - 1)
        return self.plan_pos_m[k], self.quat, obs.step >= self.n_end


class ReplanPolicy:
    """FA-ProDMP closed loop: the :class:`faprodmp.ForceEventReplanner` (or the
    :class:`faprodmp.ModeSwitchingReplanner` over several) fed with the measured force.

    With ``measured_position`` the replanner also gets the measured position of the controlled
    point (``Observation.ee_pos_m``) to condition its events on.

    With ``phase_stop_n`` > 0 the plan runs on its own clock instead of real time: each control
    period advances it by ``dt`` times :func:`faprodmp.phase_stop_rate` of the plan's velocity,
    the low-passed measured force and the plan's expected force there, with ``phase_stop_n`` as the
    force scale. So the plan holds its push while it would back off from a part that resists more
    than expected. With ``phase_stop_m`` > 0 the same excess slows the clock more while the
    measured position is short of the plan's end along the push (:func:`faprodmp.push_shortfall`),
    with ``phase_stop_m`` as the length scale: the plan holds its push until the plug has arrived
    where the demonstrated plugs did. The replanner, with its events, refractory time and blending,
    sees only that clock. Once the clock has passed the plan's end, the end is held for
    ``settle_s`` of real time. With ``phase_stop_n`` 0 the clock is real time, as in the paper.

    Attributes
    ----------
    replanner : faprodmp.ForceEventReplanner
    events : list of faprodmp.ReplanEvent
    t_plan_s : float, s
        The plan's clock (real time when ``phase_stop_n`` is 0).
    event_times_s : list of float, s
        Episode time of each event (an event's own ``t`` is on the plan's clock).
    """

    #: Reads neither ``ee_quat`` nor ``ee_vel_m_s``; the episode leaves them NaN and skips their cost.
    reads_orientation_and_velocity = False

    def __init__(self, replanner, quat: np.ndarray, settle_s: float, dt_s: float = DT_S,
                 measured_position: bool = False, phase_stop_n: float = 0.0, phase_stop_m: float = 0.0):
        if not phase_stop_n >= 0.0:
            raise ValueError(f"phase_stop_n must be >= 0 N, got {phase_stop_n}")
        if not phase_stop_m >= 0.0:
            raise ValueError(f"phase_stop_m must be >= 0 m, got {phase_stop_m}")
        self.replanner = replanner
        self.measured_position = bool(measured_position)
        self.phase_stop_n = float(phase_stop_n)
        self.phase_stop_m = float(phase_stop_m)
        self.quat = np.asarray(quat, float)
        self.dt_s, self.settle_s = float(dt_s), float(settle_s)
        self.t_stop = float(replanner.T[-1]) + settle_s
        self.t_plan_s = float(replanner.T[0])
        self.event_times_s: list[float] = []
        self.model = replanner.model

    @property
    def events(self) -> list:
        return self.replanner.events

    @property
    def n_replans(self) -> int:
        return len(self.replanner.events)

    @property
    def T_end(self) -> float:
        """End of the executed plan on its clock, s (a switch of mode may change it)."""
        return float(self.replanner.T[-1])

    @property
    def plan_end_s(self) -> float:
        """Episode time at which the plan ended (its clock passed :attr:`T_end`) and the hold of
        its last command began, s; before that, when the plan would end on real time."""
        return self.t_stop - self.settle_s

    def __call__(self, obs):
        rp = self.replanner
        t = obs.t_s if self.phase_stop_n == 0.0 else self.t_plan_s
        T_end = self.T_end
        if t > T_end:  # plan over: hold its end (no replanning past it)
            if self.phase_stop_n == 0.0:
                self.t_stop = T_end + self.settle_s
            return rp.positions[-1], self.quat, obs.t_s >= self.t_stop
        pos, _, fired = rp.step(t, obs.wrench_n[:3], position=obs.ee_pos_m if self.measured_position else None)
        if fired:
            self.event_times_s.append(float(obs.t_s))
        if self.phase_stop_n > 0.0:
            k = rp.index(t)  # the plan as this step left it (an event may have replanned it)
            short = (mp.push_shortfall(rp.positions[-1], obs.ee_pos_m, rp.force_seen)
                     if self.phase_stop_m > 0.0 else 0.0)
            self.t_plan_s += self.dt_s * mp.phase_stop_rate(rp.velocities[k], rp.force_seen, rp.forces[k],
                                                            self.phase_stop_n, short, self.phase_stop_m)
            if self.t_plan_s > T_end:  # the settle time counts from the plan's end on real time
                self.t_stop = obs.t_s + self.dt_s + self.settle_s
        return pos, self.quat, False


@dataclass
class ModeSet:
    """FA-ProDMP per mode of the demonstrations (``HYPER.modes = "end_pose"``).

    Attributes
    ----------
    labels : ndarray of int, shape (n_demos,)
        Mode of each demonstration (:func:`faprodmp.split_modes` of their final commanded positions).
    data : list of TrainingSet
        Each mode's demonstrations on their own time grid.
    models : list of faprodmp.FAProDMP
    weights : ndarray, shape (n_modes,)
        Prior weights: the modes' numbers of demonstrations.
    """

    labels: np.ndarray
    data: list
    models: list
    weights: np.ndarray


#: What FA-ProDMP learns its distribution over (:attr:`MethodHyperParams.modes`).
MODES = ("one", "end_pose")


def fit_modes(demos: list[Demonstration], hp: MethodHyperParams = HYPER):
    """FA-ProDMP per mode of the demonstrations' final commanded positions.

    Returns a :class:`ModeSet` when :func:`faprodmp.split_modes` finds more than one mode, else
    None (then one FA-ProDMP over all demonstrations is the model).
    """
    labels = mp.split_modes(np.array([d.pos_m[-1] for d in demos]))
    n_modes = int(labels.max()) + 1
    if n_modes == 1:
        return None
    data = [training_set([d for d, c in zip(demos, labels) if c == m], align=hp.align) for m in range(n_modes)]
    # one basis spacing for every mode, the one K gives the shortest: with K fixed, a mode that
    # lasts longer would be resolved more coarsely and its brief push through the click smoothed
    # away (a far socket's mean command then peaked 0.1 mm past the seat instead of 0.5 mm)
    shortest = min(float(d.T[-1]) for d in data)
    models = [fit_model("FA-ProDMP", d, dataclasses.replace(
        hp, modes="one", n_basis=int(round(hp.n_basis * float(d.T[-1]) / shortest)))) for d in data]
    return ModeSet(labels, data, models, np.bincount(labels).astype(float))


def fit_model(method: str, data: TrainingSet, hp: MethodHyperParams = HYPER, demos=None):
    """Train the ProMP, ProDMP or FA-ProDMP of ``method`` on all demonstrations.

    With ``hp.modes = "end_pose"``, FA-ProDMP is learned per mode of the demonstrations
    (:func:`fit_modes`, which needs ``demos``) when they have more than one; the result is then a
    :class:`ModeSet`.
    """
    if method == "FA-ProDMP" and hp.modes != "one":
        if hp.modes not in MODES:
            raise ValueError(f"modes must be one of {', '.join(MODES)}, got {hp.modes!r}")
        if demos is None:
            raise ValueError("modes='end_pose' needs the demonstrations (demos=...)")
        modes = fit_modes(list(demos), hp)
        if modes is not None:
            return modes
    tau = float(data.T[-1])
    kw = dict(n_basis=hp.n_basis, tau=tau)
    if method == "ProMP":
        return mp.ProMP(3, bandwidth=hp.bandwidth, cov_floor=hp.position_floor_m2, **kw).fit(
            data.T, data.positions)
    pd = dict(alpha=hp.alpha, alpha_phase=hp.alpha_phase, bandwidth=hp.bandwidth, dt=DT_S, **kw)
    if method == "ProDMP":
        return mp.ProDMP(3, cov_floor=hp.position_floor_m2, **pd).fit(data.T, data.positions)
    if method == "FA-ProDMP":
        return mp.FAProDMP(3, 3, position_floor=hp.position_floor_m2, force_floor=hp.force_floor_n2,
                           force_noise=hp.force_noise_n2, **pd).fit(
            data.T, positions=data.positions, forces=data.forces)
    raise ValueError(f"method {method!r} has no trained model; choose one of ProMP, ProDMP, FA-ProDMP")


#: What an event may condition the positions on (:attr:`MethodHyperParams.event_position`).
EVENT_POSITIONS = ("none", "measured", "commanded")


def make_replanner(model, T: np.ndarray, hp: MethodHyperParams = HYPER):
    """The force-event replanner with the frozen hyper-parameters."""
    if hp.force_lowpass not in ("basis", "none"):
        raise ValueError(f"force_lowpass must be 'basis' or 'none', got {hp.force_lowpass!r}")
    if hp.event_position not in EVENT_POSITIONS:
        raise ValueError(f"event_position must be one of {', '.join(EVENT_POSITIONS)}, got {hp.event_position!r}")
    lowpass = mp.basis_bandwidth_hz(model) if hp.force_lowpass == "basis" else None
    return mp.ForceEventReplanner(model, T=T, delta_n=hp.delta_n, coverage=hp.coverage,
                                  gamma_per_s=hp.gamma_per_s, t_mix_offset_s=hp.t_mix_offset_s,
                                  refractory_s=hp.refractory_s, force_noise=hp.force_noise_n2,
                                  force_lowpass_hz=lowpass, accumulate=hp.accumulate,
                                  window_s=hp.window_s, window_points=hp.window_points,
                                  condition_position=hp.event_position != "none",
                                  position_noise=hp.position_noise_m2)


def make_policy(method: str, model_or_demos, rng: np.random.Generator, hp: MethodHyperParams = HYPER,
                data: TrainingSet | None = None):
    """A policy of ``method``.

    Parameters
    ----------
    method : {"CIC", "DMP", "ProMP", "ProDMP", "FA-ProDMP"}
    model_or_demos : list of Demonstration, or a fitted ProMP/ProDMP/FAProDMP
        CIC and DMP need demonstrations (one is drawn with ``rng``). The others take either a fitted
        model (then ``data`` gives the time grid and orientation) or demonstrations (fitted here).
    rng : numpy.random.Generator
        Draws the demonstration (CIC, DMP) or the sampled trajectory (ProMP, ProDMP).
    hp : MethodHyperParams
    data : TrainingSet, optional
        The training set of a given model.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    is_demos = isinstance(model_or_demos, (list, tuple))
    if method in ("CIC", "DMP"):
        if not is_demos:
            raise ValueError(f"{method} needs the list of demonstrations, got {type(model_or_demos).__name__}")
        i = int(rng.integers(len(model_or_demos)))
        d = model_or_demos[i]
        q = np.asarray(d.quat[-1], float)
        if method == "CIC":
            return PlanPolicy(d.pos_m, q, hp.settle_s, info={"demo": i})
        T = d.t_s - d.t_s[0]
        dmp = mp.DMP(3, n_basis=hp.n_basis, tau=float(T[-1]), alpha=hp.alpha, alpha_phase=hp.alpha_phase,
                     bandwidth=hp.bandwidth, dt=DT_S).imitate(T, d.pos_m)
        _, Y, _ = dmp.open_loop(T)
        return PlanPolicy(Y, q, hp.settle_s, info={"demo": i})
    if is_demos:
        data = training_set(list(model_or_demos), align=hp.align)
        model = fit_model(method, data, hp, demos=list(model_or_demos))
    else:
        model = model_or_demos
        if data is None:
            raise ValueError("a fitted model needs its TrainingSet (data=...) for the time grid")
    if method == "FA-ProDMP":
        if isinstance(model, ModeSet):
            rp = mp.ModeSwitchingReplanner([make_replanner(m, d.T, hp) for m, d in zip(model.models, model.data)],
                                           weights=model.weights, contact_n=CONTACT_LANDMARK_N)
        else:
            rp = make_replanner(model, data.T, hp)
        return ReplanPolicy(rp, data.quat, hp.settle_s,
                            measured_position=hp.event_position == "measured",
                            phase_stop_n=hp.phase_stop_n, phase_stop_m=hp.phase_stop_m)
    if hp.baseline_execution == "mean":
        Y = np.asarray(model.mean(data.T), float)[:, :3]
    elif hp.baseline_execution == "sample":
        Y = model.sample(data.T, rng, 1)[0]
    else:
        raise ValueError(f"baseline_execution must be 'mean' or 'sample', got {hp.baseline_execution!r}")
    return PlanPolicy(Y, data.quat, hp.settle_s)
