"""Parameter dataclasses of the POEMPEL parts, in millimetres and degrees (the CAD boundary).

Every dimension used by the geometry code lives here, with its default and its reason; the geometry
functions take one of these dataclasses and contain no numbers of their own. Convert to SI (m, rad)
when handing values to the simulator.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlugParams:
    """The TPU snap plug, inspired by Lego Technic pin 6558 (REFERENCE §1).

    The plug is printed upright: the keyed stem on the bed, the collar above it, then the shaft with
    the annular snap ridge and the tip at the top (every section narrows upwards, so nothing
    overhangs more than the ridge's 45° return flank). The axial bore runs through the whole plug;
    its diameter comes from the stiffness table, not from here.

    Round dimensions are nominal diameters; the mesh places its polygon vertices so that the
    inscribed circle of every n-gon is nominal (REFERENCE §2, circumradius r / cos(π/n)).

    Attributes
    ----------
    shaft_d_mm : float
        Shaft diameter; Lego's 4.8 mm.
    ridge_d_mm : float
        Crest diameter of the annular snap ridge; Lego's lip 5.2 mm.
    lead_angle_deg : float
        Flank angle of the ridge facing the tip (insertion), measured from the shaft axis as in the
        snap-fit guides (0° would be a cylinder, friction only); 30° is the guides' usual lead.
    return_angle_deg : float
        Flank angle facing the collar (separation). It faces down in the print orientation, so it
        must stay ≤ 45° to print without support.
    ridge_land_mm : float
        Axial length of the cylindrical crest of the ridge. The *ridge crest position* used for the
        groove depths is the middle of this land.
    tip_length_mm : float
        Plain shaft beyond the lead flank, so the tip is centred in the bore before the ridge bites.
    crest_to_collar_mm : float
        Axial distance from the collar face to the ridge crest: the deepest the crest can go below the
        socket's top face before the collar lands on it. 15.0 = deepest groove of any layout (14.5)
        plus 0.5 mm over-travel.
    collar_d_mm : float
        Collar diameter; it must exceed the socket's entrance chamfer so that it lands on the top face.
    collar_height_mm : float
        Axial length of the collar (how far it stands proud of the plug holder).
    stem_d_mm : float
        Diameter of the keyed stem (the round part of its D profile). The plug holder pocket
        (CAD-2) is made from ``stem_d_mm``, ``stem_flat_mm`` and ``stem_height_mm``.
    stem_flat_mm : float
        Distance from the axis to the D-flat of the stem; the flat indexes the plug one way round. It
        must exceed the collar radius so that the collar never overhangs the flat. The flat lies at
        +y in the part frame.
    stem_height_mm : float
        Height of the stem (its depth in the holder pocket).
    circular_segments : int
        Polygon segments of every round feature (64 → 0.003 mm chord error on Ø5).
    """

    shaft_d_mm: float = 4.8
    ridge_d_mm: float = 5.2
    lead_angle_deg: float = 30.0
    return_angle_deg: float = 45.0
    ridge_land_mm: float = 0.4
    tip_length_mm: float = 1.0
    crest_to_collar_mm: float = 15.0
    collar_d_mm: float = 7.0
    collar_height_mm: float = 2.0
    stem_d_mm: float = 9.0
    stem_flat_mm: float = 3.75
    stem_height_mm: float = 4.0
    circular_segments: int = 64


@dataclass(frozen=True)
class SocketParams:
    """The rigid (PLA/PETG) socket with snap grooves.

    The socket is printed upright, as it stands at socket tilt 0: the keyed base on the bed, the
    opening at the top. The bore runs through. Each groove is a Ø ``groove_d_mm`` land with 45°
    conical flanks; the upper flank (the groove ceiling, which faces down in print) is a 45° chamfer,
    so no groove needs support or a bridge. The groove depths come from the configuration
    (``GROOVE_LAYOUTS_MM``): the depth of a groove is where the plug's ridge crest rests in it, the
    middle of the interval over which the ridge is free; the land is placed around that depth so the
    interval is symmetric (see ``socket.groove_land_mm``).

    Attributes
    ----------
    bore_d_mm : float
        Bore diameter between the grooves; 4.9 mm, the printed-fit Technic hole (REFERENCE §1).
    groove_d_mm : float
        Groove diameter; larger than the ridge crest so that the ridge relaxes fully in a groove.
    groove_land_mm : float
        Axial length of the cylindrical part of a groove. With the 45° flanks the groove opens
        ``groove_land_mm + (groove_d_mm - bore_d_mm)`` = 1.4 mm along the bore, which leaves 1.1 mm of
        bore between the grooves of the finest layout (2.5 mm pitch); the crest is free over
        ±0.295 mm around the groove depth.
    groove_flank_angle_deg : float
        Angle of both groove flanks from the axis; ≤ 45° so the ceiling prints without support.
    entrance_d_mm : float
        Diameter of the 45° entrance chamfer at the top face (lead-in for the plug tip); smaller than
        the plug collar.
    outer_d_mm : float
        Outside diameter of the socket body above the base.
    height_mm : float
        Overall height, base included (top face at z = height_mm in the print frame). Must exceed the
        deepest reach of the plug tip (crest_to_collar + lead flank + tip ≈ 16.4 mm).
    top_chamfer_mm : float
        45° chamfer on the outer top edge (faces up in print; handling and no sharp edge).
    base_d_mm : float
        Diameter of the keyed base (the round part of its D profile). The socket holder pocket (CAD-2)
        is made from ``base_d_mm``, ``base_flat_mm`` and ``base_height_mm``.
    base_flat_mm : float
        Distance from the axis to the base's D-flat, which indexes the socket in its holder; the flat
        lies at +y in the part frame. Must exceed outer_d_mm / 2 (with the polygon
        circumradius; else the body overhangs the flat). 6.5 leaves 0.5 mm of shoulder.
    base_height_mm : float
        Height of the base (its depth in the holder pocket).
    circular_segments : int
        Polygon segments of every round feature.
    """

    bore_d_mm: float = 4.9
    groove_d_mm: float = 5.5
    groove_land_mm: float = 0.8
    groove_flank_angle_deg: float = 45.0
    entrance_d_mm: float = 6.5
    outer_d_mm: float = 12.0
    height_mm: float = 20.0
    top_chamfer_mm: float = 0.5
    base_d_mm: float = 14.0
    base_flat_mm: float = 6.5
    base_height_mm: float = 4.0
    circular_segments: int = 64


# ---------------------------------------------------------------------------------------------------
# Holders, grid plates, bracket and feet (CAD-2). Clearances are gaps PER SIDE (radial for round
# fits), in the fit classes of REFERENCE §2: tight 0.05–0.1, normal 0.15–0.25, loose 0.3–0.5 mm.
# ---------------------------------------------------------------------------------------------------
FIT_CLASSES_MM: dict[str, tuple[float, float]] = {
    "tight": (0.05, 0.10),
    "normal": (0.15, 0.25),
    "loose": (0.30, 0.50),
}
"""Fit classes of printed mating features: (min, max) clearance per side, mm (REFERENCE §2)."""


@dataclass(frozen=True)
class PlugHolderParams:
    """The plug holder: a flange adapter on the robot flange and a fan-shaped holder body.

    Flange pattern ISO 9409-1-31.5-4-M5: 4 × M5 on a Ø31.5 mm pitch circle with one Ø5 H7 locating
    pin on the pitch circle between two bolts (the issue's pattern; note that Franka's published
    Panda flange is DIN ISO 9409-1-A50, 4 × M6 on Ø50 with a Ø6 pin — set the ``flange_*`` fields
    for that robot, see docs/parts.md). The adapter bolts on one way only (one pin hole). The body
    sits on the adapter with one key boss in one of four key holes (roll 0/90/180/270°), the same
    four bolts clamp both; the body's fan carries four keyed stem bores at 0/30/60/90° from the
    flange axis, all in its x–z plane and radiating from one centre C on the flange axis.

    Attributes
    ----------
    flange_bolt_circle_d_mm : float
        Pitch circle of the flange bolts, ISO 9409-1-31.5: 31.5 mm.
    flange_bolt_count : int
        Number of bolts, 4.
    flange_bolt_angle0_deg : float
        Angle of the first bolt from the flange +x axis; 45° puts the pin (on +x) midway.
    flange_bolt_clearance_d_mm : float
        Clearance hole for M5, ISO 273 medium series: 5.5 mm.
    flange_bolt_head_d_mm : float
        Counterbore for an ISO 4762 M5 head (Ø8.5) plus a loose fit on each side: 9.5 mm.
    flange_bolt_head_depth_mm : float
        Counterbore depth in the body base (M5 head height 5 mm, so the head sinks 4 mm).
    flange_pin_d_mm : float
        Locating pin of the flange, Ø5 (m6 pin in the flange's H7 hole).
    flange_pin_angle_deg : float
        Angle of the flange's locating pin from the flange +x axis.
    flange_pin_clearance_mm : float
        Gap per side around the pin in the adapter (tight fit).
    adapter_d_mm, adapter_thickness_mm : float
        Adapter disc; 6 mm thick so that the pin protrusion (≤ 6 mm) stays inside it.
    key_d_mm, key_height_mm, key_radius_mm, key_angle_deg : float
        The adapter's single roll key boss and where it sits (radius and angle from adapter +x).
    key_clearance_mm : float
        Gap per side between key boss and the body's key holes (normal fit).
    base_d_mm, base_thickness_mm : float
        Round base of the holder body, on the adapter.
    fan_width_mm : float
        Thickness of the fan (along body y); 12 mm leaves the M5 counterbores free.
        Adjacent pockets need ``2·(R − depth)·sin 15° ≥ flat + teardrop tip + 0.8`` (R = 28 mm).
    fan_center_height_mm : float
        Height of the bore centre C above the body's bottom face.
    fan_face_radius_mm : float
        Distance from C to each flat spot face (where the plug collar sits).
    fan_back_mm : float
        How far the fan reaches behind C (towards body −x).
    stem_clearance_mm : float
        Gap per side around the plug's D stem in its pocket (tight fit). The pocket itself is made
        from ``PlugParams.stem_d_mm``, ``stem_flat_mm`` and ``stem_height_mm`` (flush with the spot
        face); its flat faces the direction of increasing tilt, and a 45° teardrop roof on the
        opposite side keeps every pocket printable upright at any tilt.
    mark_height_mm, mark_stroke_mm, mark_depth_mm : float
        Index digits: glyph height, stroke width, and depth of the digits debossed on faces that
        print facing up. On the fan's vertical side face the digits are V-engraved (45° faces,
        half a stroke deep); the 6 mm / 1.3 mm glyph leaves ≥ 1 mm between strokes.
    """

    flange_bolt_circle_d_mm: float = 31.5
    flange_bolt_count: int = 4
    flange_bolt_angle0_deg: float = 45.0
    flange_bolt_clearance_d_mm: float = 5.5
    flange_bolt_head_d_mm: float = 9.5
    flange_bolt_head_depth_mm: float = 4.0
    flange_pin_d_mm: float = 5.0
    flange_pin_angle_deg: float = 0.0
    flange_pin_clearance_mm: float = 0.08
    adapter_d_mm: float = 60.0
    adapter_thickness_mm: float = 6.0
    key_d_mm: float = 4.0
    key_height_mm: float = 3.0
    key_radius_mm: float = 8.0
    key_angle_deg: float = 90.0
    key_clearance_mm: float = 0.2
    base_d_mm: float = 44.0
    base_thickness_mm: float = 8.0
    fan_width_mm: float = 12.0
    fan_center_height_mm: float = 12.0
    fan_face_radius_mm: float = 28.0
    fan_back_mm: float = 8.0
    stem_clearance_mm: float = 0.08
    mark_height_mm: float = 6.0
    mark_stroke_mm: float = 1.3
    mark_depth_mm: float = 0.6


@dataclass(frozen=True)
class SocketHolderParams:
    """The socket holder: a square base located on a grid position and a fan with four keyed bores.

    The base sits on the plate at a grid position: an M4 screw from under the plate through the
    position's centre hole into a heat-set insert, and one Ø4 dowel (pressed into the base at body
    +x) in one of the position's four key holes gives yaw 0/90/180/270°, one way each. The fan
    carries four bores at 0/30/60/90° from vertical, leaning towards body +x, radiating from C.

    Attributes
    ----------
    base_size_mm, base_thickness_mm : float
        Square base (side) and its thickness.
    insert_d_mm, insert_depth_mm : float
        Hole for an M4 heat-set insert in the base bottom (Ø5.6 × 8.1 insert, 1 mm extra depth).
    dowel_d_mm : float
        Yaw key dowel, ISO 2338 Ø4 m6 × 12.
    dowel_radius_mm : float
        Distance of the dowel from the position centre (also the plate's key hole radius).
    dowel_press_clearance_mm : float
        Gap per side of the dowel's hole in the base (tight; the dowel is pressed or glued).
    dowel_depth_mm : float
        Depth of the dowel hole in the base (half the 12 mm dowel).
    fan_width_mm, fan_center_height_mm, fan_face_radius_mm, fan_back_mm : float
        Fan geometry as in :class:`PlugHolderParams`.
    socket_key_clearance_mm : float
        Gap per side around the socket's D base in its pocket (normal fit). The pocket is made from
        ``SocketParams.base_d_mm``, ``base_flat_mm`` and ``base_height_mm``, like the plug's.
    mark_height_mm, mark_stroke_mm, mark_depth_mm : float
        Index digits, as in :class:`PlugHolderParams`.
    """

    base_size_mm: float = 48.0
    base_thickness_mm: float = 8.0
    insert_d_mm: float = 5.6
    insert_depth_mm: float = 9.0
    dowel_d_mm: float = 4.0
    dowel_radius_mm: float = 8.0
    dowel_press_clearance_mm: float = 0.05
    dowel_depth_mm: float = 6.0
    fan_width_mm: float = 20.0
    fan_center_height_mm: float = 46.0
    # 46 mm, not the 14 mm of the first version: with the socket horizontal (tilt 90°) its axis is
    # this high above the plate, and the plug holder's fan reaches 28 mm (its spot-face radius)
    # below the plug axis. 46 mm leaves 18 mm, about 4σ of the operator's 4 mm path noise; at 14 mm
    # every horizontal setup was refused (14 mm overlap with the grid plate).
    fan_face_radius_mm: float = 40.0
    fan_back_mm: float = 12.0
    socket_key_clearance_mm: float = 0.2
    mark_height_mm: float = 6.0
    mark_stroke_mm: float = 1.3
    mark_depth_mm: float = 0.6


@dataclass(frozen=True)
class GridParams:
    """The grid plates: 2 × 2 identical plates of 8 × 8 positions tile the 16 × 16 grid.

    Pitch 24 mm = 3 Lego units, so the 16 × 16 grid spans 384 mm and a plate 192 mm (+ its dovetail
    tongues, 200 mm: fits the 220 × 220 mm bed). Grid frame G: origin at the centre of position
    (column 0, row 0) on the plate top; x along increasing column, y along increasing row, z up.
    Every position has a centre hole (M4 clearance) and four dowel key holes at 0/90/180/270°.
    Plates join by vertical-slide dovetails: tongues on the +x and +y edges, grooves on −x and −y.

    Attributes
    ----------
    pitch_mm : float
        Distance between neighbouring positions.
    positions_per_plate : int
        Positions per plate edge (8 → 2 × 2 plates).
    plate_thickness_mm : float
        Plate thickness (6 mm: the Ø4 dowel's lower half).
    center_hole_d_mm : float
        Centre hole, M4 clearance (ISO 273 medium).
    key_hole_radius_mm : float
        Radius of the four key holes (= SocketHolderParams.dowel_radius_mm).
    key_hole_d_mm : float
        Key holes: Ø4 dowel + normal clearance 0.2 per side.
    dovetail_count : int
        Dovetails per joined edge.
    dovetail_depth_mm, dovetail_root_mm, dovetail_angle_deg : float
        Tongue depth, width at its root and flank angle from the edge normal.
    dovetail_clearance_mm : float
        Gap per side between tongue and groove (normal fit).
    foot_hole_d_mm : float
        Through holes for the feet's pins (Ø6 pin + normal clearance).
    foot_hole_inset_cells : int
        Foot holes sit at cell corners this many cells in from each plate corner.
    label_height_mm, label_stroke_mm, label_depth_mm : float
        Debossed column/row digits of each position; height and stroke leave ≥ 0.8 mm of plate
        between strokes (PLA minimum wall).
    label_offset_mm : tuple of float
        Lower-left corner of a position's label relative to its centre (x, y): the free corner
        between the +x key hole, the +y key hole and the cell-corner foot hole.
    """

    pitch_mm: float = 24.0
    positions_per_plate: int = 8
    plate_thickness_mm: float = 6.0
    center_hole_d_mm: float = 4.5
    key_hole_radius_mm: float = 8.0
    key_hole_d_mm: float = 4.4
    dovetail_count: int = 2
    dovetail_depth_mm: float = 8.0
    dovetail_root_mm: float = 10.0
    dovetail_angle_deg: float = 15.0
    dovetail_clearance_mm: float = 0.2
    foot_hole_d_mm: float = 6.4
    foot_hole_inset_cells: int = 1
    label_height_mm: float = 4.2
    label_stroke_mm: float = 0.8
    label_depth_mm: float = 0.6
    label_offset_mm: tuple[float, float] = (5.0, 3.6)


@dataclass(frozen=True)
class FootParams:
    """An exchangeable foot: a disc with a pin that drops into a plate's foot hole.

    Feet of another ``height_mm`` (e.g. to clear a robot's base plate) swap in without tools; the
    plate top height above the table is ``height_mm + GridParams.plate_thickness_mm``.

    Attributes
    ----------
    height_mm : float
        Height of the foot body (table to plate bottom).
    d_mm : float
        Foot diameter.
    pin_d_mm : float
        Pin diameter (Ø6), in the plate's Ø6.4 hole.
    pin_length_mm : float
        Pin length; shorter than the plate thickness so the plate top stays flat.
    chamfer_mm : float
        45° chamfer at the foot's top edge and the pin's tip.
    """

    height_mm: float = 14.0
    d_mm: float = 20.0
    pin_d_mm: float = 6.0
    pin_length_mm: float = 5.0
    chamfer_mm: float = 1.0


@dataclass(frozen=True)
class BracketParams:
    """The mounting bracket: fixes the grid to the robot's base.

    A flat bar whose two dovetail tongues slide into the −x edge grooves of plates (0, 0) and
    (0, 1) and whose two slots take M6 bolts into the table or the robot's base plate, so that the
    grid origin sits at ``grid_origin_in_base_mm`` in the robot base frame.

    Attributes
    ----------
    grid_origin_in_base_mm : tuple of float
        Grid origin (centre of position 0/0, on the plate top) in the robot base frame (x forward
        from the robot, y left, z up), mm. The default puts the grid centre 0.5 m in front of the
        robot base on its x axis; z = foot height + plate thickness = 20 mm.
    length_mm : float
        Bar length along the grid edge (≤ 220 mm bed); spans the joint of the two near plates.
    width_mm : float
        Bar width along x (towards the robot).
    thickness_mm : float
        Bar thickness (= plate thickness, so the bar's tongues match the grooves).
    slot_d_mm, slot_length_mm : float
        Slots for M6 bolts (Ø6.6 clearance), elongated along x for adjustment.
    slot_offset_mm : float
        Slot centres from the bar's centre line along its length.
    """

    grid_origin_in_base_mm: tuple[float, float, float] = (320.0, -180.0, 20.0)
    length_mm: float = 200.0
    width_mm: float = 40.0
    thickness_mm: float = 6.0
    slot_d_mm: float = 6.6
    slot_length_mm: float = 16.0
    slot_offset_mm: float = 70.0

HOLDER_CIRCULAR_SEGMENTS = 48
"""Polygon segments of the round holes and pins of holders, plates, bracket and feet (48 → 0.05 mm
chord error on Ø12, well inside the fit classes; holes use the inscribed-radius rule)."""
