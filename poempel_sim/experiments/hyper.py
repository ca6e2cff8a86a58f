"""The hyper-parameters of the five methods, chosen once for every setup and variant.

Nothing here is tuned per variant, and no test execution was used to choose a value.

* Primitive settings: the authors' (REFERENCE §8: K = 20, α = 25, α_x = 2, bw = 2).
* Replanning: γ = 20 /s, t_mix = t + 75 ms, refractory 0.2 s, 50 % coverage, δ = 5 N and force
  observation noise (2 N)², all as the 1-D study found them (REFERENCE §10); each event conditions
  the model as earlier events left it (``accumulate = True``), so the conditionings of one
  execution add up; and the measured force low-passed at the model's basis bandwidth (K − 1)/τ
  before the replanner compares it with the plan (``force_lowpass = "basis"``, about 3.5 Hz on a
  5.5 s plan): the expected force of a K = 20 model holds nothing faster, while the scene's squeezed
  ridge stick-slips with 5–15 N of chatter at tens of hertz. The training set's time base is the
  first contact (``align = "contact"``). **Each event conditions on the measured force at the
  event's step and on the measured position of the plug's tool frame there, with (2 mm)²
  observation noise** (``event_position = "measured"``, ``position_noise_m2 = 4e-6``; one force
  sample, ``window_s = 0``). The paper's events condition on the force alone. The demonstrations
  record the commanded pose, and under the impedance spring the plug lags its command by about
  F/K, so the measured position reads as "behind the demonstrations" where the plug is held back,
  and the conditioned plan pushes on. The sixth validation (session 7) chose it; its two
  candidates were developed on diagnosis seeds 1002–1005 (row 4: 28/28 against 0/28; experiment
  2: 22/28 against 19/28), which are not validation seeds. FA-ProDMP successes, held-out seeds
  1000, 1001, 1006 and 1007 (the first row is the fifth validation's, whose code path is unchanged
  bit for bit):

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  force only, one step per event    35/35                   25/28 / 0/56 / 7/28   -> 32
  + measured position, (2 mm)²      35/35                   25/28 / 0/56 / 21/28  -> 46 (chosen)
  + measured position, (1 mm)²      35/35                   11/28 / 0/56 / 28/28  -> 39
  ================================  ======================  ========================================

  On Table I's test seeds 0, 1 and 2 that setting seats 5, 5 and 6 of 7 in experiment 2
  (the force alone: 6, 6 and 7) and 0, 7 and 0 in row 4 (the same as the force alone).
* **Phase stopping on release** (``phase_stop_n = 5``, seventh validation, session 8; beyond the
  paper, whose plan runs on real time): the plan's clock slows to ``1 / (1 + (e / 5 N)**2)`` of
  real time while the planned motion backs off against the measured force and that force exceeds
  the expected one by ``e`` (:func:`faprodmp.phase_stop_rate`). A time-indexed plan backs off
  where the demonstrated parts gave way; a stiffer part has not yet, and the plan now holds its
  push until it does. The scale is δ: an excess of δ halves the clock. The candidates came from
  diagnosis seeds 1002-1005 (experiment 2: 27/28 with 2 N, 24/28 with 5 N, 22/28 without) and
  1002-1005, 1010, 1012 (row 4, first 3 executions: 18/18 with 2 N, against 12/18 without);
  docs/experiments.md. Held out (1000/1001/1006/1007):

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  the sixth validation's choice     35/35                   25/28 / 0/56 / 21/28  -> 46
  + phase stop 2 N                  35/35                   21/28 / 0/56 / 28/28  -> 49
  + phase stop 5 N                  35/35                   26/28 / 0/56 / 28/28  -> 54 (chosen)
  ================================  ======================  ========================================

* **Modes of the end pose** (``modes = "end_pose"``, eighth validation, session 9; beyond the
  paper): the demonstrations are split by their final commanded positions
  (:func:`faprodmp.split_modes`), one FA-ProDMP is learned per mode, and
  :class:`faprodmp.ModeSwitchingReplanner` executes the most probable, weighed by the measured
  force. Where the demonstrations end at one pose (experiment 2, row 4, every demonstration-setup
  case) the model is the single Gaussian, so those rows are unchanged; experiment 3's two sockets
  are two modes. The mechanism was developed on diagnosis seeds 1002-1005 and 1008-1027
  (docs/experiments.md). An earlier version of it was run once on the validation seeds
  (experiment 3: 7, 14, 13 and 7 of 14). Two of the changes that followed were developed on
  diagnosis seed failures only (1016, 1027): weighing only where contact is in question, starting
  with the mode that expects contact soonest, and 19:1 odds to switch. Then the validation was run
  again with the final code:

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  the seventh validation's choice   35/35                   26/28 / 0/56 / 28/28  -> 54
  + modes of the end pose           35/35                   26/28 / 56/56 / 28/28 -> 110 (chosen)
  ================================  ======================  ========================================

* **The shortfall in the phase stop** (``phase_stop_m = 1 mm``; the ninth validation, session 10,
  did not choose it, the tenth, session 14, did). The excess force slows the clock
  ``1 + (d / phase_stop_m)**2`` times as much while the measured plug lies ``d`` short of the
  plan's end along the push (:func:`faprodmp.push_shortfall`). On diagnosis seeds 1002-1005 and
  1008-1013 (experiment 2, where every failure ends 0.6-1.0 mm short with the plan backing off) it
  seated 67/70 with 2 mm and with 1 mm, against 63/70; experiment 3 (12 seeds, 3 executions per
  socket) and row 4 (6 seeds, 3 executions) were unchanged, 69/72 and 18/18. Held out, it lost
  one execution:

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  the eighth validation's choice    35/35                   26/28 / 56/56 / 28/28 -> 110 (kept)
  + shortfall, 2 mm                 35/35                   25/28 / 56/56 / 28/28 -> 109
  + shortfall, 1 mm                 35/35                   25/28 / 56/56 / 28/28 -> 109
  ================================  ======================  ========================================

  The first row ran again with the new code and gave the eighth validation's numbers exactly
  (its code path is unchanged bit for bit).

  **Tenth validation** (session 14): 28 executions cannot tell a change of a few per cent from
  noise, so experiment 2 was run on 24 fresh held-out seeds, 3000-3023
  (:data:`.validation.TENTH_SEEDS`; ``python -m poempel_sim.experiments.validation heldout-force
  3000-3023``), chosen before any candidate ran on them, and added to the held-out count.
  Experiment 3 and row 4 were left at the four seeds, where no candidate changed them. The
  executions are paired: the same demonstrations and execution seeds for every candidate.

  ================================  ======================  ========================================
  candidate                         held-out 1000/1001/     exp. 2 at seeds 3000-3023 (168)
                                    1006/1007 (above)       -> held-out total
  ================================  ======================  ========================================
  the eighth validation's choice    110                     153/168 -> 263
  + shortfall, 2 mm                 109                     154/168 -> 263
  + shortfall, 1 mm                 109                     158/168 -> 267 (chosen)
  ================================  ======================  ========================================

  With 1 mm no seed of the 24 seats fewer than with the eighth validation's choice, and four seat
  more (3006: 5 against 4 of 7; 3007: 7 against 6; 3015: 7 against 5; 3019: 7 against 6).
  FA-ProDMP's mean error over the best baseline's in experiment 2 at those seeds has median 0.17
  and is at most 1/5 at 13 of 24 (the eighth validation's choice: median 0.24, 10 of 24). That
  ratio was not a criterion.

  Fifth validation (session 6, after session 5's fix of the controller's null-space projector
  changed every episode; force only):

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  one step per event                35/35                   25/28 / 0/56 / 7/28   -> 32 (chosen)
  0.2 s window of 5 steps (the      32/35 (position a,      25/28 / 2/56 / 21/28  -> 48, excluded
  fourth validation's choice)       own: 4/7)
  0.2 s window of 9 steps           28/35 (firm 3/7,        23/28 / 2/56 / 21/28  -> 46, excluded
                                    position a 4/7)
  ================================  ======================  ========================================

  The rule (:mod:`.validation`, fixed since the fourth validation) excludes a candidate that
  breaks a demonstration-setup replay, so the window, which seats more held-out row-4 runs, is
  out. Fourth validation (session 4, before the controller fix; it chose the window of 5):

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000/1001/1006/1007:
                                    (5 cases × 7 runs)      exp. 2 / exp. 3 / row 4
  ================================  ======================  ========================================
  one step per event (the third     35/35                   24/28 / 0/56 / 14/28  -> 38 held out
  validation's choice)
  0.2 s window of 5 steps           35/35                   22/28 / 0/56 / 21/28  -> 43 (chosen)
  0.2 s window of 9 steps           34/35 (firm, own 6/7)   25/28 / 0/56 / 21/28  -> 46, excluded
  ================================  ======================  ========================================

  Rule (:mod:`.validation`): the most held-out successes among the candidates that pass every
  demonstration-setup case. Counting everything instead, the window of 9 would score 80 against
  78. The window was developed on row-4 diagnosis runs with seeds 1000–1005 (1002–1005 are not
  validation seeds); seeds 1006 and 1007 were added before any candidate ran on them. The other
  candidates of the third validation (35–47 there) were not run again.

  Third validation (after the horizontal experiment 3, the operator's
  approach speed and the raised socket holder changed every demonstration):

  ================================  ======================  ========================================
  candidate                         demonstration setups    held-out seeds 1000 + 1001: exp. 2 /
                                    (5 cases × 7 runs)      exp. 3 / row 4
  ================================  ======================  ========================================
  5 N, (2 N)², basis, accumulated   35/35                   12/14 / 0/28 / 14/14  -> 61 (chosen)
  10 N, (10 N)², basis, accum.      35/35                   0/14 / 0/28 / 0/14    -> 35
  10 N, (10 N)², none, accum.       35/35                   6/14 / 0/28 / 0/14    -> 41
  5 N, (2 N)², basis, from prior    35/35                   12/14 / 0/28 / 0/14   -> 47
  ... from prior, duration base     28/35 (position a 0/7)  13/14 / 0/28 / 0/14   -> 41
  ... from prior, contact per setup 35/35                   10/14 / 0/28 / 0/14   -> 45
  ================================  ======================  ========================================

  Rule then: the most validation successes in all (ties to the earlier candidate); it agreed with
  the module's rule. The
  demonstration-setup cases train and run on one setup (no adaptation); the held-out runs are the
  protocols of experiments 2, 3 and row 4 with other root seeds than Table I and the sweep (seed
  0), so other demonstrations and executions.
  History, for honesty: the first version ran on the raw force with (δ 10 N, (10 N)²), chosen on the
  demonstration-setup cases alone because the REFERENCE setting ran away on the raw chatter; its
  events moved the command by 0.1–0.3 mm and it seated the firm plug 0/7 in Table I. The low-pass,
  the operator's single tempo and the contact alignment of the training set (:mod:`.methods`) were
  then added for the reasons given where they are defined. While they were being developed,
  Table I (seed 0) was also run with the first two candidates (6/7 and 1/7 on experiment 2), before
  the held-out validation existed. The second validation (same candidates on the earlier scene)
  chose "from the prior" (47 against 46 for accumulated; row 4 failed with all). In this third one
  the first three candidates had at first run with ``accumulate`` taken from ``HYPER`` (then
  False), so the first candidate equalled the fourth; every candidate now names its fields, and
  the first three were run again as labelled. The diagnosis runs of experiment 3 that led to the
  one start pose and the approach speed used Table I's seed 0 (FA-ProDMP only) and validation seed
  1000; no hyper-parameter was chosen on them.
* ProMP and ProDMP execute their mean (``baseline_execution = "mean"``), as FA-ProDMP does: the
  comparison is between the prior mean and the force-conditioned mean ("mode averaging").
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class MethodHyperParams:
    """Hyper-parameters of DMP, ProMP, ProDMP and FA-ProDMP (with the force-event replanner)."""

    n_basis: int = 20
    """Basis functions per dimension K."""
    alpha: float = 25.0
    """Spring constant of the (Pro)DMP transformation system (β = α/4)."""
    alpha_phase: float = 2.0
    """Phase decay α_x."""
    bandwidth: float = 2.0
    """Basis bandwidth factor bw."""
    delta_n: float = 5.0
    """Event threshold δ on the L1 deviation of the measured from the expected force, N."""
    coverage: float = 0.5
    """Fraction of the total deviation the conditioned force dims must cover."""
    gamma_per_s: float = 20.0
    """Steepness γ of the blending sigmoid, 1/s."""
    t_mix_offset_s: float = 0.075
    """t_mix = t_event + this, s."""
    refractory_s: float = 0.2
    """Minimum time between two replanning events, s."""
    force_noise_n2: float = 4.0
    """Observation noise of the force conditioning, N² ((2 N)²)."""
    accumulate: bool = True
    """Each event conditions the already conditioned model (True, chosen on validation: the
    conditionings of one execution add up) or the prior (False: every event conditions the learned
    distribution on the latest measured force only, from the current state)."""
    force_lowpass: str = "basis"
    """What the replanner low-passes the measured force with before comparing it with the plan:
    ``"basis"`` -- a first-order filter at the model's basis bandwidth ``(K - 1)/tau``
    (:func:`faprodmp.basis_bandwidth_hz`, about 3.5 Hz on a 5.5 s plan), since the expected force
    holds nothing faster; ``"none"`` -- the sensor's force as it comes."""
    window_s: float = 0.0
    """Each event conditions on the measured force over this window before it, s (0: the event's
    step only, as in the paper; :class:`faprodmp.ForceEventReplanner`). The fourth validation chose
    0.2 s; the fifth excluded it (module docstring)."""
    window_points: int = 1
    """Steps of that window conditioned on."""
    event_position: str = "measured"
    """What each event conditions the positions on besides the force (:class:`faprodmp.
    ForceEventReplanner` ``condition_position``): ``"none"`` (the force only, as in the paper),
    ``"measured"`` (the measured position of the plug's tool frame at the event) or ``"commanded"``
    (the current command, which the plan itself gives)."""
    position_noise_m2: float = 4e-6
    """Observation noise of that position, m² ((2 mm)², chosen by the sixth validation)."""
    phase_stop_n: float = 5.0
    """Force scale of FA-ProDMP's phase stopping, N (:func:`faprodmp.phase_stop_rate`,
    :class:`.methods.ReplanPolicy`): the plan's clock slows to ``1 / (1 + (e / phase_stop_n)**2)``
    of real time while the plan backs off against a measured force that exceeds the expected one
    by ``e``. 0: the plan runs on real time, as in the paper. 5 N (= δ) was chosen by the seventh
    validation (module docstring)."""
    phase_stop_m: float = 0.001
    """Length scale of the plug's shortfall in that phase stopping, m: the excess slows the clock
    ``1 + (d / phase_stop_m)**2`` times as much while the measured position is ``d`` short of the
    plan's end along the push (:func:`faprodmp.push_shortfall`). 0: the shortfall is not used.
    1 mm was chosen by the tenth validation (module docstring)."""
    modes: str = "end_pose"
    """What FA-ProDMP learns its distribution over: ``"one"`` -- one Gaussian over every
    demonstration's weights, as in the paper; ``"end_pose"`` -- one per mode of the
    demonstrations' final commanded positions (:func:`faprodmp.split_modes`), executed by
    :class:`faprodmp.ModeSwitchingReplanner`, which weighs the modes by how well each predicts
    the measured force. With one mode the two are the same. The eighth validation chose
    ``"end_pose"`` (module docstring)."""
    align: str = "contact"
    """Time base of the training set (:func:`.methods.training_set`): ``"contact"`` warps every
    demonstration piecewise linearly so that its first contact falls on the mean contact time;
    ``"duration"`` normalises each demonstration's duration only (the paper's phase); ``"time"`` and
    ``"setup_time"`` keep real time (see :func:`.methods.training_set`; tried on experiment 3 in
    session 5 on a diagnosis seed, not adopted: docs/diagnosis.md)."""
    position_floor_m2: float = 1e-8
    """Covariance floor of positions, m² ((0.1 mm)²)."""
    force_floor_n2: float = 1e-2
    """Covariance floor of forces, N² ((0.1 N)²)."""
    baseline_execution: str = "mean"
    """What ProMP and ProDMP execute: ``"mean"`` (their mean trajectory) or ``"sample"`` (one
    trajectory drawn from the distribution with the method's generator)."""
    settle_s: float = 1.0
    """Every executed plan holds its last command this long after it ends, s."""

    def digest(self) -> str:
        """Short stable hash of the values (part of the sweep's cache key)."""
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:12]


HYPER = MethodHyperParams()
"""The one set used everywhere."""
