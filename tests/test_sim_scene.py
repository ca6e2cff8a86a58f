"""The scene of a configuration: it compiles and steps without warnings (or is refused in one line),
the exported folder loads from anywhere, the hull cache is hit, and the CLI commands behave."""
from __future__ import annotations


import mujoco
import numpy as np
import pytest
from click.testing import CliRunner

from poempel_cad import assembly as A
from poempel_cad.config import DEFAULT_CONFIG, decode
from poempel_sim import scene as S
from poempel_sim.cli import main as cli_main
from poempel_sim.cli_sim import COMMANDS
from poempel_sim.scene_export import export_scene, hull_faces

HEX = "0123456789ABCDEF"
# Sixteen configurations that together use every value of every digit (S = 2 and 7 are invalid for
# their groove layouts and refused in one line by design; S = 3 is the power-plug task, simulated).
SAMPLE = [f"{HEX[i]}{HEX[(i * 5) % 16]}{HEX[(i * 3) % 16]}{HEX[(i * 7) % 16]}{HEX[i]}{HEX[(i * 11 + 3) % 16]}"
          for i in range(16)]


def test_sample_uses_every_digit_value():
    for pos in range(6):
        assert {c[pos] for c in SAMPLE} == set(HEX)


def _step_clean(model: mujoco.MjModel, seconds: float = 0.01) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    from poempel_sim.control import CartesianImpedance
    ctl = CartesianImpedance(model, S.TCP_SITE)
    mujoco.mj_forward(model, data)
    ctl.reset(data)
    info_pos = data.site(S.TCP_SITE).xpos.copy()
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, data.site(S.TCP_SITE).xmat)
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step1(model, data)
        ctl.compute(data, info_pos, quat)
        mujoco.mj_step2(model, data)
    assert not data.warning.number.any(), f"MuJoCo warnings {data.warning.number}"
    assert np.isfinite(data.qpos).all()
    return data


def test_sample_compiles_and_steps_or_is_refused_in_one_line(capsys):
    refused = {}
    for code in SAMPLE:
        try:
            build = S.build_scene(code, visual=False)
        except ValueError as e:
            msg = str(e)
            assert "\n" not in msg and msg, code
            refused[code] = msg
            continue
        model = S.compile_scene(build)
        data = _step_clean(model)
        # home is the pre-insertion pose
        np.testing.assert_allclose(data.site(S.TCP_SITE).xpos, build.info.pre_insertion_pos_m, atol=1e-4)
    with capsys.disabled():
        print(f"\n[scene sample] {len(SAMPLE) - len(refused)} of {len(SAMPLE)} compiled and stepped; "
              f"{len(refused)} refused:")
        for code, msg in refused.items():
            print(f"  {code}: {msg}")
    # every refusal names the configuration or the bad digit, and exactly the strings the encoding
    # rejects are refused: every valid configuration of the sample builds, compiles and steps
    for code, msg in refused.items():
        assert code in msg or "digit" in msg
    assert set(refused) == {code for code in SAMPLE if not _decodes(code)}


def _decodes(code: str) -> bool:
    from poempel_cad.config import decode
    try:
        decode(code)
    except ValueError:
        return False
    return True


def test_default_scene_names_and_frames():
    build = S.build_scene(DEFAULT_CONFIG, visual=False)
    model = S.compile_scene(build)
    for name in ("plug", "plug_holder", "socket", "socket_holder", "grid", "flange", "link0"):
        model.body(name)
    for name in (S.TCP_SITE, "plug_tip", "socket_top", "flange", "base"):
        model.site(name)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    cfg = decode(DEFAULT_CONFIG)
    np.testing.assert_allclose(data.site("socket_top").xpos, A.socket_frame(cfg)[:3, 3], atol=1e-9)
    # plug tip 30 mm out of the socket along its axis, plug axis on the socket axis
    tip = data.site("plug_tip").xpos
    info = build.info
    assert info.depth_of(tip) == pytest.approx(-S.PRE_INSERTION_TIP_GAP_M, abs=1e-6)
    z_plug = data.site(S.TCP_SITE).xmat.reshape(3, 3)[:, 2]
    np.testing.assert_allclose(z_plug, info.insertion_axis, atol=1e-6)
    # the seated pose of the flange agrees with assembly.seated_flange_pose
    T = A.seated_flange_pose(cfg, info.target_depth_m) @ A.plug_frame_in_flange(cfg)
    np.testing.assert_allclose(info.target_seated_pos_m, T[:3, 3], atol=1e-12)
    # visual and collision classes of the menagerie style
    for g in range(model.ngeom):
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 and model.geom_group[g] != 4:
            assert model.geom_group[g] in (2,), model.geom(g).name
    assert build.n_collision_pieces["socket"] > 100


def test_export_loads_from_another_cwd(tmp_path, monkeypatch):
    res = export_scene(DEFAULT_CONFIG, tmp_path / "out", "exact", progress=False)
    assert res.scene_xml.is_file()
    stls = list((res.path / "assets").glob("*.stl"))
    assert len(stls) == res.n_meshes and any(p.name.startswith("socket_wall_") for p in stls)
    assert any(p.name == "socket_visual.stl" for p in stls)
    xml = res.scene_xml.read_text()
    assert 'meshdir="assets"' in xml and str(tmp_path) not in xml
    other = tmp_path / "elsewhere"
    other.mkdir()
    monkeypatch.chdir(other)
    model = mujoco.MjModel.from_xml_path(str(res.scene_xml))
    _step_clean(model)
    # no temporary folders are left behind
    assert [p.name for p in (tmp_path / "out").iterdir()] == [DEFAULT_CONFIG]


def test_hull_faces_close_a_sector_prism():
    from poempel_sim import exact_pieces as ep
    v = ep.sector_prism(-1e-3, 0.0, 2.5e-3, 2.5e-3, 4e-3, 0.0, 0.2)
    f = hull_faces(v)
    # a closed, outward-wound hexahedron: 12 triangles, positive volume
    assert f.shape == (12, 3)
    vol = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
    assert vol > 0


def test_coacd_cache_is_hit_on_second_build(tmp_path, capsys):
    """The coacd path (``decomposer="coacd"``) with a coarse threshold, cached in a fresh folder."""
    pytest.importorskip("coacd")
    kw = dict(visual=False, cache_dir=tmp_path / "cache", coacd_threshold=0.3)
    first = S.build_scene(DEFAULT_CONFIG, "coacd", **kw)
    assert first.coacd_cache_hits and not any(first.coacd_cache_hits.values())
    second = S.build_scene(DEFAULT_CONFIG, "coacd", **kw)
    assert all(second.coacd_cache_hits.values())
    assert second.n_collision_pieces == first.n_collision_pieces
    S.compile_scene(second)


def test_bad_configuration_is_one_line():
    with pytest.raises(ValueError, match=r"^digit 2 'G' is invalid") as e:
        S.build_scene("3G0077")
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="decomposer"):
        S.build_scene(DEFAULT_CONFIG, "vhacd")


def test_unreachable_configuration_names_the_limit():
    # socket in the far corner, horizontal, opening away from the robot: beyond the arm's reach
    code = "3A03FF"
    with pytest.raises(ValueError) as e:
        S.build_scene(code, visual=False)
    msg = str(e.value)
    assert "\n" not in msg and code in msg
    assert "limit" in msg or "workspace" in msg or "collides" in msg


# CLI --------------------------------------------------------------------------------------------
def test_cli_help_of_every_command():
    runner = CliRunner()
    for cmd in COMMANDS:
        r = runner.invoke(cli_main, [cmd.name, "--help"])
        assert r.exit_code == 0, r.output
        assert "CONFIG" in r.output


def test_cli_scene_writes_a_folder(tmp_path):
    r = CliRunner().invoke(cli_main, ["scene", DEFAULT_CONFIG, "--out", str(tmp_path), "--decomposer", "exact",
                                      "--quiet"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / DEFAULT_CONFIG / "scene.xml").is_file()
    assert "wrote" in r.output


def test_cli_errors_are_one_line(tmp_path):
    r = CliRunner().invoke(cli_main, ["scene", "XYZ", "--out", str(tmp_path)])
    assert r.exit_code == 1
    assert r.output.strip().count("\n") == 0 and r.output.startswith("Error:")
    assert "Traceback" not in r.output


def test_cli_view_without_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = CliRunner().invoke(cli_main, ["view", DEFAULT_CONFIG])
    assert r.exit_code == 1
    assert r.output.strip().count("\n") == 0 and "display" in r.output
    assert "Traceback" not in r.output


def test_second_export_hits_the_caches(tmp_path):
    """A second export into the same folder finds the identical scene by its manifest and rewrites
    nothing; a rebuild elsewhere takes every CAD mesh from the disk cache; a changed file is rebuilt."""
    from poempel_sim import scene_export as X
    cache = tmp_path / "cache"
    first = X.export_scene(DEFAULT_CONFIG, tmp_path / "a", "exact", progress=False, cache_dir=cache)
    assert not first.unchanged and first.visual_cache_hits and not all(first.visual_cache_hits.values())
    man = X.read_manifest(first.path)
    assert man["input_key"] == X.input_key(DEFAULT_CONFIG, "exact") and "scene.xml" in man["files"]
    mtime = first.scene_xml.stat().st_mtime_ns
    second = X.export_scene(DEFAULT_CONFIG, tmp_path / "a", "exact", progress=False, cache_dir=cache)
    assert second.unchanged and second.scene_xml.stat().st_mtime_ns == mtime
    assert second.n_meshes == first.n_meshes and second.n_collision_pieces == first.n_collision_pieces
    other = X.export_scene(DEFAULT_CONFIG, tmp_path / "b", "exact", progress=False, cache_dir=cache)
    assert not other.unchanged and all(other.visual_cache_hits.values())
    assert (other.path / "scene.xml").read_bytes() == first.scene_xml.read_bytes()
    (first.path / "scene.xml").write_text("<mujoco/>")
    again = X.export_scene(DEFAULT_CONFIG, tmp_path / "a", "exact", progress=False, cache_dir=cache)
    assert not again.unchanged and "<mujoco/>" != again.scene_xml.read_text()


@pytest.mark.parametrize("code", ["030077", "F30077"])
def test_power_plug_scene_compiles_without_warnings(code):
    """The power-plug task (S = 3): socket insert with contact springs, Europlug on the plug holder."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        build = S.build_scene(code, "exact", visual=False)
        model = S.compile_scene(build)
    assert build.task == "powerplug" and len(S.spring_joints(build)) == 4
    for name in ("plug_tcp", "plug_tip", "socket_top", "powerplug_socket_face", "powerplug_plug_face"):
        model.site(name)
    data = _step_clean(model, 0.05)
    info = build.info
    np.testing.assert_allclose(data.site(S.TCP_SITE).xpos, info.pre_insertion_pos_m, atol=1e-4)
    # the seated pose is the socket frame origin (plug face on the recess floor); plug z along the pins
    np.testing.assert_allclose(info.target_seated_pos_m, info.socket_pos_m)
    assert info.groove_depths_m == (0.0,) and info.target_groove == 0 and info.tip_from_tcp_m == pytest.approx(0.019)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, info.tcp_quat)
    np.testing.assert_allclose(R.reshape(3, 3)[:, 2], info.insertion_axis, atol=1e-9)


def test_horizontal_insertion_clears_the_grid_plates():
    """Socket horizontal along +y, plug held at 90° (the position experiment's holders): the plug
    holder's fan reaches its spot-face radius below the plug axis, which is the socket holder's bore
    height above the plate, so the clearance at the pre-insertion pose is exactly their difference."""
    import mujoco
    from poempel_cad.params import PlugHolderParams, SocketHolderParams
    code = "3A3777"
    model = S.compile_scene(S.build_scene(code, visual=False))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    fan = model.geom("plug_holder_fan").id
    plates = [g for g in range(model.ngeom) if model.geom(g).name.startswith("grid_plate")]
    clearance_m = min(mujoco.mj_geomDistance(model, data, fan, g, 0.2, None) for g in plates)
    expected_m = (SocketHolderParams().fan_center_height_mm - PlugHolderParams().fan_face_radius_mm) * 1e-3
    assert clearance_m == pytest.approx(expected_m, abs=1e-4)


def test_operator_target_uses_the_scene_tool_orientation():
    """A horizontal setup turns the tool about the plug axis (``tool_turn``); the operator's target
    must command that orientation, not the assembly's, or its first move swings the wrist around."""
    from poempel_sim.experiments.geometry import assembly_socket_target
    for code in ("3A3777", DEFAULT_CONFIG, "3A1577"):
        info = S.scene_info(code)
        tg = assembly_socket_target(code)
        q, r = np.asarray(tg.quat), np.asarray(info.tcp_quat)
        assert min(np.abs(q - r).max(), np.abs(q + r).max()) < 1e-12, code
        np.testing.assert_allclose(tg.entry_m, info.socket_pos_m, atol=1e-12)
    assert S.tool_turn(S.as_config("3A3777"), 0.0) != 0.0   # the case the check is about
