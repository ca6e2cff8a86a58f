"""The MuJoCo scene of one POEMPEL configuration, built with :class:`mujoco.MjSpec`.

World frame = robot base frame B (:mod:`poempel_cad.assembly`): x forward, y left, z up, origin on
the Panda's mounting surface, which is also the table top (feet 14 mm + plate 6 mm = the grid
origin's 20 mm above B).

What is in the scene (names are the names in the compiled model)
----------------------------------------------------------------
* ``floor`` (table plane), light ``top``.
* Our Panda (:func:`poempel_sim.panda.add_panda`): bodies ``link0`` .. ``link7``, ``flange``,
  joints ``joint1..7``, motors ``actuator1..7``, sensors ``flange_force``/``flange_torque``.
* Body ``plug_holder`` (adapter + fan body) on the flange at ``assembly.plug_holder_in_flange`` and
  body ``plug`` in it at ``assembly.plug_frame_in_flange``: its frame is the plug frame P (origin at
  the ridge crest centre, +z from the collar to the tip). The plug carries the snap-fit latch bodies
  ``latch0..7`` on slide joints (:func:`poempel_sim.snapfit_physics.add_plug`).
* Sites: **``plug_tcp``** (the controlled point = the plug frame P, i.e. the ridge crest centre on the
  plug axis, z along the insertion direction), ``plug_crest`` (same place), ``plug_tip`` (the tip),
  ``socket_top`` (socket frame S: top face centre, +z out of the opening), ``base``, ``flange``.
* Bodies ``grid`` (four plates; bracket and feet drawn only), ``socket_holder`` on the configuration's
  grid position and yaw (``assembly.socket_holder_frame``), ``socket`` in it (``assembly.socket_frame``).
* Keyframe ``home``: the arm at an IK solution of the pre-insertion pose (plug tip
  :data:`PRE_INSERTION_TIP_GAP_M` out of the socket along its axis, plug axis on the socket axis).
* With ``controller="fast"``: mocap body/site ``target`` and the six ``cart_*`` actuators of
  :func:`poempel_sim.fastpath.add_cartesian_actuators` on ``plug_tcp`` (arm bodies get gravcomp).

Collision geometry (class ``collision``, group 3; drawn geometry class ``visual``, group 2)
--------------------------------------------------------------------------------------------
``decomposer`` chooses how the non-convex parts are split into convex pieces:

==========  ==================================  =================================  ==============
decomposer  socket bore and grooves, plug       socket holder, plug holder          grid plates
==========  ==================================  =================================  ==============
``exact``   exact pieces (exact_pieces)         convex primitives: base box/disc,   boxes
                                                adapter disc, fan prism
``mixed``   exact pieces                        coacd of the CAD mesh (cached)      boxes
``coacd``   socket: coacd of the CAD mesh;      coacd of the CAD mesh (cached)      boxes
            plug: exact (latches need it)
==========  ==================================  =================================  ==============

The grid plates collide as plain boxes (their holes and dovetails never touch anything in the
task); bracket and feet are drawn only. The plug and its latches never collide with the socket
*holder* (``exclude`` pairs): the plug only ever touches the socket, and the holder's pocket region
behind the socket must not reach into the bore (holder collision is there for the arm and the plug
holder).

The socket's exact pieces collide only with the plug geoms (collision bits, see
:data:`poempel_sim.snapfit_physics.COLLISION_BIT_SOCKET`): the arm, holders and grid skip them.

Power-plug task (S digit 3)
---------------------------
The same arm, grid and holders (CAD-2's holders with the power-plug dimensions, parts of
:func:`poempel_cad.powerplug.parts_for`); body ``socket`` is the insert at
:func:`poempel_cad.powerplug.socket_frame` (recess floor centre, ``+z`` out of the recess) with the
contact springs ``pp_spring*`` of :func:`poempel_sim.powerplug_physics.add_powerplug_socket`, body
``plug`` the Europlug at :func:`poempel_cad.powerplug.plug_frame_in_flange` (plug face centre, ``z``
along the pins; :func:`~poempel_sim.powerplug_physics.add_powerplug_plug`). ``plug_tcp`` and
``socket_top`` sit at those frames' origins, ``plug_tip`` at the pin tips' centre. ``SceneBuild.task``
is ``"powerplug"``, its ``socket`` holds the spring handles; :func:`compile_scene` applies
:func:`poempel_sim.powerplug_physics.compensate_contact_softness`. See :func:`scene_info` for the poses.

Everything here is SI; the CAD meshes (mm) are scaled by 1e-3 and placed by the assembly frames.
"""
from __future__ import annotations

import functools
import math
import re
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from poempel_cad import assembly as A
from poempel_cad.config import Config, decode
from poempel_cad.params import BracketParams, FootParams, GridParams, PlugHolderParams, SocketHolderParams

from . import panda as P
from . import snapfit_physics as sp

DECOMPOSERS = ("exact", "mixed", "coacd")
"""Allowed ``decomposer`` values (see the module doc)."""
CONTROLLERS = ("cartesian", "fast")
"""``cartesian``: torque motors driven by the Python :class:`~poempel_sim.control.CartesianImpedance`;
``fast``: the in-MuJoCo spring-damper of :mod:`poempel_sim.fastpath`."""
PRE_INSERTION_TIP_GAP_M = 0.030
"""Pre-insertion pose: the plug tip this far out of the socket's top face along its axis, m."""
TCP_SITE = "plug_tcp"
"""The controlled point (see the module doc)."""
TARGET_BODY = "target"
"""Mocap body of the fast controller's target."""
COACD_THRESHOLD = 0.05
"""coacd concavity threshold of the holders and (``coacd``) the socket: clears a bore (REFERENCE §7)."""
HOME_PENETRATION_TOL_M = 0.0
"""A robot/tool contact deeper than this with the environment at the home or seated pose refuses
the configuration, m (0: any overlap)."""

_MM = 1e-3
_RGBA = {"plug": (0.95, 0.45, 0.1, 1.0), "socket": (0.8, 0.8, 0.85, 1.0),
         "holder": (0.2, 0.45, 0.8, 1.0), "grid": (0.55, 0.55, 0.6, 1.0), "feet": (0.3, 0.3, 0.3, 1.0)}
#: Density of the printed PLA parts as printed (about 50 % infill), kg/m³.
_PLA_PRINTED_DENSITY = 0.6 * 1240.0


# ------------------------------------------------------------------------------------------------
# Configuration and task geometry
# ------------------------------------------------------------------------------------------------
class SetupRefused(ValueError):
    """The scene cannot be built for a valid configuration: a pose out of the arm's reach, or the
    robot overlapping the rig (one-line message naming the configuration and what to change).

    A sweep records a refused setup as a task without executions; any other error in a task is a
    defect and stops the sweep (:func:`poempel_sim.experiments.sweep.run_task`)."""


def as_config(config: str | Config) -> Config:
    """A :class:`Config` from a configuration string or a Config; one-line ValueError otherwise."""
    if isinstance(config, Config):
        cfg = config
    else:
        cfg = decode(config)
    return cfg


def is_power_plug(cfg: Config) -> bool:
    """The configuration is the power-plug task (S digit 3; see :mod:`poempel_sim.powerplug_physics`)."""
    return bool(getattr(cfg, "is_power_plug", False))


def _quat_of(T: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(T[:3, :3]).ravel())
    return q / np.linalg.norm(q)


@dataclass(frozen=True)
class SceneInfo:
    """The task geometry of one configuration, base (= world) frame, SI.

    Attributes
    ----------
    config : str
        Configuration string.
    socket_pos_m : ndarray, shape (3,), m
        Socket frame origin: centre of the top face (the bore entrance).
    socket_quat : ndarray, shape (4,)
        Socket frame orientation (w, x, y, z); its +z points out of the opening.
    insertion_axis : ndarray, shape (3,)
        Unit insertion direction, *into* the socket (= −socket z).
    tcp_quat : ndarray, shape (4,)
        Orientation of ``plug_tcp`` with the plug on the socket axis (used for every pose below): the
        assembly's (:func:`tcp_pose_at_depth`), turned about the plug axis by :func:`tool_turn` where
        that orientation would put the wrist into the table.
    pre_insertion_pos_m : ndarray, shape (3,), m
        ``plug_tcp`` at the pre-insertion pose (tip :data:`PRE_INSERTION_TIP_GAP_M` out).
    groove_depths_m : tuple of float, m
        Depth of each groove (ridge crest rest position) below the top face.
    seated_pos_m : ndarray, shape (n_grooves, 3), m
        ``plug_tcp`` seated in each groove (``socket_pos + depth·insertion_axis``).
    target_groove : int
        0-based.
    target_depth_m : float, m
    tip_from_tcp_m : float, m
        Distance from ``plug_tcp`` to the plug tip along the plug axis.
    control_dt_s, physics_dt_s : float, s
        Control period (1 kHz) and physics timestep.
    tcp_site : str
        Name of the controlled site.
    """

    config: str
    socket_pos_m: np.ndarray
    socket_quat: np.ndarray
    insertion_axis: np.ndarray
    tcp_quat: np.ndarray
    pre_insertion_pos_m: np.ndarray
    groove_depths_m: tuple
    seated_pos_m: np.ndarray
    target_groove: int
    target_depth_m: float
    tip_from_tcp_m: float
    control_dt_s: float = P.CONTROL_PERIOD_S
    physics_dt_s: float = sp.TIMESTEP_S
    tcp_site: str = TCP_SITE

    @property
    def target_seated_pos_m(self) -> np.ndarray:
        """``plug_tcp`` seated in the target groove, m."""
        return self.seated_pos_m[self.target_groove]

    def point_at_depth(self, depth_m: float) -> np.ndarray:
        """``plug_tcp`` position with the ridge crest ``depth_m`` below the top face (negative:
        above), m."""
        return self.socket_pos_m + float(depth_m) * self.insertion_axis

    def depth_of(self, pos_m) -> float:
        """Depth of a position along the insertion axis below the top face, m."""
        return float(np.dot(np.asarray(pos_m, dtype=float) - self.socket_pos_m, self.insertion_axis))

    def socket_target(self):
        """The same geometry as :class:`poempel_sim.experiments.geometry.SocketTarget`."""
        from poempel_sim.experiments.geometry import SocketTarget
        return SocketTarget(self.socket_pos_m.copy(), self.insertion_axis.copy(), self.groove_depths_m,
                            self.target_groove, self.tcp_quat.copy())


def tcp_pose_at_depth(cfg: Config, depth_m: float) -> np.ndarray:
    """``T_B_P``: the plug frame (= ``plug_tcp``) with its crest ``depth_m`` below the socket top face,
    axes aligned as in :func:`poempel_cad.assembly.seated_flange_pose`. Shape (4, 4), m."""
    return A.seated_flange_pose(cfg, depth_m) @ A.plug_frame_in_flange(cfg)


#: The flange axis behind the tool (flange origin to 0.2 m back along −z_flange) must stay this high
#: above the table top (the base frame's z = 0) at the pre-insertion and the seated pose for the
#: assembly's tool orientation to be kept, m; below it :func:`tool_turn` turns the tool about the plug
#: axis. (Every configuration of the 16-config sample the arm reached with the assembly's orientation
#: has ≥ 0.118 m; those refused for an arm–table/grid collision have ≤ −0.03 m.)
TOOL_CLEARANCE_M = 0.06
#: Turns of the tool about the plug axis that leave the task unchanged: multiples of 2π/N_LATCHES map
#: the latch pads onto pads and the socket's sector chords onto chords (SOCKET_SECTORS is a multiple).
TOOL_TURN_STEP_RAD = 2 * math.pi / sp.N_LATCHES


def _rot_z4(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _flange_axis_clearance(cfg: Config, depth_m: float, turn: float) -> float:
    T_BF = tcp_pose_at_depth(cfg, depth_m) @ _rot_z4(turn) @ A.invert(A.plug_frame_in_flange(cfg))
    return float(min((T_BF[:3, 3] - t * T_BF[:3, 2])[2] for t in np.linspace(0.0, 0.2, 21)))


def tool_turn(cfg: Config, *depths_m: float) -> float:
    """Turn of the tool about the plug axis (rad, a multiple of :data:`TOOL_TURN_STEP_RAD`) used for
    every ``plug_tcp`` pose: 0 (the assembly's orientation, :func:`tcp_pose_at_depth`) when the flange
    axis clears the table by :data:`TOOL_CLEARANCE_M` at the given crest depths, else the turn that
    clears it most. Pure geometry; the plug and socket are symmetric under these turns, so the task is
    the same, only the wrist comes from the other side (arm–table collisions otherwise refuse steeply
    tilted setups)."""
    def clearance(turn):
        return min(_flange_axis_clearance(cfg, d, turn) for d in depths_m)
    if clearance(0.0) >= TOOL_CLEARANCE_M:
        return 0.0
    turns = [k * TOOL_TURN_STEP_RAD for k in range(sp.N_LATCHES)]
    return max(turns, key=clearance)


def scene_info(config: str | Config) -> SceneInfo:
    """The task geometry of a configuration (pure geometry, no compilation).

    For the power-plug task the socket frame is the recess floor centre (``+z`` out of the recess),
    ``plug_tcp`` is the plug face centre with ``z`` along the pins, and there is one "groove": the
    seated pose, depth 0 (the plug face on the recess floor, pins at full depth); the pre-insertion
    pose has the pin tips :data:`PRE_INSERTION_TIP_GAP_M` out of the recess opening."""
    cfg = as_config(config)
    if is_power_plug(cfg):
        return _powerplug_info(cfg)
    T_BS = A.socket_frame(cfg)
    tip = A.invert(A.plug_frame_in_flange(cfg)) @ A.plug_tip_in_flange(cfg)
    tip_m = float(tip[2, 3])
    axis_in = -T_BS[:3, 2]
    depths = tuple(d * _MM for d in cfg.groove_depths_mm)
    o = T_BS[:3, 3].copy()
    turn = tool_turn(cfg, depths[cfg.target_groove], -(PRE_INSERTION_TIP_GAP_M + tip_m))
    return SceneInfo(
        config=cfg.code, socket_pos_m=o, socket_quat=_quat_of(T_BS), insertion_axis=axis_in,
        tcp_quat=_quat_of(tcp_pose_at_depth(cfg, 0.0) @ _rot_z4(turn)),
        pre_insertion_pos_m=o - (PRE_INSERTION_TIP_GAP_M + tip_m) * axis_in,
        groove_depths_m=depths, seated_pos_m=np.array([o + d * axis_in for d in depths]),
        target_groove=cfg.target_groove, target_depth_m=depths[cfg.target_groove], tip_from_tcp_m=tip_m)


def _powerplug_info(cfg: Config) -> SceneInfo:
    from poempel_cad import powerplug as ppcad
    from poempel_cad.powerplug_params import EuroplugParams, SocketInsertParams
    T_BS = ppcad.socket_frame(cfg)
    axis_in = -T_BS[:3, 2]
    o = T_BS[:3, 3].copy()
    pin_m = EuroplugParams().pin_length_mm * _MM
    recess_m = SocketInsertParams().recess_depth_mm * _MM
    # plug z = −socket z, pin line on x; the plug is symmetric under a half turn about its pins, so of
    # the two seated orientations take the one whose flange pose is nearer the POEMPEL task's for the
    # same holders (the arm's usual wrist range; the other can sit at the joint-7 limit)
    T_FP = ppcad.plug_frame_in_flange(cfg)
    R_ref = A.seated_flange_pose(cfg.replace(task="poempel", stiffness_level=0), 0.0)[:3, :3]

    def turn(T):
        R = T[:3, :3] @ A.invert(T_FP)[:3, :3]
        return math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R_ref.T @ R) - 1.0))))
    T_seated = min((T_BS @ np.diag([1.0, -1.0, -1.0, 1.0]), T_BS @ np.diag([-1.0, 1.0, -1.0, 1.0])), key=turn)
    return SceneInfo(
        config=cfg.code, socket_pos_m=o, socket_quat=_quat_of(T_BS), insertion_axis=axis_in,
        tcp_quat=_quat_of(T_seated),
        pre_insertion_pos_m=o - (recess_m + PRE_INSERTION_TIP_GAP_M + pin_m) * axis_in,
        groove_depths_m=(0.0,), seated_pos_m=np.array([o]), target_groove=0, target_depth_m=0.0,
        tip_from_tcp_m=pin_m)


# ------------------------------------------------------------------------------------------------
# Small mesh helpers
# ------------------------------------------------------------------------------------------------
def _manifold_arrays(m) -> tuple[np.ndarray, np.ndarray]:
    mesh = m.to_mesh64()
    return (np.asarray(mesh.vert_properties, dtype=float)[:, :3].copy(),
            np.asarray(mesh.tri_verts, dtype=np.int64).copy())


def _transform(T: np.ndarray, v: np.ndarray) -> np.ndarray:
    return v @ T[:3, :3].T + T[:3, 3]


def _mm_to_m(T_mm_part: np.ndarray) -> np.ndarray:
    """A part placement whose translation is in mm → in m (rotation unchanged)."""
    T = np.array(T_mm_part, dtype=float)
    T[:3, 3] *= _MM
    return T


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """SHA-256 (16 hex digits) of the source of :mod:`poempel_cad` and the top-level
    :mod:`poempel_sim` modules: part of every key of a cached visual mesh and of the scene manifest, so
    any change of the code that makes parts or scenes invalidates them."""
    import hashlib
    from pathlib import Path
    import poempel_cad
    h = hashlib.sha256(f"mujoco {mujoco.__version__}\n".encode())
    for root, pattern in ((Path(poempel_cad.__file__).parent, "**/*.py"), (Path(__file__).parent, "*.py")):
        for f in sorted(root.glob(pattern)):
            h.update(f.relative_to(root.parent).as_posix().encode() + b"\0")
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _cad_part_cached(name: str, cfg: Config, cache_dir=None) -> tuple[tuple[np.ndarray, np.ndarray], bool]:
    """Like :func:`_cad_part`, through the disk cache (:mod:`poempel_sim.meshcache`), keyed by the
    part name, the configuration and :func:`code_version`. Returns ``((v, f), hit)``."""
    import hashlib
    from . import meshcache
    key = hashlib.sha256(f"poempel-cadpart/1\n{name}\n{cfg.code}\n{code_version()}".encode()).hexdigest()
    cache = meshcache.MeshCache(cache_dir)
    got = cache.get(key)
    if got is not None:
        return got[0], True
    v, f = _cad_part(name, cfg)
    try:
        cache.put(key, [(v, f)])
    except OSError:
        pass  # a read-only cache only costs time
    return (v, f), False


def _cad_part(name: str, cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (m, print frame) and faces of a part from the CAD registry (:mod:`poempel_cad.build`),
    or for the power-plug parts from :func:`poempel_cad.powerplug.parts_for`."""
    if name.startswith("powerplug"):
        from poempel_cad import powerplug as ppcad
        v, f = _manifold_arrays(ppcad.parts_for(cfg)[name][0])
        return v * _MM, f
    from poempel_cad import build
    parts = build.discover_parts()
    if name not in parts:
        raise KeyError(f"the CAD registry has no part {name!r} (has {', '.join(parts)})")
    v, f = _manifold_arrays(parts[name].build(cfg))
    return v * _MM, f


def _prism(profile_xz: np.ndarray, half_width: float) -> tuple[np.ndarray, np.ndarray]:
    """A convex prism: an (x, z) convex polygon (counter-clockwise in x–z) extruded ±half_width in y."""
    k = len(profile_xz)
    v = np.array([(x, y, z) for y in (-half_width, half_width) for x, z in profile_xz])
    faces = []
    for i in range(1, k - 1):
        faces += [(0, i, i + 1), (k, k + i + 1, k + i)]
    for i in range(k):
        j = (i + 1) % k
        faces += [(i, j, k + j), (i, k + j, k + i)]
    return v, np.array(faces, dtype=np.int64)


def _fan_profile(center_height_mm: float, face_radius_mm: float, back_mm: float, floor_mm: float) -> np.ndarray:
    """The fan side profile of :func:`poempel_cad.fan.profile` (convex), m, floor raised to ``floor_mm``."""
    from poempel_cad import fan
    cs = fan.profile(center_height_mm, face_radius_mm, back_mm)
    pts = np.asarray(cs.to_polygons()[0], dtype=float)
    pts[:, 1] = np.maximum(pts[:, 1], floor_mm)
    # counter-clockwise in (x, z), without duplicates
    area = 0.5 * np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1])
    if area < 0:
        pts = pts[::-1]
    keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
    return pts[keep] * _MM


# ------------------------------------------------------------------------------------------------
# Scene
# ------------------------------------------------------------------------------------------------
@dataclass
class SceneBuild:
    """A scene spec and what the episode runner needs to drive it.

    Attributes
    ----------
    spec : mujoco.MjSpec
        Complete scene (``home`` keyframe included); compile with ``spec.compile()``.
    cfg : Config
    info : SceneInfo
    decomposer, controller : str
    panda : PandaHandles
    plug : PlugHandles
    phys : SnapFitPhysics
    home_q_rad, seated_q_rad : ndarray, shape (7,), rad
        IK solutions of the pre-insertion pose and of the target seated pose.
    fast : CartesianActuatorHandles or None
    socket : powerplug_physics.SocketHandles or None
        The power-plug socket's contact springs (power-plug task only).
    task : {"poempel", "powerplug"}
        For ``powerplug``, ``plug`` is a :class:`poempel_sim.powerplug_physics.PlugHandles` and ``phys``
        a :class:`~poempel_sim.powerplug_physics.PowerplugPhysics`.
    n_collision_pieces : dict
        Convex pieces per part.
    coacd_cache_hits : dict
        Per decomposed part: True if every hull set came from the cache.
    visual_cache_hits : dict
        Per drawn CAD part: True if its mesh came from the disk cache (:func:`_cad_part_cached`).
    timings_s : dict
    """

    spec: mujoco.MjSpec
    cfg: Config
    info: SceneInfo
    decomposer: str
    controller: str
    panda: P.PandaHandles
    plug: sp.PlugHandles
    phys: sp.SnapFitPhysics
    home_q_rad: np.ndarray
    seated_q_rad: np.ndarray
    fast: object = None
    socket: object = None
    task: str = "poempel"
    n_collision_pieces: dict = field(default_factory=dict)
    coacd_cache_hits: dict = field(default_factory=dict)
    visual_cache_hits: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)


class _Builder:
    def __init__(self, cfg: Config, decomposer: str, visual: bool, progress: bool, cache_dir,
                 coacd_threshold: float):
        self.cfg, self.decomposer, self.visual = cfg, decomposer, visual
        self.progress, self.cache_dir, self.coacd_threshold = progress, cache_dir, coacd_threshold
        self.pieces: dict[str, int] = {}
        self.cache_hits: dict[str, bool] = {}
        self.visual_hits: dict[str, bool] = {}
        self.spec = mujoco.MjSpec()

    # geometry helpers ---------------------------------------------------------------------------
    def mesh_geom(self, body, name: str, v: np.ndarray, f: np.ndarray | None, cls, rgba=None, **kw):
        self.spec.add_mesh(name=name, uservert=np.asarray(v, float).ravel().tolist(),
                           userface=[] if f is None else np.asarray(f, np.int64).ravel().tolist())
        g = body.add_geom(default=cls, name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, **kw)
        if rgba is not None:
            g.rgba = list(rgba)
        return g

    def visual_part(self, body, part: str, T_body_part: np.ndarray, rgba, mesh_name: str | None = None):
        if not self.visual:
            return
        (v, f), hit = _cad_part_cached(part, self.cfg, self.cache_dir)
        self.visual_hits[part] = hit
        self.mesh_geom(body, mesh_name or f"{part}_visual", _transform(T_body_part, v), f, self.cls_visual,
                       rgba=rgba)

    def coacd_part(self, body, part: str, T_body_part: np.ndarray, cls, rgba=None) -> int:
        from . import decompose as dc
        from . import meshcache
        (v, f), _ = _cad_part_cached(part, self.cfg, self.cache_dir)
        # cache status: look the key up before decomposing (the same key decompose_many uses)
        settings = dc.CoacdSettings(threshold=self.coacd_threshold)
        cv, cf = meshcache.canonical_mesh(v, f)
        cache = meshcache.MeshCache(self.cache_dir)
        key = meshcache.mesh_key(cv, cf, dc.cache_settings(settings))
        self.cache_hits[part] = cache.get(key) is not None
        hulls = dc.decompose_many({part: (v, f)}, threshold=self.coacd_threshold, cache_dir=self.cache_dir,
                                  progress=self.progress)[part]
        for i, (hv, hf) in enumerate(hulls):
            self.mesh_geom(body, f"{part}_hull_{i}", _transform(T_body_part, hv), hf, cls, rgba=rgba)
        self.pieces[part] = len(hulls)
        return len(hulls)

    def socket_coacd_class(self):
        """Class ``socket_coacd``: the contact softness the snap-fit physics is calibrated with
        (:mod:`poempel_sim.snapfit_physics`; the plug geoms have priority, so theirs is used)."""
        from poempel_cad.materials import FRICTION_RIGID_ON_RIGID
        dt = self.spec.option.timestep
        c = self.spec.add_default("socket_coacd", self.cls_collision)
        c.geom.solref = [2 * dt, 1.0]
        c.geom.solimp = list(sp.SOLIMP)
        c.geom.condim = 3
        c.geom.friction = [FRICTION_RIGID_ON_RIGID, 0.005, 0.0001]
        c.geom.rgba = [0.75, 0.75, 0.8, 1.0]
        return c

    # parts ----------------------------------------------------------------------------------------
    def build(self, controller: str, controller_config) -> SceneBuild:
        t0 = time.perf_counter()
        cfg, spec = self.cfg, self.spec
        spec.modelname = f"poempel_{cfg.code}"
        spec.compiler.degree = False
        sp.configure_options(spec, sp.TIMESTEP_S)   # the power-plug physics uses the same options
        spec.visual.global_.offwidth = 1280
        spec.visual.global_.offheight = 960
        spec.stat.center = [0.35, 0.0, 0.25]
        spec.stat.extent = 1.0
        world = spec.worldbody
        world.add_light(name="top", pos=[0.4, 0.0, 1.5], dir=[0, 0, -1])
        world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.2, 1.2, 0.05],
                       rgba=[0.75, 0.72, 0.68, 1.0], group=0)

        self.panda = P.add_panda(spec)
        self.cls_visual = spec.find_default("visual")
        self.cls_collision = spec.find_default("collision")
        self.grid()
        self.socket = None
        if is_power_plug(cfg):
            self.powerplug_socket()
            self.powerplug_plug()
        else:
            self.socket_holder_and_socket()
            self.plug_holder_and_plug()
        info = scene_info(cfg)
        fast = None
        if controller == "fast":
            from .control import CartesianImpedanceConfig
            from .fastpath import add_cartesian_actuators
            cc = CartesianImpedanceConfig() if controller_config is None else controller_config
            fast = add_cartesian_actuators(spec, site=TCP_SITE, target_body=TARGET_BODY,
                                           k_trans_n_per_m=cc.k_trans_n_per_m,
                                           k_rot_nm_per_rad=cc.k_rot_nm_per_rad,
                                           damping_ratio=cc.damping_ratio,
                                           target_pos_m=info.pre_insertion_pos_m, target_quat=info.tcp_quat)
        t_spec = time.perf_counter() - t0
        home_q, seated_q = self.home_keyframe(info, fast is not None)
        return SceneBuild(spec=spec, cfg=cfg, info=info, decomposer=self.decomposer, controller=controller,
                          panda=self.panda, plug=self.plug, phys=self.phys, home_q_rad=home_q,
                          seated_q_rad=seated_q, fast=fast, socket=self.socket,
                          task="powerplug" if is_power_plug(cfg) else "poempel", n_collision_pieces=dict(self.pieces),
                          coacd_cache_hits=dict(self.cache_hits), visual_cache_hits=dict(self.visual_hits),
                          timings_s={"spec": t_spec, "total": time.perf_counter() - t0})

    def grid(self):
        """Grid plates (collision: boxes), bracket and feet (drawn only), static."""
        from poempel_cad import grid as G
        g, spec = GridParams(), self.spec
        T_BG = A.robot_base_from_grid()
        body = spec.worldbody.add_body(name="grid", pos=T_BG[:3, 3].tolist())
        n = g.positions_per_plate
        size = G.plate_size_mm(g) * _MM
        for px in range(2):
            for py in range(2):
                ox, oy, oz = (c * _MM for c in G.plate_origin_in_grid_mm(px, py, g))
                # plate section spans [−pitch/2, size − pitch/2] from its origin (tongues not included)
                cx, cy = ox + 0.5 * size - 0.5 * g.pitch_mm * _MM, oy + 0.5 * size - 0.5 * g.pitch_mm * _MM
                t = g.plate_thickness_mm * _MM
                body.add_geom(default=self.cls_collision, name=f"grid_plate_{px}{py}",
                              type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * size, 0.5 * size, 0.5 * t],
                              pos=[cx, cy, oz + 0.5 * t])
                T_plate = A.translation(ox, oy, oz)
                self.visual_part(body, f"grid_plate_{px}{py}", T_plate, _RGBA["grid"])
                if self.visual:
                    (fv, ff), self.visual_hits["foot"] = _cad_part_cached("foot", self.cfg, self.cache_dir)
                    for k, (hx, hy) in enumerate(G.foot_hole_centres_mm(g)):
                        T_foot = A.translation(ox + hx * _MM, oy + hy * _MM,
                                               oz - FootParams().height_mm * _MM)
                        self.mesh_geom(body, f"foot_{px}{py}_{k}", _transform(T_foot, fv), ff, self.cls_visual,
                                       rgba=_RGBA["feet"])
        bx, by, bz = (c * _MM for c in G.bracket_origin_in_grid_mm(BracketParams(), g))
        self.visual_part(body, "bracket", A.translation(bx, by, bz), _RGBA["feet"])
        self.pieces["grid_plates"] = 4
        del n

    def socket_holder_and_socket(self):
        cfg, spec = self.cfg, self.spec
        hp = SocketHolderParams()
        T_BH = A.socket_holder_frame(cfg)
        holder = spec.worldbody.add_body(name="socket_holder", pos=T_BH[:3, 3].tolist(),
                                         quat=_quat_of(T_BH).tolist())
        self.visual_part(holder, "socket_holder", np.eye(4), _RGBA["holder"])
        if self.decomposer == "exact":
            s = 0.5 * hp.base_size_mm * _MM
            t = hp.base_thickness_mm * _MM
            holder.add_geom(default=self.cls_collision, name="socket_holder_base", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[s, s, 0.5 * t], pos=[0, 0, 0.5 * t])
            v, f = _prism(_fan_profile(hp.fan_center_height_mm, hp.fan_face_radius_mm, hp.fan_back_mm,
                                       hp.base_thickness_mm), 0.5 * hp.fan_width_mm * _MM)
            self.mesh_geom(holder, "socket_holder_fan", v, f, self.cls_collision)
            self.pieces["socket_holder"] = 2
        else:
            self.coacd_part(holder, "socket_holder", np.eye(4), self.cls_collision)

        T_HS = A.socket_in_holder(cfg)
        sock = holder.add_body(name="socket", pos=T_HS[:3, 3].tolist(), quat=_quat_of(T_HS).tolist())
        T_S_part = A.invert(T_HS) @ A.socket_part_in_holder(cfg)
        self.visual_part(sock, "socket", T_S_part, _RGBA["socket"])
        if self.decomposer == "coacd":
            self.coacd_part(sock, "socket", T_S_part, self.socket_coacd_class())
            sock.add_site(name="socket_top", size=[0.5e-3, 0, 0], group=4)
        else:
            sp.add_socket(sock, cfg, spec=spec)
            self.pieces["socket"] = sum(1 for g in sock.geoms if g.name.startswith("socket_wall_"))
        # the socket's own mass does not matter (static); the sensor-free static body needs none

    def _plug_holder(self, holder_part: str, adapter_part: str):
        """The plug holder on the flange (body ``plug_holder``, frame of its bottom face): the CAD
        parts drawn, collision from primitives (``exact``) or coacd, and an explicit inertia estimate.
        Returns the body and ``T_H_F`` (flange frame in the holder frame)."""
        cfg = self.cfg
        hp = PlugHolderParams()
        T_FH = A.plug_holder_in_flange(cfg)
        holder = self.panda.flange.add_body(name="plug_holder", pos=T_FH[:3, 3].tolist(),
                                            quat=_quat_of(T_FH).tolist())
        T_H_F = A.invert(T_FH)
        # adapter: print frame = flange frame (bolted on the flange face)
        self.visual_part(holder, adapter_part, T_H_F, _RGBA["holder"])
        self.visual_part(holder, holder_part, np.eye(4), _RGBA["holder"])
        ra, ta = 0.5 * hp.adapter_d_mm * _MM, hp.adapter_thickness_mm * _MM
        rb, tb = 0.5 * hp.base_d_mm * _MM, hp.base_thickness_mm * _MM
        if self.decomposer == "exact":
            holder.add_geom(default=self.cls_collision, name="plug_holder_adapter", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                            size=[ra, 0.5 * ta, 0], pos=[0, 0, -0.5 * ta])
            holder.add_geom(default=self.cls_collision, name="plug_holder_base", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                            size=[rb, 0.5 * tb, 0], pos=[0, 0, 0.5 * tb])
            v, f = _prism(_fan_profile(hp.fan_center_height_mm, hp.fan_face_radius_mm, hp.fan_back_mm,
                                       hp.base_thickness_mm), 0.5 * hp.fan_width_mm * _MM)
            self.mesh_geom(holder, "plug_holder_fan", v, f, self.cls_collision)
            self.pieces["plug_holder"] = 3
        else:
            self.coacd_part(holder, holder_part, np.eye(4), self.cls_collision)
            self.coacd_part(holder, adapter_part, T_H_F, self.cls_collision)
        # inertia of the printed holder: a solid disc of adapter + base + fan, explicit (geoms massless)
        holder.explicitinertial = True
        h_total = ta + tb + (hp.fan_center_height_mm + hp.fan_face_radius_mm) * _MM
        vol = math.pi * ra ** 2 * ta + math.pi * rb ** 2 * tb + \
            (hp.fan_face_radius_mm + hp.fan_back_mm) * hp.fan_width_mm * (hp.fan_center_height_mm + hp.fan_face_radius_mm) * _MM ** 3
        m = _PLA_PRINTED_DENSITY * vol
        holder.mass = m
        holder.ipos = [0.0, 0.0, 0.25 * h_total - ta]
        holder.inertia = [m * (3 * ra ** 2 + h_total ** 2) / 12] * 2 + [0.5 * m * ra ** 2]
        return holder, T_H_F

    def plug_holder_and_plug(self):
        cfg, spec = self.cfg, self.spec
        holder, T_H_F = self._plug_holder("plug_holder", "plug_holder_adapter")

        T_FP = A.plug_frame_in_flange(cfg)
        T_HP = T_H_F @ T_FP
        plug = holder.add_body(name="plug", pos=T_HP[:3, 3].tolist(), quat=_quat_of(T_HP).tolist())
        self.phys = sp.snapfit_physics(cfg.stiffness_level, timestep_s=spec.option.timestep)
        self.plug = sp.add_plug(plug, cfg, spec=spec, phys=self.phys)
        tip = A.invert(T_FP) @ A.plug_tip_in_flange(cfg)
        plug.add_site(name=TCP_SITE, size=[1e-3, 0, 0], group=4, rgba=[0, 1, 0, 1])
        plug.add_site(name="plug_tip", size=[0.5e-3, 0, 0], group=4, pos=tip[:3, 3].tolist())
        self.visual_part(plug, "plug", A.invert(T_FP) @ A.plug_part_in_flange(cfg), _RGBA["plug"])
        self.pieces["plug"] = len(self.plug.geoms) + len(self.plug.latch_geoms)
        # the plug only touches the socket: no contacts with the socket holder (see module doc)
        for b in ("plug", *self.plug.latch_bodies):
            spec.add_exclude(bodyname1=b, bodyname2="socket_holder")

    # power-plug task -------------------------------------------------------------------------------
    def _holder_collision(self, body, part: str, fan_center_height_mm: float, base_box: bool):
        """Collision of a holder: primitives (``exact``) or coacd of the CAD part."""
        hp = SocketHolderParams()
        if self.decomposer != "exact":
            self.coacd_part(body, part, np.eye(4), self.cls_collision)
            return
        s = 0.5 * hp.base_size_mm * _MM
        t = hp.base_thickness_mm * _MM
        body.add_geom(default=self.cls_collision, name=f"{part}_base", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[s, s, 0.5 * t], pos=[0, 0, 0.5 * t])
        v, f = _prism(_fan_profile(fan_center_height_mm, hp.fan_face_radius_mm, hp.fan_back_mm,
                                   hp.base_thickness_mm), 0.5 * hp.fan_width_mm * _MM)
        self.mesh_geom(body, f"{part}_fan", v, f, self.cls_collision)
        self.pieces[part] = 2

    def powerplug_socket(self):
        """The power-plug socket holder (CAD-2's holder, fan raised for the insert) and the insert with
        its contact springs (:func:`poempel_sim.powerplug_physics.add_powerplug_socket`)."""
        from poempel_cad import powerplug as ppcad
        from . import powerplug_physics as pph
        cfg, spec = self.cfg, self.spec
        T_BH = A.socket_holder_frame(cfg)
        holder = spec.worldbody.add_body(name="socket_holder", pos=T_BH[:3, 3].tolist(),
                                         quat=_quat_of(T_BH).tolist())
        self.visual_part(holder, "powerplug_socket_holder", np.eye(4), _RGBA["holder"])
        self._holder_collision(holder, "powerplug_socket_holder",
                               ppcad.socket_holder_params().fan_center_height_mm, True)
        T_HS = A.invert(T_BH) @ ppcad.socket_frame(cfg)
        sock = holder.add_body(name="socket", pos=T_HS[:3, 3].tolist(), quat=_quat_of(T_HS).tolist())
        self.visual_part(sock, "powerplug_socket", A.invert(_mm_to_m(ppcad.socket_origin_in_part_mm())),
                         _RGBA["socket"])
        self.pp_phys = pph.powerplug_physics(cfg.resistance_level, timestep_s=spec.option.timestep)
        self.socket = pph.add_powerplug_socket(sock, cfg, spec=spec, phys=self.pp_phys)
        sock.add_site(name="socket_top", size=[0.5e-3, 0, 0], group=4)
        self.pieces["socket"] = len(self.socket.geoms) + len(self.socket.contact_bodies)

    def powerplug_plug(self):
        """The Europlug on the CAD-2 plug holder (:func:`poempel_sim.powerplug_physics.add_powerplug_plug`)."""
        from poempel_cad import powerplug as ppcad
        from . import powerplug_physics as pph
        cfg, spec = self.cfg, self.spec
        holder, T_H_F = self._plug_holder("powerplug_holder", "powerplug_holder_adapter")
        T_HP = T_H_F @ ppcad.plug_frame_in_flange(cfg)
        plug = holder.add_body(name="plug", pos=T_HP[:3, 3].tolist(), quat=_quat_of(T_HP).tolist())
        self.plug = pph.add_powerplug_plug(plug, cfg, spec=spec)
        self.phys = self.pp_phys
        pin_m = pph.full_depth_m()
        plug.add_site(name=TCP_SITE, size=[1e-3, 0, 0], group=4, rgba=[0, 1, 0, 1])
        plug.add_site(name="plug_tip", size=[0.5e-3, 0, 0], group=4, pos=[0.0, 0.0, pin_m])
        self.visual_part(plug, "powerplug", A.invert(_mm_to_m(ppcad.plug_origin_in_part_mm())), _RGBA["plug"])
        self.pieces["plug"] = len(self.plug.geoms)
        spec.add_exclude(bodyname1="plug", bodyname2="socket_holder")

    # keyframe -------------------------------------------------------------------------------------
    def home_keyframe(self, info: SceneInfo, fast: bool) -> tuple[np.ndarray, np.ndarray]:
        if self.visual:
            # the drawn meshes do not change the kinematics: solve on the (cached) bare twin
            home, seated, qpos0 = _kinematic_solution(self.cfg.code, self.decomposer, self.cache_dir,
                                                      self.coacd_threshold)
        else:
            home, seated, qpos0 = _solve_home(self.spec, self.cfg, info)
        qpos = qpos0.copy()
        qpos[_ARM_QPOS] = home
        key = self.spec.add_key(name="home", qpos=qpos.tolist(), ctrl=[0.0] * len(self.spec.actuators))
        if fast:
            key.mpos = info.pre_insertion_pos_m.tolist()
            key.mquat = info.tcp_quat.tolist()
        return home, seated


_ARM_QPOS = slice(0, 7)
"""The arm joints come first in every scene (add_panda is called before anything with joints)."""


def _solve_home(spec: mujoco.MjSpec, cfg: Config, info: SceneInfo):
    """IK of the pre-insertion and the seated pose: among the IK solutions from several seeds, the
    one with the largest joint-limit margin whose arm and tool are clear of the setup."""
    model = spec.compile()
    if not np.array_equal(P.arm_qpos_indices(model), np.arange(7)):
        raise RuntimeError("the arm joints must be the first seven qpos entries of the scene")
    data = mujoco.MjData(model)
    homes = _solve_pose(model, data, info.pre_insertion_pos_m, info.tcp_quat, cfg,
                        "pre-insertion pose (plug tip 30 mm out of the socket)")
    first_error = None
    for home in homes:
        try:
            _check_clear(model, data, home, cfg, "pre-insertion pose")
            seated = _solve_pose(model, data, info.target_seated_pos_m, info.tcp_quat, cfg,
                                 f"seated pose (groove {cfg.target_groove + 1})", seeds=[home], first_only=True)[0]
            _check_clear(model, data, seated, cfg, "seated pose")
            return home, seated, model.qpos0.copy()
        except ValueError as e:
            first_error = first_error or e
    raise first_error


@functools.lru_cache(maxsize=64)
def _kinematic_solution(code: str, decomposer: str, cache_dir, coacd_threshold: float):
    b = _Builder(decode(code), decomposer, False, False, cache_dir, coacd_threshold).build("cartesian", None)
    model = b.spec.compile()
    return b.home_q_rad, b.seated_q_rad, model.qpos0.copy()


def _ik_seeds(target_pos: np.ndarray) -> list[np.ndarray]:
    q1 = math.atan2(target_pos[1], target_pos[0])
    seeds = []
    for a1 in (q1, 0.0):
        for q7 in (math.pi / 4, -math.pi / 4, 3 * math.pi / 4, -3 * math.pi / 4):
            q = P.Q_HOME_RAD.copy()
            q[0], q[6] = a1, q7
            seeds.append(q)
    # reaching far/low (a stretched arm), and a flipped wrist for plug tilts
    for q7 in (math.pi / 4, -3 * math.pi / 4):
        seeds.append(np.array([q1, 0.3, 0.0, -1.6, 0.0, 1.9, q7]))
        seeds.append(np.array([q1, -0.3, 0.0, -2.2, 0.0, 3.0, q7]))
        seeds.append(np.array([q1, 0.0, 0.0, -2.0, 2.0, 1.0, q7]))
        seeds.append(np.array([q1, 0.0, 0.0, -2.0, -2.0, 1.0, q7]))
    return seeds


def _limit_margin(q: np.ndarray) -> float:
    return float(np.min(np.minimum(q - P.Q_MIN_RAD, P.Q_MAX_RAD - q)))


def _solve_pose(model, data, pos, quat, cfg: Config, what: str, seeds=None, first_only: bool = False) -> list:
    """IK solutions of ``plug_tcp`` for a pose from several seeds, best joint-limit margin first
    (duplicates removed).

    Raises ValueError (one line) naming the configuration and the limit when there is none."""
    sols, errors = [], []
    for q0 in (list(seeds) if seeds else []) + _ik_seeds(np.asarray(pos)):
        try:
            q = P.solve_ik(model, data, TCP_SITE, pos, quat, q0=q0, max_iters=400)
        except ValueError as e:
            errors.append(str(e))
            continue
        try:  # polish to well below a micrometre (zero drift when holding the home pose)
            q = P.solve_ik(model, data, TCP_SITE, pos, quat, q0=q, damping=1e-6, null_gain=0.0,
                           tol_pos_m=1e-9, tol_rot_rad=1e-8, max_iters=50)
        except ValueError:
            pass
        if not any(np.allclose(q, s, atol=1e-3) for s in sols):
            sols.append(q)
        if first_only:
            break
    if sols:
        return sorted(sols, key=_limit_margin, reverse=True)
    # prefer a message that names a joint limit
    named = [e for e in errors if re.search(r"\((joint\d[^)]*)\)", e)]
    detail = named[0] if named else errors[0]
    m = re.search(r"\((joint\d[^)]*)\)", detail)
    reason = (f"unreachable within the joint limits ({m.group(1)})" if m
              else "out of the arm's workspace (no IK solution within the joint limits)")
    raise SetupRefused(f"configuration {cfg.code} is refused: the {what} is {reason}")


def _robot_body_ids(model) -> set:
    """Bodies of the arm and tool (everything below link0, link0 included)."""
    base = model.body("link0").id
    out = set()
    for b in range(model.nbody):
        k = b
        while k > 0 and k != base:
            k = model.body_parentid[k]
        if k == base:
            out.add(b)
    return out


def _has_body(model, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def _below(model, b: int, root: int) -> bool:
    """Body ``b`` is ``root`` or in its subtree."""
    while b > 0 and b != root:
        b = model.body_parentid[b]
    return b == root


def _check_clear(model, data, q, cfg: Config, what: str) -> None:
    """Refuse a configuration whose robot or tool overlaps the environment at pose ``q`` (the
    plug–socket contacts of the task itself excepted)."""
    mujoco.mj_resetData(model, data)
    data.qpos[P.arm_qpos_indices(model)] = q
    mujoco.mj_forward(model, data)
    robot = _robot_body_ids(model)
    plug_bodies = {model.body("plug").id} | {model.body(f"latch{i}").id for i in range(sp.N_LATCHES)
                                              if _has_body(model, f"latch{i}")}
    socket_bodies = {b for b in range(model.nbody) if _below(model, b, model.body("socket").id)}
    worst = None
    for c in data.contact[:data.ncon] if data.ncon else []:
        b1, b2 = model.geom_bodyid[c.geom[0]], model.geom_bodyid[c.geom[1]]
        if (b1 in robot) == (b2 in robot):
            continue  # self-contacts are filtered by the model; environment-only pairs are static
        if {b1, b2} & plug_bodies and {b1, b2} & socket_bodies:
            continue
        if c.dist < -HOME_PENETRATION_TOL_M and (worst is None or c.dist < worst[0]):
            worst = (c.dist, c.geom[0], c.geom[1])
    if worst is not None:
        n1, n2 = model.geom(worst[1]).name or f"geom {worst[1]}", model.geom(worst[2]).name or f"geom {worst[2]}"
        raise SetupRefused(f"configuration {cfg.code} is refused: at the {what} {n1} collides with {n2} "
                           f"({-worst[0] * 1e3:.1f} mm overlap)")


def build_scene(config: str | Config, decomposer: str = "exact", *, controller: str = "cartesian",
                controller_config=None, visual: bool = True, progress: bool = False, cache_dir=None,
                coacd_threshold: float = COACD_THRESHOLD) -> SceneBuild:
    """Build the MjSpec of the whole scene of a configuration.

    Parameters
    ----------
    config : str or Config
    decomposer : {"exact", "mixed", "coacd"}
        Convex decomposition of the parts (see the module doc).
    controller : {"cartesian", "fast"}
        ``fast`` adds the mocap target and the in-MuJoCo Cartesian spring-damper on ``plug_tcp``.
    controller_config : CartesianImpedanceConfig, optional
        Gains of the ``fast`` actuators (default: the insertion defaults).
    visual : bool
        Add the CAD meshes as drawn geometry (off: faster compile, same physics).
    progress : bool
        Show coacd progress on stderr.
    cache_dir : path, optional
        Hull cache (default ``$POEMPEL_CACHE_DIR`` or ``~/.cache/poempel/hulls``).
    coacd_threshold : float

    Returns
    -------
    SceneBuild

    Raises
    ------
    ValueError
        One line: invalid configuration string, unknown decomposer/controller, or a configuration
        the robot cannot reach within its joint limits (naming the configuration and the limit) or
        whose robot collides with the setup at the pre-insertion or seated pose.
    """
    cfg = as_config(config)
    if decomposer not in DECOMPOSERS:
        raise ValueError(f"decomposer {decomposer!r} is unknown; allowed {', '.join(DECOMPOSERS)}")
    if controller not in CONTROLLERS:
        raise ValueError(f"controller {controller!r} is unknown; allowed {', '.join(CONTROLLERS)}")
    return _Builder(cfg, decomposer, visual, progress, cache_dir, coacd_threshold).build(controller, controller_config)


def compile_scene(build: SceneBuild) -> mujoco.MjModel:
    """Compile a scene and apply the compiled-model corrections of the snap-fit physics
    (:func:`poempel_sim.snapfit_physics.compensate_contact_softness`)."""
    model = build.spec.compile()
    if build.task == "powerplug":
        from . import powerplug_physics as pph
        pph.compensate_contact_softness(model, build.socket, build.phys, plug_body="plug")
    else:
        sp.compensate_contact_softness(model, build.plug, build.phys)
    return model


def spring_joints(build: SceneBuild) -> tuple:
    """The joints whose springs make the clicks: the plug's latch pads, or (power plug) the socket's
    contact springs."""
    return build.socket.contact_joints if build.task == "powerplug" else build.plug.latch_joints


class SeatedDetector:
    """The power-plug counterpart of :class:`poempel_sim.snapfit_physics.ClickDetector`: one event
    (index 0, "seated") the first time the plug reaches full pin depth
    (:func:`poempel_sim.powerplug_physics.seated`). ``depth_m`` is the depth of ``plug_tcp`` below
    the socket frame origin (the recess floor) along the insertion axis, as the episode computes it."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.events: list[tuple[float, int]] = []
        self.clicked: set[int] = set()

    def update(self, t_s: float, spring_q_m, depth_m: float) -> int | None:
        from . import powerplug_physics as pph
        if not self.events and pph.seated(pph.full_depth_m() + depth_m):
            self.events.append((t_s, 0))
            self.clicked.add(0)
            return 0
        return None


def click_detector(build: SceneBuild, dt_s: float):
    """The event detector of a scene: clicks (POEMPEL) or the seated event (power plug)."""
    if build.task == "powerplug":
        return SeatedDetector()
    return sp.ClickDetector(build.cfg, build.phys.interference_m, dt_s)


def seated_index(build: SceneBuild, depth_m: float) -> int | None:
    """Power plug: 0 when seated at full pin depth (``depth_m`` as in :class:`SeatedDetector`), else None."""
    from . import powerplug_physics as pph
    return 0 if pph.seated(pph.full_depth_m() + depth_m) else None
