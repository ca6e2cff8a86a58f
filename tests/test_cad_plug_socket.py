"""Plug and socket geometry against closed-form values, the revolved profiles, and the insertion sweep."""
import math

import numpy as np
import pytest

from poempel_cad import plug as plug_mod
from poempel_cad import socket as socket_mod
from poempel_cad.config import GROOVE_LAYOUTS_MM
from poempel_cad.geom import d_area_mm2, ngon_area_factor, radius_at
from poempel_cad.params import PlugParams, SocketParams
from poempel_cad.stiffness import N_LEVELS, insertion_force_n, stiffness_level
from poempel_cad.sweep import DEPTH_TOL_MM, insertion_sweep

P, S = PlugParams(), SocketParams()
N = P.circular_segments
NGON = ngon_area_factor(N)


def frustum(h, r0, r1):
    return math.pi * h * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0


def plug_volume_by_hand(level):
    """The ideal plug, written out feature by feature from the parameters (not from the profile code)."""
    r_s, r_r, r_c = P.shaft_d_mm / 2, P.ridge_d_mm / 2, P.collar_d_mm / 2
    u = r_r - r_s
    l_ret, l_lead = u / math.tan(math.radians(P.return_angle_deg)), u / math.tan(math.radians(P.lead_angle_deg))
    shaft_len = P.crest_to_collar_mm + P.ridge_land_mm / 2 + l_lead + P.tip_length_mm
    v = d_area_mm2(P.stem_d_mm, P.stem_flat_mm) * P.stem_height_mm
    v += math.pi * r_c ** 2 * P.collar_height_mm
    v += math.pi * r_s ** 2 * shaft_len                                  # shaft cylinder, collar to tip
    v += frustum(l_ret, r_s, r_r) + frustum(l_lead, r_r, r_s) - math.pi * r_s ** 2 * (l_ret + l_lead)
    v += math.pi * (r_r ** 2 - r_s ** 2) * P.ridge_land_mm
    height = P.stem_height_mm + P.collar_height_mm + shaft_len
    return v - math.pi * (stiffness_level(level).bore_d_mm / 2) ** 2 * height, height


@pytest.mark.parametrize("level", [0, 7, 8, 15])
def test_plug_volume_and_bbox_closed_form(level):
    m = plug_mod.plug(level)
    expected, height = plug_volume_by_hand(level)
    assert plug_mod.nominal_volume_mm3(P, level) == pytest.approx(expected, rel=1e-12)
    # the n-gons circumscribe the nominal circles: volume within the n-gon area factor
    assert expected < m.volume() < expected * NGON
    assert m.volume() == pytest.approx(expected, rel=2e-3)
    lo, hi = np.array(m.bounding_box()[:3]), np.array(m.bounding_box()[3:])
    assert lo[2] == pytest.approx(0.0, abs=1e-6) and hi[2] == pytest.approx(height, abs=1e-6)
    assert hi[1] == pytest.approx(P.stem_flat_mm, abs=1e-6)            # the D-flat at +y
    assert m.genus() == 1 and len(m.decompose()) == 1                   # one body, one through-bore


def test_revolved_features_match_pappus_exactly():
    """A revolved feature alone is the n-gon factor times its Pappus volume (to the 2-D kernel's
    fixed-point precision, ~1e-8 mm)."""
    level = 3
    body = plug_mod.body(P)
    outer = plug_mod.outer_profile_zr_mm(P)
    z0 = P.stem_height_mm - 0.5
    pappus = frustum(P.stem_height_mm - z0, outer[0, 1], outer[0, 1]) + sum(
        frustum(z1 - za, ra, r1) for (za, ra), (z1, r1) in zip(outer[:-1], outer[1:]))
    assert body.volume() == pytest.approx(NGON * pappus, rel=1e-6)
    bore = stiffness_level(level).bore_d_mm / 2
    cutter = plug_mod.bore_cutter(P, 2 * bore)
    assert cutter.volume() == pytest.approx(NGON * math.pi * bore ** 2 * (plug_mod.tip_z_mm(P) + 1.0), rel=1e-6)


@pytest.mark.parametrize("layout", range(4))
def test_socket_volume_closed_form(layout):
    depths = GROOVE_LAYOUTS_MM[layout]
    m = socket_mod.socket(depths)
    r_b, r_g, r_o = S.bore_d_mm / 2, S.groove_d_mm / 2, S.outer_d_mm / 2
    fl = r_g - r_b                                                       # 45° flanks: axial = radial
    groove = math.pi * (r_g ** 2 - r_b ** 2) * S.groove_land_mm + 2 * (frustum(fl, r_b, r_g) - math.pi * r_b ** 2 * fl)
    entrance_depth = S.entrance_d_mm / 2 - r_b
    solid = (d_area_mm2(S.base_d_mm, S.base_flat_mm) * S.base_height_mm
             + math.pi * r_o ** 2 * (S.height_mm - S.base_height_mm - S.top_chamfer_mm)
             + frustum(S.top_chamfer_mm, r_o, r_o - S.top_chamfer_mm))
    hole = (math.pi * r_b ** 2 * (S.height_mm - entrance_depth) + frustum(entrance_depth, r_b, S.entrance_d_mm / 2)
            + len(depths) * groove)
    expected = solid - hole
    assert socket_mod.nominal_volume_mm3(S, depths) == pytest.approx(expected, rel=1e-12)
    assert m.volume() == pytest.approx(expected, rel=2e-3)
    assert m.bounding_box()[5] == pytest.approx(S.height_mm)
    assert m.genus() == 1 and len(m.decompose()) == 1


def test_profiles_describe_the_meshes():
    """The r(z) polylines given to the simulator are the surfaces of the mesh (slice radii)."""
    level, depths = 5, GROOVE_LAYOUTS_MM[3]
    prof = plug_mod.revolved_profile(P, level)
    m = plug_mod.plug(level)
    for z in (prof.datums_mm["crest_z"], prof.datums_mm["crest_z"] - 3.0, prof.datums_mm["tip_z"] - 0.3):
        polys = m.slice(z).to_polygons()
        radii = sorted((np.linalg.norm(np.asarray(p), axis=1) for p in polys), key=lambda r: r.max())
        inner, outer = radii[0], radii[-1]               # contour vertices: on the n-gon, some on chords
        for contour, zr in ((outer, prof.outer_zr_mm), (inner, prof.inner_zr_mm)):
            nominal = float(radius_at(zr, z))
            assert contour.max() == pytest.approx(nominal / math.cos(math.pi / N), rel=1e-6)
            assert contour.min() >= nominal - 1e-6
    sprof = socket_mod.revolved_profile(S, depths)
    sm = socket_mod.socket(depths)
    for k, g in enumerate(depths):
        z = sprof.datums_mm[f"groove_{k + 1}_z"]
        inner = min((np.linalg.norm(np.asarray(p), axis=1) for p in sm.slice(z).to_polygons()), key=np.max)
        assert inner.max() == pytest.approx(S.groove_d_mm / 2 / math.cos(math.pi / N), rel=1e-6)
        assert inner.min() >= S.groove_d_mm / 2 - 1e-6
        assert float(radius_at(sprof.inner_zr_mm, z)) == pytest.approx(S.groove_d_mm / 2)


def test_groove_land_gives_a_symmetric_free_interval():
    a, b = socket_mod.groove_land_mm(S, P)
    assert a + b == pytest.approx(S.groove_land_mm)
    # closed form for 45° groove flanks: play = (land - ridge land + shallow + deep) / 2, where the
    # crest corner limits the shallow side (clear = (D_g - D_r)/2) and the 30° lead flank the deep one
    clear, squeeze = 0.5 * (S.groove_d_mm - P.ridge_d_mm), 0.5 * (P.ridge_d_mm - S.bore_d_mm)
    deep = 0.5 * (S.groove_d_mm - S.bore_d_mm) - squeeze / math.tan(math.radians(P.lead_angle_deg))
    assert S.groove_flank_angle_deg == 45.0 and P.return_angle_deg == 45.0 and deep < clear
    expected = 0.5 * (S.groove_land_mm - P.ridge_land_mm + clear + deep)   # 0.425 - 0.075·√3 mm
    assert socket_mod.free_play_mm(S, P) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("layout", range(4))
def test_sweep_finds_each_groove_depth(layout):
    depths = GROOVE_LAYOUTS_MM[layout]
    res = insertion_sweep(3, depths)
    assert res.passed
    assert not res.extra_zero_intervals_mm
    assert len(res.grooves) == len(depths)
    play = socket_mod.free_play_mm(S, P)
    for g, d in zip(res.grooves, depths):
        assert abs(g.found_depth_mm - d) <= DEPTH_TOL_MM
        assert g.found_depth_mm == pytest.approx(d, abs=0.01)            # the land is centred exactly
        assert g.zero_interval_mm[1] - g.zero_interval_mm[0] == pytest.approx(2 * play, abs=0.01)
        assert g.overlap_at_depth_mm3 == 0.0
        assert g.peak_radial_overlap_before_mm == pytest.approx((P.ridge_d_mm - S.bore_d_mm) / 2, abs=1e-9)
        assert g.reachable
    d = res.to_dict(target_groove=0)
    assert len(d["profile"]["depth_m"]) == len(res.depths_mm)
    assert d["grooves"][0]["target"] and d["grooves"][0]["depth_m"] == pytest.approx(depths[0] * 1e-3)


def test_sweep_reports_an_unreachable_groove():
    short = PlugParams(crest_to_collar_mm=12.0)
    res = insertion_sweep(3, GROOVE_LAYOUTS_MM[3], p=short)
    assert not res.passed
    assert [g.reachable for g in res.grooves] == [True, True, True, False]


def test_sweep_detects_a_misplaced_groove():
    """A socket whose grooves are not where the layout says fails the sweep (here: ridge too large to
    relax, so no zero-interference interval at all)."""
    fat = PlugParams(ridge_d_mm=5.6)
    with pytest.raises(ValueError, match="must exceed the ridge crest"):
        insertion_sweep(3, GROOVE_LAYOUTS_MM[0], p=fat)


def test_analytic_force_rises_strictly_and_spans_the_range():
    forces = [insertion_force_n(lv) for lv in range(N_LEVELS)]
    assert all(b > a for a, b in zip(forces, forces[1:]))
    assert forces[0] <= 5.0 and forces[-1] >= 40.0


def test_every_level_keeps_the_tpu_wall():
    for lv in range(N_LEVELS):
        assert plug_mod.min_wall_analytic_mm(P, lv) >= stiffness_level(lv).material.min_wall_mm - 1e-9


def test_invalid_parameters_raise_one_line_errors():
    with pytest.raises(ValueError, match=r"return_angle_deg = 60.0 must lie in \(0, 45\]"):
        plug_mod.plug(3, PlugParams(return_angle_deg=60.0))
    with pytest.raises(ValueError, match="grooves at depths 5.0 and 6.0 mm overlap"):
        socket_mod.socket((5.0, 6.0))
    with pytest.raises(ValueError, match="reaches into the entrance chamfer"):
        socket_mod.socket((1.0,))
