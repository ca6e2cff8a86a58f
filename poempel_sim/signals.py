"""SIGTERM handled as Ctrl-C is, so that a run stopped from outside cleans up after itself.

A batch scheduler ending a job at its time limit, ``kill`` and ``timeout`` send SIGTERM, whose
default action ends the process at once: no ``finally`` block runs, so an atomic write's temporary
file, a staging folder or the sweep's worker processes would be left behind, and the user would see
no word of what was kept. Under :func:`sigterm_raises` the signal raises :class:`Terminated` in the
main thread instead. It is a ``KeyboardInterrupt``, so every path that tidies up after Ctrl-C (the
worker pool, staged output folders, atomic writes) does the same for it.
"""
from __future__ import annotations

import contextlib
import signal
import threading


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM. Exit status 143 (128 + 15), as a shell reports it."""

    exit_code = 128 + signal.SIGTERM


@contextlib.contextmanager
def sigterm_raises():
    """Within the block, SIGTERM raises :class:`Terminated` once; further SIGTERMs are ignored
    while the cleanup runs. Outside the main thread (where Python cannot set signal handlers) the
    block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_status(stop: KeyboardInterrupt) -> int:
    """The exit status a shell gives a process ended by ``stop``'s signal: 143 for SIGTERM
    (:class:`Terminated`), 130 for Ctrl-C."""
    return Terminated.exit_code if isinstance(stop, Terminated) else 128 + signal.SIGINT


def _raise_terminated(signum, frame) -> None:
    # A scheduler may signal every process of the job, and a user may signal twice: the first
    # one starts the cleanup, which a second must not cut short.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise Terminated()


@contextlib.contextmanager
def signals_deferred(signums=(signal.SIGINT, signal.SIGTERM)):
    """Within the block, Ctrl-C (SIGINT) and SIGTERM wait: each one that arrives is delivered when the
    block ends, to the handler that was in place before it.

    For a few renames that must all happen or none (publishing a run's files): a signal in the middle
    would leave some files of the new run beside some of the old one. Keep the block short, since a
    user's Ctrl-C is not felt until it ends. Outside the main thread the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []

    def note(signum, frame):
        pending.append(signum)

    previous = {s: signal.signal(s, note) for s in signums}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(pending):  # once each, in the order they came
            signal.raise_signal(s)
