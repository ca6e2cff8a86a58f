"""Independent jobs on local worker processes, for the variant sweep and Table I at many seeds.

Interrupts: the workers ignore SIGINT, so that Ctrl-C (which the terminal sends to every process of
the run) reaches only this process. Here it stops the workers at once (each unwinds, removing what
it was staging), passes on the results they had sent, and propagates as ``KeyboardInterrupt``. (With ``concurrent.futures``' process pool an
interrupted worker could leave the pool's manager thread waiting forever.)
"""
from __future__ import annotations

import functools
import multiprocessing as mproc
import os
import queue
import signal
from typing import Callable, Sequence

#: How long the parent waits for a result before it looks whether a job has ended, s. A job's
#: exception propagates at most this long after it was raised; jobs take minutes.
POLL_S = 0.5


def run_jobs(fn: Callable, jobs: Sequence, workers: int | None, on_result: Callable) -> None:
    """Call ``fn(job)`` for every job and ``on_result(result)`` here, as each one finishes.

    ``workers`` local processes (spawn, so a worker starts from a clean interpreter whatever this
    process has imported; ``fn`` must be importable); default ``os.cpu_count()``; with 1 worker or
    one job everything runs in this process, in order. When a job or ``on_result`` raises (or the
    run is interrupted), the workers are stopped and no further job starts; the exception
    propagates.
    """
    stream_jobs(functools.partial(_one_result, fn), jobs, workers, on_result)


def stream_jobs(fn: Callable, jobs: Sequence, workers: int | None, on_result: Callable) -> None:
    """Like :func:`run_jobs` for jobs that give several results: ``fn(job, emit)`` calls
    ``emit(result)`` for each one as soon as it is ready, and ``on_result(result)`` is called here
    for it while the job goes on.

    So a long job that is interrupted has passed on the results it finished. The results that jobs
    sent before one of them raised, or before an interrupt, are passed on before the exception
    propagates. Workers send their results through a queue of a ``multiprocessing`` manager, one
    more local process.
    """
    n = workers or os.cpu_count() or 1
    if n <= 1 or len(jobs) <= 1:
        for job in jobs:
            fn(job, on_result)
        return
    ctx = mproc.get_context("spawn")
    with ctx.Manager() as manager:  # its server process ignores SIGINT itself
        results = manager.Queue()
        workers_pool = ctx.Pool(min(n, len(jobs)), initializer=_worker_signals)
        try:
            pending = [workers_pool.apply_async(_emit_to, (fn, job, results)) for job in jobs]
            workers_pool.close()
            while pending:
                try:
                    on_result(results.get(timeout=POLL_S))
                    continue
                except queue.Empty:
                    pass
                ended = [p for p in pending if p.ready()]
                if ended:
                    _drain(results, on_result)  # what an ended job sent comes before its exception
                    for p in ended:
                        p.get()  # a job's exception propagates here
                        pending.remove(p)
            _drain(results, on_result)
        except BaseException:
            workers_pool.terminate()
            workers_pool.join()
            try:
                _drain(results, on_result)
            except Exception:  # noqa: BLE001 -- the first exception is the one to report
                pass
            raise
        workers_pool.join()


def _worker_signals() -> None:
    """A worker ignores Ctrl-C (the parent handles it) and unwinds on ``Pool.terminate``'s SIGTERM,
    so that its ``finally`` blocks remove what it was staging (:func:`.table.staged_directory`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit)


def _exit(signum, frame) -> None:
    raise SystemExit(128 + signum)


def _one_result(fn: Callable, job, emit: Callable) -> None:
    emit(fn(job))


def _emit_to(fn: Callable, job, results) -> None:
    """Runs in a worker: ``fn`` on ``job``, each result into the manager's queue."""
    fn(job, results.put)


def _drain(results, on_result: Callable) -> None:
    while True:
        try:
            r = results.get_nowait()
        except queue.Empty:
            return
        on_result(r)
