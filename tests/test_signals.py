"""SIGTERM (a batch scheduler's time limit, ``kill``, ``timeout``) stops a command as Ctrl-C does: the
files it wrote are whole, nothing half-written or staged is left, no worker process outlives it,
and one line says what was kept."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from poempel_sim.cli import main
from poempel_sim.experiments.methods import METHODS
from poempel_sim.signals import Terminated, signals_deferred, sigterm_raises


def test_sigterm_raises_terminated_once_and_the_handler_is_restored():
    before = signal.getsignal(signal.SIGTERM)
    cleaned = []
    with pytest.raises(Terminated):
        with sigterm_raises():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)  # not reached: the handler raises as soon as the signal arrives
            finally:
                os.kill(os.getpid(), signal.SIGTERM)  # a second one, during the cleanup, is ignored
                cleaned.append(True)
    assert cleaned == [True]
    assert signal.getsignal(signal.SIGTERM) is before
    assert isinstance(Terminated(), KeyboardInterrupt) and Terminated.exit_code == 143


@pytest.mark.parametrize("signum, status, what", [
    (signal.SIGTERM, 143, "terminated (SIGTERM)"),
    # until session 27 click printed "Aborted!" with status 1, which a script cannot tell from a failure
    (signal.SIGINT, 130, "interrupted (Ctrl-C)"),
])
def test_a_signal_during_cad_leaves_whole_files_and_says_so_in_one_line(tmp_path, monkeypatch, signum, status,
                                                                         what):
    real_fsync, calls = os.fsync, []

    def fsync_then_signal(fd):
        calls.append(fd)
        if len(calls) == 2:  # while the second file is being written, before it is moved into place
            os.kill(os.getpid(), signum)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync_then_signal)
    res = CliRunner().invoke(main, ["cad", "3A0077", "--part", "plug", "--out", str(tmp_path)])
    assert res.exit_code == status
    assert res.output.strip() == (f"Error: {what} before the command finished; the files it wrote "
                                  "are complete (each is written whole or not at all), so run the same "
                                  "command again to finish")
    # files are written in sorted order: the first one is in place, the second one's temporary is gone
    assert [p.name for p in (tmp_path / "3A0077").iterdir()] == ["assembly.md"]
    assert (tmp_path / "3A0077" / "assembly.md").read_text().startswith("#")


def test_signals_deferred_holds_sigterm_until_the_block_ends():
    order = []
    with pytest.raises(Terminated):
        with sigterm_raises():
            with signals_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                order.append("after the signal")  # reached: the signal waits
            order.append("not reached")
    assert order == ["after the signal"]


VARIANTS = "(000077|400077|800077|C00077|202E77)"  # 10 tasks of the 1-D model, 2 jobs at least


@pytest.mark.parametrize("whom", ["group", "parent"])
def test_sigterm_during_evaluate_stops_the_workers_and_keeps_the_finished_tasks(tmp_path, whom):
    """``group``: every process of the run gets the signal, as from a batch scheduler; ``parent``:
    only the ``poempel`` process, as from ``kill PID``."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "poempel_sim.cli", "evaluate", "--variants", VARIANTS,
                             "--model", "toy1d", "--workers", "2", "--quiet", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        # a whole task: the parent stores its methods one file at a time and counts the task
        # after the last, so a signal between two files leaves a task it does not count
        while not any(len(list(d.glob("*.json"))) == len(METHODS) for d in out.glob("cache/*/*/*/seed0")):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no task finished within 240 s"
            time.sleep(0.2)
        if whom == "group":
            os.killpg(proc.pid, signal.SIGTERM)
        else:
            os.kill(proc.pid, signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, stderr.decode()
    lines = stderr.decode().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: terminated (SIGTERM): "), lines
    assert f"tasks finished in this run and are cached in {out}; run the same command again to resume" in lines[0]
    n_said = int(lines[0].split(": ")[2].split()[0])
    cached_tasks = {p.parent.parent for p in out.glob("cache/*/*/*/seed0/*.json")}
    assert n_said >= 1 and len(cached_tasks) >= n_said
    # no worker, manager or resource tracker of the run is left in its session
    _wait_until_gone(proc.pid)
    assert not [p for p in out.rglob("*") if p.name.startswith(".")], "a temporary or staging file was left"


def _wait_until_gone(pgid: int, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        assert time.monotonic() < deadline, f"processes of the run are still alive: {_members(pgid)}"
        time.sleep(0.1)


def _members(pgid: int) -> list:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:
            found.append(int(stat.parent.name))
    return found
