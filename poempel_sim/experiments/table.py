"""Table I in the paper's layout, written as Markdown, CSV and JSON (atomic writes).

Rows are the experiments, columns the methods; a cell is the mean final position error in cm and
the successes, e.g. ``0.12 ✓7/7`` (all seated), ``0.12 3/7`` or ``0.12 ✗0/7`` (none). A row that has not been run reads ``not yet run``.
"""
from __future__ import annotations

import csv
import io
import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from poempel_cad.export import replace_tree, write_bytes_atomic
from poempel_sim.signals import signals_deferred

from .methods import METHODS
from .metrics import cell
from .protocol import EXPERIMENT_TITLES, EXPERIMENTS


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically: a temporary file in the same folder, then a rename."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=True, default=float) + "\n")


@contextmanager
def staged_directory(out_dir: str | os.PathLike):
    """Collect a run's files in a hidden staging folder inside ``out_dir`` and publish them together.

    Yields the staging folder. When the block completes, each staged file replaces its namesake in
    ``out_dir`` (``os.replace``), and each staged sub-folder replaces its namesake whole, so files
    of an earlier run (demonstrations of another seed) do not linger among the new ones. Other files
    in ``out_dir`` are left alone. When the block raises, the staging folder is removed and
    ``out_dir`` keeps the earlier run's complete set: a failed or interrupted run never leaves a
    table beside figures or demonstrations of another run, and the folders this call created for
    ``out_dir`` are removed again if they are empty. The files are published one rename at a time;
    a Ctrl-C or SIGTERM that arrives meanwhile is held until the last one is in place
    (:func:`poempel_sim.signals.signals_deferred`), so only a crash of the machine within those
    renames could leave a mixture (each file still whole).
    """
    out = Path(out_dir)
    created = [d for d in (out, *out.parents) if not d.exists()]  # deepest first
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    published = False
    try:
        yield stage
        with signals_deferred():  # a Ctrl-C here waits until every file is in place
            for item in sorted(stage.iterdir()):
                replace_tree(item, out / item.name)
            published = True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        for d in created if not published else ():
            try:
                d.rmdir()  # only if empty: never what another process put there meanwhile
            except OSError:
                break


def table_rows(summaries: dict, experiments=EXPERIMENTS, methods=METHODS, notes: dict | None = None) -> list:
    """``[[title, cell per method...], ...]``; ``summaries[experiment][method]`` are summaries."""
    notes = notes or {}
    rows = []
    for e in experiments:
        s = summaries.get(e)
        title = EXPERIMENT_TITLES.get(e, e)
        if not s:
            rows.append([f"{title} ({notes.get(e, 'not yet run')})"] + ["not yet run"] * len(methods))
        else:
            rows.append([title] + [cell(s.get(m, {})) for m in methods])
    return rows


def render_markdown(rows: list, methods=METHODS, caption: str = "") -> str:
    head = "| Experiment | " + " | ".join(methods) + " |\n|---|" + "---|" * len(methods) + "\n"
    body = "".join("| " + " | ".join(r) + " |\n" for r in rows)
    return (f"{caption}\n\n" if caption else "") + head + body


def write_table1(summaries: dict, out_dir: str | os.PathLike, meta: dict, methods=METHODS,
                 notes: dict | None = None, stem: str = "table1") -> dict:
    """Write ``<stem>.md``, ``<stem>.csv`` and ``<stem>.json`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    rows = table_rows(summaries, methods=methods, notes=notes)
    caption = (f"Table I on model `{meta.get('model')}`: mean final position error (cm) and successes "
               f"(seated in the target groove), {meta.get('n_exec')} executions per method and test "
               f"setup, base configuration {meta.get('config')}, seed {meta.get('seed')}.")
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["experiment", *methods])
    w.writerows(rows)
    return {"md": atomic_write_text(out / f"{stem}.md", render_markdown(rows, methods, caption)),
            "csv": atomic_write_text(out / f"{stem}.csv", buf.getvalue()),
            "json": atomic_write_json(out / f"{stem}.json", {"meta": meta, "summaries": summaries,
                                                             "cells": {r[0]: dict(zip(methods, r[1:])) for r in rows}})}
