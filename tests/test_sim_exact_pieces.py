"""Exact convex collision pieces: they follow the CAD profile, leave the bore free, and compile."""
import math

import mujoco
import numpy as np
import pytest

from poempel_cad.config import Config
from poempel_cad.params import PlugParams, SocketParams
from poempel_sim import exact_pieces as ep
from poempel_sim import snapfit_physics as sp

CFG = Config(groove_layout=3, target_groove=3)


def test_socket_pieces_are_sector_prisms_one_ring_per_profile_segment():
    prof = ep.socket_profile(CFG)
    pieces = ep.socket_pieces(CFG, n_sectors=32)
    assert len(pieces) == 32 * len(prof.segments)
    assert all(p.shape == (8, 3) for p in pieces)
    z_lo, z_hi = prof.z_range_m
    assert z_hi == pytest.approx(0.0) and z_lo == pytest.approx(-SocketParams().height_mm * 1e-3)
    # the free radius is the bore between grooves and the groove diameter at each groove depth
    for d in CFG.groove_depths_mm:
        assert prof.radius_m(np.array([-d * 1e-3]))[0] == pytest.approx(0.5 * SocketParams().groove_d_mm * 1e-3)
    assert prof.radius_m(np.array([-2.0e-3]))[0] == pytest.approx(0.5 * SocketParams().bore_d_mm * 1e-3)


def test_exact_pieces_do_not_intrude_into_the_bore():
    prof = ep.socket_profile(CFG)
    intrusion = ep.bore_intrusion_m(ep.socket_pieces(CFG), prof)
    assert intrusion <= 0.02e-3
    assert intrusion < 1e-9   # inner vertices on the circumscribed radius: chords are tangent


def test_bore_intrusion_detects_chords_with_vertices_on_the_circle():
    prof = ep.socket_profile(CFG)
    n = 16
    pieces = [ep.sector_prism(z0, z1, r0, r1, 4e-3, (k - 0.5) * 2 * math.pi / n, (k + 0.5) * 2 * math.pi / n)
              for z0, z1, r0, r1 in prof.segments for k in range(n)]
    # chord sag r (1 - cos(pi/n)) at the largest free radius: the top of the 45° entrance chamfer,
    # where the highest ray (half a z step, dz/2, below the top face) sees r_top - dz/2
    dz = 0.05e-3
    r_top = 0.5 * SocketParams().entrance_d_mm * 1e-3
    assert max(max(s[2], s[3]) for s in prof.segments) == pytest.approx(r_top, rel=1e-12)
    expected = (r_top - 0.5 * dz) * (1 - math.cos(math.pi / n))
    assert ep.bore_intrusion_m(pieces, prof, dz_m=dz) == pytest.approx(expected, rel=1e-9)


def test_latch_pad_has_the_ridge_section():
    p = PlugParams()
    pad = ep.latch_pad(p, half_width_m=0.2e-3)
    assert pad[:, 0].max() == pytest.approx(0.5 * p.ridge_d_mm * 1e-3)
    sec = ep.latch_section(p)
    # lead flank (crest corner -> tip-side base) at the lead angle from the axis
    (r0, z0), (r1, z1) = sec[4], sec[5]
    assert math.degrees(math.atan2(r0 - r1, z1 - z0)) == pytest.approx(p.lead_angle_deg)
    (r0, z0), (r1, z1) = sec[2], sec[3]
    assert math.degrees(math.atan2(r1 - r0, z1 - z0)) == pytest.approx(p.return_angle_deg)
    # erosion moves every face in by the margin
    er = ep.latch_pad(p, half_width_m=0.2e-3, erode_m=20e-6)
    assert er[:, 0].max() == pytest.approx(pad[:, 0].max() - 20e-6)
    assert er[:, 1].max() == pytest.approx(0.2e-3 - 20e-6)


def test_halfspaces_of_a_cube():
    cube = np.array([(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    A, b = ep.halfspaces(cube)
    assert len(A) == 6
    assert np.all(cube @ A.T <= b + 1e-12)


def _scene():
    spec = mujoco.MjSpec()
    sp.configure_options(spec)
    holder = spec.worldbody.add_body(name="holder", pos=[0, 0, 0.1])
    sp.add_socket(spec.worldbody, CFG, spec=spec, prefix="s/", pos=[0, 0, 0.05])
    h = sp.add_plug(holder, CFG, spec=spec, prefix="p/")
    return spec, h


def test_add_socket_and_add_plug_compile_with_names():
    spec, h = _scene()
    m = spec.compile()
    assert m.geom("s/socket_wall_0_0").type == mujoco.mjtGeom.mjGEOM_MESH
    d0 = mujoco.MjData(m)
    mujoco.mj_forward(m, d0)   # the sites sit at the origins they were placed at (socket top face, crest)
    np.testing.assert_allclose(d0.site("s/socket_top").xpos, [0, 0, 0.05], atol=1e-12)
    np.testing.assert_allclose(d0.site("p/plug_crest").xpos, [0, 0, 0.1], atol=1e-12)
    assert m.geom("p/plug_shaft").type == mujoco.mjtGeom.mjGEOM_CYLINDER
    for b, j in zip(h.latch_bodies, h.latch_joints):
        assert m.joint(j).type == mujoco.mjtJoint.mjJNT_SLIDE
        assert m.body(b).id == m.joint(j).bodyid[0]
    assert len(h.latch_joints) == sp.N_LATCHES
    d = mujoco.MjData(m)
    for _ in range(20):
        mujoco.mj_step(m, d)
    assert not any(w.number for w in d.warning)


def test_a_second_socket_needs_its_own_prefix():
    spec, _ = _scene()
    with pytest.raises(ValueError, match="repeated name"):
        sp.add_socket(spec.worldbody, CFG, spec=spec, prefix="s/", pos=[0.1, 0, 0.05])
    sp.add_socket(spec.worldbody, CFG, spec=spec, prefix="s2/", pos=[0.1, 0, 0.05])
    spec.compile()


def test_merged_pieces_cover_the_same_bore_with_fewer_pieces():
    """add_socket's pieces: one ring per convex run of the profile (land + flanks + chamfer, groove
    bottoms), 16 sectors: no intrusion into the bore, and every piece is convex with all its vertices
    on its hull (so the hull MuJoCo collides is the piece itself)."""
    prof = ep.socket_profile(CFG)
    runs = ep.convex_runs(prof)
    assert sum(len(r) for r in runs) == len(prof.segments) and len(runs) < len(prof.segments)
    for run in runs:
        slopes = [(r1 - r0) / (z1 - z0) for z0, z1, r0, r1 in run]
        assert slopes == sorted(slopes)
    pieces = ep.socket_pieces(CFG, n_sectors=sp.SOCKET_SECTORS, merge_convex=True)
    assert len(pieces) == sp.SOCKET_SECTORS * len(runs)
    assert ep.bore_intrusion_m(pieces, prof) < 1e-9
    for p in pieces[:: sp.SOCKET_SECTORS]:
        A, b = ep.halfspaces(p)
        assert np.all(p @ A.T - b <= 1e-12)                       # convex: every vertex inside
        on_hull = np.isclose(p @ A.T - b, 0.0, atol=1e-12).any(axis=1)
        assert on_hull.all()
