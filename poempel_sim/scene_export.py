"""Write the scene of a configuration as a self-contained folder that loads anywhere.

Layout of ``<out>/<CONFIG>/``::

    scene.xml            MJCF (spec.to_xml()), meshdir="assets" (relative)
    assets/<mesh>.stl    every mesh: the CAD visual meshes and one STL per convex collision piece

The folder is written into a temporary directory next to the target, loaded once with
``mujoco.MjModel.from_xml_path`` from there, and only then renamed into place, so an interrupted
or failed run never leaves a partial scene (a previous scene of the same name is replaced only
after the new one loaded).

Second runs
-----------
A written folder carries ``manifest.json``: the *input key* (configuration, decomposer, coacd
threshold and :func:`poempel_sim.scene.code_version`, the hash of the CAD and simulator source and the
MuJoCo version) and the SHA-256 of every file written. When the target folder's manifest has the same
input key and every listed file is present with its recorded hash, the folder already holds the scene
this run would write: nothing is built or rewritten (``ExportResult.unchanged``). Otherwise the scene
is rebuilt; the CAD meshes then come from the disk cache (:func:`poempel_sim.scene._cad_part_cached`)
and the coacd hulls from theirs.

Collision pieces given as vertex clouds (the exact pieces) are written as their convex hull
triangulated (:func:`hull_faces`), which is the shape MuJoCo collides anyway. The latch springs' (power plug: the socket's contact springs')
compiled-model correction (:func:`poempel_sim.snapfit_physics.compensate_contact_softness`) is written
into the joints' ``springref``, so the file reproduces the in-memory model.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from poempel_cad.config import Config
from poempel_cad.export import replace_tree

from . import exact_pieces as ep
from . import scene as S

SCENE_FILE = "scene.xml"
ASSET_DIR = "assets"
MANIFEST_FILE = "manifest.json"
MANIFEST_FORMAT = 1


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_scene` wrote.

    Attributes
    ----------
    path : Path
        The scene folder.
    n_meshes : int
        Mesh files written.
    seconds : float
        Wall time of the whole export, s.
    coacd_cache_hits : dict
        Per coacd-decomposed part: whether its hulls came from the cache.
    n_collision_pieces : dict
    unchanged : bool
        The folder already held this scene (manifest matched); nothing was built or written.
    visual_cache_hits : dict
        Per drawn CAD part: whether its mesh came from the disk cache (empty when unchanged).
    """

    path: Path
    n_meshes: int
    seconds: float
    coacd_cache_hits: dict = field(default_factory=dict)
    n_collision_pieces: dict = field(default_factory=dict)
    unchanged: bool = False
    visual_cache_hits: dict = field(default_factory=dict)

    @property
    def scene_xml(self) -> Path:
        return self.path / SCENE_FILE


def hull_faces(vertices: np.ndarray) -> np.ndarray:
    """Outward triangles of the convex hull of a small vertex set, all vertices on the hull.

    Facets come from :func:`poempel_sim.exact_pieces.halfspaces`; each facet's vertices are sorted
    around their centroid and fanned. Shape (m, 3), int.
    """
    v = np.asarray(vertices, dtype=float)
    A, b = ep.halfspaces(v)
    tol = 1e-9 * max(np.ptp(v, axis=0).max(), 1e-12)
    faces = []
    for n, off in zip(A, b):
        idx = np.nonzero(np.abs(v @ n - off) <= 10 * tol)[0]
        if len(idx) < 3:
            continue
        c = v[idx].mean(axis=0)
        u = v[idx[0]] - c
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        ang = np.arctan2((v[idx] - c) @ w, (v[idx] - c) @ u)
        ring = idx[np.argsort(ang)]          # counter-clockwise about the outward normal n
        faces += [(ring[0], ring[i], ring[i + 1]) for i in range(1, len(ring) - 1)]
    return np.array(faces, dtype=np.int64)


def stl_binary(vertices: np.ndarray, faces: np.ndarray, header: str = "") -> bytes:
    """Binary STL of a triangle mesh (float32, normals from the winding)."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm = np.divide(nrm, ln, out=np.zeros_like(nrm), where=ln > 0)
    rec = np.zeros(len(tri), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = nrm, tri
    head = header.encode("ascii", "replace")[:80].ljust(80, b" ")
    return head + np.uint32(len(tri)).tobytes() + rec.tobytes()


def input_key(code: str, decomposer: str, coacd_threshold: float = S.COACD_THRESHOLD) -> str:
    """The key of everything a written scene depends on (see the module doc)."""
    d = {"format": MANIFEST_FORMAT, "config": code, "decomposer": decomposer,
         "coacd_threshold": float(coacd_threshold), "code": S.code_version()}
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def _file_hashes(folder: Path) -> dict:
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and f.name != MANIFEST_FILE:
            out[f.relative_to(folder).as_posix()] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def read_manifest(folder: str | os.PathLike) -> dict | None:
    """The manifest of a scene folder, or None if there is none or it does not parse."""
    try:
        return json.loads((Path(folder) / MANIFEST_FILE).read_text())
    except (OSError, ValueError):
        return None


def _up_to_date(folder: Path, key: str) -> dict | None:
    man = read_manifest(folder)
    if not man or man.get("input_key") != key or not isinstance(man.get("files"), dict):
        return None
    if _file_hashes(folder) != man["files"]:
        return None
    return man


def export_scene(config: str | Config, out_dir: str | os.PathLike = "scenes", decomposer: str = "mixed", *,
                 progress: bool = True, cache_dir=None) -> ExportResult:
    """Build the scene of ``config`` and write it to ``<out_dir>/<CONFIG>/`` (atomically).

    Parameters
    ----------
    config : str or Config
    out_dir : path
        Parent folder of the scene folder.
    decomposer : {"exact", "mixed", "coacd"}
        See :mod:`poempel_sim.scene`.
    progress : bool
        coacd progress on stderr.
    cache_dir : path, optional
        Hull cache.

    Raises
    ------
    ValueError
        One line (bad configuration, unreachable configuration, refused mesh).
    """
    t0 = time.perf_counter()
    cfg = S.as_config(config)
    if decomposer not in S.DECOMPOSERS:
        raise ValueError(f"decomposer {decomposer!r} is unknown; allowed {', '.join(S.DECOMPOSERS)}")
    key = input_key(cfg.code, decomposer)
    target = Path(out_dir) / cfg.code
    man = _up_to_date(target, key) if target.is_dir() else None
    if man is not None:
        return ExportResult(path=target, n_meshes=int(man.get("n_meshes", 0)), seconds=time.perf_counter() - t0,
                            coacd_cache_hits=dict(man.get("coacd_cache_hits", {})),
                            n_collision_pieces=dict(man.get("n_collision_pieces", {})), unchanged=True)
    build = S.build_scene(cfg, decomposer, visual=True, progress=progress, cache_dir=cache_dir)
    spec = build.spec
    # the compiled-model correction of the latch springs, written back into the spec
    model = S.compile_scene(build)
    for j in S.spring_joints(build):   # latch pads, or the power-plug socket's contact springs
        spec.joint(j).springref = float(model.qpos_spring[model.jnt_qposadr[model.joint(j).id]])
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    try:
        assets = tmp / ASSET_DIR
        assets.mkdir()
        n = 0
        for mesh in spec.meshes:
            v = np.asarray(mesh.uservert, dtype=float).reshape(-1, 3)
            if len(v) == 0:
                continue  # already a file (none in our scenes)
            f = np.asarray(mesh.userface, dtype=np.int64).reshape(-1, 3)
            if len(f) == 0:
                f = hull_faces(v)
            fname = f"{mesh.name}.stl"
            (assets / fname).write_bytes(stl_binary(v, f, f"POEMPEL {build.cfg.code} {mesh.name} (m)"))
            mesh.uservert = []
            mesh.userface = []
            mesh.file = fname
            n += 1
        spec.modelfiledir = str(tmp)
        spec.meshdir = ASSET_DIR
        xml = spec.to_xml()
        (tmp / SCENE_FILE).write_text(xml)
        mujoco.MjModel.from_xml_path(str(tmp / SCENE_FILE))  # it must load before it replaces anything
        manifest = {"format": MANIFEST_FORMAT, "input_key": key, "config": cfg.code, "decomposer": decomposer,
                    "code_version": S.code_version(), "n_meshes": n,
                    "n_collision_pieces": build.n_collision_pieces, "coacd_cache_hits": build.coacd_cache_hits,
                    "files": _file_hashes(tmp)}
        (tmp / MANIFEST_FILE).write_text(json.dumps(manifest, indent=1, sort_keys=True))
        os.chmod(tmp, 0o755)
        replace_tree(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ExportResult(path=target, n_meshes=n, seconds=time.perf_counter() - t0,
                        coacd_cache_hits=build.coacd_cache_hits, n_collision_pieces=build.n_collision_pieces,
                        visual_cache_hits=build.visual_cache_hits)
