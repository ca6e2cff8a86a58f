"""Matplotlib (Agg) renders of parts for the docs: one shaded 3-D view per part, PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def render_png(m, path: Path, title: str = "", elev_deg: float = 28.0, azim_deg: float = -60.0,
               color=(0.55, 0.7, 0.9)) -> Path:
    """Render manifold ``m`` (mm) to ``path`` with flat Lambert shading."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    mesh = m.to_mesh64()
    v, f = np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)
    tris = v[f]
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    light = np.array([0.4, -0.5, 0.8]) / np.linalg.norm([0.4, -0.5, 0.8])
    shade = 0.35 + 0.65 * np.clip(n @ light, 0.0, 1.0)
    fig = plt.figure(figsize=(5, 4), dpi=110)
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(tris, facecolors=np.outer(shade, color), edgecolor="none"))
    lo, hi = v.min(axis=0), v.max(axis=0)
    c, r = 0.5 * (lo + hi), 0.5 * (hi - lo).max()
    ax.set(xlim=(c[0] - r, c[0] + r), ylim=(c[1] - r, c[1] + r), zlim=(c[2] - r, c[2] + r),
           xlabel="x / mm", ylabel="y / mm", zlabel="z / mm", title=title)
    ax.view_init(elev_deg, azim_deg)
    path = Path(path)
    from .export import savefig_atomic
    savefig_atomic(fig, path, bbox_inches="tight")
    plt.close(fig)
    return path


def render_all(out_dir: Path, code: str = "3A0077") -> list[Path]:
    """Render every registered part of configuration ``code`` to ``out_dir/parts_<name>.png``."""
    from .build import discover_parts
    from .config import decode
    cfg = decode(code)
    return [render_png(spec.build(cfg), Path(out_dir) / f"parts_{name}.png", name)
            for name, spec in discover_parts().items()]
