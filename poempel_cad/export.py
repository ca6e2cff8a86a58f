"""Writing parts to disk: binary STL in mm and JSON, byte-deterministic and atomic.

* Deterministic: the same mesh gives the same bytes. The STL header is ours (no timestamp, no
  library banner), triangles are written in a canonical order (each triangle starts at its smallest
  vertex, keeping its winding; triangles sorted by coordinates), JSON is written with sorted keys.
* Atomic: every file is written to a temporary file in the same directory and moved into place with
  ``os.replace``; on any error the temporary file is removed, so a reader sees the old file or the
  complete new one, never a partial one.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import trimesh
from manifold3d import Manifold

STL_HEADER_BYTES = 80
_STL_DTYPE = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def _arrays(mesh: Manifold | trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(mesh, Manifold):
        m64 = mesh.to_mesh64()
        return (np.asarray(m64.vert_properties, dtype=np.float64)[:, :3],
                np.asarray(m64.tri_verts, dtype=np.int64))
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def canonical_triangles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Triangles, shape (n, 3, 3), float64, in a canonical order independent of the mesh's ordering.

    Each triangle is cyclically rotated (winding kept) to start at its lexicographically smallest
    vertex; triangles are then sorted by their nine coordinates (as float32, the values written).
    """
    tris = vertices[faces]                                        # (n, 3, 3)
    t32 = tris.astype(np.float32)
    # rank the three vertices of each triangle lexicographically (x, then y, then z)
    key = np.lexsort((t32[:, :, 2].T.ravel(), t32[:, :, 1].T.ravel(), t32[:, :, 0].T.ravel()))
    rank = np.empty(key.size, dtype=np.int64)
    rank[key] = np.arange(key.size)
    rank = rank.reshape(3, -1).T                                  # (n, 3): global rank per vertex slot
    start = np.argmin(rank, axis=1)
    order = (start[:, None] + np.arange(3)[None, :]) % 3
    tris = np.take_along_axis(tris, order[:, :, None], axis=1)
    flat = tris.astype(np.float32).reshape(len(tris), 9)
    return tris[np.lexsort(flat.T[::-1])]


def stl_bytes(mesh: Manifold | trimesh.Trimesh, header: str) -> bytes:
    """Binary STL of ``mesh`` (mm) with our own 80-byte ASCII header."""
    raw = header.encode("ascii", "replace")[:STL_HEADER_BYTES]
    if raw.startswith(b"solid"):
        raw = b"POEMPEL " + raw                                    # binary STL must not start with 'solid'
        raw = raw[:STL_HEADER_BYTES]
    vertices, faces = _arrays(mesh)
    tris = canonical_triangles(vertices, faces)
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    rec = np.zeros(len(tris), dtype=_STL_DTYPE)
    rec["normal"] = n
    rec["vertices"] = tris
    return raw.ljust(STL_HEADER_BYTES, b" ") + np.uint32(len(tris)).tobytes() + rec.tobytes()


def json_bytes(obj: object) -> bytes:
    """Deterministic JSON: sorted keys, two-space indent, UTF-8, trailing newline."""
    return (json.dumps(obj, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same directory + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())                           # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def replace_tree(src: str | os.PathLike, dest: str | os.PathLike) -> Path:
    """Move the folder or file ``src`` to ``dest``, replacing whatever is there, by renames only.

    A file replaces a file in one ``os.replace``. Otherwise an existing ``dest`` is first moved
    aside into a hidden folder beside it, and deleted once ``src`` is in place (or put back if that
    fails), so ``dest`` holds the old tree or the complete new one, never a mixture. ``src`` must be
    on the same file system (a temporary folder beside ``dest``).
    """
    src, dest = Path(src), Path(dest)
    if not dest.exists() or (src.is_file() and dest.is_file()):
        os.replace(src, dest)
        return dest
    old = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".old"))
    try:
        os.replace(dest, old / dest.name)
        try:
            os.replace(src, dest)
        except BaseException:
            os.replace(old / dest.name, dest)
            raise
    finally:
        shutil.rmtree(old, ignore_errors=True)
    return dest


def savefig_atomic(fig, path: str | os.PathLike, **kwargs) -> Path:
    """``fig.savefig`` into memory, then :func:`write_bytes_atomic` (format from the suffix, PNG if none)."""
    import io
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix[1:].lower() or "png", **kwargs)
    return write_bytes_atomic(path, buf.getvalue())


def write_all_atomic(files: Mapping[str | os.PathLike, bytes]) -> list[Path]:
    """Write several files, each atomically, in a sorted (deterministic) order."""
    return [write_bytes_atomic(p, files[p]) for p in sorted(files, key=str)]


def write_stl(path: str | os.PathLike, mesh: Manifold | trimesh.Trimesh, header: str) -> Path:
    """Binary STL, atomic and byte-deterministic."""
    return write_bytes_atomic(path, stl_bytes(mesh, header))


def write_json(path: str | os.PathLike, obj: object) -> Path:
    """Deterministic JSON, atomic."""
    return write_bytes_atomic(path, json_bytes(obj))
