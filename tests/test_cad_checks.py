"""Every export check, on a sample of configurations that uses every value of every digit; the checks
catch bad parts; exports are byte-deterministic and atomic."""
import json
import os

import numpy as np
import pytest
import trimesh
from manifold3d import CrossSection, Manifold

from poempel_cad import build, checks, export
from poempel_cad.config import GROOVE_LAYOUTS_MM, POWER_PLUG_S_DIGIT, decode, encode
from poempel_cad.materials import PLA, TPU_95A

VALID_S = [(lay << 2) | t for lay, depths in enumerate(GROOVE_LAYOUTS_MM) for t in range(len(depths))]
VALID_S.append(POWER_PLUG_S_DIGIT)


def sample_codes() -> list[str]:
    """16 configurations; together they use every value of every digit (S: every valid value)."""
    return [f"{i:X}{VALID_S[i % len(VALID_S)]:X}{i:X}{15 - i:X}{(i * 7) % 16:X}{15 - (i * 7) % 16:X}"
            for i in range(16)]


SAMPLE = sample_codes()
OURS = ["plug", "socket"]      # the other parts are tested by their own modules' tests


def test_sample_uses_every_digit_value():
    for pos in range(6):
        used = {c[pos] for c in SAMPLE}
        allowed = {f"{v:X}" for v in VALID_S} if pos == 1 else set("0123456789ABCDEF")
        assert used == allowed, f"digit {pos + 1}"
    for c in SAMPLE:
        assert encode(decode(c)) == c


def _poempel(codes):
    return [decode(c) for c in codes if not decode(c).is_power_plug]


@pytest.mark.parametrize("level", range(16))
def test_plug_of_every_level_passes_every_check(level):
    cfg = decode(SAMPLE[level])                                          # SAMPLE[i] has P = i
    if cfg.is_power_plug:
        cfg = decode("3A0077").replace(stiffness_level=level)
    part = build.build_part("plug", cfg)
    names = {c.name for c in part.checks}
    assert {"watertight", "winding_consistent", "positive_volume", "single_body", "no_degenerate_faces",
            "fits_bed", "max_overhang", "min_wall_measured", "min_wall_analytic",
            "shaft_reaches_deepest_groove"} <= names
    assert part.passed
    measured = next(c for c in part.checks if c.name == "min_wall_measured").value
    analytic = next(c for c in part.checks if c.name == "min_wall_analytic").value
    assert measured == pytest.approx(analytic, abs=1e-3)     # the ray cast finds the shaft wall
    assert measured >= 1.2 - 1e-6


@pytest.mark.parametrize("layout", range(4))
def test_socket_of_every_layout_passes_every_check_and_the_sweep(layout):
    cfg = next(c for c in _poempel(SAMPLE) if c.groove_layout == layout)
    result = build.build_config(cfg, ["socket"])
    part = result.parts["socket"]
    assert part.passed
    clicks = [c for c in part.checks if c.name.startswith("click_")]
    assert len(clicks) == len(GROOVE_LAYOUTS_MM[layout])
    assert all(abs(c.value - c.limit) <= 0.1 for c in clicks)
    overhang = next(c for c in part.checks if c.name == "max_overhang")
    assert overhang.value <= 45.0 + 1e-3


def test_parts_json_for_the_sample(tmp_path):
    for cfg in _poempel(SAMPLE):
        doc = build.parts_json(build.build_config(cfg, ["plug"]))
        assert doc["config"] == encode(cfg)
        d = doc["decoded"]
        assert (d["holder_roll"], d["plug_tilt"], d["socket_yaw"], d["socket_tilt"], d["grid_x"], d["grid_y"]) == \
            (cfg.holder_roll, cfg.plug_tilt, cfg.socket_yaw, cfg.socket_tilt, cfg.grid_x, cfg.grid_y)
        grooves = doc["snap_fit"]["grooves"]
        assert len(grooves) == len(cfg.groove_depths_mm) and sum(g["target"] for g in grooves) == 1
        assert doc["parts"]["plug"]["checks_passed"]
        assert doc["parts"]["plug"]["print_settings"]["supports"] == "none"


def test_power_plug_configuration_has_no_snap_parts():
    cfg = next(decode(c) for c in SAMPLE if decode(c).is_power_plug)
    with pytest.raises(ValueError, match="does not belong to the powerplug task"):
        build.resolve_parts(["plug"], cfg)


# The checks catch bad parts ------------------------------------------------------------------------
def _ctx(m, material=PLA, name="test_part"):
    return checks.PartContext(name, m, material)


def _by_name(results):
    return {r.name: r for r in results}


def test_overhang_is_caught():
    mushroom = Manifold.cylinder(10.0, 2.0, 2.0, 64) + Manifold.cylinder(2.0, 6.0, 6.0, 64).translate((0, 0, 10))
    r = _by_name(checks.run_part_checks(_ctx(mushroom)))
    assert not r["max_overhang"].passed and r["max_overhang"].value == pytest.approx(90.0)
    chamfer = Manifold.cylinder(10.0, 2.0, 2.0, 64) + Manifold.cylinder(4.0, 2.0, 6.0, 64).translate((0, 0, 10))
    assert _by_name(checks.run_part_checks(_ctx(chamfer)))["max_overhang"].passed     # a 45° cone passes


def test_thin_wall_is_caught():
    tube = CrossSection([[(2.0, 0.0), (2.5, 0.0), (2.5, 10.0), (2.0, 10.0)]]).revolve(64)   # 0.5 mm wall
    r = _by_name(checks.run_part_checks(_ctx(tube, TPU_95A)))
    assert not r["min_wall_measured"].passed
    assert r["min_wall_measured"].value == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(checks.CheckError, match=r"min_wall_measured = 0\.49"):
        checks.require("tube", r.values())


def test_two_bodies_bed_and_float_are_caught():
    two = Manifold.cube((5, 5, 5)) + Manifold.cube((5, 5, 5)).translate((10, 0, 0))
    assert not _by_name(checks.run_part_checks(_ctx(two)))["single_body"].passed
    big = Manifold.cube((230.0, 10.0, 10.0))
    assert not _by_name(checks.run_part_checks(_ctx(big)))["fits_bed"].passed
    floating = Manifold.cube((5, 5, 5)).translate((0, 0, 1))
    assert not _by_name(checks.run_part_checks(_ctx(floating)))["on_bed"].passed


def test_mesh_validity_on_a_broken_mesh():
    mesh = trimesh.creation.box((1, 1, 1))
    broken = trimesh.Trimesh(mesh.vertices, mesh.faces[:-1], process=False)
    r = _by_name(checks.check_mesh_validity(Manifold.cube((1, 1, 1)), broken))
    assert not r["watertight"].passed


def test_registry_adds_checks_and_a_failure_blocks_the_build(tmp_path, monkeypatch):
    calls = []

    def extra(ctx):
        calls.append(ctx.name)
        return checks.CheckResult("cad2_fit", True, value=0.1, limit=0.2, unit="mm")

    monkeypatch.setattr(checks, "_REGISTRY", {k: list(v) for k, v in checks._REGISTRY.items()})
    checks.register("test_part", extra)
    checks.register("test_part", extra)                              # twice: no effect
    r = checks.run_part_checks(_ctx(Manifold.cube((5, 5, 5))))
    assert [x.name for x in r].count("cad2_fit") == 1 and calls == ["test_part"]

    checks.register("plug", lambda ctx: checks.CheckResult("always_fails", False, detail="injected"))
    with pytest.raises(checks.CheckError, match="plug failed its checks: always_fails: injected"):
        build.build_config(decode("3A0077"), OURS)


# Determinism and atomic writes -------------------------------------------------------------------
def test_exports_are_byte_deterministic(tmp_path):
    cfg = decode("3A0077")
    a, b = build.build_config(cfg, OURS).files(), build.build_config(cfg, OURS).files()
    assert a.keys() == b.keys() and all(a[k] == b[k] for k in a)
    stl = a["plug.stl"]
    assert stl[:8] == b"POEMPEL " and not stl.startswith(b"solid")
    n_tri = int(np.frombuffer(stl[80:84], dtype="<u4")[0])
    assert len(stl) == 84 + 50 * n_tri
    # independent of the triangle order and vertex numbering of the mesh
    mesh = checks.to_trimesh(build.build_part("plug", cfg).manifold)
    rng = np.random.default_rng(0)
    faces = np.roll(mesh.faces[rng.permutation(len(mesh.faces))], 1, axis=1)
    perm = rng.permutation(len(mesh.vertices))
    inv = np.argsort(perm)
    shuffled = trimesh.Trimesh(mesh.vertices[perm], inv[faces], process=False)
    header = build.stl_header("plug", cfg, build.stiffness_level(3).material)
    assert export.stl_bytes(shuffled, header) == stl
    loaded = trimesh.load(trimesh.util.wrap_as_stream(stl), file_type="stl")
    assert loaded.is_watertight and loaded.volume == pytest.approx(mesh.volume, rel=1e-5)
    json.loads(a["parts.json"]) and json.loads(a["insertion_profile.json"])


def test_write_build_layout(tmp_path):
    paths = build.write_build(build.build_config(decode("3a0077"), OURS), tmp_path)
    names = sorted(p.name for p in paths)
    assert names == ["assembly.md", "insertion_profile.json", "parts.json", "plug.stl", "socket.stl"]
    assert all(p.parent == tmp_path / "3A0077" for p in paths)
    prof = json.loads((tmp_path / "3A0077" / "insertion_profile.json").read_text())
    assert [g["found_depth_m"] for g in prof["grooves"]] == pytest.approx([0.005, 0.0075, 0.010, 0.0125], abs=1e-5)
    assert prof["grooves"][2]["target"] and prof["insertion_force_n"] > 0


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "part.stl"
    target.write_bytes(b"old complete file")

    def fail(*args, **kwargs):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="simulated"):
        export.write_bytes_atomic(target, b"new" * 1000)
    assert target.read_bytes() == b"old complete file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part.stl"]   # no temporary file left
    monkeypatch.undo()

    real_fdopen = os.fdopen

    class Breaks:
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, data):
            self.f.write(data[: len(data) // 2])
            raise OSError("write failed halfway (simulated)")

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: Breaks(real_fdopen(fd, mode)))
    with pytest.raises(OSError, match="halfway"):
        export.write_bytes_atomic(tmp_path / "new.stl", b"x" * 1000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part.stl"]


def _tree(root):
    return {str(p.relative_to(root)): p.read_text() for p in sorted(root.rglob("*")) if p.is_file()}


def test_replace_tree_swaps_a_folder_and_puts_the_old_one_back_when_the_swap_fails(tmp_path, monkeypatch):
    dest, new = tmp_path / "scene", tmp_path / ".scene.tmp"
    for root, files in ((dest, {"scene.xml": "old", "assets/a.stl": "old a", "assets/gone.stl": "x"}),
                        (new, {"scene.xml": "new", "assets/a.stl": "new a"})):
        for name, text in files.items():
            (root / name).parent.mkdir(parents=True, exist_ok=True)
            (root / name).write_text(text)
    real = os.replace
    calls = []

    def second_fails(a, b):
        calls.append(b)
        if len(calls) == 2:
            raise OSError("interrupted (simulated)")
        real(a, b)

    monkeypatch.setattr(os, "replace", second_fails)
    with pytest.raises(OSError, match="simulated"):
        export.replace_tree(new, dest)
    monkeypatch.undo()
    assert _tree(dest) == {"scene.xml": "old", "assets/a.stl": "old a", "assets/gone.stl": "x"}
    assert sorted(p.name for p in tmp_path.iterdir()) == [".scene.tmp", "scene"]
    export.replace_tree(new, dest)
    assert _tree(dest) == {"scene.xml": "new", "assets/a.stl": "new a"}
    assert [p.name for p in tmp_path.iterdir()] == ["scene"]
    (tmp_path / "f.new").write_text("file")
    (tmp_path / "f").write_text("old file")
    export.replace_tree(tmp_path / "f.new", tmp_path / "f")
    assert (tmp_path / "f").read_text() == "file" and sorted(p.name for p in tmp_path.iterdir()) == ["f", "scene"]
