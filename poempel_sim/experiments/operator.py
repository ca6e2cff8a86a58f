"""A simulated operator teaching kinesthetically with force feedback, and demonstration collection.

The operator model
------------------
:class:`Operator` is a :data:`~poempel_sim.episode_types.Policy` with internal state. Per
demonstration it draws, from the generator it is given:

* a timing scale, uniform in ``1 ± timing_jitter`` (±15 %), applied to every duration;
* a path-noise via-point (Gaussian, ``path_noise_mm``) that bends the approach and vanishes at its
  ends, and a small residual misalignment (``align_noise_mm``) at the pre-insertion pose;
* a reaction delay, uniform in ``reaction_s`` (50–100 ms, REFERENCE §10's gentle operator); its
  pushing speed is ``push_speed_mm_s`` divided by the timing scale (7.0–9.4 mm/s): one tempo per
  demonstration, so that a quicker demonstration is quicker throughout.

It then

1. moves the commanded pose from where the robot starts to a pre-insertion pose ``hover_mm`` before
   the socket entry on a minimum-jerk path, in ``approach_s`` or at ``approach_speed_mm_s``,
   whichever takes longer (farther targets take longer, as for people);
2. pushes the command along the socket axis at its speed -- the measured force grows as the spring
   winds up: it pushes harder until it notices a click;
3. notices clicks (``perception``): by default it *hears the snap* -- the episode runners report the
   number of latch snaps so far in ``obs.n_clicks`` -- or, with ``perception="force"``, it recognises
   them in the measured axial force (low-passed at ``filter_hz``; a drop below 15 % of the running
   peak after a rise, counted only with the tip in the bore and ``click_refractory_s`` apart,
   :class:`ClickDetector`); it becomes aware of each one ``reaction`` later and counts them;
4. at the click of the target groove it stops pushing: within ``release_s`` it pulls the command
   ``settle_pull_mm`` behind where the plug was when it clicked, holds that ``settle_s`` (the ridge,
   carried up the groove's far flank by the wound-up spring, settles into the groove), brings the
   command back to where it clicked (plus ``hold_mm``), holds ``hold_s`` and ends the
   demonstration. It also stops (where the plug is) when the force it feels exceeds ``max_force_n``
   or it has pushed ``max_push_mm`` past the entry.

A demonstration that does not end seated is discarded and redone (:func:`collect_demonstrations`).

It never reads the simulator's seated state or groove depths; the snaps it hears are physical events
of the latch bodies, and the learned methods never see them (only the measured wrench). The socket comes from a
:class:`~.geometry.SocketTarget` (``poempel_cad.assembly`` for the real scene, the toy geometry for
:mod:`.toy1d`, or a callable of the episode runner).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from poempel_cad.config import Config, decode
from poempel_sim.episode_types import EpisodeResult, Observation, SimulationDiverged

from .geometry import SocketTarget


@dataclass(frozen=True)
class OperatorParams:
    """The operator model's constants (seconds, millimetres, newtons)."""

    approach_s: float = 2.0
    """Shortest duration of the approach to the pre-insertion pose, s."""
    approach_speed_mm_s: float = 12.5
    """Fastest average speed of the approach, mm/s: the approach lasts ``approach_s`` or
    distance / this, whichever is longer (then times the timing scale). From the scene's home pose
    (plug tip 30 mm out) the distance is about 25 mm, covered in the 2 s; from a start pose 24 mm
    farther out (experiment 3's farther socket, taught from the same home pose) it takes about 4 s,
    so the farther socket is touched later, as when a person guides the arm there. (The first
    model, 2 s plus 2 s per metre, touched a socket 24 mm farther only 0.05 s later, far inside
    the ±15 % timing spread.)"""
    timing_jitter: float = 0.15
    """Half-width of the uniform timing scale (±15 %)."""
    hover_mm: float = 6.0
    """Pre-insertion stand-off before the socket entry along the axis, mm."""
    path_noise_mm: float = 4.0
    """Std of the mid-approach via-point offset, mm."""
    align_noise_mm: float = 0.3
    """Std of the residual lateral misalignment at the pre-insertion pose (per axis), mm."""
    push_speed_mm_s: float = 8.0
    """Nominal pushing speed of the command along the axis, mm/s; the demonstration's speed is this
    divided by its timing scale. (An independent speed per demonstration, uniform in 6–10 mm/s,
    was the first model: it shifts the push against the rest of the movement, so at one normalised
    time the demonstrations of a soft and a firm plug overlap in commanded depth, and the
    position-force correlation FA-ProDMP conditions through is smeared out.)"""
    reaction_s: tuple = (0.05, 0.10)
    """Range of the reaction delay between a click and the operator acting on it, s (REFERENCE §10:
    a gentle operator stops 50–100 ms after the click it feels). With 150–250 ms the wound-up
    spring carries soft and firm plugs alike, and the mean of their demonstrations seats the firm
    plug (docs/diagnosis.md, "The issue's reaction delay")."""
    filter_hz: float = 30.0
    """Cut-off of the first-order low-pass the operator 'feels' the force through, Hz."""
    click_drop_frac: float = 0.85
    """Relative drop from the running peak recognised as a click (the snap into a groove unloads the
    ridge almost fully; breaking out of a groove onto the friction plateau of the bore does not: on
    the MuJoCo scene the plateau is 25–35 % of the break-out peak)."""
    click_min_peak_n: float = 1.5
    """Smallest force peak before a drop that counts, N."""
    click_min_rise_n: float = 1.0
    """Rise above the last trough needed before the next drop counts, N."""
    click_min_depth_mm: float = 1.0
    """Drops count as clicks only once the operator sees the plug tip inside the bore (the plug at
    least this deep past the entry), mm: first contact with the chamfer and the slide into the bore
    give force drops too, which nobody takes for a click."""
    click_refractory_s: float = 0.12
    """A drop within this time of the last click is the same click (the ridge snapping in and
    striking the groove's far flank are felt as one event), s."""
    perception: str = "auto"
    """How the operator notices a click: ``"snap"`` -- it hears/feels the latch snap into a groove
    (the observation's ``n_clicks``, the count of snaps so far, as the episode runners provide it);
    ``"force"`` -- it recognises the click in the measured force alone (:class:`ClickDetector`);
    ``"auto"`` -- ``snap`` when the observation carries ``n_clicks``, else ``force``. On the MuJoCo
    scene the force signature of the clicks after the first groove is buried in stick-slip of the
    squeezed ridge (8–15 N of chatter), so ``force`` misses or invents clicks there."""
    release_s: float = 0.05
    """Time to bring the command back to the plug after the target click, s (the operator stops
    pushing: it relaxes the impedance spring's wind-up instead of holding the command ahead of the
    plug, which would drive the ridge up the groove's far flank)."""
    hold_mm: float = 0.0
    """Command depth while holding, relative to where the plug was when the target click happened,
    mm: the operator goes back to where it clicked (the wound-up spring may have carried the plug
    up the groove's far flank during the reaction time, where friction holds the squeezed ridge;
    the impedance spring then pulls it back into the groove bottom). (1 mm was tried: it seats the
    30° setups where the plug otherwise rests 0.6–0.8 mm short on the groove's entry flank, 4 of 4
    on ``351135`` against 1 of 5, but it leaves the soft plug of the vertical setup on the far flank
    after the primitives' smoothing: ProDMP 0/7 on demonstration replay, validation seed 1000.)"""
    settle_pull_mm: float = 1.2
    """After the target click the operator first pulls the command this far behind where it clicked
    for ``settle_s``, then goes to the hold pose, mm: the squeezed ridge, carried up the groove's far
    flank during the reaction time, is held there by friction against a light pull (measured: 4 N
    moved a soft plug 0.4 mm/s), and this "settle" seats it as a person feels it settle."""
    settle_s: float = 0.25
    """Duration of the settling pull, s."""
    hold_s: float = 0.5
    """Holding time before the demonstration ends, s."""
    max_push_mm: float = 40.0
    """The operator gives up (releases and ends) after pushing this far past the entry, mm."""
    max_force_n: float = 50.0
    """The operator never pushes harder than this: it releases and ends (the part has bottomed out or
    jammed), N."""


def _min_jerk(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


def axial_force_n(wrench: np.ndarray, axis: np.ndarray) -> float:
    """Magnitude of the measured force along the socket axis, N (sign-convention free)."""
    return abs(float(np.dot(wrench[:3], axis)))


class ClickDetector:
    """Recognise clicks in a force signal: a sharp drop after a rise.

    The signal is low-passed (first order, ``filter_hz``). The detector arms once the force has risen
    by ``min_rise_n`` above its last trough; armed, a fall below ``(1 - drop_frac)`` of the running
    peak (which must be at least ``min_peak_n``) is a click, and the detector disarms. A second drop
    without a rise in between (e.g. the ridge sliding off a friction plateau into the groove) is
    therefore not counted twice.

    Parameters
    ----------
    dt_s : float, s
    filter_hz : float, Hz
    drop_frac : float
    min_peak_n : float, N
    min_rise_n : float, N
    """

    def __init__(self, dt_s: float, filter_hz: float, drop_frac: float, min_peak_n: float,
                 min_rise_n: float):
        self.a = 1.0 - np.exp(-2.0 * np.pi * filter_hz * dt_s)
        self.drop_frac, self.min_peak_n, self.min_rise_n = drop_frac, min_peak_n, min_rise_n
        self.f = None
        self.peak = 0.0
        self.trough = np.inf
        self.armed = False

    def update(self, f: float) -> bool:
        """Feed one sample (N); True when a click is recognised at this sample."""
        self.f = f if self.f is None else self.f + self.a * (f - self.f)
        if not self.armed:
            self.trough = min(self.trough, self.f)
            if self.f - self.trough >= self.min_rise_n:
                self.armed, self.peak = True, self.f
            return False
        self.peak = max(self.peak, self.f)
        if self.peak >= self.min_peak_n and self.f < (1.0 - self.drop_frac) * self.peak:
            self.armed, self.trough = False, self.f
            return True
        return False


class Operator:
    """The operator as a policy (see the module docstring).

    Parameters
    ----------
    target : SocketTarget
    rng : numpy.random.Generator
        Draws this demonstration's timing, path noise, speed and reaction delay.
    params : OperatorParams
    dt_s : float, s
        Control period.

    Attributes
    ----------
    felt_clicks_s : list of float
        Times the operator became aware of each click, s.
    detected_clicks_s : list of float
        Times the drops happened in the force signal, s.
    phase : str
        ``approach``, ``push``, ``release``, ``hold`` or ``done``.
    """

    #: Reads neither ``ee_quat`` nor ``ee_vel_m_s``; the episode leaves them NaN and skips their cost.
    reads_orientation_and_velocity = False

    def __init__(self, target: SocketTarget, rng: np.random.Generator,
                 params: OperatorParams = OperatorParams(), dt_s: float = 1e-3):
        p = self.params = params
        self.target = target
        self.dt_s = dt_s
        self.scale = 1.0 + rng.uniform(-p.timing_jitter, p.timing_jitter)
        self.speed_m_s = p.push_speed_mm_s * 1e-3 / self.scale
        self.reaction_s = rng.uniform(*p.reaction_s)
        ax = target.axis
        self._via = rng.normal(0.0, p.path_noise_mm * 1e-3, 3)
        mis = rng.normal(0.0, p.align_noise_mm * 1e-3, 3)
        self._misalign = mis - np.dot(mis, ax) * ax
        self.pre_m = target.point_at_depth(-p.hover_mm * 1e-3) + self._misalign
        self.detector = ClickDetector(dt_s, p.filter_hz, p.click_drop_frac, p.click_min_peak_n,
                                      p.click_min_rise_n)
        self.detected_clicks_s: list[float] = []
        self.felt_clicks_s: list[float] = []
        self.click_depths_m: list[float] = []
        self.phase = "approach"
        self._start = None
        self._t_push = self._t_release = None
        self._release_from = self._release_to = None

    @property
    def n_felt(self) -> int:
        return len(self.felt_clicks_s)

    def __call__(self, obs: Observation):
        p, tg = self.params, self.target
        t = obs.t_s
        if self._start is None:
            self._start = np.array(obs.ee_pos_m, float)
            dist = float(np.linalg.norm(self.pre_m - self._start))
            self.approach_s = self.scale * max(p.approach_s, dist / (p.approach_speed_mm_s * 1e-3))
        # feel the force, recognise clicks, become aware of them after the reaction delay
        drop = self.detector.update(axial_force_n(obs.wrench_n, tg.axis))
        n_snaps = getattr(obs, "n_clicks", None) if p.perception != "force" else None
        if p.perception == "snap" and n_snaps is None:
            raise ValueError("perception='snap' needs observations with n_clicks")
        if n_snaps is not None:
            if self.phase in ("approach", "push"):
                while len(self.detected_clicks_s) < n_snaps:
                    self.detected_clicks_s.append(t)
                    self.click_depths_m.append(tg.depth_of(obs.ee_pos_m))
        elif drop and self.phase in ("approach", "push") \
                and tg.depth_of(obs.ee_pos_m) >= p.click_min_depth_mm * 1e-3 \
                and (not self.detected_clicks_s or t - self.detected_clicks_s[-1] >= p.click_refractory_s):
            self.detected_clicks_s.append(t)
            self.click_depths_m.append(tg.depth_of(obs.ee_pos_m))
        while len(self.felt_clicks_s) < len(self.detected_clicks_s) and \
                self.detected_clicks_s[len(self.felt_clicks_s)] + self.reaction_s <= t:
            self.felt_clicks_s.append(t)
        done = False
        if self.phase == "approach":
            s = _min_jerk(t / self.approach_s)
            bump = 4.0 * s * (1.0 - s)
            cmd = self._start + (self.pre_m - self._start) * s + self._via * bump
            if t >= self.approach_s:
                self.phase, self._t_push = "push", t
        if self.phase == "push":
            depth = -p.hover_mm * 1e-3 + self.speed_m_s * (t - self._t_push)
            cmd = tg.point_at_depth(depth) + self._misalign
            too_hard = self.detector.f is not None and self.detector.f > p.max_force_n
            if self.n_felt > tg.target_groove or depth > p.max_push_mm * 1e-3 or too_hard:
                self.phase, self._t_release = "release", t
                self._release_from = cmd.copy()
                if self.n_felt > tg.target_groove:  # back to where it clicked
                    hold_depth = self.click_depths_m[tg.target_groove] + p.hold_mm * 1e-3
                else:  # gave up: stop pushing where the plug is
                    hold_depth = tg.depth_of(obs.ee_pos_m)
                self._release_to = tg.point_at_depth(hold_depth) + self._misalign
                pull = p.settle_pull_mm * 1e-3 if self.n_felt > tg.target_groove else 0.0
                self._pull_to = self._release_to - (p.hold_mm * 1e-3 + pull) * tg.axis \
                    if pull > 0 else self._release_to
        if self.phase in ("release", "hold"):
            tr = (t - self._t_release) / self.scale
            s = _min_jerk(tr / p.release_s)
            cmd = self._release_from + (self._pull_to - self._release_from) * s
            s2 = _min_jerk((tr - p.release_s - p.settle_s) / p.release_s)
            cmd = cmd + (self._release_to - self._pull_to) * s2
            if self.phase == "release" and s2 >= 1.0:
                self.phase = "hold"
                self._t_hold = t
            if self.phase == "hold" and t - self._t_hold >= self.scale * p.hold_s:
                self.phase, done = "done", True
        return cmd, tg.quat, done


class DemonstrationError(RuntimeError):
    """The operator could not produce the demonstrations a setup needs (one-line message)."""


class DemonstrationDiverged(DemonstrationError):
    """One demonstration's simulation diverged (one-line message with the simulator's reason).

    :func:`collect_demonstrations` treats it as a discarded attempt: a person teaching would let go
    after a collision and start over, and the simulator's divergence (an arm contact deeper than
    1 mm, a NaN) is our stand-in for that collision."""


@dataclass
class Demonstration:
    """One recorded demonstration (1 kHz): commanded pose and measured wrench.

    Attributes
    ----------
    config : str
    seed : int
    t_s : ndarray, shape (n,), s
    pos_m : ndarray, shape (n, 3), m
        Commanded position.
    quat : ndarray, shape (n, 4)
        Commanded orientation.
    wrench_n : ndarray, shape (n, 6), N and N·m
        Measured wrench.
    success : bool
        Seated in the target groove at the end (simulator state).
    felt_clicks_s : list of float
        When the operator felt each click, s.
    episode : EpisodeResult
    """

    config: str
    seed: int
    t_s: np.ndarray
    pos_m: np.ndarray
    quat: np.ndarray
    wrench_n: np.ndarray
    success: bool
    felt_clicks_s: list = field(default_factory=list)
    episode: EpisodeResult | None = None

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])


def record_demonstration(config: str | Config, seed: int, run_fn: Callable, target_fn: Callable,
                         params: OperatorParams = OperatorParams(), duration_s: float = 20.0,
                         operator_cls: type = None) -> Demonstration:
    """Record one demonstration: the operator (generator ``default_rng(seed)``) drives one episode.

    ``operator_cls`` (default :class:`Operator`) lets a task bring its own operator subclass."""
    cfg = decode(config) if isinstance(config, str) else config
    rng = np.random.default_rng(seed)
    op = (operator_cls or Operator)(target_fn(cfg), rng, params)
    try:
        ep = run_fn(cfg.code, op, int(rng.integers(2**31)), duration_s=duration_s)
    except SimulationDiverged as e:  # the MuJoCo runner raises, the 1-D model reports
        raise DemonstrationDiverged(f"demonstration {cfg.code} seed {seed}: {str(e).splitlines()[0]}") from None
    if ep.diverged:
        raise DemonstrationDiverged(f"demonstration {cfg.code} seed {seed} diverged: {ep.divergence_reason}")
    return Demonstration(cfg.code, int(seed), ep.t_s, ep.commanded_pos_m, ep.commanded_quat, ep.wrench_n,
                         ep.success, list(op.felt_clicks_s), ep)


def collect_demonstrations(config: str | Config, n: int, rng: np.random.Generator, run_fn: Callable,
                           target_fn: Callable, params: OperatorParams = OperatorParams(),
                           duration_s: float = 20.0, max_attempts: int | None = None,
                           discarded: list | None = None, operator_cls: type = None) -> list[Demonstration]:
    """``n`` successful demonstrations of one setup, each with a seed drawn from ``rng``.

    As in kinesthetic teaching, a demonstration that did not end seated in the target groove (read
    from the simulator state), or whose simulation diverged (:class:`DemonstrationDiverged`), is
    discarded and the operator tries again with a new seed, up to ``max_attempts`` (default
    ``3 n``) in total; then a :class:`DemonstrationError` says how many succeeded and how many
    diverged, with the last divergence's reason.
    The seeds of discarded attempts are appended to ``discarded`` when given.
    """
    max_attempts = 3 * n if max_attempts is None else max_attempts
    out: list[Demonstration] = []
    tries, diverged, last_reason = 0, 0, ""
    while len(out) < n:
        if tries >= max_attempts:
            code = decode(config).code if isinstance(config, str) else config.code
            why = f" ({diverged} diverged, last: {last_reason})" if diverged else ""
            raise DemonstrationError(f"only {len(out)} of {n} demonstrations of {code} "
                                     f"succeeded in {tries} attempts{why}")
        seed = int(rng.integers(2**31))
        tries += 1
        try:
            d = record_demonstration(config, seed, run_fn, target_fn, params, duration_s, operator_cls)
        except DemonstrationDiverged as e:
            diverged, last_reason, d = diverged + 1, str(e), None
        if d is not None and d.success:
            out.append(d)
        elif discarded is not None:
            discarded.append(seed)
    return out


def write_demonstrations(demos: list[Demonstration], out_dir) -> list:
    """Write each demonstration in the authors' CSV format (``<config>_<seed>.csv``), atomically."""
    from pathlib import Path
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [d.episode.to_authors_csv(out / f"{d.config}_{d.seed}.csv") for d in demos]
