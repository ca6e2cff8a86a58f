"""Variant selection, resuming a partly cached sweep, the local-process and Dask paths, the CLI."""
import json

import numpy as np
import pytest
from click.testing import CliRunner

from poempel_sim.blas import kernel
from poempel_sim.cli import main
from poempel_sim.experiments import sweep as S
from poempel_sim.experiments import toy1d
from poempel_sim.experiments.geometry import toy_socket_target

SMALL = S.SweepSettings(n_demos=2, n_exec=1, duration_s=15.0)
METHODS = ("CIC", "ProDMP")


def test_all_is_deterministic_and_covers_the_factors():
    v = S.all_variants()
    assert len(v) == 64 and len(set(v)) == 64 and v == S.all_variants()
    assert {c[0] for c in v} == set("0123456789ABCDEF")
    assert {int(c[1], 16) >> 2 for c in v} == {0, 1, 2, 3}
    # one orientation family per tilt 0/30/60/90°, the plug holder's tilt matching the socket's
    assert {int(c[3], 16) & 3 for c in v} == {0, 1, 2, 3}
    assert all(int(c[2], 16) & 3 == int(c[3], 16) & 3 for c in v)
    # the second-to-last groove is the target (the first of layout 0's two)
    assert all((int(c[1], 16) & 3) == max(0, (2, 3, 4, 4)[int(c[1], 16) >> 2] - 2) for c in v)
    # every variant of "all" is in one of the four named families, 16 each
    fams = [S.family_of(c) for c in v]
    assert {f: fams.count(f) for f in fams} == {f: 16 for f in S.FAMILY_NAMES}
    assert S.family_of("3A0477") == "H0 O4"


def test_patterns_files_and_regex(tmp_path):
    assert len(S.select_variants("3A00??")) == 256
    assert S.select_variants("3a0077") == ["3A0077"]
    f = tmp_path / "v.txt"
    f.write_text("# two\n3A0077\n\n360077  # comment\n")
    assert S.select_variants(str(f)) == ["3A0077", "360077"]
    assert all(c.startswith("F") for c in S.select_variants("F.*"))


@pytest.mark.parametrize("spec, msg", [
    ("3Z00??", "matches no valid configuration"),
    ("[", "is not 'all', an existing file"),
    ("??????", "at most 4096"),
])
def test_bad_pattern_is_one_line_error(spec, msg):
    with pytest.raises(ValueError, match=msg) as e:
        S.select_variants(spec)
    assert "\n" not in str(e.value)


def test_bad_pattern_cli_one_line():
    r = CliRunner().invoke(main, ["evaluate", "--variants", "3Z00??", "--model", "toy1d"])
    assert r.exit_code != 0
    assert r.output.strip().splitlines() == ["Error: variant selection '3Z00??' matches no valid configuration"]


def test_resume_partly_cached_sweep(tmp_path):
    kw = dict(seeds=(0,), experiments=("force",), settings=SMALL, workers=1)
    first = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, methods=("CIC",), **kw)
    assert first.computed == 1 and first.cached == 0
    # a second run with one more method computes only that one
    second = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, methods=METHODS, **kw)
    assert second.computed == 1 and second.cached == 1
    assert second.rows[("360077", "force")]["CIC"] == first.rows[("360077", "force")]["CIC"]
    third = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, methods=METHODS, **kw)
    assert third.computed == 0 and third.cached == 2
    for k in ("success_md", "success_csv", "json", "heatmap"):
        assert third.paths[k].exists()
    assert (tmp_path / "variants" / "360077.md").exists()
    md = third.paths["success_md"].read_text()
    cic = sum(r["success"] for r in third.rows[("360077", "force")]["CIC"])
    assert f"| vertical | {cic}/{len(third.rows[('360077', 'force')]['CIC'])} |" in md
    report = json.loads(third.paths["json"].read_text())
    assert report["error_ratio"] == {}  # FA-ProDMP did not run
    assert report["code_version"]["libraries"]["numpy"] == np.__version__
    # a different setting is a different cache key
    other = S.SweepSettings(n_demos=2, n_exec=2, duration_s=15.0)
    assert other.digest(toy1d.run_episode, toy_socket_target) != SMALL.digest(toy1d.run_episode, toy_socket_target)


def test_the_error_ratio_per_variant_is_fa_prodmps_mean_error_over_the_best_baselines(tmp_path):
    res = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, seeds=(0,),
                      experiments=("force",), methods=("CIC", "DMP", "FA-ProDMP"), settings=SMALL, workers=1)
    rows = res.rows[("360077", "force")]
    errs = {m: np.mean([r["position_error_cm"] for r in rows[m] if r["position_error_cm"] is not None])
            for m in rows}
    best = min(("CIC", "DMP"), key=errs.get)
    ratio = json.loads(res.paths["json"].read_text())["error_ratio"]["force"]
    assert ratio["best_baseline"] == [best]
    assert ratio["per_variant"] == pytest.approx([errs["FA-ProDMP"] / errs[best]])
    assert f"| 2. Vertical force adaptation | {errs['FA-ProDMP'] / errs[best]:.2f} |" in res.paths["success_md"].read_text()


def test_progress_counts_the_work_of_each_task():
    """A position task runs 2 test setups and its own 2 × 7 demonstrations; a force task 1 setup
    and a quarter of the 2 × 7 demonstrations its group of four collects once."""
    st = S.SweepSettings()
    task = {"methods": list(METHODS), "settings": st, "variant": "3A0077"}
    assert S.task_work({**task, "experiment": "position"}) == 2 * 7 * 2 + 14
    assert S.task_work({**task, "experiment": "force"}, share=4) == 1 * 7 * 2 + 14 / 4


def test_the_sweep_reports_the_fraction_of_its_work_done(tmp_path):
    seen = []
    S.run_sweep(["360077", "D60077"], tmp_path, toy1d.run_episode, toy_socket_target, seeds=(0,),
                experiments=("force", "position"), methods=("CIC",), settings=SMALL, workers=1,
                progress=lambda done, total, text, fraction: seen.append((done, total, fraction)))
    assert [d for d, _, _ in seen] == [1, 2, 3, 4] and {t for _, t, _ in seen} == {4}
    fractions = [f for _, _, f in seen]
    assert fractions == sorted(fractions) and fractions[-1] == pytest.approx(1.0)
    # the two force tasks share their demonstrations: 1 + 4/2 episodes each; the position tasks 2 + 4
    steps = np.diff([0.0, *fractions]) * (2 * 3 + 2 * 6)
    assert sorted(steps.round(9)) == [3, 3, 6, 6]


@pytest.mark.slow
def test_local_processes(tmp_path):
    # 3A0077 trains on other setups than the two others: two jobs, so two worker processes
    variants = ["360077", "D60077", "3A0077"]
    res = S.run_sweep(variants, tmp_path, toy1d.run_episode, toy_socket_target, seeds=(0,),
                      experiments=("force",), methods=METHODS, settings=SMALL, workers=2)
    assert res.computed == 6
    single = S.run_sweep(variants, tmp_path / "one", toy1d.run_episode, toy_socket_target,
                         seeds=(0,), experiments=("force",), methods=METHODS, settings=SMALL, workers=1)
    assert single.rows == res.rows


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        res = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, seeds=(0,),
                          experiments=("force",), methods=("CIC",), settings=SMALL,
                          scheduler=cluster.scheduler_address)
    assert res.computed == 1
    local = S.run_sweep(["360077"], tmp_path / "local", toy1d.run_episode, toy_socket_target, seeds=(0,),
                        experiments=("force",), methods=("CIC",), settings=SMALL, workers=1)
    assert local.rows == res.rows
    data = json.loads(res.paths["json"].read_text())
    assert data["variants"] == ["360077"]
    assert res.blas == {kernel(): 1}  # recorded by the worker, on the same machine and set-up


def test_the_report_says_when_some_results_were_computed_on_other_blas_kernels(tmp_path):
    kw = dict(seeds=(0,), experiments=("force",), methods=METHODS, settings=SMALL, workers=1)
    first = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, **kw)
    assert first.blas == {kernel(): 2}
    assert json.loads(first.paths["json"].read_text())["blas_per_result"] == {kernel(): 2}
    assert "other BLAS kernels" not in first.paths["success_md"].read_text()
    # as a Dask worker on another CPU would have stored it
    path = S.cache_path(tmp_path, first.digest, "360077", "force", 0, "CIC")
    path.write_text(json.dumps(json.loads(path.read_text()) | {"blas": "OpenBLAS SkylakeX"}))
    again = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, **kw)
    assert again.computed == 0 and again.blas == {kernel(): 1, "OpenBLAS SkylakeX": 1}
    assert (f"Method results computed on other BLAS kernels than this process's ({kernel()}): "
            "1 on OpenBLAS SkylakeX.") in again.paths["success_md"].read_text()


def test_cli_help():
    for cmd in ("experiments", "evaluate"):
        r = CliRunner().invoke(main, [cmd, "--help"])
        assert r.exit_code == 0, r.output


def test_experiments_cli_says_in_one_line_when_demonstrations_fail(tmp_path):
    """The 1-D model cannot teach Table I's firm plug (level F jumps past the target groove there):
    the command stops with one line naming the setup, not a traceback, and writes no table. The
    replay row ran before the failure; its files are not published beside an earlier run's."""
    earlier = {"table1.md": "earlier table\n", "replay_executions.json": "{}\n",
               "demos/replay/3A0077_1.csv": "t\n", "notes.txt": "the user's\n"}
    for name, text in earlier.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    r = CliRunner().invoke(main, ["experiments", "--model", "toy1d", "--out", str(tmp_path), "--executions", "1",
                                  "--demos", "2", "--quiet", "--rows", "replay,force"])
    assert r.exit_code == 1, r.output
    line = r.output.strip()
    assert "\n" not in line and "FA0077" in line and "--model mujoco" in line
    now = {str(p.relative_to(tmp_path)): p.read_text() for p in tmp_path.rglob("*") if p.is_file()}
    assert now == earlier
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demos", "notes.txt", "replay_executions.json",
                                                          "table1.md"]


def test_a_change_of_the_code_is_a_new_cache_key(tmp_path, monkeypatch):
    kw = dict(seeds=(0,), experiments=("force",), methods=("CIC",), settings=SMALL, workers=1)
    assert S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, **kw).computed == 1
    assert S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, **kw).cached == 1
    real = S.code_version(S.RESULT_MODULES)
    for changed in ({**real, "sources": "0" * 16}, {**real, "libraries": {**real["libraries"], "mujoco": "0.0"}}):
        monkeypatch.setattr(S, "code_version", lambda names, changed=changed: changed)
        again = S.run_sweep(["360077"], tmp_path, toy1d.run_episode, toy_socket_target, **kw)
        assert again.computed == 1 and again.cached == 0
    assert len(again.other_digests) == 2 and again.digest not in again.other_digests


def test_evaluate_says_when_the_cache_holds_only_other_versions(tmp_path):
    args = ["evaluate", "--variants", "360077", "--model", "toy1d", "--workers", "1", "--demos", "2",
            "--out", str(tmp_path)]
    first = CliRunner().invoke(main, args + ["--executions", "1"])
    assert first.exit_code == 0, first.output
    assert "other folder" not in first.output
    second = CliRunner().invoke(main, args + ["--executions", "2"])
    assert second.exit_code == 0, second.output
    assert "0 from the cache (the cache's 1 other folder(s) hold results of other settings or code, not used)" \
        in second.output


def test_the_1d_model_leaves_out_by_default_the_rows_it_cannot_run():
    """`poempel experiments --model toy1d` runs replay and position and says why the others are
    empty; the force row's firm plug is one the 1-D model cannot teach (the test above)."""
    from poempel_sim.experiments.cli import _parse_rows, _row_notes
    assert _parse_rows(None, "toy1d") == ("replay", "position")
    assert _parse_rows(None, "mujoco") == ("replay", "force", "position", "power_plug")
    assert _parse_rows("force", "toy1d") == ("force",)
    assert _row_notes(("replay", "position"), "toy1d") == {
        "force": "not run on model toy1d: it cannot teach the firm plug; --rows force tries",
        "power_plug": "needs the MuJoCo scene (model toy1d)"}
    assert _row_notes(("replay",), "toy1d") == {
        "force": "not run (--rows)", "position": "not run (--rows)",
        "power_plug": "needs the MuJoCo scene (model toy1d)"}
    assert _row_notes(("replay",), "mujoco") == {e: "not run (--rows)" for e in ("force", "position", "power_plug")}
    assert _row_notes(_parse_rows(None, "mujoco"), "mujoco") == {}


def test_the_report_counts_the_seats_that_clicked_during_the_hold(tmp_path):
    def row(success, in_hold):
        return {"position_error_cm": 0.02 if success else 0.08, "peak_force_n": 20.0, "success": success,
                "n_replans": 0, "time_to_insertion_s": 4.0 if success else None, "clicked_in_hold": in_hold}

    res = S.SweepResult(["360077"], "0" * 16)
    res.rows[("360077", "force")] = {"CIC": [row(True, False), row(False, False)],
                                     "FA-ProDMP": [row(True, True), row(True, False), row(False, False)]}
    paths = S.write_reports(res, tmp_path, ("force",), ("CIC", "FA-ProDMP"), SMALL)
    assert ("Seats whose click came after the plan had ended, while its last command was held (counted as "
            "successes): CIC 0 of 1, FA-ProDMP 1 of 2.") in paths["success_md"].read_text()


def test_an_interrupted_evaluate_says_in_one_line_what_it_kept(tmp_path, monkeypatch):
    def interrupted_sweep(variants, out_dir, run_fn, target_fn, *, progress=None, **kw):
        progress(1, 10, "360077 force seed 0", 0.1)
        raise KeyboardInterrupt

    monkeypatch.setattr(S, "run_sweep", interrupted_sweep)
    r = CliRunner().invoke(main, ["evaluate", "--variants", "360077", "--model", "toy1d", "--quiet",
                                  "--out", str(tmp_path)])
    assert r.exit_code == 130
    assert r.output.strip() == (f"Error: interrupted: 1 of 10 tasks finished in this run and are cached in "
                                f"{tmp_path}; run the same command again to resume")


def test_a_lost_worker_process_is_a_one_line_error_of_evaluate(tmp_path, monkeypatch):
    from poempel_sim.experiments.pool import WorkerLost

    def lost(*args, **kw):
        raise WorkerLost("a worker process ended while running job 2 of 7 (it crashed or was killed); the jobs "
                         "that finished are kept, so run the same command again to resume")

    monkeypatch.setattr(S, "run_sweep", lost)
    r = CliRunner().invoke(main, ["evaluate", "--variants", "360077", "--model", "toy1d", "--quiet",
                                  "--out", str(tmp_path)])
    assert r.exit_code == 1 and r.output.count("\n") == 1 and "job 2 of 7" in r.output


def _refusing_episode(config, policy, seed, **kw):
    from poempel_sim.scene import SetupRefused
    raise SetupRefused(f"configuration {config} is refused: the pre-insertion pose is out of the arm's workspace")


def _broken_episode(config, policy, seed, **kw):
    return {}["no such key"]  # a defect of the code, as a KeyError


def _misused_episode(config, policy, seed, **kw):
    # session 30's defect: every task raised this, was cached as "no executions", and evaluate exited 0
    raise ValueError("keep_resume_point and resume_from need controller='cartesian', record_every=1")


def test_a_refused_setup_is_a_task_without_executions(tmp_path):
    res = S.run_sweep(["360077"], tmp_path, _refusing_episode, toy_socket_target, methods=("CIC",), seeds=(0,),
                      experiments=("force",), settings=SMALL, workers=1)
    assert res.rows[("360077", "force")]["CIC"] == []
    msg = res.errors[("360077", "force", 0)]
    assert msg.startswith("configuration ") and "is refused" in msg
    assert "1 (variant, experiment, seed) tasks without executions:" in res.paths["success_md"].read_text()


@pytest.mark.parametrize("episode, kind", [(_broken_episode, "KeyError"), (_misused_episode, "ValueError")])
def test_any_other_error_of_a_task_stops_the_sweep_and_caches_nothing(tmp_path, episode, kind):
    with pytest.raises(S.TaskFailed) as e:
        S.run_sweep(["360077"], tmp_path, episode, toy_socket_target, methods=("CIC",), seeds=(0,),
                    experiments=("force",), settings=SMALL, workers=1)
    assert e.value.args[0].startswith(f"task 360077 force seed 0 failed with {kind}: ")
    assert "\n" not in e.value.args[0]
    assert episode.__name__ in e.value.traceback_text  # the worker's traceback travels with it
    assert not list(tmp_path.rglob("360077/**/*.json"))  # no method file: a rerun runs the task again


def test_a_failed_task_is_a_one_line_error_of_evaluate_with_its_traceback_in_a_file(tmp_path, monkeypatch):
    def failing(*args, **kw):
        raise S.TaskFailed("task 360077 force seed 0 failed with KeyError: 'x'", "Traceback (most recent call last):\n")

    monkeypatch.setattr(S, "run_sweep", failing)
    r = CliRunner().invoke(main, ["evaluate", "--variants", "360077", "--model", "toy1d", "--quiet",
                                  "--out", str(tmp_path)])
    assert r.exit_code == 1 and r.output.count("\n") == 1
    assert "task 360077 force seed 0 failed with KeyError" in r.output and "task_failure.txt" in r.output
    assert (tmp_path / "task_failure.txt").read_text().startswith("task 360077 force seed 0 failed")
