"""Tests of the coacd decomposition wrapper, its disk cache, the progress reporter and the
bore-intrusion measurement.

Default tests use a 20 mm L-block (2 hulls at threshold 0.1, about 0.5 s per coacd run).
The slow test decomposes a grooved-socket-like block and prints the bore intrusion.
"""

import io
import subprocess
import sys

import manifold3d as m3d
import numpy as np
import pytest
import trimesh

from poempel_sim import decompose as D
from poempel_sim import meshcache
from poempel_sim.progress import Progress, format_duration

MM = 1e-3
THRESHOLD = 0.1  # coarse: the L-block needs 2 hulls at any threshold below ~0.3

# L-block dimensions, mm: a 20 x 10 x 10 bar with a 10 x 10 x 10 upright on one end.
L_BAR_MM = (20.0, 10.0, 10.0)
L_UPRIGHT_MM = (10.0, 10.0, 20.0)


def manifold_to_m(solid: m3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    mesh = solid.to_mesh64()
    return np.asarray(mesh.vert_properties)[:, :3] * MM, np.asarray(mesh.tri_verts, dtype=np.int64)


def l_block() -> m3d.Manifold:
    return m3d.Manifold.cube(L_BAR_MM) + m3d.Manifold.cube(L_UPRIGHT_MM)


@pytest.fixture(scope="module")
def l_mesh():
    return manifold_to_m(l_block())


@pytest.fixture
def runs(monkeypatch):
    """Counts subprocess.run calls made by the decomposer."""
    calls = []
    real = subprocess.run

    def counting(*args, **kwargs):
        calls.append(args[0])
        return real(*args, **kwargs)

    monkeypatch.setattr(D.subprocess, "run", counting)
    return calls


def assert_convex(v: np.ndarray, f: np.ndarray, tol_m: float = 1e-9) -> None:
    """Closed, and every vertex lies behind (or on) the plane of every face."""
    assert trimesh.Trimesh(v, f, process=False).is_watertight
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    heights = np.einsum("fk,fvk->fv", n, v[None, :, :] - a[:, None, :])
    assert heights.max() <= tol_m


def union_volume_mm3(hulls) -> float:
    solids = [m3d.Manifold.hull_points(hv / MM) for hv, _ in hulls]
    return m3d.Manifold.batch_boolean(solids, m3d.OpType.Add).volume()


def assert_same_hulls(a, b) -> None:
    assert len(a) == len(b)
    for (va, fa), (vb, fb) in zip(a, b):
        assert va.tobytes() == vb.tobytes() and fa.tobytes() == fb.tobytes()


# ---------------------------------------------------------------------------------------------
# Decomposition


def test_l_block_decomposes_into_convex_hulls_covering_its_volume(l_mesh, tmp_path):
    hulls = D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path, name="L")
    assert len(hulls) >= 2
    for v, f in hulls:
        assert v.dtype == np.float64 and f.dtype == np.int64
        assert_convex(v, f)
    # Union of the hulls within 2 % of the L volume (20*10*10 + 10*10*10 = 3000 mm³).
    assert union_volume_mm3(hulls) == pytest.approx(3000.0, rel=0.02)
    # Same units as the input: the hulls span the L's bounding box in metres.
    allv = np.concatenate([v for v, _ in hulls])
    np.testing.assert_allclose(np.ptp(allv, axis=0), np.array([20.0, 10.0, 20.0]) * MM, atol=0.2 * MM)


def test_second_call_is_a_cache_hit_without_subprocess(l_mesh, tmp_path, runs):
    first = D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path, name="L")
    assert len(runs) == 1
    second = D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path, name="L")
    assert len(runs) == 1
    assert_same_hulls(first, second)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    assert not list(tmp_path.glob(".*"))  # no temp files left behind


def test_other_settings_miss_the_cache(l_mesh, tmp_path, runs):
    D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path)
    D.decompose(*l_mesh, threshold=THRESHOLD, seed=1, cache_dir=tmp_path)
    assert len(runs) == 2
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_cache_key_covers_mesh_settings_and_coacd_version(l_mesh):
    v, f = l_mesh
    s = D.cache_settings(D.CoacdSettings(threshold=THRESHOLD))
    assert s["coacd_version"] == "1.0.14"
    key = meshcache.mesh_key(v, f, s)
    assert meshcache.mesh_key(v.copy(), f.astype(np.int32), dict(reversed(s.items()))) == key
    assert meshcache.mesh_key(v * 2, f, s) != key
    assert meshcache.mesh_key(v, f[:, ::-1], s) != key
    for change in ({"threshold": 0.05}, {"seed": 1}, {"max_convex_hull": 4},
                   {"preprocess_mode": "off"}, {"coacd_version": "1.0.15"}):
        assert meshcache.mesh_key(v, f, {**s, **change}) != key


@pytest.mark.parametrize("damage", ["truncate", "flip_byte", "garbage"])
def test_corrupt_cache_entry_is_recomputed(l_mesh, tmp_path, runs, damage):
    first = D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("*.npz")
    data = entry.read_bytes()
    if damage == "truncate":
        entry.write_bytes(data[: len(data) // 2])
    elif damage == "flip_byte":  # inside the first member's payload: caught by the zip CRC
        entry.write_bytes(data[:200] + bytes([data[200] ^ 0xFF]) + data[201:])
    else:
        entry.write_bytes(b"not an npz")
    again = D.decompose(*l_mesh, threshold=THRESHOLD, cache_dir=tmp_path)
    assert len(runs) == 2
    assert_same_hulls(first, again)
    assert meshcache.MeshCache(tmp_path).get(entry.stem) is not None


def test_cache_dir_from_env_var_and_default(monkeypatch, tmp_path):
    monkeypatch.setenv("POEMPEL_CACHE_DIR", str(tmp_path / "env"))
    assert meshcache.default_cache_dir() == tmp_path / "env"
    assert meshcache.resolve_cache_dir(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv("POEMPEL_CACHE_DIR")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert meshcache.default_cache_dir() == tmp_path / "home" / ".cache" / "poempel" / "hulls"


def test_decompose_uses_env_cache_dir(l_mesh, monkeypatch, tmp_path):
    monkeypatch.setenv("POEMPEL_CACHE_DIR", str(tmp_path))
    D.decompose(*l_mesh, threshold=THRESHOLD)
    assert len(list(tmp_path.glob("*.npz"))) == 1


def test_same_seed_gives_identical_hulls(l_mesh):
    a = D.decompose(*l_mesh, threshold=THRESHOLD, seed=3, use_cache=False)
    b = D.decompose(*l_mesh, threshold=THRESHOLD, seed=3, use_cache=False)
    assert_same_hulls(a, b)


# ---------------------------------------------------------------------------------------------
# Worker failures become one-line errors and leave no cache entry


def _fake_worker(monkeypatch, code: str) -> None:
    monkeypatch.setattr(D, "_worker_command", lambda: [sys.executable, "-c", code])


def test_aborting_worker_gives_one_line_error_and_no_cache_entry(l_mesh, tmp_path, monkeypatch):
    _fake_worker(monkeypatch, "import os, sys; sys.stderr.write(\"terminate called after throwing "
                              "an instance of 'std::logic_error'\\n\"); os.abort()")
    with pytest.raises(D.DecompositionError) as e:
        D.decompose(*l_mesh, cache_dir=tmp_path, name="holder")
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith("coacd aborted on mesh 'holder' (exit code -6, SIGABRT: terminate called")
    assert msg.endswith("or use --decomposer exact")
    assert not any(tmp_path.iterdir())


def test_failing_worker_names_the_last_error_line(l_mesh, tmp_path, monkeypatch):
    _fake_worker(monkeypatch, "raise RuntimeError('boom')")
    with pytest.raises(D.DecompositionError, match=r"^coacd worker failed on mesh 'part' "
                                                   r"\(exit code 1: RuntimeError: boom\)"):
        D.decompose(*l_mesh, cache_dir=tmp_path)
    assert not any(tmp_path.iterdir())


def test_worker_without_output_is_an_error(l_mesh, tmp_path, monkeypatch):
    _fake_worker(monkeypatch, "pass")
    with pytest.raises(D.DecompositionError, match="coacd worker wrote no valid result for mesh 'part'"):
        D.decompose(*l_mesh, cache_dir=tmp_path)
    assert not any(tmp_path.iterdir())


def test_timeout_gives_a_clear_error(l_mesh, tmp_path, monkeypatch):
    _fake_worker(monkeypatch, "import time; time.sleep(30)")
    with pytest.raises(D.DecompositionError) as e:
        D.decompose(*l_mesh, cache_dir=tmp_path, timeout_s=0.5, name="grid")
    assert str(e.value) == ("coacd timed out on mesh 'grid' after 0.5 s (threshold 0.05): raise "
                            "timeout_s, use a coarser threshold, or use --decomposer exact")
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------------------------------------
# Pre-checks refuse bad meshes before coacd runs


@pytest.fixture
def no_subprocess(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("coacd must not run on a refused mesh")

    monkeypatch.setattr(D.subprocess, "run", refuse)


def cube_with_zero_area_face():
    """A closed 10 mm cube whose first triangle is split at an edge midpoint: one face is a
    collinear sliver (zero area), as float32 export of touching cutters produces."""
    v, f = manifold_to_m(m3d.Manifold.cube([10.0, 10.0, 10.0]))
    a, b, c = f[0]
    v = np.vstack([v, (v[a] + v[b]) / 2])
    m = len(v) - 1
    # The neighbour across edge (a, b) keeps that edge: (a, m, b) closes it with zero area.
    f = np.vstack([[[a, m, c], [m, b, c], [a, b, m]], f[1:]])
    return v, f


def test_degenerate_faces_are_refused_before_coacd(no_subprocess, tmp_path):
    v, f = cube_with_zero_area_face()
    with pytest.raises(D.DecompositionError, match=r"^mesh 'holder' has 1 degenerate \(zero-area\) "
                                                   r"faces, first is face 2: refusing to run coacd"):
        D.decompose(v, f, cache_dir=tmp_path, name="holder")


def test_repeated_index_face_is_refused(no_subprocess, l_mesh):
    v, f = l_mesh
    f = f.copy()
    f[5] = [f[5, 0], f[5, 0], f[5, 1]]
    with pytest.raises(D.DecompositionError, match="degenerate"):
        D.decompose(v, f, use_cache=False)


def test_open_mesh_is_refused(no_subprocess, l_mesh):
    v, f = l_mesh
    with pytest.raises(D.DecompositionError, match=r"^mesh 'part' is not watertight \(3 open and 0 "
                                                   r"non-manifold edges\)"):
        D.decompose(v, f[1:], use_cache=False)


def test_inverted_mesh_is_refused(no_subprocess, l_mesh):
    v, f = l_mesh
    with pytest.raises(D.DecompositionError, match="non-positive signed volume"):
        D.decompose(v, f[:, ::-1], use_cache=False)


def test_inconsistent_winding_is_refused(no_subprocess, l_mesh):
    v, f = l_mesh
    f = f.copy()
    f[0] = f[0, ::-1]
    with pytest.raises(D.DecompositionError, match="inconsistent face winding"):
        D.decompose(v, f, use_cache=False)


def test_decompose_many_checks_every_mesh_before_running(no_subprocess, l_mesh):
    bad = cube_with_zero_area_face()
    with pytest.raises(D.DecompositionError, match="^mesh 'grid'"):
        D.decompose_many({"holder": l_mesh, "grid": bad}, use_cache=False, progress=False)


def test_bad_settings_name_the_value():
    with pytest.raises(ValueError, match=r"^threshold must be in \(0, 1\], got 0.0$"):
        D.CoacdSettings(threshold=0.0)
    with pytest.raises(ValueError, match="preprocess_mode must be"):
        D.CoacdSettings(preprocess_mode="yes")


# ---------------------------------------------------------------------------------------------
# decompose_many and progress


def test_decompose_many_reports_per_mesh_progress(l_mesh, tmp_path, capsys, runs):
    meshes = {"holder": l_mesh, "holder_2x": (l_mesh[0] * 2, l_mesh[1])}
    out = D.decompose_many(meshes, threshold=THRESHOLD, cache_dir=tmp_path)
    assert list(out) == ["holder", "holder_2x"] and all(len(h) >= 2 for h in out.values())
    again = D.decompose_many(meshes, threshold=THRESHOLD, cache_dir=tmp_path)
    assert len(runs) == 2
    for name in meshes:
        assert_same_hulls(out[name], again[name])
    err = capsys.readouterr().err
    assert "\r" not in err  # not a TTY: plain lines
    assert "decompose: 2/2" in err and "holder_2x: 2 hulls, cached" in err
    assert "decompose: 2 meshes (2 cached)" in err


def test_coacd_log_goes_to_stderr_only_in_verbose_mode(l_mesh, capsys):
    D.decompose(*l_mesh, threshold=THRESHOLD, use_cache=False)
    quiet = capsys.readouterr()
    assert quiet.out == "" and "CoACD" not in quiet.err
    D.decompose(*l_mesh, threshold=THRESHOLD, use_cache=False, verbose=True)
    loud = capsys.readouterr()
    assert loud.out == "" and "[CoACD] [info] # Convex Hulls: 2" in loud.err


def test_progress_plain_lines_are_sparse():
    s = io.StringIO()
    with Progress(100, "collect", stream=s, min_interval_s=3600) as p:
        for _ in range(100):
            p.update(1, "ok")
    lines = s.getvalue().splitlines()
    assert [ln.split("  ")[0] for ln in lines] == ["collect: 1/100", "collect: 100/100"]
    assert "ETA" in lines[0] and "ETA" not in lines[1]


def test_progress_tty_redraws_one_line_and_quiet_mode_is_silent():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = Tty()
    with Progress(2, "sweep", stream=s) as p:
        p.note("case a")
        p.update(1, "a")
        p.update(1, "b")
    assert s.getvalue().count("\r") == 3 and s.getvalue().endswith("\n")
    q = io.StringIO()
    with Progress(2, "sweep", stream=q, enabled=False) as p:
        p.update(2)
    assert q.getvalue() == ""


def test_progress_tells_the_time_left_from_the_work_done_when_given(monkeypatch):
    """Items of unequal cost: 1 of 4 done after 10 s but with 0.1 of the work, 90 s are left (by
    the count of items it would say 30 s)."""
    from poempel_sim import progress as PR
    clock = [100.0]
    monkeypatch.setattr(PR.time, "monotonic", lambda: clock[0])
    s = io.StringIO()
    p = Progress(4, "sweep", stream=s, min_interval_s=0)
    clock[0] = 110.0
    p.update(1, "short")
    p.update(0, "", fraction=0.1)
    clock[0] = 150.0
    p.update(1, "long", fraction=0.5)
    first, by_work, half = s.getvalue().splitlines()
    assert first.endswith("ETA 30.0 s  short") and by_work.endswith("ETA 1:30")
    assert half.endswith("ETA 50.0 s  long")  # 50 s for half the work: 50 s more


def test_format_duration():
    assert [format_duration(x) for x in (0.04, 59.9, 75, 3725)] == ["0.0 s", "59.9 s", "1:15", "1:02:05"]


# ---------------------------------------------------------------------------------------------
# Intrusion into a cylinder


def box_hull(lo, hi):
    box = trimesh.creation.box(bounds=[lo, hi])
    return np.asarray(box.vertices), np.asarray(box.faces)


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


R = 0.5  # cylinder radius, m (units are arbitrary in these analytic cases)
D_FACE = 0.3  # distance of the box face from the axis


def test_box_face_cutting_into_cylinder_with_all_vertices_outside():
    v, f = box_hull([D_FACE, -1, -1], [D_FACE + 1, 1, 1])
    assert (np.hypot(v[:, 0], v[:, 1]) > R).all()  # no vertex inside the cylinder
    got = D.intrusion_into_cylinder_m([(v, f)], [0, 0, 0], [0, 0, 1], R, (-0.5, 0.5))
    assert got == pytest.approx(R - D_FACE, abs=1e-12)


def test_intrusion_is_invariant_under_rigid_motion():
    rng = np.random.default_rng(0)
    v, f = box_hull([D_FACE, -1, -1], [D_FACE + 1, 1, 1])
    for _ in range(10):
        rot, shift = random_rotation(rng), rng.normal(size=3)
        got = D.intrusion_into_cylinder_m([(v @ rot.T + shift, f)], shift, rot @ [0, 0, 2.0], R,
                                          (-0.5, 0.5))
        assert got == pytest.approx(R - D_FACE, abs=1e-12)


def test_tilted_face_is_clipped_to_the_slab():
    """Face plane x = D + z·tan θ; the box spans z in [-2, 2] but only z in [0.5, 1] counts, so the
    nearest point is on the slab plane z = 0.5, between vertices (found through edge crossings)."""
    tan = 0.2
    v, f = box_hull([D_FACE, -1, -2], [D_FACE + 1, 1, 2])
    v = v + np.outer(v[:, 2], [tan, 0, 0])  # shear: convex, and the face tilts
    got = D.intrusion_into_cylinder_m([(v, f)], [0, 0, 0], [0, 0, 1], R, (0.5, 1.0))
    assert got == pytest.approx(R - (D_FACE + 0.5 * tan), abs=1e-12)


def test_clear_blocked_and_out_of_slab_hulls():
    clear = box_hull([R + 0.01, -1, -1], [2, 1, 1])
    across_axis = box_hull([-0.1, -0.1, -1], [0.1, 0.1, 1])
    beyond_slab = box_hull([-1, -1, 2], [1, 1, 3])
    per_hull = D.cylinder_intrusions_m([clear, across_axis, beyond_slab], [0, 0, 0], [0, 0, 1], R,
                                       (-1, 1))
    np.testing.assert_allclose(per_hull, [0.0, R, 0.0])
    assert D.intrusion_into_cylinder_m([], [0, 0, 0], [0, 0, 1], R, (0, 1)) == 0.0


def test_edge_nearest_to_axis():
    """A box turned 45° about z presents an edge at distance D to the axis."""
    v, f = box_hull([-0.5, -0.5, -1], [0.5, 0.5, 1])
    c = np.sqrt(0.5)
    rot = np.array([[c, -c, 0], [c, c, 0], [0, 0, 1]])
    v = v @ rot.T + [D_FACE + c, 0, 0]
    got = D.intrusion_into_cylinder_m([(v, f)], [0, 0, 0], [0, 0, 1], R, (-0.5, 0.5))
    assert got == pytest.approx(R - D_FACE, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# A real part (slow)

# Grooved-socket-like block, mm: Ø16 x 16 cylinder, Ø4.9 through bore, two Ø5.6 x 0.8 grooves.
SOCKET_D_MM, SOCKET_H_MM, BORE_D_MM = 16.0, 16.0, 4.9
GROOVE_D_MM, GROOVE_H_MM, GROOVE_Z_MM = 5.6, 0.8, (6.0, 10.0)
SEGMENTS = 96


def grooved_socket() -> m3d.Manifold:
    body = m3d.Manifold.cylinder(SOCKET_H_MM, SOCKET_D_MM / 2, SOCKET_D_MM / 2, SEGMENTS)
    # The bore overshoots both ends so no cutter face touches a body face (REFERENCE.md §7).
    bore = m3d.Manifold.cylinder(SOCKET_H_MM + 2, BORE_D_MM / 2, BORE_D_MM / 2, SEGMENTS).translate([0, 0, -1])
    grooves = [m3d.Manifold.cylinder(GROOVE_H_MM, GROOVE_D_MM / 2, GROOVE_D_MM / 2, SEGMENTS)
               .translate([0, 0, z - GROOVE_H_MM / 2]) for z in GROOVE_Z_MM]
    return body - bore - m3d.Manifold.batch_boolean(grooves, m3d.OpType.Add)


@pytest.mark.slow
@pytest.mark.parametrize("threshold", [0.1, 0.05])
def test_socket_bore_intrusion(threshold, tmp_path, capsys):
    v, f = manifold_to_m(grooved_socket())
    hulls = D.decompose(v, f, threshold=threshold, cache_dir=tmp_path, name="socket")
    r = BORE_D_MM / 2 * MM
    # The full bore height, and its middle half (away from the chamfer-free ends).
    full = D.intrusion_into_cylinder_m(hulls, [0, 0, 0], [0, 0, 1], r, (0, SOCKET_H_MM * MM))
    mid = D.intrusion_into_cylinder_m(hulls, [0, 0, 0], [0, 0, 1], r,
                                      (SOCKET_H_MM / 4 * MM, 3 * SOCKET_H_MM / 4 * MM))
    facets = r * (1 - np.cos(np.pi / SEGMENTS))  # the polygonal bore itself
    with capsys.disabled():
        print(f"\nsocket threshold {threshold}: {len(hulls)} hulls, intrusion {full / MM:.3f} mm "
              f"(middle half {mid / MM:.3f} mm; facets alone {facets / MM:.4f} mm)")
    for hv, hf in hulls:
        assert_convex(hv, hf, tol_m=1e-8)
    # mid <= full holds exactly (the middle slab is part of the full one), but each is computed
    # from its own plane crossings, so they may differ by rounding (4e-19 m has been seen)
    assert 0 <= mid <= full + 1e-15 and full <= r
