"""Properties of the assembly frames (poempel_cad.assembly)."""
import itertools

import numpy as np
import pytest

from poempel_cad import assembly as asm
from poempel_cad.config import DEFAULT_CONFIG, Config, decode
from poempel_cad import plug as plug_part
from poempel_cad.params import BracketParams, FootParams, GridParams, PlugParams

CONFIGS = [Config(socket_yaw=y, socket_tilt=t, holder_roll=r, plug_tilt=p, grid_x=x, grid_y=g)
           for (y, t, r, p), (x, g) in zip(itertools.product(range(4), repeat=4),
                                           itertools.cycle([(0, 0), (7, 7), (15, 3), (2, 15)]))]


def assert_rigid(T):
    assert T.shape == (4, 4)
    R = T[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("cfg", CONFIGS[::7])
def test_all_frames_are_rigid(cfg):
    for T in (asm.robot_base_from_grid(), asm.socket_frame(cfg), asm.plug_frame_in_flange(cfg),
              asm.plug_tip_in_flange(cfg), asm.seated_flange_pose(cfg, 0.0075)):
        assert_rigid(T)


def test_grid_centre_is_half_a_metre_in_front_of_the_robot():
    grid = GridParams()
    centre = (asm.robot_base_from_grid() @ np.array([7.5 * grid.pitch_mm * 1e-3] * 2 + [0, 1]))[:3]
    np.testing.assert_allclose(centre, [0.5, 0.0, 0.020], atol=1e-12)


def test_bracket_height_matches_feet_and_plate():
    assert BracketParams().grid_origin_in_base_mm[2] * 1e-3 == pytest.approx(
        asm.plate_top_height_m(GridParams(), FootParams()))


def test_grid_positions_step_by_the_pitch():
    pitch_m = GridParams().pitch_mm * 1e-3
    p0 = asm.grid_position_m(Config(grid_x=3, grid_y=5))
    np.testing.assert_allclose(asm.grid_position_m(Config(grid_x=4, grid_y=5)) - p0, [pitch_m, 0, 0])
    np.testing.assert_allclose(asm.grid_position_m(Config(grid_x=3, grid_y=6)) - p0, [0, pitch_m, 0])
    np.testing.assert_allclose(asm.grid_position_m(Config(grid_x=0, grid_y=0)),
                               np.array(BracketParams().grid_origin_in_base_mm) * 1e-3)


@pytest.mark.parametrize("cfg", CONFIGS)
def test_socket_axis_tilt_and_azimuth(cfg):
    a = asm.axis(asm.socket_frame(cfg))
    assert np.degrees(np.arccos(np.clip(a[2], -1, 1))) == pytest.approx(cfg.socket_tilt_deg)
    if cfg.socket_tilt:
        azimuth = np.degrees(np.arctan2(a[1], a[0])) % 360.0
        assert azimuth == pytest.approx(cfg.socket_yaw_deg, abs=1e-9)


def test_default_socket_is_vertical_above_its_position():
    cfg = decode(DEFAULT_CONFIG)
    T = asm.socket_frame(cfg)
    pos = asm.grid_position_m(cfg)
    np.testing.assert_allclose(T[:2, 3], pos[:2], atol=1e-12)
    assert T[2, 3] - pos[2] == pytest.approx(0.102)  # 46 + 40 + 16 mm above the plate top


@pytest.mark.parametrize("cfg", CONFIGS[::5])
def test_plug_axis_tilt_and_roll(cfg):
    T = asm.plug_frame_in_flange(cfg)
    a = asm.axis(T)
    assert np.degrees(np.arccos(a[2])) == pytest.approx(cfg.plug_tilt_deg)
    if cfg.plug_tilt:
        assert np.degrees(np.arctan2(a[1], a[0])) % 360 == pytest.approx(cfg.holder_roll_deg, abs=1e-9)
    tip = asm.plug_tip_in_flange(cfg)
    np.testing.assert_allclose(tip[:3, 3] - T[:3, 3], (plug_part.tip_z_mm(PlugParams()) - plug_part.crest_z_mm(PlugParams())) * 1e-3 * a,
                               atol=1e-12)


def test_default_plug_offsets_along_the_flange_axis():
    cfg = decode(DEFAULT_CONFIG)
    np.testing.assert_allclose(asm.plug_frame_in_flange(cfg)[:3, 3], [0, 0, 0.063], atol=1e-12)
    np.testing.assert_allclose(asm.plug_tip_in_flange(cfg)[:3, 3], [0, 0, 0.0645464], atol=1e-7)


@pytest.mark.parametrize("cfg", CONFIGS[::3])
@pytest.mark.parametrize("depth_m", [0.0, 0.0075, 0.0145])
def test_seated_pose_puts_the_ridge_on_the_socket_axis_at_depth(cfg, depth_m):
    T_B_S = asm.socket_frame(cfg)
    T_B_P = asm.seated_flange_pose(cfg, depth_m) @ asm.plug_frame_in_flange(cfg)
    p_S = (asm.invert(T_B_S) @ T_B_P)[:3, 3]
    np.testing.assert_allclose(p_S, [0, 0, -depth_m], atol=1e-12)
    np.testing.assert_allclose(asm.axis(T_B_P), -asm.axis(T_B_S), atol=1e-12)


def test_default_seated_flange_points_down_over_the_socket():
    cfg = decode(DEFAULT_CONFIG)
    T = asm.seated_flange_pose(cfg, cfg.target_depth_mm * 1e-3)
    np.testing.assert_allclose(asm.axis(T), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(T[:2, 3], [0.5 - 0.012, -0.012], atol=1e-12)


def test_plug_part_and_frame_agree_with_the_plug_datums():
    cfg = decode("3A9B2C")
    p = PlugParams()
    T_part = asm.plug_part_in_flange(cfg)
    crest = T_part @ np.array([0, 0, plug_part.crest_z_mm(p) * 1e-3, 1])
    np.testing.assert_allclose(asm.plug_frame_in_flange(cfg)[:3, 3], crest[:3], atol=1e-12)
    np.testing.assert_allclose(asm.axis(T_part), asm.axis(asm.plug_frame_in_flange(cfg)), atol=1e-12)


def test_inverse_and_rotations():
    T = asm.rot_z(30) @ asm.translation(1, 2, 3) @ asm.rot_y(40) @ asm.rot_x(-20)
    np.testing.assert_allclose(T @ asm.invert(T), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(asm.rot_y(90)[:3, 2], [1, 0, 0], atol=1e-12)


def test_assembly_steps_name_the_configuration():
    cfg = decode("3A9B2C")
    text = "\n".join(asm.assembly_steps(cfg))
    assert "column 2, row C" in text and "3A9B2C" in text
    assert "tilt bore 3 (90° from vertical)" in text
    assert "roll mark 2 (180°)" in text and "tilt bore 1 (30° from the flange axis)" in text
    assert "yaw mark 2" in text
