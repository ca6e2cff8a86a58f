"""Power-plug task, CAD side: the analytic contact-spring model, the parts and CAD-1's checks."""
import math

import numpy as np
import pytest

from poempel_cad import contact_spring as cs, powerplug as pp
from poempel_cad.config import decode
from poempel_cad.powerplug_params import EuroplugParams, SocketInsertParams


def test_analytic_force_rises_strictly_within_real_socket_range():
    f = [cs.insertion_force_n(i) for i in range(cs.N_LEVELS)]
    assert all(b > a for a, b in zip(f, f[1:]))
    assert 9.0 <= f[0] <= 11.0 and 50.0 <= f[-1] <= 60.0
    # the rounded lengths stay within 3 % of the geometric targets
    targets = cs.FORCE_MIN_N * (cs.FORCE_MAX_N / cs.FORCE_MIN_N) ** (np.arange(16) / 15)
    assert np.allclose(f, targets, rtol=0.03)
    assert all(cs.spring_strain(i) <= cs.ALLOWABLE_STRAIN for i in range(16))
    assert all(cs.withdrawal_force_n(i) < cs.insertion_force_n(i) for i in range(16))


def test_cantilever_formula_closed_form():
    # P = E b h^3 y / (4 L^3): doubling h gives 8x, doubling L gives 1/8
    p = cs.cantilever_force_n(2e9, 3e-3, 1e-3, 10e-3, 0.2e-3)
    assert p == pytest.approx(2e9 * 3e-3 * 1e-9 * 0.2e-3 / (4 * 1e-6))
    assert cs.cantilever_force_n(2e9, 3e-3, 2e-3, 10e-3, 0.2e-3) == pytest.approx(8 * p)
    assert cs.cantilever_force_n(2e9, 3e-3, 1e-3, 20e-3, 0.2e-3) == pytest.approx(p / 8)
    w = cs.insertion_force_n(0)
    t = math.tan(math.radians(30.0))
    assert w == pytest.approx(4 * cs.contact_force_n(0) * (0.35 + t) / (1 - 0.35 * t))


def test_force_depth_curve_peaks_at_the_crest():
    d = np.linspace(0, 19, 19001)
    f = cs.force_depth_n(15, d)
    assert np.nanmax(f) == pytest.approx(cs.insertion_force_n(15), rel=5e-3)
    assert d[np.nanargmax(f)] == pytest.approx(cs.peak_depth_mm(), abs=2e-3)
    assert f[-1] == pytest.approx(cs.drag_force_n(15))


def test_resistance_level_errors():
    with pytest.raises(ValueError, match="resistance level 16 is out of range"):
        cs.resistance_level(16)
    with pytest.raises(ValueError, match="POEMPEL setup"):
        pp.parts_for(decode("3A0077"))
    assert decode("F30077").resistance_level == 15


def test_europlug_dimensions():
    p = EuroplugParams()
    m = pp.europlug(p)
    lo, hi = np.array(m.bounding_box()[:3]), np.array(m.bounding_box()[3:])
    assert hi[2] - pp.plug_face_z_mm(p) == pytest.approx(19.0, abs=1e-6)      # pin length
    assert hi[0] - lo[0] == pytest.approx(35.3, abs=0.05)                     # body width
    assert hi[1] - lo[1] == pytest.approx(13.7, abs=0.05)                     # body thickness
    # pins: a slice through the tip section holds two Ø4.0 discs 19 mm apart
    sl = m.slice(pp.plug_face_z_mm(p) + 15.0)
    area = sl.area()
    assert area == pytest.approx(2 * math.pi * 2.0 ** 2, rel=0.01)
    bb = sl.bounds()
    assert bb[2] - bb[0] == pytest.approx(19.0 + 4.0, abs=0.01)


def test_socket_insert_dimensions():
    s = SocketInsertParams()
    m = pp.socket_insert(7, s)
    h = m.bounding_box()[5]
    assert h - pp.floor_z_mm(s) == pytest.approx(17.5)
    # the recess is Ø39 (slice just above the floor: annulus Ø46/Ø39)
    ring = m.slice(pp.floor_z_mm(s) + 5.0).area()
    assert ring == pytest.approx(math.pi / 4 * (46.0 ** 2 - 39.0 ** 2), rel=0.005)


@pytest.mark.parametrize("code", ["030077", "F30077"])
def test_power_plug_parts_pass_checks(code):
    cfg = decode(code)
    out = pp.check_parts(cfg)          # raises CheckError on any failure
    assert set(out) == set(pp.PART_NAMES)
    sock = {r.name: r for r in out["powerplug_socket"]}
    assert sock["seated_pin_interference"].passed and sock["seated_body_clearance"].passed
    assert sock["min_wall_measured"].value >= 1.0 - 1e-6


def test_levels_differ_only_in_slot_depth():
    a, b = pp.socket_insert(0), pp.socket_insert(15)
    assert a.bounding_box() == pytest.approx(b.bounding_box())
    assert a.volume() < b.volume()          # longer slots (level 0) remove more material


def test_frames():
    cfg = decode("030077")
    T_B_S = pp.socket_frame(cfg)
    assert T_B_S[:3, 2] == pytest.approx([0, 0, 1], abs=1e-9)               # tilt 0: recess opens up
    T_F_P = pp.plug_frame_in_flange(cfg)
    assert T_F_P[:3, 2] == pytest.approx([0, 0, 1], abs=1e-9)               # tilt 0: pins along the flange axis


def test_cad_command_exports_the_power_plug_parts(tmp_path):
    """`poempel cad` on a power-plug string writes its parts, parts.json and assembly steps."""
    import json

    from click.testing import CliRunner

    from poempel_cad.contact_spring import insertion_force_n
    from poempel_sim.cli import main

    result = CliRunner().invoke(main, ["cad", "F30077", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    out = tmp_path / "F30077"
    doc = json.loads((out / "parts.json").read_text())
    assert set(doc["parts"]) == {"powerplug", "powerplug_socket", "powerplug_holder",
                                 "powerplug_holder_adapter", "powerplug_socket_holder"}
    assert all(p["checks_passed"] for p in doc["parts"].values())
    assert doc["contact_springs"]["insertion_force_n"] == round(insertion_force_n(15), 3)
    assert "snap_fit" not in doc
    assert "resistance level F" in (out / "assembly.md").read_text()


def test_encode_command_builds_power_plug_strings():
    from click.testing import CliRunner

    from poempel_cad.config import decode
    from poempel_sim.cli import main

    out = CliRunner().invoke(main, ["encode", "--power-plug", "C", "--yaw", "90", "--x", "3"])
    assert out.exit_code == 0, out.output
    cfg = decode(out.output.strip())
    assert cfg.is_power_plug and cfg.resistance_level == 12 and cfg.socket_yaw == 1 and cfg.grid_x == 3
    bad = CliRunner().invoke(main, ["encode", "--power-plug", "G"])
    assert bad.exit_code != 0 and len(bad.output.strip().splitlines()) == 1 and "--power-plug" in bad.output
