"""Independent jobs on local worker processes, for the variant sweep and Table I at many seeds.

Interrupts: the workers ignore SIGINT, so that Ctrl-C (which the terminal sends to every process of
the run) reaches only this process. Here it stops the workers at once (each unwinds, removing what
it was staging), passes on the results they had sent, and propagates as ``KeyboardInterrupt``.
The ``poempel`` command turns SIGTERM into one too (:mod:`poempel_sim.signals`), so a run ended by a
batch scheduler or ``kill`` is stopped the same way.
(With ``concurrent.futures``' process pool, used until session 22, an interrupt printed a
traceback of its manager thread and could leave the run waiting forever.)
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
    more local process. A worker that ends while running a job (a crash, or killed from outside)
    raises :class:`WorkerLost` here, within about :data:`POLL_S`.
    """
    n = workers or os.cpu_count() or 1
    if n <= 1 or len(jobs) <= 1:
        for job in jobs:
            fn(job, on_result)
        return
    ctx = mproc.get_context("spawn")
    with ctx.Manager() as manager:  # its server process ignores SIGINT itself
        messages = manager.Queue()
        # the queue reaches each worker once, when it starts, and is not part of any job: stopping
        # the pool unpickles the jobs it had not handed out, and a queue among them would make that
        # call the manager, which a SIGTERM sent to every process of the run has already ended
        workers_pool = ctx.Pool(min(n, len(jobs)), initializer=_worker_init, initargs=(messages,))
        started: dict = {}  # job number -> pid of the worker running it

        def take(msg) -> None:
            kind, i, value = msg
            if kind == _STARTED:
                started[i] = value
            else:
                on_result(value)

        try:
            pending = {i: workers_pool.apply_async(_emit_to, (fn, i, job)) for i, job in enumerate(jobs)}
            workers_pool.close()
            while pending:
                try:
                    msg = messages.get(timeout=POLL_S)
                except queue.Empty:
                    msg = None
                if msg is not None:
                    take(msg)
                    continue
                ended = [i for i, p in pending.items() if p.ready()]
                _drain(messages, take)  # what an ended job sent comes before its exception
                for i in ended:
                    pending.pop(i).get()  # a job's exception propagates here
                alive = {c.pid for c in mproc.active_children()}
                lost = [i for i in pending if i in started and started[i] not in alive and not pending[i].ready()]
                if lost:
                    raise WorkerLost(f"a worker process ended while running job {lost[0] + 1} of {len(jobs)} (it "
                                     "crashed or was killed); the jobs that finished are kept, so run the same "
                                     "command again to resume")
            _drain(messages, take)
        except BaseException:
            workers_pool.terminate()
            workers_pool.join()
            try:
                _drain(messages, take)
            except Exception:  # noqa: BLE001 -- the first exception is the one to report
                pass
            raise
        workers_pool.join()


class WorkerLost(RuntimeError):
    """A worker process ended (a crash, or killed from outside) while it was running a job."""


_STARTED, _RESULT = "started", "result"


#: In a worker process: the manager's queue that its results go to (set by :func:`_worker_init`).
_messages = None


def _worker_init(messages) -> None:
    """A worker keeps the results' queue, ignores Ctrl-C (the parent handles it) and unwinds on
    SIGTERM (``Pool.terminate``'s, or a batch scheduler's), so that its ``finally`` blocks remove
    what it was staging (:func:`.table.staged_directory`)."""
    global _messages
    _messages = messages
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit)


def _exit(signum, frame) -> None:
    # A scheduler's SIGTERM is followed by the parent's: the second must not interrupt the
    # unwinding that the first started.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise SystemExit(128 + signum)


def _one_result(fn: Callable, job, emit: Callable) -> None:
    emit(fn(job))


def _emit_to(fn: Callable, i: int, job) -> None:
    """Runs in a worker: says that job ``i`` started here, then runs ``fn`` on it, each result into
    the manager's queue."""
    _messages.put((_STARTED, i, os.getpid()))
    fn(job, lambda r: _messages.put((_RESULT, i, r)))


def _drain(messages, take: Callable) -> None:
    while True:
        try:
            msg = messages.get_nowait()
        except queue.Empty:
            return
        take(msg)
