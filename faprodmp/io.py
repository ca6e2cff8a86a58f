"""Demonstration I/O (the FA-ProDMP authors' CSV format) and model files (npz + JSON metadata).

CSV format: a header row whose first field is empty (the time column, normalised to [0, 1]), then
``ee_pos_x,y,z`` (m), ``ee_quat_a,b,c,d``, ``ee_wrench_desired_x,y,z`` (N) and
``ee_wrench_desired_torque_x,y,z`` (N·m).
"""
from __future__ import annotations

import csv
import json
import os
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np

POSITION_COLUMNS = ("ee_pos_x", "ee_pos_y", "ee_pos_z")
FORCE_COLUMNS = ("ee_wrench_desired_x", "ee_wrench_desired_y", "ee_wrench_desired_z")
FORMAT_VERSION = 1


def _short(name: str) -> str:
    return name.rsplit("_", 1)[-1]


def load_demo_csv(path, position_columns: Sequence[str] = POSITION_COLUMNS,
                  force_columns: Sequence[str] = FORCE_COLUMNS) -> tuple[np.ndarray, np.ndarray]:
    """Read one demonstration.

    Parameters
    ----------
    path : str or Path
    position_columns, force_columns : sequence of str
        Columns to return, positions first (m) then forces (N). Either may be empty.

    Returns
    -------
    t : ndarray, shape (n_rows,)
        First column, time normalised to [0, 1].
    Y : ndarray, shape (n_rows, n_pos + n_force)

    Raises
    ------
    ValueError
        One line naming the file and the bad column, row or value.
    """
    path = Path(path)
    try:
        with open(path, newline="") as fh:
            header = next(csv.reader(fh), None)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a text CSV file ({exc.__class__.__name__})") from None
    if not header or len(header) < 2:
        raise ValueError(f"{path}: empty file or no header row; expected a time column then "
                         f"{', '.join(POSITION_COLUMNS)}, ...")
    header = [h.strip() for h in header]
    wanted = list(position_columns) + list(force_columns)
    if not wanted:
        raise ValueError("choose at least one position or force column")
    idx = []
    for c in wanted:
        if c not in header:
            raise ValueError(f"{path}: missing column {c!r}; the file has: {', '.join(header[1:])}")
        idx.append(header.index(c))
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, usecols=[0] + idx)
    except ValueError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else "unparseable value"
        raise ValueError(f"{path}: malformed CSV: {msg}; every data row needs {len(header)} "
                         f"numeric fields") from None
    if data.shape[0] < 3:
        raise ValueError(f"{path}: only {data.shape[0]} data rows; need at least 3")
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        col = "time" if c == 0 else wanted[c - 1]
        raise ValueError(f"{path}: non-finite value in column {col!r} at data row {r + 1}")
    t = data[:, 0]
    if np.any(np.diff(t) < 0):
        r = int(np.argmax(np.diff(t) < 0)) + 2
        raise ValueError(f"{path}: time column (first) decreases at data row {r}; it must be sorted")
    if t[-1] <= t[0]:
        raise ValueError(f"{path}: time column (first) does not advance")
    return t, data[:, 1:]


def resample(t: np.ndarray, Y: np.ndarray, n_points: int = 1000,
             t_new: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Linear resampling of a demonstration onto ``n_points`` evenly spaced times.

    Parameters
    ----------
    t : ndarray, shape (n_rows,)
    Y : ndarray, shape (n_rows, n_dims)
    n_points : int, default 1000
    t_new : ndarray, optional
        Target times; default ``linspace(t[0], t[-1], n_points)``.

    Returns
    -------
    t_new : ndarray, shape (n_points,)
    Y_new : ndarray, shape (n_points, n_dims)
    """
    t = np.asarray(t, dtype=float)
    Y = np.asarray(Y, dtype=float)
    if t_new is None:
        if n_points < 2:
            raise ValueError(f"n_points must be >= 2, got {n_points}")
        t_new = np.linspace(t[0], t[-1], n_points)
    # duplicate time stamps: np.interp needs increasing xp, keep the last sample of each stamp
    keep = np.append(np.diff(t) > 0, True)
    t, Y = t[keep], Y[keep]
    return t_new, np.column_stack([np.interp(t_new, t, Y[:, j]) for j in range(Y.shape[1])])


def demo_paths(source) -> list[Path]:
    """CSV files of a directory (sorted naturally), or the given list of files."""
    if isinstance(source, (str, os.PathLike)):
        p = Path(source)
        if p.is_dir():
            files = sorted(p.glob("*.csv"), key=lambda q: (len(q.stem), q.stem))
            if not files:
                raise ValueError(f"{p}: no *.csv demonstrations in this directory")
            return files
        if not p.exists():
            raise ValueError(f"{p}: no such file or directory")
        return [p]
    return [Path(q) for q in source]


def load_demos(source, n_points: int = 1000, position_columns: Sequence[str] = POSITION_COLUMNS,
               force_columns: Sequence[str] = FORCE_COLUMNS, min_demos: int = 1
               ) -> tuple[np.ndarray, np.ndarray]:
    """Load and resample demonstrations to a common length.

    Parameters
    ----------
    source : str, Path or sequence of paths
        Directory of ``*.csv`` files or the files themselves.
    n_points : int, default 1000
    position_columns, force_columns : sequence of str
    min_demos : int, default 1
        Raise if fewer demonstrations are found (use 2 to fit a distribution).

    Returns
    -------
    T : ndarray, shape (n_points,)
        Common normalised time in [0, 1].
    Y : ndarray, shape (n_demos, n_points, n_pos + n_force)
        Positions (m) then forces (N).
    """
    paths = demo_paths(source)
    if len(paths) < min_demos:
        raise ValueError(f"found {len(paths)} demonstration(s) in {source}; need at least {min_demos} "
                         f"to fit a distribution")
    Ys, T = [], None
    for p in paths:
        t, Y = load_demo_csv(p, position_columns, force_columns)
        T, Yr = resample(t, Y, n_points, t_new=T)
        Ys.append(Yr)
    return T, np.stack(Ys)


# ---------------------------------------------------------------------- model files
def _write_atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text_atomic(path, text: str) -> Path:
    """UTF-8 text, written to a temporary file in the same directory and moved into place."""
    path = Path(path)
    _write_atomic(path, lambda fh: fh.write(text.encode("utf-8")))
    return path


def savefig_atomic(fig, path, **kwargs) -> Path:
    """``fig.savefig`` to a temporary file, then ``os.replace``; the format is the suffix's (PNG if none),
    so the file written is exactly ``path``."""
    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"
    _write_atomic(path, lambda fh: fig.savefig(fh, format=fmt, **kwargs))
    return path


def save_model(model, path) -> Path:
    """Save a fitted ProMP, ProDMP or FAProDMP as one ``.npz`` holding arrays and JSON metadata.

    Written to a temporary file in the same directory, then moved into place with ``os.replace``.
    """
    from .faprodmp import FAProDMP
    from .prodmp import ProDMP
    from .promp import ProMP

    if not isinstance(model, (ProDMP, ProMP)):
        raise ValueError(f"cannot save a {type(model).__name__}; expected ProMP, ProDMP or FAProDMP")
    model._check_fitted()
    meta = {"format": "faprodmp-model", "version": FORMAT_VERSION, "kind": model.kind,
            "hyper_parameters": model.hyper_parameters()}
    arrays = {k: np.asarray(getattr(model, k)) for k in model._state_arrays()}
    if isinstance(model, FAProDMP):
        meta["noise"] = {"position_noise": model.position_noise.tolist(),
                         "force_noise": model.force_noise.tolist()}
    path = Path(path)
    _write_atomic(path, lambda fh: np.savez(fh, meta_json=np.array(json.dumps(meta)), **arrays))
    return path


def load_model(path):
    """Load a model written by :func:`save_model`."""
    from .faprodmp import FAProDMP
    from .prodmp import ProDMP
    from .promp import ProMP

    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta_json"]))
            arrays = {k: z[k] for k in z.files if k != "meta_json"}
    except FileNotFoundError:
        raise ValueError(f"{path}: no such model file") from None
    except (OSError, ValueError, KeyError, EOFError) as exc:  # EOFError: an empty file
        raise ValueError(f"{path}: not a faprodmp model file ({exc.__class__.__name__})") from None
    if meta.get("format") != "faprodmp-model":
        raise ValueError(f"{path}: not a faprodmp model file")
    if meta.get("version", 0) > FORMAT_VERSION:
        raise ValueError(f"{path}: model format version {meta['version']} is newer than this "
                         f"faprodmp (supports {FORMAT_VERSION})")
    cls = {"ProDMP": ProDMP, "ProMP": ProMP, "FAProDMP": FAProDMP}.get(meta.get("kind"))
    if cls is None:
        raise ValueError(f"{path}: unknown model kind {meta.get('kind')!r}")
    kw = dict(meta["hyper_parameters"])
    kw.update(meta.get("noise", {}))
    model = cls(**kw)
    for k, v in arrays.items():
        setattr(model, k, float(v) if v.ndim == 0 else v)
    return model
