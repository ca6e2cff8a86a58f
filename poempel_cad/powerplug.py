"""Geometry of the power-plug task: the Europlug, its flange holder, the type F socket insert with its
pin contact springs, and the insert's grid holder (manifold3d, mm).

One pure function per feature; :func:`europlug` and :func:`socket_insert` combine them. Parameters
come from :mod:`poempel_cad.powerplug_params`, the resistance level's leaf length from
:mod:`poempel_cad.contact_spring`. The holders are CAD-2's feature functions with the power-plug
dimensions (:func:`plug_holder_body`, :func:`socket_holder`).

Print frames (the frames of the exported STLs, see :mod:`poempel_cad.powerplug_params`):

* plug: stem bottom at z = 0, pins up along +z at x = ±pitch/2, D-flat on +y. The **plug frame** of the
  simulator is the plug face centre (where the pins leave the body), z along the pins:
  :func:`plug_origin_in_part_mm`.
* socket insert: base bottom at z = 0, recess opening up, pin holes at x = ±pitch/2, D-flat on +y. The
  **socket frame** of the simulator is the centre of the recess floor (the insert face the plug face
  lands on), z out of the recess: :func:`socket_origin_in_part_mm`.

:func:`parts_for` returns every part of a power-plug configuration, the adapter a part registry needs.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from manifold3d import CrossSection, Manifold, OpType

from . import assembly, checks, contact_spring, plug_holder
from . import socket_holder as _socket_holder
from .config import Config
from .geom import CUTTER_OVERLAP_MM, d_shape, revolve_profile
from .materials import PLA, Material
from .params import PlugHolderParams, PlugParams, SocketHolderParams, SocketParams
from .powerplug_params import EuroplugParams, PowerplugHolderParams, SocketInsertParams

CONE_RISE = 1.01
"""Rise per unit of radius of the 45° transitions (1 % steeper than 45° so they pass the overhang
limit with margin against rounding)."""
HOLDER_MATERIAL: Material = PLA
PLUG_MATERIAL: Material = contact_spring.PLUG_MATERIAL
INSERT_MATERIAL: Material = contact_spring.SPRING_MATERIAL


# ------------------------------------------------------------------------------------------------
# Europlug
# ------------------------------------------------------------------------------------------------
def body_outline(p: EuroplugParams = EuroplugParams()) -> CrossSection:
    """The Europlug's section: a 35.3 × 13.7 mm hexagon with 45° ends, centred, wide along x."""
    w, t = 0.5 * p.body_width_mm, 0.5 * p.body_thickness_mm
    return CrossSection([[(w, 0.0), (w - t, t), (-(w - t), t), (-w, 0.0), (-(w - t), -t), (w - t, -t)]])


def stem_section(p: EuroplugParams = EuroplugParams()) -> CrossSection:
    """The keyed D stem's section (flat on +y), the POEMPEL plug's."""
    return d_shape(p.stem_d_mm, p.stem_flat_mm, p.circular_segments)


def loft_height_mm(p: EuroplugParams = EuroplugParams()) -> float:
    """Height of the loft from the stem to the body: the largest horizontal step between the two
    sections (over all directions) plus the margin, so no loft face is steeper than 45°."""
    a = np.linspace(0.0, 2 * math.pi, 720, endpoint=False)
    dirs = np.c_[np.cos(a), np.sin(a)]
    hexv = np.asarray(body_outline(p).to_polygons()[0])
    dv = np.asarray(stem_section(p).to_polygons()[0])
    step = (hexv @ dirs.T).max(axis=0) - (dv @ dirs.T).max(axis=0)
    return float(step.max()) * CONE_RISE + p.loft_margin_mm


def plug_face_z_mm(p: EuroplugParams = EuroplugParams()) -> float:
    """Height of the plug face (where the pins leave the body) in the plug's print frame."""
    return p.stem_height_mm + loft_height_mm(p) + p.body_length_mm


def pin_profile_rz_mm(p: EuroplugParams = EuroplugParams()) -> np.ndarray:
    """(r, z) section of one pin, z from the plug face (overlapping into the body), mm: the Ø3.8
    sleeve, a 45° step to the Ø4.0 tip, the 45° tip chamfer."""
    rs, rt = 0.5 * p.sleeve_d_mm, 0.5 * p.pin_d_mm
    L, c = p.pin_length_mm, p.tip_chamfer_mm
    z_step = p.sleeve_length_mm
    return np.array([(0.0, -CUTTER_OVERLAP_MM), (rs, -CUTTER_OVERLAP_MM), (rs, z_step - (rt - rs)),
                     (rt, z_step), (rt, L - c), (rt - c, L), (0.0, L)])


def pins(p: EuroplugParams = EuroplugParams()) -> Manifold:
    """Both pins, standing on the plug face."""
    pin = revolve_profile(pin_profile_rz_mm(p), p.circular_segments)
    z = plug_face_z_mm(p)
    return Manifold.batch_boolean([pin.translate((sx * 0.5 * p.pin_pitch_mm, 0.0, z)) for sx in (-1, 1)],
                                  OpType.Add)


def plug_body(p: EuroplugParams = EuroplugParams()) -> Manifold:
    """Stem, then one convex hull over the stem's D section, the body section at the loft height and
    the body section at the plug face: the 45° loft and the prismatic body in one piece (no pins)."""
    stem = Manifold.extrude(stem_section(p), p.stem_height_mm + CUTTER_OVERLAP_MM)
    z0 = p.stem_height_mm
    z1 = z0 + loft_height_mm(p)
    dv = np.asarray(stem_section(p).to_polygons()[0])
    hexv = np.asarray(body_outline(p).to_polygons()[0])
    pts = np.vstack([np.c_[dv, np.full(len(dv), z0)], np.c_[hexv, np.full(len(hexv), z1)],
                     np.c_[hexv, np.full(len(hexv), z1 + p.body_length_mm)]])
    return stem + Manifold.hull_points(pts.tolist())


def europlug(p: EuroplugParams = EuroplugParams()) -> Manifold:
    """The printed Europlug in its print frame."""
    return plug_body(p) + pins(p)


def plug_origin_in_part_mm(p: EuroplugParams = EuroplugParams()) -> np.ndarray:
    """4 × 4 pose of the plug frame (plug face centre, z along the pins) in the plug's print frame, mm."""
    T = np.eye(4)
    T[2, 3] = plug_face_z_mm(p)
    return T


# ------------------------------------------------------------------------------------------------
# Socket insert
# ------------------------------------------------------------------------------------------------
def _max_free_length_mm() -> float:
    return max(r.free_length_mm for r in contact_spring.RESISTANCE_TABLE)


def slot_extent_mm(s: SocketInsertParams = SocketInsertParams()) -> tuple[float, float]:
    """Half-width (x, about the hole axis) and outer reach (y, from the hole axis) of a leaf's slot."""
    r_face = 0.5 * s.pin_hole_d_mm + s.spring_face_offset_mm
    return (0.5 * s.spring_width_mm + s.slot_side_gap_mm,
            r_face + s.spring_thickness_mm + s.slot_back_gap_mm)


def cone_top_z_mm(s: SocketInsertParams = SocketInsertParams()) -> float:
    """Height where the 45° cone over the D base reaches the body's outer radius."""
    return s.base_height_mm + CONE_RISE * (0.5 * s.outer_d_mm - cone_start_r_mm(s))


def cone_start_r_mm(s: SocketInsertParams = SocketInsertParams()) -> float:
    """Radius of the cone where it meets the base top: inside the D-flat, so it does not overhang it."""
    return s.base_flat_mm - 0.1


def floor_z_mm(s: SocketInsertParams = SocketInsertParams()) -> float:
    """Height of the recess floor (the insert face) in the insert's print frame.

    The deepest slot (the longest leaf of any level) must keep ``floor_below_slot_mm`` of wall to the
    cone, so the insert has the same outside for every level."""
    hx, hy = slot_extent_mm(s)
    r_slot = math.hypot(0.5 * s.pin_pitch_mm + hx, hy) + s.floor_below_slot_mm
    z_root = s.base_height_mm + CONE_RISE * max(0.0, r_slot - cone_start_r_mm(s))
    return z_root + s.bump_depth_mm + _max_free_length_mm()


def insert_height_mm(s: SocketInsertParams = SocketInsertParams()) -> float:
    return floor_z_mm(s) + s.recess_depth_mm


def insert_outer(s: SocketInsertParams = SocketInsertParams()) -> Manifold:
    """D base, 45° cone and round body, solid."""
    base = Manifold.extrude(d_shape(s.base_d_mm, s.base_flat_mm, s.circular_segments),
                            s.base_height_mm + CUTTER_OVERLAP_MM)
    R, H = 0.5 * s.outer_d_mm, insert_height_mm(s)
    rz = [(0.0, s.base_height_mm), (cone_start_r_mm(s), s.base_height_mm), (R, cone_top_z_mm(s)), (R, H), (0.0, H)]
    return base + revolve_profile(np.array(rz), s.circular_segments)


def recess_cutter(s: SocketInsertParams = SocketInsertParams()) -> Manifold:
    """The Ø39 × 17.5 recess with its 45° rim chamfer."""
    r, c = 0.5 * s.recess_d_mm, s.recess_chamfer_mm
    zf, H = floor_z_mm(s), insert_height_mm(s)
    rz = [(0.0, zf), (r, zf), (r, H - c), (r + c + CUTTER_OVERLAP_MM, H + CUTTER_OVERLAP_MM),
          (0.0, H + CUTTER_OVERLAP_MM)]
    return revolve_profile(np.array(rz), s.circular_segments)


def pin_hole_cutter(s: SocketInsertParams = SocketInsertParams()) -> Manifold:
    """One pin hole about the z axis, from its bottom to above the recess floor (entrance chamfer)."""
    r, c = 0.5 * s.pin_hole_d_mm, s.pin_hole_chamfer_mm
    zf = floor_z_mm(s)
    rz = [(0.0, zf - s.pin_hole_depth_mm), (r, zf - s.pin_hole_depth_mm), (r, zf - c),
          (r + c + CUTTER_OVERLAP_MM, zf + CUTTER_OVERLAP_MM), (0.0, zf + CUTTER_OVERLAP_MM)]
    return revolve_profile(np.array(rz), s.circular_segments)


def bump_heights_mm(s: SocketInsertParams = SocketInsertParams(), p: EuroplugParams = EuroplugParams()) -> dict:
    """Depths below the recess floor of a bump's features and its crest radius, mm: ``flank_top``,
    ``crest_top``, ``crest_bottom``, ``bottom``, ``crest_r`` (from the hole axis), ``face_r``."""
    face_r = 0.5 * s.pin_hole_d_mm + s.spring_face_offset_mm
    crest_r = 0.5 * p.pin_d_mm - s.interference_mm
    h = face_r - crest_r
    crest_top = s.bump_depth_mm - 0.5 * s.bump_land_mm
    crest_bottom = s.bump_depth_mm + 0.5 * s.bump_land_mm
    return {"flank_top": crest_top - h / math.tan(math.radians(s.lead_angle_deg)), "crest_top": crest_top,
            "crest_bottom": crest_bottom, "bottom": crest_bottom + h / math.tan(math.radians(s.return_angle_deg)),
            "crest_r": crest_r, "face_r": face_r}


def leaf_top_depth_mm(s: SocketInsertParams = SocketInsertParams(), p: EuroplugParams = EuroplugParams()) -> float:
    """Depth of a leaf's free top below the recess floor."""
    return bump_heights_mm(s, p)["flank_top"] - s.spring_top_gap_mm


def slot_cutter(s: SocketInsertParams, level: int) -> Manifold:
    """The slots of one pin hole (hole axis = z axis), both sides, down to the leaf roots."""
    hx, hy = slot_extent_mm(s)
    zf = floor_z_mm(s)
    z_root = zf - s.bump_depth_mm - contact_spring.resistance_level(level).free_length_mm
    height = zf + CUTTER_OVERLAP_MM - z_root
    box = Manifold.cube((2 * hx, 2 * hy, height)).translate((-hx, -hy, z_root))
    return box


def leaf(s: SocketInsertParams, level: int, side: int, p: EuroplugParams = EuroplugParams()) -> Manifold:
    """One leaf spring with its contact bump (hole axis = z axis), on side ``side`` = +1 (+y) or −1."""
    zf = floor_z_mm(s)
    z_root = zf - s.bump_depth_mm - contact_spring.resistance_level(level).free_length_mm
    z_top = zf - leaf_top_depth_mm(s, p)
    b = bump_heights_mm(s, p)
    fr, h = b["face_r"], s.spring_thickness_mm
    plate = Manifold.cube((s.spring_width_mm, h, z_top - z_root + CUTTER_OVERLAP_MM)).translate(
        (-0.5 * s.spring_width_mm, fr, z_root - CUTTER_OVERLAP_MM))
    # bump section in (y, z), extruded along x
    sec = [(fr + CUTTER_OVERLAP_MM, zf - b["flank_top"]), (fr, zf - b["flank_top"]),
           (b["crest_r"], zf - b["crest_top"]), (b["crest_r"], zf - b["crest_bottom"]),
           (fr, zf - b["bottom"]), (fr + CUTTER_OVERLAP_MM, zf - b["bottom"])]
    cs = CrossSection([sec[::-1]]) if CrossSection([sec]).area() < 0 else CrossSection([sec])
    bump = Manifold.extrude(cs, s.spring_width_mm)          # (y, z, x) → place: x = w − b/2
    T = np.array([[0.0, 0.0, 1.0, -0.5 * s.spring_width_mm], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    bump = bump.transform(T)
    m = plate + bump
    return m if side > 0 else m.mirror((0.0, 1.0, 0.0))


def pin_positions_mm(s: SocketInsertParams = SocketInsertParams()) -> list[tuple[float, float]]:
    return [(-0.5 * s.pin_pitch_mm, 0.0), (0.5 * s.pin_pitch_mm, 0.0)]


def socket_insert(level: int, s: SocketInsertParams = SocketInsertParams(),
                  p: EuroplugParams = EuroplugParams()) -> Manifold:
    """The type F socket insert of resistance ``level`` in its print frame."""
    contact_spring.validate(s)
    cut = [recess_cutter(s)]
    add = []
    for x, y in pin_positions_mm(s):
        cut += [pin_hole_cutter(s).translate((x, y, 0.0)), slot_cutter(s, level).translate((x, y, 0.0))]
        add += [leaf(s, level, side, p).translate((x, y, 0.0)) for side in range(-1, 2, 2)]
    body = insert_outer(s) - Manifold.batch_boolean(cut, OpType.Add)
    return body + Manifold.batch_boolean(add, OpType.Add)


def socket_origin_in_part_mm(s: SocketInsertParams = SocketInsertParams()) -> np.ndarray:
    """4 × 4 pose of the socket frame (recess floor centre, z out of the recess) in the insert's print
    frame, mm."""
    T = np.eye(4)
    T[2, 3] = floor_z_mm(s)
    return T


def seated_plug_in_insert_mm(p: EuroplugParams = EuroplugParams(),
                             s: SocketInsertParams = SocketInsertParams(), depth_mm: float | None = None) -> np.ndarray:
    """4 × 4 pose of the plug's print frame in the insert's print frame with the pin tips ``depth_mm``
    below the recess floor (default: seated, the plug face on the floor), pins on the holes."""
    d = p.pin_length_mm if depth_mm is None else depth_mm
    T = np.diag([1.0, -1.0, -1.0, 1.0])                   # plug z = −socket z, pins stay on x
    T[2, 3] = floor_z_mm(s) + (p.pin_length_mm - d) + plug_face_z_mm(p)
    return T


# ------------------------------------------------------------------------------------------------
# Holders (CAD-2's features with the power-plug dimensions)
# ------------------------------------------------------------------------------------------------
def stem_plug_params(p: EuroplugParams = EuroplugParams()) -> PlugParams:
    """PlugParams carrying the Europlug's stem, for CAD-2's pocket and frame functions."""
    return replace(PlugParams(), stem_d_mm=p.stem_d_mm, stem_flat_mm=p.stem_flat_mm, stem_height_mm=p.stem_height_mm)


def base_socket_params(s: SocketInsertParams = SocketInsertParams()) -> SocketParams:
    """SocketParams carrying the insert's D base, for CAD-2's pocket and frame functions."""
    return replace(SocketParams(), base_d_mm=s.base_d_mm, base_flat_mm=s.base_flat_mm, base_height_mm=s.base_height_mm)


def socket_holder_params(hp: PowerplugHolderParams = PowerplugHolderParams()) -> SocketHolderParams:
    return replace(SocketHolderParams(), fan_center_height_mm=hp.socket_fan_center_height_mm)


def plug_holder_body(p: EuroplugParams = EuroplugParams(), h: PlugHolderParams = PlugHolderParams()) -> Manifold:
    """The flange holder body (CAD-2's, pockets for the Europlug's stem)."""
    return plug_holder.body(h, stem_plug_params(p))


def plug_holder_adapter(h: PlugHolderParams = PlugHolderParams()) -> Manifold:
    """The ISO 9409-1-31.5-4-M5 flange adapter (CAD-2's)."""
    return plug_holder.adapter(h)


def socket_holder(s: SocketInsertParams = SocketInsertParams(),
                  hp: PowerplugHolderParams = PowerplugHolderParams()) -> Manifold:
    """The grid holder of the insert: CAD-2's socket holder (M4 insert + yaw dowel on a grid position,
    four D pockets at 0/30/60/90°) with the fan centre raised for the Ø46 insert."""
    return _socket_holder.holder(socket_holder_params(hp), base_socket_params(s))


# ------------------------------------------------------------------------------------------------
# Frames in the robot (SI, m)
# ------------------------------------------------------------------------------------------------
def socket_frame(cfg: Config, s: SocketInsertParams = SocketInsertParams(),
                 hp: PowerplugHolderParams = PowerplugHolderParams()) -> np.ndarray:
    """``T_B_S``: the power-plug socket frame (recess floor centre, z out of the recess) in the robot
    base frame, m; pin line along the socket frame's x."""
    T_B_H = assembly.socket_holder_frame(cfg)
    T_H_part = assembly.socket_part_in_holder(cfg, socket_holder_params(hp), base_socket_params(s))
    return T_B_H @ T_H_part @ assembly.translation(0.0, 0.0, floor_z_mm(s) * 1e-3)


def plug_frame_in_flange(cfg: Config, p: EuroplugParams = EuroplugParams(),
                         h: PlugHolderParams = PlugHolderParams()) -> np.ndarray:
    """``T_F_P``: the power-plug frame (plug face centre, z along the pins) in the flange frame, m;
    pin line along the plug frame's x."""
    return assembly.plug_part_in_flange(cfg, h, stem_plug_params(p)) @ assembly.translation(
        0.0, 0.0, plug_face_z_mm(p) * 1e-3)


def assembly_steps(cfg: Config) -> list[str]:
    """Assembly steps of a power-plug configuration: the grid and holders as for POEMPEL, then the
    Europlug and the type F insert in place of the plug and socket."""
    poempel_steps = assembly.assembly_steps(cfg.replace(task="poempel", stiffness_level=0))
    grid_and_holders = [s for s in poempel_steps if "socket with the groove layout" not in s
                        and "plug of stiffness level" not in s and not s.startswith("Check:")]
    level = cfg.resistance_level
    return grid_and_holders + [
        f"Push the type F socket insert of resistance level {level:X} (powerplug_socket.stl) into the "
        f"socket holder's tilt bore {cfg.socket_tilt} ({cfg.socket_tilt_deg:g}° from vertical), its D-flat "
        "towards the higher tilt marks.",
        f"Push the Europlug (powerplug.stl) into the plug holder's tilt bore {cfg.plug_tilt} "
        f"({cfg.plug_tilt_deg:g}° from the flange axis), its D-flat towards the higher tilt marks.",
        f"Check: the setup now reads {cfg.code} (P S H O X Y; S = 3 is the power-plug task).",
        f"Task: insert the plug to full pin depth ({contact_spring.insertion_force_n(level):.1f} N "
        "plug-in force at this resistance level).",
    ]


# ------------------------------------------------------------------------------------------------
# Parts of a configuration and their checks
# ------------------------------------------------------------------------------------------------
PRINT_SETTINGS = {
    "powerplug": {"nozzle_mm": 0.4, "layer_height_mm": 0.15, "infill_pct": 100, "supports": False,
                  "orientation": "as exported: stem on the bed, pins up"},
    "powerplug_socket": {"nozzle_mm": 0.4, "layer_height_mm": 0.1, "infill_pct": 100, "supports": False,
                         "orientation": "as exported: D base on the bed, recess up; leaves print upright",
                         "note": "solid leaves: 100 % infill, ≥ 3 perimeters; layer 0.1 mm holds the leaf length"},
    "powerplug_holder": {"nozzle_mm": 0.4, "layer_height_mm": 0.2, "infill_pct": 40, "supports": False,
                         "orientation": "as exported: bottom face on the bed"},
    "powerplug_holder_adapter": {"nozzle_mm": 0.4, "layer_height_mm": 0.2, "infill_pct": 40, "supports": False,
                                 "orientation": "as exported: flange face on the bed"},
    "powerplug_socket_holder": {"nozzle_mm": 0.4, "layer_height_mm": 0.2, "infill_pct": 40, "supports": False,
                                "orientation": "as exported: base on the bed"},
}
"""Print settings per part name (what ``parts.json`` should record)."""

PART_NAMES = tuple(PRINT_SETTINGS)


def parts_for(cfg: Config) -> dict[str, tuple[Manifold, Material, dict]]:
    """Every part of a power-plug configuration: name → (Manifold in print frame, material, print
    settings). Only the socket insert depends on the configuration (its resistance level); the
    holders' roll, tilt and yaw are set at assembly (H and O digits)."""
    if not cfg.is_power_plug:
        raise ValueError(f"configuration {cfg.code} is a POEMPEL setup, not the power-plug task (S digit 3)")
    level = cfg.resistance_level
    return {
        "powerplug": (europlug(), PLUG_MATERIAL, PRINT_SETTINGS["powerplug"]),
        "powerplug_socket": (socket_insert(level), INSERT_MATERIAL,
                             {**PRINT_SETTINGS["powerplug_socket"], "resistance_level": f"{level:X}",
                              "insertion_force_n": round(contact_spring.insertion_force_n(level), 3)}),
        "powerplug_holder": (plug_holder_body(), HOLDER_MATERIAL, PRINT_SETTINGS["powerplug_holder"]),
        "powerplug_holder_adapter": (plug_holder_adapter(), HOLDER_MATERIAL,
                                     PRINT_SETTINGS["powerplug_holder_adapter"]),
        "powerplug_socket_holder": (socket_holder(), HOLDER_MATERIAL, PRINT_SETTINGS["powerplug_socket_holder"]),
    }


def seated_fit_check(ctx: checks.PartContext) -> list[checks.CheckResult]:
    """The seated Europlug overlaps the insert only at the contact bumps (the interference), and the
    plug body clears the recess."""
    s, p = SocketInsertParams(), EuroplugParams()
    plug_seated = europlug(p).transform(seated_plug_in_insert_mm(p, s)[:3, :])
    body_seated = plug_body(p).transform(seated_plug_in_insert_mm(p, s)[:3, :])
    overlap = plug_seated ^ ctx.manifold
    body_overlap = float((body_seated ^ ctx.manifold).volume())
    zf = floor_z_mm(s)
    b = bump_heights_mm(s, p)
    ok_region = True
    vol = float(overlap.volume())
    if vol > 0:
        lo, hi = overlap.bounding_box()[:3], overlap.bounding_box()[3:]
        ok_region = (hi[2] <= zf - b["flank_top"] + 1e-6) and (lo[2] >= zf - b["bottom"] - 1e-6)
    return [
        checks.CheckResult("seated_pin_interference", vol > 0 and ok_region, value=vol, limit=0.0, unit="mm^3",
                           detail="overlap of the seated pins with the insert (must be > 0, at the bumps only)"),
        checks.CheckResult("seated_body_clearance", body_overlap <= 1e-9, value=body_overlap, limit=0.0,
                           unit="mm^3", detail="overlap of the seated plug body with the insert"),
    ]


def leaf_strain_check(ctx: checks.PartContext) -> checks.CheckResult:
    level = ctx.config.resistance_level if ctx.config is not None else 0
    e = contact_spring.spring_strain(level)
    return checks.CheckResult("leaf_strain", e <= contact_spring.ALLOWABLE_STRAIN, value=100 * e,
                              limit=100 * contact_spring.ALLOWABLE_STRAIN, unit="%",
                              detail="root strain 1.5·h·y/L² of the leaf springs with the pin in")


checks.register("powerplug_socket", seated_fit_check)
checks.register("powerplug_socket", leaf_strain_check)


def check_parts(cfg: Config, names=None) -> dict[str, list[checks.CheckResult]]:
    """Run CAD-1's checks (generic + registered) on the power-plug parts; raises CheckError on failure."""
    out = {}
    for name, (m, mat, _) in parts_for(cfg).items():
        if names is not None and name not in names:
            continue
        res = checks.run_part_checks(checks.PartContext(name, m, mat, config=cfg))
        checks.require(name, res)
        out[name] = res
    return out


def plot_insert_section(path, s: SocketInsertParams = SocketInsertParams()) -> None:
    """Section of the insert through a pin axis (levels 0 and F) with the seated pin, saved as PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.6), dpi=120)
    for ax, lv in zip(axes, (0, 15)):
        m = socket_insert(lv).translate((-0.5 * s.pin_pitch_mm, 0, 0)).rotate((0, 90, 0))
        plug = europlug().transform(seated_plug_in_insert_mm()[:3, :]).translate((-0.5 * s.pin_pitch_mm, 0, 0)).rotate((0, 90, 0))
        for mm, color in ((m, "0.75"), (plug, "C0")):
            sec = mm.slice(0.0)
            for poly in sec.to_polygons():
                P = np.asarray(poly)
                ax.add_patch(Polygon(np.c_[P[:, 1], P[:, 0]], closed=True,
                                     facecolor=color, edgecolor="k", lw=0.3, alpha=0.9 if color == "0.75" else 0.6))
        ax.set_aspect("equal")
        ax.set_xlim(-12, 12)
        ax.set_ylim(8, 58)
        ax.set_title(f"level {lv:X}: leaf L = {contact_spring.resistance_level(lv).free_length_mm} mm", fontsize=9)
        ax.set_xlabel("y, mm (section through a pin axis)")
        ax.set_ylabel("z (print frame), mm")
    fig.suptitle("Socket insert section with the seated Europlug pin (blue): leaf springs and bumps", fontsize=10)
    fig.tight_layout()
    from .export import savefig_atomic
    savefig_atomic(fig, path)
    plt.close(fig)


# ------------------------------------------------------------------------------------------------
# CAD-1's part registry (poempel_cad.build discovers this module's PARTS)
# ------------------------------------------------------------------------------------------------
def _registry_parts() -> tuple:
    from .build import PartSpec, PrintSettings   # CAD-1's registry; imported here to keep geometry standalone
    from dataclasses import asdict

    def settings(name: str, temp_c: float, bed_c: float, perimeters: int, speed: float):
        d = PRINT_SETTINGS[name]
        ps = PrintSettings(layer_height_mm=d["layer_height_mm"], nozzle_mm=d["nozzle_mm"],
                           infill_percent=d["infill_pct"], perimeters=perimeters, speed_mm_per_s=speed,
                           nozzle_temp_c=temp_c, bed_temp_c=bed_c, orientation=d["orientation"],
                           notes=d.get("note", ""))
        return lambda cfg: ps

    def one(name):
        return lambda cfg: parts_for(cfg)[name][0]

    return (
        PartSpec("powerplug", one("powerplug"), lambda cfg: PLUG_MATERIAL,
                 settings("powerplug", 210.0, 60.0, 3, 40.0), lambda cfg: asdict(EuroplugParams()),
                 tasks=("powerplug",)),
        PartSpec("powerplug_socket", lambda cfg: socket_insert(cfg.resistance_level), lambda cfg: INSERT_MATERIAL,
                 settings("powerplug_socket", 240.0, 80.0, 4, 30.0),
                 lambda cfg: {**asdict(SocketInsertParams()), **contact_spring.table_rows()[cfg.resistance_level]},
                 depends_on=("stiffness_level",), tasks=("powerplug",)),
        PartSpec("powerplug_holder", lambda cfg: plug_holder_body(), lambda cfg: HOLDER_MATERIAL,
                 settings("powerplug_holder", 210.0, 60.0, 3, 50.0), lambda cfg: asdict(PlugHolderParams()),
                 tasks=("powerplug",)),
        PartSpec("powerplug_holder_adapter", lambda cfg: plug_holder_adapter(), lambda cfg: HOLDER_MATERIAL,
                 settings("powerplug_holder_adapter", 210.0, 60.0, 3, 50.0), lambda cfg: asdict(PlugHolderParams()),
                 tasks=("powerplug",)),
        PartSpec("powerplug_socket_holder", lambda cfg: socket_holder(), lambda cfg: HOLDER_MATERIAL,
                 settings("powerplug_socket_holder", 210.0, 60.0, 3, 50.0),
                 lambda cfg: asdict(socket_holder_params()), tasks=("powerplug",)),
    )


try:
    PARTS = _registry_parts()
except ImportError:          # CAD-1's build module not importable: parts_for() still works
    PARTS = ()
