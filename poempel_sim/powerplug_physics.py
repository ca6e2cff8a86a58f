"""Physics of the power-plug task, derived from the CAD: the socket insert's pin contact springs in
MuJoCo, the MjSpec builders for socket and plug, and a slow-insertion rig.

The contact springs
-------------------
Each leaf spring of the insert (:mod:`poempel_cad.powerplug`) is a **contact body** carrying the leaf's
bump (lead flank, crest, return flank; an exact convex prism) on a slide joint across the pin hole,
preloaded against its joint limit: the same mechanism as the POEMPEL plug's latch pads
(:mod:`poempel_sim.snapfit_physics`, REFERENCE §6), here in the socket. The pins are rigid. Everything
follows from the analytic model that gives the resistance table (:mod:`poempel_cad.contact_spring`):

* **Stiffness.** Joint stiffness ``k = E·b·h³/(4·L³)`` of the leaf at its bump, with ``L`` the
  level's free length; at rest the crest stands the interference ``y`` inside the pin radius, so the
  inserted pin holds each leaf at ``k·y = P`` (its preload).
* **Plug-in force.** The pin's tip edge meets the bump's lead flank (angle α) with Coulomb friction
  μ, so the axial force per leaf rises to ``k·y·(μ + tan α)/(1 − μ tan α)`` = the analytic ``W``; then
  it drops to the drag ``μ·k·y``. The simulated force is the analytic one by construction of the
  physics (bump geometry, spring, friction), not by fitting.
* **Contact softness.** solref = (2·dt, 1), solimp = (0.99, 0.99, 1 mm) as for the POEMPEL plug; the
  contact's compliance in series with the leaf would take ``c·f_n`` out of the interference, so the
  joint's spring reference is placed ``δ = c·f_n/cos α`` beyond its limit
  (:func:`compensate_contact_softness`, after compiling; ``c`` from the compiled inverse weights of the
  contact body and the plug body).
* **Dynamics.** The joint armature puts each contact body's natural frequency at
  :data:`SPRING_FREQUENCY_HZ` for every level, damping ratio :data:`SPRING_DAMPING_RATIO`.

Frames (SI): the **socket frame** has its origin at the centre of the recess floor (the insert face the
plug face lands on) and ``+z`` out of the recess; the **plug frame** has its origin at the centre of the
plug face (where the pins leave the body) and ``+z`` along the pins towards their tips. Both have the
pin line on their ``x`` axis. Inserted coaxially, plug ``z`` = −socket ``z``; the **insertion depth**
is the depth of the pin tips below the recess floor, ``pin_length − z_face`` (``z_face`` = plug face
height over the floor in the socket frame); it is ``pin_length`` (19 mm) when seated.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from poempel_cad import contact_spring as cs
from poempel_cad import powerplug as ppcad
from poempel_cad.config import Config
from poempel_cad.powerplug_params import EuroplugParams, SocketInsertParams

from .insertion_rig import (CARRIAGE_MASS_KG, DRIVE_ARMATURE_KG, DRIVE_KP_N_PER_M, LATERAL_ARMATURE_KG,
                            LATERAL_K_N_PER_M, SPEED_M_S, RigDrive, add_socket_mount)
from .snapfit_physics import configure_options as snapfit_configure_options
from .snapfit_physics import contact_classes

#: Timestep the physics is calibrated at, s (the control period).
TIMESTEP_S = 1e-3
#: Natural frequency of each contact body on its spring (sets its armature), Hz.
SPRING_FREQUENCY_HZ = 100.0
#: Damping ratio of a contact body.
SPRING_DAMPING_RATIO = 0.7
#: Outward travel of a contact body before its outer limit, m (more than the interference).
SPRING_TRAVEL_M = 0.6e-3
#: Contact impedance: constant d0 = dmax = 0.99 over a 1 mm transition, so the penetration is linear
#: in the force (the values the POEMPEL snap fit was calibrated with; kept here so that this
#: calibration does not move when that module is retuned).
SOLIMP = (0.99, 0.99, 1e-3, 0.5, 2.0)
#: Radial thickness of the fixed wall pieces, m.
WALL_M = 3e-3
#: Boxes around the recess wall.
RECESS_SECTORS = 24
#: Small explicit masses, kg (the contact bodies' inertia is their joint armature).
CONTACT_BODY_MASS_KG = 1e-4
PLUG_DENSITY_KG_PER_M3 = cs.PLUG_MATERIAL.density_kg_per_m3
SEATED_TOL_M = 0.5e-3
"""Success tolerance: the plug face within this distance of full pin depth."""


@dataclass(frozen=True)
class PowerplugPhysics:
    """Simulation parameters of one resistance level, all derived from the CAD model.

    Attributes
    ----------
    level : int
        Resistance level 0–15.
    n_springs : int
        Contact springs of the insert (both pins).
    spring_stiffness_n_per_m : float
        Stiffness of one leaf at its bump, N/m.
    interference_m : float
        Radial interference of a bump crest with the pin, m.
    friction : float
        Coulomb friction of pin on leaf.
    lead_angle_deg : float
        Lead flank angle of the bumps from the pin axis, deg.
    armature_kg, damping_n_s_per_m : float
        Joint armature and damping of a contact body.
    timestep_s : float
    solref : tuple
    solimp : tuple
    """

    level: int
    n_springs: int
    spring_stiffness_n_per_m: float
    interference_m: float
    friction: float
    lead_angle_deg: float
    armature_kg: float
    damping_n_s_per_m: float
    timestep_s: float
    solref: tuple[float, float]
    solimp: tuple[float, ...]

    def wedge_factor(self) -> float:
        t = math.tan(math.radians(self.lead_angle_deg))
        return (self.friction + t) / (1.0 - self.friction * t)

    @property
    def contact_force_n(self) -> float:
        """Preload of one leaf on the seated pin, N."""
        return self.spring_stiffness_n_per_m * self.interference_m

    @property
    def peak_force_n(self) -> float:
        """Analytic plug-in force of the whole plug, N."""
        return self.n_springs * self.contact_force_n * self.wedge_factor()

    @property
    def drag_force_n(self) -> float:
        """Sliding drag of the pins after the peak (and the withdrawal force), N."""
        return self.n_springs * self.friction * self.contact_force_n

    def flank_normal_force_n(self) -> float:
        a = math.radians(self.lead_angle_deg)
        return self.contact_force_n / (math.cos(a) - self.friction * math.sin(a))

    def contact_compliance_m_per_n(self, inv_weight_per_kg: float) -> float:
        d, dmax = self.solimp[0], self.solimp[1]
        tc, zeta = self.solref
        return (1.0 - d) / d ** 2 * inv_weight_per_kg * (dmax * tc * zeta) ** 2

    def spring_offset_m(self, inv_weight_per_kg: float) -> float:
        """Spring reference beyond the joint limit, m: the interference the contact takes at the peak."""
        return (self.contact_compliance_m_per_n(inv_weight_per_kg) * self.flank_normal_force_n()
                / math.cos(math.radians(self.lead_angle_deg)))


def powerplug_physics(level: int, s: SocketInsertParams = SocketInsertParams(),
                      timestep_s: float = TIMESTEP_S) -> PowerplugPhysics:
    """Derive the simulation parameters of resistance ``level`` from the CAD model (module doc)."""
    if timestep_s <= 0:
        raise ValueError(f"timestep_s = {timestep_s} must be positive")
    omega = 2 * math.pi * SPRING_FREQUENCY_HZ
    if omega * timestep_s > 1.0:
        raise ValueError(f"timestep {timestep_s} s is too long for contact springs at {SPRING_FREQUENCY_HZ} Hz")
    k = cs.spring_stiffness_n_per_m(level, s)
    m = k / omega ** 2
    return PowerplugPhysics(level=level, n_springs=cs.n_springs(s), spring_stiffness_n_per_m=k,
                            interference_m=cs.interference_m(s), friction=cs.FRICTION,
                            lead_angle_deg=s.lead_angle_deg, armature_kg=m,
                            damping_n_s_per_m=2 * SPRING_DAMPING_RATIO * math.sqrt(k * m),
                            timestep_s=timestep_s, solref=(2 * timestep_s, 1.0), solimp=SOLIMP)


# ------------------------------------------------------------------------------------------------
# Geometry in SI, from the CAD functions
# ------------------------------------------------------------------------------------------------
def bump_vertices_m(s: SocketInsertParams = SocketInsertParams(), p: EuroplugParams = EuroplugParams(),
                    back_m: float = 0.5e-3) -> np.ndarray:
    """Vertices (12, 3), m, of one bump as a convex prism in its body frame: hole axis = z axis
    (z = 0 at the recess floor, negative below), bump on the +y side, crest at ``crest_r``."""
    b = ppcad.bump_heights_mm(s, p)
    fr, cr = b["face_r"] * 1e-3, b["crest_r"] * 1e-3
    sec = [(fr + back_m, -b["flank_top"]), (fr, -b["flank_top"]), (cr, -b["crest_top"]),
           (cr, -b["crest_bottom"]), (fr, -b["bottom"]), (fr + back_m, -b["bottom"])]
    hw = 0.5 * s.spring_width_mm * 1e-3
    return np.array([(x, y, z * 1e-3) for x in (-hw, hw) for (y, z) in sec])


def full_depth_m(p: EuroplugParams = EuroplugParams()) -> float:
    """Insertion depth of a seated plug (the pin length), m."""
    return p.pin_length_mm * 1e-3


def seated(depth_m: float, p: EuroplugParams = EuroplugParams(), tol_m: float = SEATED_TOL_M) -> bool:
    """Success: the plug face within ``tol_m`` of full pin depth (``|depth − pin_length| ≤ tol``)."""
    return abs(depth_m - full_depth_m(p)) <= tol_m


def insertion_depth_m(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "",
                      p: EuroplugParams = EuroplugParams()) -> float:
    """Insertion depth, m, from the sites ``{prefix}powerplug_socket_face`` and
    ``{prefix}powerplug_plug_face``: pin length minus the plug face's height over the recess floor
    along the socket axis."""
    s = model.site(f"{prefix}powerplug_socket_face").id
    f = model.site(f"{prefix}powerplug_plug_face").id
    z = data.site_xmat[s].reshape(3, 3)[:, 2] @ (data.site_xpos[f] - data.site_xpos[s])
    return full_depth_m(p) - float(z)


# ------------------------------------------------------------------------------------------------
# MjSpec builders
# ------------------------------------------------------------------------------------------------
def _defaults(spec: mujoco.MjSpec, prefix: str) -> tuple:
    """Default classes ``{prefix}powerplug`` (root), ``…_socket_collision`` and ``…_plug_collision``,
    set up as the snap fit's (:func:`poempel_sim.snapfit_physics.contact_classes`) with this task's
    contact softness and the spring-on-pin friction."""
    (root, sock, plug), created = contact_classes(
        spec, (f"{prefix}powerplug", f"{prefix}powerplug_socket_collision", f"{prefix}powerplug_plug_collision"),
        SOLIMP)
    if created:  # children copy their parent when created, so each class gets the friction itself
        for cls in (root, sock, plug):
            cls.geom.friction = [cs.FRICTION, 0.005, 0.0001]
        sock.geom.rgba = [0.95, 0.95, 0.9, 1.0]
        plug.geom.rgba = [0.2, 0.2, 0.2, 1.0]
        plug.geom.priority = 1
    return root, sock, plug


def _box(body, cls, name, lo, hi, quat=(1.0, 0.0, 0.0, 0.0)):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return body.add_geom(default=cls, name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                         size=(0.5 * (hi - lo)).tolist(), pos=(0.5 * (hi + lo)).tolist(), quat=list(quat))


@dataclass(frozen=True)
class SocketHandles:
    """Names created by :func:`add_powerplug_socket`."""

    prefix: str
    contact_bodies: tuple[str, ...]
    contact_joints: tuple[str, ...]
    face_site: str
    geoms: tuple[str, ...]


def add_powerplug_socket(body: mujoco.MjsBody, cfg: Config, *, spec: mujoco.MjSpec, prefix: str = "",
                         s: SocketInsertParams = SocketInsertParams(), p: EuroplugParams = EuroplugParams(),
                         phys: PowerplugPhysics | None = None) -> SocketHandles:
    """Add the socket insert's collision pieces and its contact springs to ``body``.

    ``body``'s frame is the socket frame (recess floor centre, ``+z`` out of the recess, pin line on
    ``x``); the body must not move relative to the socket holder (no joint of its own). Created names:

    * geoms ``{prefix}pp_floor_*``, ``{prefix}pp_hole{i}_*``, ``{prefix}pp_recess_{k}`` (boxes, class
      ``{prefix}powerplug_socket_collision``): the recess floor with its two pin holes (square,
      side = hole diameter; the ±y sides open into the leaves' slots), the hole bottoms, the recess wall;
    * site ``{prefix}powerplug_socket_face`` at the origin;
    * bodies and slide joints ``{prefix}pp_spring{i}{side}`` (i = 0, 1 for the pins at −x, +x; side
      ``p``/``n`` for +y/−y), each with mesh geom ``{prefix}pp_spring{i}{side}`` (the bump). Joint position
      0 = at rest against the limit, negative = pushed out by the pin.

    Call :func:`compensate_contact_softness` after compiling.
    """
    phys = powerplug_physics(cfg.resistance_level, s, spec.option.timestep) if phys is None else phys
    _, sock_cls, _ = _defaults(spec, prefix)
    mm = 1e-3
    a = 0.5 * s.pin_hole_d_mm * mm
    hx, hy = (v * mm for v in ppcad.slot_extent_mm(s))
    D = s.pin_hole_depth_mm * mm
    R = 0.5 * s.recess_d_mm * mm
    w = WALL_M
    x0 = 0.5 * s.pin_pitch_mm * mm
    geoms = []

    def box(name, lo, hi, quat=(1.0, 0.0, 0.0, 0.0)):
        _box(body, sock_cls, f"{prefix}{name}", lo, hi, quat)
        geoms.append(f"{prefix}{name}")

    # floor between and outside the hole columns (the plug face lands on z = 0)
    box("pp_floor_mid", (-(x0 - a), -R, -D), (x0 - a, R, 0.0))
    for i, sx in enumerate((-1, 1)):
        box(f"pp_floor_out{i}", (min(sx * (x0 + a), sx * R), -R, -D), (max(sx * (x0 + a), sx * R), R, 0.0))
        xc = sx * x0
        box(f"pp_floor_col{i}p", (xc - a, hy, -D), (xc + a, R, 0.0))
        box(f"pp_floor_col{i}n", (xc - a, -R, -D), (xc + a, -hy, 0.0))
        box(f"pp_hole{i}_bottom", (xc - a, -hy, -D - w), (xc + a, hy, -D))
    n = RECESS_SECTORS
    half = R * math.tan(math.pi / n) + 0.2 * mm
    for k in range(n):
        th = 2 * math.pi * k / n
        c = (R + 0.5 * w)
        g = body.add_geom(default=sock_cls, name=f"{prefix}pp_recess_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                          size=[0.5 * w, half, 0.5 * s.recess_depth_mm * mm],
                          pos=[c * math.cos(th), c * math.sin(th), 0.5 * s.recess_depth_mm * mm],
                          quat=[math.cos(th / 2), 0, 0, math.sin(th / 2)])
        geoms.append(g.name)
    body.add_site(name=f"{prefix}powerplug_socket_face", size=[0.5e-3, 0, 0], group=4)

    verts = bump_vertices_m(s, p)
    spec.add_mesh(name=f"{prefix}pp_bump", uservert=verts.ravel().tolist())
    names_b, names_j = [], []
    for i, sx in enumerate((-1, 1)):
        for side, quat in (("p", [1.0, 0, 0, 0]), ("n", [0.0, 0, 0, 1.0])):    # n: turned 180° about z
            name = f"{prefix}pp_spring{i}{side}"
            cb = body.add_body(name=name, pos=[sx * x0, 0.0, 0.0], quat=quat)
            cb.explicitinertial = True
            cb.mass = CONTACT_BODY_MASS_KG
            cb.ipos = [0.0, float(verts[:, 1].mean()), float(verts[:, 2].mean())]
            cb.inertia = [1e-10] * 3
            j = cb.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, -1, 0],
                             range=[-SPRING_TRAVEL_M, 0.0], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                             armature=phys.armature_kg)
            j.stiffness = [phys.spring_stiffness_n_per_m, 0.0, 0.0]
            j.damping = [phys.damping_n_s_per_m, 0.0, 0.0]
            j.springref = phys.spring_offset_m(1.0 / phys.armature_kg)
            j.solref_limit = [2 * spec.option.timestep, 1.0]
            cb.add_geom(default=sock_cls, name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{prefix}pp_bump")
            names_b.append(name), names_j.append(name)
    return SocketHandles(prefix, tuple(names_b), tuple(names_j), f"{prefix}powerplug_socket_face", tuple(geoms))


@dataclass(frozen=True)
class PlugHandles:
    """Names created by :func:`add_powerplug_plug`."""

    prefix: str
    face_site: str
    geoms: tuple[str, ...]
    mass_kg: float


def add_powerplug_plug(body: mujoco.MjsBody, cfg: Config, *, spec: mujoco.MjSpec, prefix: str = "",
                       p: EuroplugParams = EuroplugParams(), set_inertia: bool = True) -> PlugHandles:
    """Add the Europlug's collision geometry to ``body`` (rigid pins).

    ``body``'s frame is the plug frame (plug face centre, ``+z`` along the pins, pin line on ``x``).
    Created names: geoms ``{prefix}pp_body`` (hexagonal prism, mesh), ``{prefix}pp_pin{i}_sleeve``,
    ``{prefix}pp_pin{i}_tip`` (cylinders), ``{prefix}pp_pin{i}_chamfer`` (mesh), class
    ``{prefix}powerplug_plug_collision``; site ``{prefix}powerplug_plug_face`` at the origin. With
    ``set_inertia`` the body gets the printed plug's mass (PLA, solid) as an explicit inertial.
    """
    _, _, plug_cls = _defaults(spec, prefix)
    mm = 1e-3
    hexv = np.asarray(ppcad.body_outline(p).to_polygons()[0]) * mm
    L = p.body_length_mm * mm
    body_v = np.vstack([np.c_[hexv, np.full(len(hexv), z)] for z in (-L, 0.0)])
    spec.add_mesh(name=f"{prefix}pp_body", uservert=body_v.ravel().tolist())
    body.add_geom(default=plug_cls, name=f"{prefix}pp_body", type=mujoco.mjtGeom.mjGEOM_MESH,
                  meshname=f"{prefix}pp_body")
    geoms = [f"{prefix}pp_body"]
    rs, rt = 0.5 * p.sleeve_d_mm * mm, 0.5 * p.pin_d_mm * mm
    zs, zl, c = p.sleeve_length_mm * mm, p.pin_length_mm * mm, p.tip_chamfer_mm * mm
    ns = 32
    ang = np.arange(ns) * 2 * math.pi / ns
    k = 1.0 / math.cos(math.pi / ns)          # circumscribed: the flats are at the nominal radius
    cham = np.concatenate([np.c_[r * k * np.cos(ang), r * k * np.sin(ang), np.full(ns, z)]
                           for r, z in ((rt, zl - c), (rt - c, zl))])
    spec.add_mesh(name=f"{prefix}pp_chamfer", uservert=cham.ravel().tolist())
    for i, sx in enumerate((-1, 1)):
        x = sx * 0.5 * p.pin_pitch_mm * mm
        body.add_geom(default=plug_cls, name=f"{prefix}pp_pin{i}_sleeve", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[rs, 0.5 * zs, 0], pos=[x, 0, 0.5 * zs])
        body.add_geom(default=plug_cls, name=f"{prefix}pp_pin{i}_tip", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[rt, 0.5 * (zl - c - zs), 0], pos=[x, 0, 0.5 * (zs + zl - c)])
        body.add_geom(default=plug_cls, name=f"{prefix}pp_pin{i}_chamfer", type=mujoco.mjtGeom.mjGEOM_MESH,
                      meshname=f"{prefix}pp_chamfer", pos=[x, 0, 0])
        geoms += [f"{prefix}pp_pin{i}_sleeve", f"{prefix}pp_pin{i}_tip", f"{prefix}pp_pin{i}_chamfer"]
    body.add_site(name=f"{prefix}powerplug_plug_face", size=[0.5e-3, 0, 0], group=4)
    mass = PLUG_DENSITY_KG_PER_M3 * ppcad.europlug(p).volume() * 1e-9
    if set_inertia:
        body.explicitinertial = True
        body.mass = mass
        wx, wy = p.body_width_mm * mm, p.body_thickness_mm * mm
        body.ipos = [0, 0, -0.5 * L]
        body.inertia = [mass * (wy ** 2 + L ** 2) / 12, mass * (wx ** 2 + L ** 2) / 12, mass * (wx ** 2 + wy ** 2) / 12]
    return PlugHandles(prefix, f"{prefix}powerplug_plug_face", tuple(geoms), mass)


def compensate_contact_softness(model: mujoco.MjModel, handles: SocketHandles, phys: PowerplugPhysics,
                                plug_body: str | None = None) -> np.ndarray:
    """Set each contact joint's spring reference in a compiled model from the compiled inverse weights
    of its body and (if given) the plug's body: ``Â = invweight(contact body) + invweight(plug)``.
    Returns the offsets, m."""
    extra = float(model.body_invweight0[model.body(plug_body).id, 0]) if plug_body else 0.0
    out = []
    for b, j in zip(handles.contact_bodies, handles.contact_joints):
        inv_w = float(model.body_invweight0[model.body(b).id, 0]) + extra
        off = phys.spring_offset_m(inv_w)
        model.qpos_spring[model.jnt_qposadr[model.joint(j).id]] = off
        out.append(off)
    return np.array(out)


def configure_options(spec: mujoco.MjSpec, timestep_s: float = TIMESTEP_S) -> None:
    """The global options the physics is calibrated with: those of the POEMPEL snap fit
    (:func:`poempel_sim.snapfit_physics.configure_options`), so both tasks share one scene setup."""
    snapfit_configure_options(spec, timestep_s)


# ------------------------------------------------------------------------------------------------
# Slow-insertion rig
# ------------------------------------------------------------------------------------------------
# The drive, lateral compliance, masses and speed are those of the POEMPEL rig (insertion_rig).
#: Start: pin tips this far above the recess floor, m.
START_GAP_M = 0.5e-3
#: The drive target goes this far past full depth (presses the face on the floor with kp·overshoot).
OVERDRIVE_M = 0.1e-3
SETTLE_S = 0.2


def build_rig(cfg: Config, *, horizontal: bool = False, s: SocketInsertParams = SocketInsertParams(),
              p: EuroplugParams = EuroplugParams(), timestep_s: float = TIMESTEP_S):
    """The rig's MjSpec: socket fixed (body ``socket_mount`` = socket frame, force sensor
    ``socket_force`` at its face site), plug on body ``plug`` (plug frame) with lateral slides
    ``lateral_x``/``lateral_y`` on a ``carriage`` driven by slide joint and position servo ``drive``
    along the socket's −z; ``drive`` position = insertion depth. Returns (spec, socket handles, plug
    handles, physics)."""
    if not cfg.is_power_plug:
        raise ValueError(f"configuration {cfg.code} is not a power-plug setup (S digit 3)")
    spec = mujoco.MjSpec()
    spec.modelname = f"powerplug_rig_{cfg.code}"
    configure_options(spec, timestep_s)
    spec.compiler.degree = False
    phys = powerplug_physics(cfg.resistance_level, s, timestep_s)
    world = spec.worldbody
    mount, rig_quat = add_socket_mount(spec, horizontal)
    sh = add_powerplug_socket(mount, cfg, spec=spec, s=s, p=p, phys=phys)
    spec.add_sensor(name="socket_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=sh.face_site)
    rot = np.zeros(4)
    mujoco.mju_mulQuat(rot, np.array(rig_quat), np.array([0.0, 1.0, 0.0, 0.0]))
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.array(rig_quat))
    pos = R.reshape(3, 3) @ np.array([0.0, 0.0, full_depth_m(p)])
    carriage = world.add_body(name="carriage", pos=pos.tolist(), quat=rot.tolist())
    carriage.explicitinertial = True
    carriage.mass = CARRIAGE_MASS_KG
    carriage.inertia = [1e-8] * 3
    carriage.add_joint(name="drive", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], armature=DRIVE_ARMATURE_KG)
    body = carriage.add_body(name="plug")
    for name, axis in (("lateral_x", [1, 0, 0]), ("lateral_y", [0, 1, 0])):
        j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, armature=LATERAL_ARMATURE_KG)
        j.stiffness = [LATERAL_K_N_PER_M, 0.0, 0.0]
        j.damping = [2 * math.sqrt(LATERAL_K_N_PER_M * LATERAL_ARMATURE_KG), 0.0, 0.0]
    ph = add_powerplug_plug(body, cfg, spec=spec, p=p)
    act = spec.add_actuator(name="drive", target="drive", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=DRIVE_KP_N_PER_M, kv=2 * math.sqrt(DRIVE_KP_N_PER_M * DRIVE_ARMATURE_KG))
    act.group = 1
    return spec, sh, ph, phys


@dataclass
class PowerplugTrace:
    """Time series of one rig insertion (one sample per timestep).

    Attributes
    ----------
    t_s, depth_m, force_n : ndarray, shape (n,)
        Time (s), insertion depth (m) and the axial force of the plug on the socket (N, pushing in,
        the socket's own weight removed).
    spring_q_m : ndarray, shape (n, n_springs)
        Contact joint positions (0 = at rest, negative = pushed out).
    released_at : int
        Sample index at which the drive was released.
    """

    cfg: Config
    horizontal: bool
    t_s: np.ndarray
    depth_m: np.ndarray
    force_n: np.ndarray
    spring_q_m: np.ndarray
    released_at: int
    phys: PowerplugPhysics
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def peak_force_n(self) -> float:
        """Largest force before the plug face nears the floor (depth < full − 1 mm), N."""
        full = float(self.depth_m.max()) if len(self.depth_m) else 0.0
        mask = self.depth_m[: self.released_at] < min(full, 0.019) - 1e-3
        return float(self.force_n[: self.released_at][mask].max())

    @property
    def final_depth_m(self) -> float:
        return float(self.depth_m[-1])

    @property
    def seated(self) -> bool:
        return seated(self.final_depth_m)


def run_insertion(cfg: Config, *, horizontal: bool = False, speed_m_s: float = SPEED_M_S,
                  hold_s: float = 0.05, settle_s: float = SETTLE_S, s: SocketInsertParams = SocketInsertParams(),
                  p: EuroplugParams = EuroplugParams(), timestep_s: float = TIMESTEP_S) -> PowerplugTrace:
    """Drive the plug in at ``speed_m_s`` to full pin depth (+ :data:`OVERDRIVE_M`), hold, release the
    drive and let it settle."""
    wall = time.perf_counter()
    spec, sh, ph, phys = build_rig(cfg, horizontal=horizontal, s=s, p=p, timestep_s=timestep_s)
    model = spec.compile()
    compensate_contact_softness(model, sh, phys, plug_body="plug")
    data = mujoco.MjData(model)
    qs = np.array([model.jnt_qposadr[model.joint(j).id] for j in sh.contact_joints])
    drive = RigDrive(model, data, -START_GAP_M, full_depth_m(p) + OVERDRIVE_M, speed_m_s=speed_m_s, hold_s=hold_s,
                     settle_s=settle_s, timestep_s=timestep_s)
    n = drive.n_steps
    t, depth, force = np.empty(n), np.empty(n), np.empty(n)
    sq = np.empty((n, len(qs)))
    for i in drive.steps():
        t[i] = data.time
        depth[i] = insertion_depth_m(model, data, p=p)
        force[i] = drive.socket_force_n()
        sq[i] = data.qpos[qs]
    released = drive.released_at
    return PowerplugTrace(cfg, horizontal, t, depth, force, sq, released, phys, time.perf_counter() - wall)


# ------------------------------------------------------------------------------------------------
# Docs: the resistance table and the force–depth figure
# ------------------------------------------------------------------------------------------------
def resistance_table(levels=range(cs.N_LEVELS), horizontal: bool = False) -> list[dict]:
    """Analytic and simulated (slow rig insertion) force of each level, one dict per level."""
    rows = []
    for lv in levels:
        tr = run_insertion(Config(stiffness_level=lv, groove_layout=0, target_groove=0, task="powerplug"),
                           horizontal=horizontal)
        an = cs.insertion_force_n(lv)
        rows.append({"level": lv, "free_length_mm": cs.resistance_level(lv).free_length_mm,
                     "stiffness_n_per_m": cs.spring_stiffness_n_per_m(lv), "analytic_n": an,
                     "simulated_n": tr.peak_force_n, "ratio": tr.peak_force_n / an,
                     "withdrawal_n": cs.withdrawal_force_n(lv), "final_depth_mm": 1e3 * tr.final_depth_m,
                     "seated": tr.seated})
    return rows


def plot_force_depth(path, levels=(0, 7, 15)) -> None:
    """Analytic and simulated force–depth curves of some levels, saved as PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=120)
    d = np.linspace(0.0, 19.0, 1901)
    for k, lv in enumerate(levels):
        color = f"C{k}"
        tr = run_insertion(Config(stiffness_level=lv, groove_layout=0, target_groove=0, task="powerplug"))
        m = slice(0, tr.released_at)
        keep = tr.depth_m[m] <= full_depth_m() - 0.05e-3
        f = tr.force_n[m][keep]
        alpha = 1.0 - math.exp(-2 * math.pi * 30.0 * TIMESTEP_S)     # 30 Hz low-pass against the chatter
        f_lp = np.empty_like(f)
        acc = 0.0
        for i, v in enumerate(f):
            acc += alpha * (v - acc)
            f_lp[i] = acc
        ax.plot(1e3 * tr.depth_m[m][keep], f, color=color, lw=0.5, alpha=0.35)
        ax.plot(1e3 * tr.depth_m[m][keep], f_lp, color=color, lw=1.2,
                label=f"level {lv:X} simulated, 30 Hz low-pass (raw peak {tr.peak_force_n:.1f} N)")
        ax.plot(d, cs.force_depth_n(lv, d), color=color, lw=1.6, ls="--",
                label=f"level {lv:X} analytic ({cs.insertion_force_n(lv):.1f} N)")
    ax.set_xlim(10.0, 19.5)
    ax.axvline(19.0, color="0.5", lw=0.8, ls=":")
    ax.text(18.9, ax.get_ylim()[1] * 0.9, "seated", ha="right", color="0.4", fontsize=8)
    ax.set_xlabel("insertion depth of the pin tips below the recess floor, mm")
    ax.set_ylabel("axial force on the socket, N")
    ax.set_title("Europlug into the type F insert: slow insertion at 5 mm/s")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    from poempel_cad.export import savefig_atomic
    savefig_atomic(fig, path)
    plt.close(fig)


def main() -> None:  # pragma: no cover - regenerates docs/power-plug.md's table and figure
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    (root / "docs" / "img").mkdir(parents=True, exist_ok=True)
    plot_force_depth(root / "docs" / "img" / "powerplug_force_depth.png")
    ppcad.plot_insert_section(root / "docs" / "img" / "powerplug_insert_section.png")
    print("| level | L (mm) | k per spring (N/m) | analytic plug-in (N) | simulated peak (N) | sim/analytic "
          "| analytic withdrawal (N) | seated depth (mm) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in resistance_table():
        print(f"| {r['level']:X} | {r['free_length_mm']:.2f} | {r['stiffness_n_per_m']:.0f} | {r['analytic_n']:.1f} "
              f"| {r['simulated_n']:.1f} | {r['ratio']:.3f} | {r['withdrawal_n']:.1f} | {r['final_depth_mm']:.3f} |")


if __name__ == "__main__":  # pragma: no cover
    main()
