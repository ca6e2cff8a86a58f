"""The validation that chose the replanner's δ and force noise, on demonstration setups only.

Each validation case trains a model on demonstrations of the Table I seed and executes it on a
setup it was trained on, with execution seeds ``5000 + i`` (never the Table I executions):

========================  =========================================  ==================
case                      demonstrations                             executed on
========================  =========================================  ==================
soft, own                 the 7 soft-plug demos of experiment 2      soft plug
firm, own                 the 7 firm-plug demos of experiment 2      firm plug
soft, mixed               all 14 demos of experiment 2               soft plug
position a / b, own       the 7 demos of one socket position, exp 3  that position
========================  =========================================  ==================

None of them is a Table I test condition (experiment 2 tests the mixed model on the *firm* plug,
experiment 3 the mixed model at both positions). These cases check that a setting does not break
what the demonstrations show; they do not exercise adaptation.

The adaptation itself is validated on **held-out seeds** (:func:`validate_heldout`): the protocols of
experiments 2 and 3 and of row 4, run end to end with the root seeds :data:`VALIDATION_SEEDS`, so
with other demonstrations and other executions than Table I (seed 0) and the sweep (seed 0 unless
asked otherwise), and, since the tenth validation, experiment 2 at :data:`TENTH_SEEDS` too. The
rule: the candidate with the most held-out FA-ProDMP successes, among those that pass every
demonstration-setup case; ties go to the earlier candidate in :data:`CANDIDATES` (the REFERENCE
setting first).

Run: ``python -m poempel_sim.experiments.validation [N_EXEC [CANDIDATE ...]]`` for the
demonstration-setup cases, ``... heldout SEEDS [CANDIDATE ...]`` for held-out seeds (``1000`` or
``3000-3023``; every experiment of :data:`HELDOUT_EXPERIMENTS`), ``... heldout-force SEEDS
[CANDIDATE ...]`` for experiment 2 alone (the tenth validation: ``heldout-force 3000-3023``).
"""
from __future__ import annotations

if __name__ == "__main__":  # run as a script: the poempel command's BLAS set-up, before NumPy loads
    from poempel_sim.blas import pin_before_numpy
    pin_before_numpy()

import dataclasses
import functools
import sys

import numpy as np

from . import methods as M
from . import protocol
from .demomemo import DemonstrationMemo
from .hyper import HYPER
from .metrics import run_execution
from .operator import OperatorParams, collect_demonstrations

VALIDATION_SEEDS = (1000, 1001, 1006, 1007)
#: The tenth validation's further held-out seeds (experiment 2 only): 28 executions at the four seeds
#: above could not tell a change of a few per cent from noise (hyper.py).
TENTH_SEEDS = tuple(range(3000, 3024))
#: The candidate the rule chose (hyper.py's table, tenth validation): HYPER carries exactly these
#: values (with :data:`_DEFAULTS` for the fields the candidate does not name).
CHOSEN = ("δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 5 N, modes of the end pose, "
          "shortfall 1 mm")
HELDOUT_EXPERIMENTS = ("force", "position", "power_plug")
#: Every candidate names every field it varies (``accumulate`` and ``align`` included), so that a
#: candidate means the same setting whatever ``HYPER`` holds.
CANDIDATES = {"δ 5 N, (2 N)², basis low-pass": dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis",
                                                    accumulate=True, align="contact"),
              "δ 10 N, (10 N)², basis low-pass": dict(delta_n=10.0, force_noise_n2=100.0, force_lowpass="basis",
                                                      accumulate=True, align="contact"),
              "δ 10 N, (10 N)², no low-pass": dict(delta_n=10.0, force_noise_n2=100.0, force_lowpass="none",
                                                   accumulate=True, align="contact"),
              "δ 5 N, (2 N)², basis low-pass, from the prior": dict(delta_n=5.0, force_noise_n2=4.0,
                                                                   force_lowpass="basis", accumulate=False,
                                                                   align="contact"),
              "δ 5 N, (2 N)², basis low-pass, from the prior, duration time base":
                  dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=False, align="duration"),
              "δ 5 N, (2 N)², basis low-pass, from the prior, contact per setup":
                  dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=False,
                       align="setup_contact"),
              "δ 5 N, (2 N)², basis low-pass, 0.2 s window of 5": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  window_s=0.2, window_points=5),
              "δ 5 N, (2 N)², basis low-pass, 0.2 s window of 9": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  window_s=0.2, window_points=9),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)²": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  event_position="measured", position_noise_m2=4e-6),
              "δ 5 N, (2 N)², basis low-pass, measured position (1 mm)²": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  event_position="measured", position_noise_m2=1e-6),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 2 N": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  event_position="measured", position_noise_m2=4e-6, phase_stop_n=2.0),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 5 N": dict(
                  delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                  event_position="measured", position_noise_m2=4e-6, phase_stop_n=5.0),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 5 N, modes of the end pose":
                  dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                       event_position="measured", position_noise_m2=4e-6, phase_stop_n=5.0, modes="end_pose"),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 5 N, modes of the end pose, "
              "shortfall 2 mm":
                  dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                       event_position="measured", position_noise_m2=4e-6, phase_stop_n=5.0, modes="end_pose",
                       phase_stop_m=0.002),
              "δ 5 N, (2 N)², basis low-pass, measured position (2 mm)², phase stop 5 N, modes of the end pose, "
              "shortfall 1 mm":
                  dict(delta_n=5.0, force_noise_n2=4.0, force_lowpass="basis", accumulate=True, align="contact",
                       event_position="measured", position_noise_m2=4e-6, phase_stop_n=5.0, modes="end_pose",
                       phase_stop_m=0.001)}
#: Fields every candidate that does not name them takes (the paper's single-sample event).
_DEFAULTS = dict(window_s=0.0, window_points=1, event_position="none", position_noise_m2=1e-6,
                 phase_stop_n=0.0, modes="one", phase_stop_m=0.0)


def _demos(experiment: str, seed: int, run_fn, target_fn):
    """The experiment's demonstrations per training setup, its setups, and its episode runner (with
    the experiment's shared start pose, as :func:`.protocol.run_experiment` runs it)."""
    des = protocol.design(experiment, protocol.table_config(experiment))
    if des.start is not None:
        run_fn = functools.partial(run_fn, start_from=des.start)
    demo_rng = np.random.default_rng(seed).spawn(1 + len(M.METHODS))[0]
    return [collect_demonstrations(cfg, n, demo_rng, run_fn, target_fn, OperatorParams(), 20.0)
            for cfg, n in des.train], [cfg for cfg, _ in des.train], run_fn


def cases(run_fn, target_fn, seed: int = 0) -> list[tuple]:
    """(name, demonstrations, executed setup, episode runner) of every validation case."""
    (soft, firm), (soft_cfg, firm_cfg), run_f = _demos("force", seed, run_fn, target_fn)
    (pa, pb), (a_cfg, b_cfg), run_p = _demos("position", seed, run_fn, target_fn)
    return [("soft, own", soft, soft_cfg, run_f), ("firm, own", firm, firm_cfg, run_f),
            ("soft, mixed", soft + firm, soft_cfg, run_f),
            ("position a, own", pa, a_cfg, run_p), ("position b, own", pb, b_cfg, run_p)]


def validate(run_fn, target_fn, n_exec: int = 3, seed: int = 0, candidates=CANDIDATES, out=sys.stdout) -> dict:
    """Successes of FA-ProDMP per candidate setting and validation case."""
    cs = cases(run_fn, target_fn, seed)
    res = {}
    for label, kw in candidates.items():
        hp = dataclasses.replace(HYPER, **(_DEFAULTS | kw))
        for name, demos, cfg, run in cs:
            data = M.training_set(demos, align=hp.align)
            model = M.fit_model("FA-ProDMP", data, hp, demos=demos)
            ok = 0
            for i in range(n_exec):
                pol = M.make_policy("FA-ProDMP", model, np.random.default_rng(5000 + i), hp, data=data)
                ok += run_execution(run, cfg, pol, 5000 + i, 20.0, method="FA-ProDMP", experiment="validation",
                                    seed=seed, index=i)[1].success
            res[(label, name)] = ok
            print(f"{label:34s} {name:18s} {ok}/{n_exec}", file=out, flush=True)
    return res


def validate_heldout(run_fn, target_fn, seed: int, candidates=CANDIDATES, out=sys.stdout,
                     experiments=HELDOUT_EXPERIMENTS) -> dict:
    """FA-ProDMP successes per candidate and adaptation protocol, with root seed ``seed``."""
    res = {}
    memo = DemonstrationMemo()  # every candidate learns from the same demonstrations
    for label, kw in candidates.items():
        hp = dataclasses.replace(HYPER, **(_DEFAULTS | kw))
        for e in experiments:
            r = protocol.run_experiment(e, protocol.table_config(e), seed, run_fn, target_fn,
                                        methods=("FA-ProDMP",), hp=hp, demo_memo=memo)
            rows = r.rows["FA-ProDMP"]
            res[(label, e)] = (sum(x["success"] for x in rows), len(rows))
            print(f"{label:34s} seed {seed} {e:10s} {res[(label, e)][0]}/{res[(label, e)][1]}", file=out, flush=True)
    return res


def _pick(names: list) -> dict:
    chosen = {k: v for k, v in CANDIDATES.items() if not names or any(a in k for a in names)}
    if not chosen:
        raise SystemExit(f"no candidate matches {' '.join(names)!r}; candidates: {'; '.join(CANDIDATES)}")
    return chosen


def main(argv=None) -> None:
    """``python -m poempel_sim.experiments.validation [N_EXEC [CANDIDATE ...]]``, ``... heldout SEEDS
    [CANDIDATE ...]`` or ``... heldout-force SEEDS [CANDIDATE ...]`` (module docstring)."""
    from .backends import resolve
    from .seeds import parse_seeds
    argv = sys.argv[1:] if argv is None else argv
    held = argv[:1] in (["heldout"], ["heldout-force"])
    usage = ("usage: python -m poempel_sim.experiments.validation [N_EXEC [CANDIDATE ...]] | "
             "heldout SEEDS [CANDIDATE ...] | heldout-force SEEDS [CANDIDATE ...]  (N_EXEC a whole number, "
             "SEEDS e.g. 1000 or 3000-3023)")
    if held:
        try:
            seeds = parse_seeds(argv[1]) if len(argv) > 1 else None
        except ValueError:
            seeds = None
        if not seeds:
            raise SystemExit(usage)
        chosen = _pick(argv[2:])
        be = resolve("mujoco")
        experiments = ("force",) if argv[0] == "heldout-force" else HELDOUT_EXPERIMENTS
        for seed in seeds:
            validate_heldout(be.run_fn, be.target_fn, seed, candidates=chosen, experiments=experiments)
        return
    if not all(a.isdigit() for a in argv[:1]):
        raise SystemExit(usage)
    n_exec = int(argv[0]) if argv else 3
    chosen = _pick(argv[1:])
    be = resolve("mujoco")
    validate(be.run_fn, be.target_fn, n_exec=n_exec, candidates=chosen)


if __name__ == "__main__":
    main()
