"""Local worker processes: a long job's results reach the parent, and the sweep's cache, while the job
is still running, so an interrupted sweep keeps every task it finished."""
import multiprocessing
import os
import time

import pytest

from poempel_sim.experiments import pool
from poempel_sim.experiments import sweep as S
from poempel_sim.experiments import toy1d
from poempel_sim.experiments.geometry import toy_socket_target
from poempel_sim.experiments.table import staged_directory

SMALL = S.SweepSettings(n_demos=2, n_exec=1, duration_s=15.0)
#: The environment variable through which a test tells the workers' episode function where to stop
#: (spawned workers inherit the environment, not this module's state).
STOP_AT = "POEMPEL_TEST_STOP_AT"


class Stopped(Exception):
    """Stands for an error that stops the sweep: not one of the errors a sweep task records as a
    failed setup, so the sweep raises it as :class:`~poempel_sim.experiments.sweep.TaskFailed`."""


def _emit_then_fail(job, emit):
    for i in range(job["n"]):
        emit((job["name"], i, os.getpid()))
    if job.get("fail"):
        raise Stopped(f"job {job['name']} stopped")


def _stopping_episode(config, policy, seed, **kw):
    if config == os.environ.get(STOP_AT):
        raise Stopped(f"stopped at {config}")
    return toy1d.run_episode(config, policy, seed, **kw)


def test_each_result_of_a_job_is_passed_on_in_order_from_the_workers():
    got = []
    pool.stream_jobs(_emit_then_fail, [{"name": "a", "n": 3}, {"name": "b", "n": 2}], 2, got.append)
    assert sorted((name, i) for name, i, _ in got) == [("a", 0), ("a", 1), ("a", 2), ("b", 0), ("b", 1)]
    assert [i for name, i, _ in got if name == "a"] == [0, 1, 2]
    assert os.getpid() not in {pid for *_, pid in got}  # they ran in worker processes


def test_what_a_job_emitted_before_it_failed_is_passed_on_before_its_exception():
    for workers in (1, 2):
        got = []
        with pytest.raises(Stopped, match="job b stopped"):
            pool.stream_jobs(_emit_then_fail, [{"name": "a", "n": 1}, {"name": "b", "n": 2, "fail": True}],
                             workers, got.append)
        assert {("b", 0), ("b", 1)} <= {(name, i) for name, i, _ in got}


def test_run_jobs_gives_one_result_per_job():
    got = []
    pool.run_jobs(abs, [-3, 4, -5], 2, got.append)
    assert sorted(got) == [3, 4, 5]


def _stop_at_d60077(tmp_path, monkeypatch, variants, workers):
    """Run the force sweep of ``variants`` (CIC) until D60077's task stops it; returns the settings."""
    kw = dict(seeds=(0,), experiments=("force",), methods=("CIC",), settings=SMALL, workers=workers)
    monkeypatch.setenv(STOP_AT, "D60077")  # D60077 is only a test setup, so its task is the one that stops
    with pytest.raises(S.TaskFailed, match="task D60077 force seed 0 failed with Stopped: stopped at D60077"):
        S.run_sweep(variants, tmp_path, _stopping_episode, toy_socket_target, **kw)
    monkeypatch.delenv(STOP_AT)
    digest = SMALL.digest(_stopping_episode, toy_socket_target)
    # 360077 and D60077 share their training: one job, run in the list's order
    assert S.cache_path(tmp_path, digest, "360077", "force", 0, "CIC").is_file()
    assert not S.cache_path(tmp_path, digest, "D60077", "force", 0, "CIC").exists()
    return kw


def test_a_sweep_stopped_inside_a_shared_job_keeps_the_tasks_it_finished(tmp_path, monkeypatch):
    variants = ["360077", "D60077"]
    kw = _stop_at_d60077(tmp_path, monkeypatch, variants, workers=1)
    res = S.run_sweep(variants, tmp_path, _stopping_episode, toy_socket_target, **kw)
    assert (res.cached, res.computed) == (1, 1)
    assert len(res.rows[("D60077", "force")]["CIC"]) == SMALL.n_exec
    # the resumed sweep's rows are those of one run from scratch
    fresh = S.run_sweep(variants, tmp_path / "fresh", _stopping_episode, toy_socket_target, **kw)
    assert res.rows == fresh.rows


def test_worker_processes_cache_each_task_of_a_shared_job_when_it_is_done(tmp_path, monkeypatch):
    # 3A0077 is a second job, so that the two workers are processes
    _stop_at_d60077(tmp_path, monkeypatch, ["360077", "D60077", "3A0077"], workers=2)


def _sends_once_then_waits(job, emit):
    if job["name"] == "a":
        while not list(job["staged"].glob(".staging-*")):  # until b has started staging
            time.sleep(0.05)
        emit("a sent")
        time.sleep(60)
        emit("a sent again")
    else:
        with staged_directory(job["staged"]) as stage:
            (stage / "half.txt").write_text("half")
            time.sleep(60)
        emit("b published")


def test_an_interrupt_stops_the_workers_at_once_and_passes_on_what_they_sent(tmp_path):
    got = []

    def on_result(r):
        got.append(r)
        raise KeyboardInterrupt  # Ctrl-C while the first result is stored

    jobs = [{"name": "a", "staged": tmp_path}, {"name": "b", "staged": tmp_path}]
    with pytest.raises(KeyboardInterrupt):
        pool.stream_jobs(_sends_once_then_waits, jobs, 2, on_result)
    assert got == ["a sent"]
    assert multiprocessing.active_children() == []  # the workers and the manager are gone
    # the stopped worker unwound: its staging folder is removed and nothing was published
    assert list(tmp_path.iterdir()) == []


def _crashes(job, emit):
    if job == "crash":
        os._exit(3)  # as a segfault or the kernel's OOM killer would end it: no exception, no cleanup
    emit(job)


def test_a_worker_that_dies_in_a_job_is_a_one_line_error_not_a_hang():
    got = []
    with pytest.raises(pool.WorkerLost) as e:
        pool.stream_jobs(_crashes, ["crash", "fine", "fine too"], 2, got.append)
    assert "\n" not in str(e.value) and "job 1 of 3" in str(e.value) and "run the same command again" in str(e.value)
    assert multiprocessing.active_children() == []
