"""Grid plates, the mounting bracket and the exchangeable feet.

Plate frame (mm): bottom face at z = 0, top at ``plate_thickness_mm``; x/y as the grid frame, with
the origin (x, y) at the centre of the plate's first position.
Plate (px, py) (px, py ∈ {0, 1}) holds columns 8·px … 8·px + 7 and rows 8·py … 8·py + 7; its
first position sits at (8·px·pitch, 8·py·pitch) in the grid frame. All four plates are the same
but for their debossed position labels ("XY", column then row, hex), so they export as
grid_plate_00 … grid_plate_11 (px then py).

Everything is built as 2-D cross-sections and extruded once (REFERENCE §7: 185 ms against 1.1 s).
"""
from __future__ import annotations

import functools
import math

from manifold3d import CrossSection, Manifold, OpType

from . import marks
from .geom import CUTTER_OVERLAP_MM, polygon_radius_mm
from .params import HOLDER_CIRCULAR_SEGMENTS as NSEG
from .params import BracketParams, FootParams, GridParams

MATERIAL = "PLA"
N_PLATES_PER_AXIS = 2


def _circle(d_mm: float) -> CrossSection:
    return CrossSection.circle(polygon_radius_mm(0.5 * d_mm, NSEG), NSEG)


def plate_size_mm(g: GridParams = GridParams()) -> float:
    """Edge length of a plate without its tongues."""
    return g.positions_per_plate * g.pitch_mm


def dovetail_centres_mm(g: GridParams = GridParams()) -> list[float]:
    """Positions of the dovetails along an edge, from the plate's first cell edge: at the cell
    boundaries nearest (i + ½)/n of the edge (i = 0 … n − 1)."""
    L = plate_size_mm(g)
    return [round((i + 0.5) * L / g.dovetail_count / g.pitch_mm) * g.pitch_mm
            for i in range(g.dovetail_count)]


def dovetail(g: GridParams, grow_mm: float = 0.0) -> CrossSection:
    """One tongue, root on the line x = 0 spreading into x > 0, centred on y = 0; ``grow_mm`` offsets
    its flanks and tip outwards (for the groove). It reaches ``CUTTER_OVERLAP_MM`` back over the root."""
    t = math.tan(math.radians(g.dovetail_angle_deg))
    d, half_root = g.dovetail_depth_mm, 0.5 * g.dovetail_root_mm
    # flanks offset by grow along their normals: shift of the root half-width by grow / cos(α)
    hr = half_root + grow_mm / math.cos(math.radians(g.dovetail_angle_deg))
    dd = d + grow_mm
    x0 = -CUTTER_OVERLAP_MM
    return CrossSection([[(x0, -hr + x0 * t), (dd, -hr - dd * t), (dd, hr + dd * t), (x0, hr - x0 * t)]])


def _edge_features(g: GridParams, grow_mm: float, edge: str) -> list[CrossSection]:
    """Tongues (grow 0) or grooves (grow = clearance) along one edge: '+x', '-x', '+y', '-y'."""
    L, c = plate_size_mm(g), -0.5 * g.pitch_mm
    out = []
    for s in dovetail_centres_mm(g):
        dt = dovetail(g, grow_mm)
        if edge == "+x":
            out.append(dt.translate((c + L, c + s)))
        elif edge == "-x":
            out.append(dt.translate((c, c + s)))
        elif edge == "+y":
            out.append(dt.rotate(90.0).translate((c + s, c + L)))
        else:
            out.append(dt.rotate(90.0).translate((c + s, c)))
    return out


def position_holes_2d(g: GridParams) -> CrossSection:
    """The centre hole and the four key holes of one position, centred on the origin."""
    holes = [_circle(g.center_hole_d_mm)]
    for k in range(4):
        a = math.radians(90.0 * k)
        holes.append(_circle(g.key_hole_d_mm).translate((g.key_hole_radius_mm * math.cos(a),
                                                         g.key_hole_radius_mm * math.sin(a))))
    return CrossSection.batch_boolean(holes, OpType.Add)


def foot_hole_centres_mm(g: GridParams) -> list[tuple[float, float]]:
    """Foot holes: cell corners ``foot_hole_inset_cells`` in from each plate corner."""
    n, p = g.positions_per_plate, g.pitch_mm
    lo = (g.foot_hole_inset_cells - 0.5) * p
    hi = (n - g.foot_hole_inset_cells - 0.5) * p
    return [(x, y) for x in (lo, hi) for y in (lo, hi)]


def plate_section(g: GridParams = GridParams()) -> CrossSection:
    """The plate outline with tongues, grooves and all through holes (no labels)."""
    L, c = plate_size_mm(g), -0.5 * g.pitch_mm
    outline = CrossSection.square((L, L)).translate((c, c))
    outline = CrossSection.batch_boolean([outline, *_edge_features(g, 0.0, "+x"),
                                          *_edge_features(g, 0.0, "+y")], OpType.Add)
    holes = [position_holes_2d(g).translate((i * g.pitch_mm, j * g.pitch_mm))
             for i in range(g.positions_per_plate) for j in range(g.positions_per_plate)]
    holes += [_circle(g.foot_hole_d_mm).translate(xy) for xy in foot_hole_centres_mm(g)]
    holes += _edge_features(g, g.dovetail_clearance_mm, "-x") + _edge_features(g, g.dovetail_clearance_mm, "-y")
    return outline - CrossSection.batch_boolean(holes, OpType.Add)


def labels_section(g: GridParams, px: int, py: int) -> CrossSection:
    """The debossed "XY" label of every position of plate (px, py)."""
    n = g.positions_per_plate
    cs = []
    for i in range(n):
        for j in range(n):
            label = f"{px * n + i:X}{py * n + j:X}"
            cs.append(marks.text(label, g.label_height_mm, g.label_stroke_mm).translate(
                (i * g.pitch_mm + g.label_offset_mm[0], j * g.pitch_mm + g.label_offset_mm[1])))
    return CrossSection.batch_boolean(cs, OpType.Add)


@functools.lru_cache(maxsize=4)
def plate_body(g: GridParams = GridParams()) -> Manifold:
    """The plate without its labels, extruded, in the plate frame, mm.

    The four plates differ only in their labels, so they share this body: extruding the section
    with the holes of its 64 positions is about 40 % of a plate's build, and a configuration builds
    four plates. A manifold is immutable, so sharing it is safe; ``plate_body.cache_clear()``
    forgets it."""
    return Manifold.extrude(plate_section(g), g.plate_thickness_mm)


def plate(px: int, py: int, g: GridParams = GridParams()) -> Manifold:
    """Grid plate (px, py) in its plate frame, mm."""
    if px not in range(N_PLATES_PER_AXIS) or py not in range(N_PLATES_PER_AXIS):
        raise ValueError(f"plate index ({px}, {py}) is out of range; allowed 0–{N_PLATES_PER_AXIS - 1} each")
    body = plate_body(g)
    cutter = marks.deboss_cutter(labels_section(g, px, py), g.label_depth_mm).translate(
        (0.0, 0.0, g.plate_thickness_mm))
    return body - cutter


def plate_origin_in_grid_mm(px: int, py: int, g: GridParams = GridParams()) -> tuple[float, float, float]:
    """Where plate (px, py)'s frame sits in the grid frame (its top at grid z = 0)."""
    n = g.positions_per_plate
    return px * n * g.pitch_mm, py * n * g.pitch_mm, -g.plate_thickness_mm


# Bracket -----------------------------------------------------------------------------------------
def bracket_origin_in_grid_mm(b: BracketParams = BracketParams(), g: GridParams = GridParams()):
    """The bracket frame (middle of its grid-side edge, bottom face) in the grid frame: on the −x
    edge of the grid, centred on the joint of plates (0, 0) and (0, 1)."""
    n = g.positions_per_plate
    return -0.5 * g.pitch_mm, (n - 0.5) * g.pitch_mm, -g.plate_thickness_mm


def bracket(b: BracketParams = BracketParams(), g: GridParams = GridParams()) -> Manifold:
    """The mounting bracket: a bar along y in x ∈ [−width, 0] (its +x edge meets the grid's −x
    edge), with two tongues for the near plates' grooves and two M6 slots, mm."""
    bar = CrossSection.square((b.width_mm, b.length_mm)).translate((-b.width_mm, -0.5 * b.length_mm))
    n = g.positions_per_plate
    joint = (n - 0.5) * g.pitch_mm            # grid y of the plates' joint
    tongues = []
    for py in range(N_PLATES_PER_AXIS):
        for s in dovetail_centres_mm(g):
            y = py * n * g.pitch_mm - 0.5 * g.pitch_mm + s - joint
            if abs(y) < 0.5 * b.length_mm - g.dovetail_root_mm:
                tongues.append(dovetail(g).translate((0.0, y)))
    if not tongues:
        raise ValueError(f"bracket length_mm = {b.length_mm} reaches no dovetail groove")
    r = 0.5 * b.slot_d_mm  # slot end radius
    slots = [CrossSection.hull(_circle(b.slot_d_mm).translate((-0.5 * b.width_mm - 0.5 * b.slot_length_mm + r, y))
                               + _circle(b.slot_d_mm).translate((-0.5 * b.width_mm + 0.5 * b.slot_length_mm - r, y)))
             for y in (-b.slot_offset_mm, b.slot_offset_mm)]
    section = CrossSection.batch_boolean([bar, *tongues], OpType.Add) - CrossSection.batch_boolean(slots, OpType.Add)
    return Manifold.extrude(section, b.thickness_mm)


# Foot --------------------------------------------------------------------------------------------
def foot(f: FootParams = FootParams()) -> Manifold:
    """An exchangeable foot, printed as modelled: disc on the bed, pin up; 45° chamfers on top."""
    r, rp, c = 0.5 * f.d_mm, 0.5 * f.pin_d_mm, f.chamfer_mm
    top = f.height_mm + f.pin_length_mm
    rz = [(0.0, 0.0), (r, 0.0), (r, f.height_mm - c), (r - c, f.height_mm), (rp, f.height_mm),
          (rp, top - c), (rp - c, top), (0.0, top)]
    return CrossSection([rz]).revolve(NSEG)


def build_grid_plate(px: int, py: int):
    """Factory for the registry: ``build_grid_plate(px, py)(cfg) -> Manifold``."""
    return lambda cfg=None, g=GridParams(): plate(px, py, g)


def build_bracket(cfg=None, b: BracketParams = BracketParams(), g: GridParams = GridParams()) -> Manifold:
    return bracket(b, g)


def build_foot(cfg=None, f: FootParams = FootParams()) -> Manifold:
    return foot(f)
