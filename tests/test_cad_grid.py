"""Grid plates, bracket and feet."""
import numpy as np
import pytest

from poempel_cad import fits, grid
from poempel_cad.params import GridParams


@pytest.fixture(scope="module")
def plate00():
    return grid.plate(0, 0)


def test_plate_is_valid_and_fits_the_bed(plate00):
    g = GridParams()
    assert plate00.status().name == "NoError"
    assert len(plate00.decompose()) == 1
    n = g.positions_per_plate
    assert plate00.genus() == 5 * n * n + 4      # 5 holes per position and 4 foot holes
    lo, hi = np.array(plate00.bounding_box()[:3]), np.array(plate00.bounding_box()[3:])
    assert np.all(hi - lo <= [220, 220, 250])
    assert (hi - lo)[2] == pytest.approx(g.plate_thickness_mm)


def test_plates_tile_the_16_by_16_grid():
    g = GridParams()
    assert grid.N_PLATES_PER_AXIS * g.positions_per_plate == 16
    assert grid.plate_origin_in_grid_mm(1, 1) == (8 * g.pitch_mm, 8 * g.pitch_mm, -g.plate_thickness_mm)


def test_joined_plates_do_not_overlap_and_have_normal_clearance():
    r = fits.plate_joint_fit()
    assert r.overlap_at_pose == 0.0 and r.passed


def test_labels_differ_between_plates():
    g = GridParams()
    a = grid.labels_section(g, 0, 0)
    b = grid.labels_section(g, 1, 1)
    assert a.area() != pytest.approx(b.area())


def test_yaw_dowel_fits_every_key_hole():
    for yaw in range(4):
        assert fits.holder_on_grid_fit(yaw).passed


def test_bracket_tongues_fit_the_near_plates():
    g = GridParams()
    br = grid.bracket().translate(grid.bracket_origin_in_grid_mm())
    for py in range(2):
        ox, oy, oz = grid.plate_origin_in_grid_mm(0, py)
        section = grid.plate_section(g).translate((ox, oy))
        bs = grid.bracket().slice(0.5 * g.plate_thickness_mm).translate(grid.bracket_origin_in_grid_mm()[:2])
        assert (section ^ bs).area() < 1e-6
    assert br.status().name == "NoError"


def test_foot_is_a_closed_solid_of_revolution():
    f = grid.foot()
    assert f.status().name == "NoError" and f.genus() == 0
    assert f.bounding_box()[5] == pytest.approx(19.0)


def test_plates_sharing_their_body_are_the_plates_built_alone():
    """The four plates share one label-free body (``grid.plate_body``); a plate built after the
    others is the mesh it would be if it had extruded its own, to the vertex."""
    grid.plate(0, 0).num_tri()
    shared = grid.plate(1, 1).to_mesh()
    grid.plate_body.cache_clear()
    alone = grid.plate(1, 1).to_mesh()
    assert np.array_equal(shared.vert_properties, alone.vert_properties)
    assert np.array_equal(shared.tri_verts, alone.tri_verts)
    assert grid.plate_body(GridParams()) is grid.plate_body(GridParams())  # equal params, one body
