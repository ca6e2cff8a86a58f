"""Your own method in Table I (poempel_sim.experiments.contenders), on the quick 1-D model."""
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from poempel_sim.cli import main
from poempel_sim.experiments import protocol, toy1d
from poempel_sim.experiments.contenders import Contender, ContenderError, contender_rng, load
from poempel_sim.experiments.geometry import toy_socket_target

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "mean_replay.py"
SAMPLED = EXAMPLE.with_name("sampled_baselines.py")


def _replay(contenders=(), methods=("CIC", "DMP"), seed=0):
    return protocol.run_experiment("replay", "3A0077", seed, toy1d.run_episode, toy_socket_target, n_demos=3,
                                   n_exec=2, methods=methods, contenders=contenders)


class Recorder:
    """A contender that replays the first demonstration and keeps what its policies were shown."""

    def __init__(self):
        self.seen, self.trained_on = [], None

    def __call__(self, demos):
        self.trained_on = [d.seed for d in demos]
        self.shown_simulator_record = any(d.episode is not None or d.felt_clicks_s for d in demos)
        d = demos[0]

        def draw(rng):
            def policy(obs):
                self.seen.append((hasattr(obs, "n_clicks"), np.array(obs.wrench_n), obs.t_s))
                i = min(obs.step, len(d.pos_m) - 1)
                return d.pos_m[i], d.quat[-1], obs.step >= len(d.pos_m) + 500
            return policy
        return draw


def test_a_contender_runs_on_the_experiments_demonstrations_and_leaves_the_built_in_draws_alone():
    rec = Recorder()
    with_it = _replay([Contender("rec", rec)])
    without = _replay()
    assert rec.trained_on == [d.seed for d in with_it.demos]
    # the recording, not the simulator's record of it (the experiment's own copies keep theirs)
    assert not rec.shown_simulator_record and all(d.episode is not None for d in with_it.demos)
    for m in ("CIC", "DMP"):
        assert with_it.rows[m] == without.rows[m]
    rows = with_it.rows["rec"]
    assert len(rows) == 2 and [r["index"] for r in rows] == [0, 1]
    assert set(rows[0]) == set(with_it.rows["CIC"][0]) - {"drawn_demo", "drawn_demo_config"}
    # replaying a demonstration of the test setup seats the plug, as CIC's replay does
    assert all(r["success"] and r["method"] == "rec" for r in rows)
    # the policy saw the measured wrench (contact: well above the sensor's 0.5 N noise) but never
    # the simulator's count of snaps, which the operator's demonstrations were given
    assert not any(flag for flag, _, _ in rec.seen)
    assert max(np.linalg.norm(w[:3]) for _, w, _ in rec.seen) > 3.0


def test_the_mean_replay_example_seats_on_demonstration_replay_and_is_deterministic():
    c = load(f"mean={EXAMPLE}:train")
    a, b = _replay([c], methods=()), _replay([c], methods=())
    assert a.rows["mean"] == b.rows["mean"]
    assert all(r["success"] for r in a.rows["mean"])
    assert a.rows["mean"][0]["position_error_cm"] < 0.1


@pytest.fixture(scope="module")
def replay_demos():
    return list(_replay(methods=("CIC",)).demos)


@pytest.mark.parametrize("method", ["ProMP", "ProDMP"])
def test_the_sampled_baselines_example_draws_from_the_learned_distribution(method, replay_demos):
    """Its executions are draws of the built-in model: their mean converges to the model's mean
    (Monte Carlo, 5 standard errors at every step) and they differ from draw to draw."""
    from poempel_sim.experiments import methods
    demos = replay_demos
    c = load(f"s={SAMPLED}:train_{method.lower()}")
    draw = c.train(list(demos))
    rng = np.random.default_rng(3)
    plans = np.array([draw(rng).plan_pos_m for _ in range(200)])  # (200, n, 3), m
    data = methods.training_set(list(demos), align=methods.HYPER.align)
    mean = np.asarray(methods.fit_model(method, data, methods.HYPER, demos=list(demos)).mean(data.T))[:, :3]
    assert plans.shape[1:] == mean.shape
    se = plans.std(axis=0, ddof=1) / np.sqrt(len(plans))
    assert np.all(np.abs(plans.mean(axis=0) - mean) <= 5 * se + 1e-9)
    assert plans.std(axis=0).max() > 1e-5  # the draws spread (> 10 µm somewhere), unlike the mean's
    again = np.array([draw(np.random.default_rng(3)).plan_pos_m for _ in range(2)])
    np.testing.assert_array_equal(again[0], plans[0])


def test_contender_generators_depend_on_seed_and_name_only():
    x = contender_rng(0, "mine").integers(2**31, size=3)
    assert np.array_equal(x, contender_rng(0, "mine").integers(2**31, size=3))
    assert not np.array_equal(x, contender_rng(0, "yours").integers(2**31, size=3))
    assert not np.array_equal(x, contender_rng(1, "mine").integers(2**31, size=3))


@pytest.mark.parametrize("spec, message", [
    ("nocolon", "is invalid; give NAME=module:function"),
    ("x=:train", "is invalid"),
    ("x=missing_file.py:train", "there is no file missing_file.py"),
    ("x=no_such_module_here:train", "importing no_such_module_here failed (ModuleNotFoundError"),
    (f"x={EXAMPLE}:nothing", "has no attribute 'nothing'"),
    (f"CIC={EXAMPLE}:train", "is a built-in method"),
    (f"9lives={EXAMPLE}:train", "is invalid; use a letter"),
    (f"a|b={EXAMPLE}:train", "is invalid; use a letter"),
])
def test_a_method_that_cannot_be_loaded_is_a_one_line_error(spec, message):
    with pytest.raises(ValueError) as e:
        load(spec)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_module_that_fails_on_import_is_a_one_line_error(tmp_path):
    bad = tmp_path / "broken.py"
    bad.write_text("raise RuntimeError('no GPU here\\nsecond line')\n")
    with pytest.raises(ValueError, match=r"importing .*broken.py failed \(RuntimeError: no GPU here\)$"):
        load(f"b={bad}:train")


def test_two_methods_of_one_name_are_refused():
    c = load(f"mean={EXAMPLE}:train")
    with pytest.raises(ValueError, match="'mean' is given twice"):
        _replay([c, c])


def _failing(where):
    def train(demos):
        if where == "train":
            raise KeyError("force_z")

        def draw(rng):
            if where == "draw":
                raise ValueError("empty")

            def policy(obs):
                if where == "policy" and obs.t_s > 0.1:
                    raise ZeroDivisionError("division by zero")
                return (np.zeros(2), np.zeros(4)) if where == "shape" else (obs.ee_pos_m, obs.ee_quat)
            return policy
        return None if where == "returns" else draw
    return train


@pytest.mark.parametrize("where, message", [
    ("train", "'bad' failed to train (KeyError: 'force_z')"),
    ("returns", "train(demos) returned NoneType"),
    ("draw", "'bad' failed to draw a policy (ValueError: empty)"),
    ("policy", "'bad' failed at t = 0.10"),
    ("shape", "answered shapes (2,) and (4,)"),
])
def test_a_failing_method_is_a_one_line_error_naming_it(where, message):
    with pytest.raises(ContenderError) as e:
        _replay([Contender("bad", _failing(where))], methods=())
    assert message in str(e.value) and "\n" not in str(e.value)


def test_experiments_cli_adds_the_method_as_a_column_for_the_chosen_rows(tmp_path):
    r = CliRunner().invoke(main, ["experiments", "--model", "toy1d", "--rows", "replay", "--executions", "1",
                                  "--demos", "2", "--quiet", "--out", str(tmp_path),
                                  "--method", f"mean={EXAMPLE}:train"])
    assert r.exit_code == 0, r.output
    table = (tmp_path / "table1.md").read_text().splitlines()
    assert table[2] == "| Experiment | CIC | DMP | ProMP | ProDMP | FA-ProDMP | mean |"
    assert table[4].startswith("| 1. Demonstration replay |") and table[4].endswith("✓1/1 |")
    assert "(not run (--rows))" in table[5] and "needs the MuJoCo scene" in table[7]
    assert "| 1. Demonstration replay | mean | 1/1 |" in (tmp_path / "table1_details.md").read_text()
    # figures need the rows they show
    assert not (tmp_path / "fig_force_events.png").exists()


@pytest.mark.parametrize("args, message", [
    (["--rows", "replay,nope"], "--rows 'replay,nope' is invalid"),
    (["--rows", "power_plug"], "the power_plug row needs the MuJoCo scene"),
    (["--rows", "replay", "--method", "x=missing_file.py:train"], "there is no file missing_file.py"),
])
def test_experiments_cli_bad_rows_or_method_is_one_line(tmp_path, args, message):
    r = CliRunner().invoke(main, ["experiments", "--model", "toy1d", "--quiet", "--out", str(tmp_path), *args])
    assert r.exit_code == 1
    line = r.output.strip()
    assert "\n" not in line and message in line
    assert not any(tmp_path.iterdir())


def test_experiments_cli_failing_method_writes_no_table(tmp_path):
    mod = tmp_path / "fails.py"
    mod.write_text("def train(demos):\n    raise KeyError('force_z')\n")
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["experiments", "--model", "toy1d", "--rows", "replay", "--executions", "1",
                                  "--demos", "2", "--quiet", "--out", str(out), "--method", f"f={mod}:train"])
    assert r.exit_code == 1
    line = r.output.strip()
    assert "\n" not in line and "'f' failed to train (KeyError: 'force_z'); no table written" in line
    assert not (out / "table1.md").exists()


# --- the sweep (poempel evaluate --method) -------------------------------------------------------

def _sweep(out, contenders=(), methods=("CIC",), workers=1, variants=("360077",)):
    from poempel_sim.experiments import sweep as S
    return S.run_sweep(list(variants), out, toy1d.run_episode, toy_socket_target, seeds=(0,),
                       experiments=("force",), methods=methods,
                       settings=S.SweepSettings(n_demos=2, n_exec=1, duration_s=15.0), workers=workers,
                       contenders=contenders)


def test_a_sweep_caches_a_method_by_its_source_and_recomputes_it_when_the_file_changes(tmp_path):
    src = tmp_path / "mine.py"
    src.write_text(EXAMPLE.read_text())
    c = load(f"mine={src}:train")
    assert c.spec == f"mine={src.resolve()}:train" and len(c.version) == 12
    first = _sweep(tmp_path / "out", [c])
    assert first.computed == 2 and first.cached == 0
    assert len(first.rows[("360077", "force")]["mine"]) == 1
    assert (tmp_path / "out" / "cache" / first.digest / "360077" / "force" / "seed0" / f"mine@{c.version}.json").exists()
    assert "| mine |" in first.paths["success_md"].read_text()
    # the built-in rows are those of a sweep without it
    alone = _sweep(tmp_path / "alone")
    assert alone.rows[("360077", "force")]["CIC"] == first.rows[("360077", "force")]["CIC"]
    again = _sweep(tmp_path / "out", [c])
    assert again.computed == 0 and again.cached == 2 and again.rows == first.rows
    src.write_text(src.read_text() + "\nHOLD_S = 0.6\n")
    edited = load(f"mine={src}:train")
    assert edited.version != c.version
    third = _sweep(tmp_path / "out", [edited])
    assert third.computed == 1 and third.cached == 1


def test_a_sweep_recomputes_a_method_when_a_module_it_imports_changes(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "path", list(sys.path))
    helper = f"hold_{zlib.crc32(str(tmp_path).encode()):08x}"  # sys.modules is shared by the run
    (tmp_path / f"{helper}.py").write_text("HOLD_S = 0.5\n")
    src = tmp_path / "mine.py"
    src.write_text(EXAMPLE.read_text().replace("HOLD_S = 0.5\n", f"from {helper} import HOLD_S\n"))
    try:
        c = load(f"mine={src}:train")
        first = _sweep(tmp_path / "out", [c])
        assert first.computed == 2
        (tmp_path / f"{helper}.py").write_text("HOLD_S = 0.6\n")
        del sys.modules[helper]
        edited = load(f"mine={src}:train")
        assert edited.version != c.version
        again = _sweep(tmp_path / "out", [edited])
        assert again.computed == 1 and again.cached == 1
    finally:
        sys.modules.pop(helper, None)


def test_a_sweep_needs_a_version_for_a_method_made_in_code(tmp_path):
    with pytest.raises(ValueError, match="'rec' has no version"):
        _sweep(tmp_path, [Contender("rec", Recorder())])


def test_a_failing_method_stops_the_sweep_and_caches_nothing_for_its_task(tmp_path):
    bad = Contender("bad", _failing("train"), version="v1")
    with pytest.raises(ContenderError, match="'bad' failed to train"):
        _sweep(tmp_path, [bad])
    assert not list(tmp_path.rglob("*.json"))


def test_evaluate_cli_with_a_method_file(tmp_path):
    r = CliRunner().invoke(main, ["evaluate", "--variants", "360077", "--model", "toy1d", "--workers", "1",
                                  "--executions", "1", "--demos", "2", "--quiet", "--out", str(tmp_path),
                                  "--method", f"mean={EXAMPLE}:train"])
    assert r.exit_code == 0, r.output
    assert "| mean |" in (tmp_path / "success_rates.md").read_text()
    assert (tmp_path / "success_by_variant.csv").read_text().splitlines()[0] == \
        "variant,CIC,DMP,ProMP,ProDMP,FA-ProDMP,mean"
    r = CliRunner().invoke(main, ["evaluate", "--variants", "360077", "--model", "toy1d", "--quiet",
                                  "--out", str(tmp_path / "x"), "--method", "ProMP=x.py:train"])
    assert r.exit_code == 1 and r.output.strip().count("\n") == 0 and "there is no file x.py" in r.output


@pytest.mark.slow
def test_a_method_file_runs_in_the_sweeps_worker_processes(tmp_path):
    c = load(f"mean={EXAMPLE}:train")
    # two variants that train on different setups: two jobs, so the workers are processes
    two = _sweep(tmp_path / "two", [c], workers=2, variants=("360077", "3A0077"))
    one = _sweep(tmp_path / "one", [c], workers=1, variants=("360077", "3A0077"))
    assert two.computed == 4 and two.rows == one.rows
