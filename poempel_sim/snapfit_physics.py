"""Snap-fit physics of the TPU plug in the rigid socket, derived from the CAD, and its MjSpec builders.

The click mechanism
-------------------
The plug's annular ridge is modelled as ``n`` latch pads on radial slide joints (REFERENCE §6, "clicks
that worked"). Each pad carries a sector of the ridge section (lead flank, crest, return flank, see
:func:`poempel_sim.exact_pieces.latch_pad`); at rest it sits against its outer joint limit with its
crest at the ridge radius. Everything else follows from the analytic snap-fit model that gives
``parts.json`` its insertion force (:mod:`poempel_cad.stiffness`):

* **Stiffness.** The annular model gives the ridge's radial stiffness ``k_ridge = P/y`` (N/m). The ``n``
  pads act in parallel on the radial interference ``y``, so each gets ``k = k_ridge/n`` and the
  radial force summed over the pads is ``n·k·y = P``.
* **Mating force.** A pad pressed by the bore edge on its lead flank (angle α from the axis) with
  Coulomb friction μ carries the axial force ``k·y·(μ + tan α)/(1 − μ tan α)``; summed over the pads
  this is the analytic ``W = P·(μ + tan α)/(1 − μ tan α)``. The simulated force is therefore the
  analytic one by construction of the physics — pads, flanks and friction — not by fitting.
* **Friction.** μ = :data:`poempel_cad.materials.FRICTION_TPU_ON_RIGID` (0.6) on every plug geom; the
  plug geoms have contact priority, so each plug–socket contact is the TPU-on-rigid pair.
* **Contact softness.** solref = (2·dt, 1): the stiffest time constant MuJoCo accepts (it clamps to
  ≥ 2·dt), critically damped. solimp = :data:`SOLIMP`: impedance 0.5 at first touch rising to 0.99
  within 10 µm. At equilibrium MuJoCo's soft constraint satisfies ``R·f = K·d·r`` with
  ``R = (1 − d)/d·Â`` and ``K = 1/(d_max·τ·ζ)²`` (``Â``: the body's ``body_invweight0``), so a
  contact point is a nonlinear spring ``f = d(r)²·r/((1 − d(r))·Â·(d_max·τ·ζ)²)``
  (:meth:`SnapFitPhysics.contact_force_n`), in series with the pad spring.
* **Correction by physics.** At the peak a groove edge presses the pad's lead flank with
  ``f_n = k·y/(cos α − μ sin α)`` over :data:`EDGE_CONTACT_POINTS` contact points; the penetration
  ``r`` solving the law above (6–9 µm here) would take ``r/cos α`` out of the interference. The pad's
  spring reference is placed that far outside its joint limit (a preload ``k·r/cos α`` against the
  limit). ``Â`` depends on the compiled model, so :func:`compensate_contact_softness` sets it after
  compilation; the builders set an estimate from the pad's armature.
* **Latch dynamics.** Each pad's joint armature is chosen so that the pad's natural frequency is
  :data:`LATCH_FREQUENCY_HZ` at every level (``m = k/ω²``), with damping ratio
  :data:`LATCH_DAMPING_RATIO` (``c = 2ζ√(k m)``): the integrator sees the same ``ω·dt`` for the
  softest and the stiffest plug. The joint limit uses ``solreflimit = (2·dt, 1)``.

Everything is SI. The plug frame has its origin at the centre of the ridge crest on the axis and
``+z`` from the collar to the tip; the socket frame has its origin at the centre of the top face and
``+z`` out of the opening.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from poempel_cad import stiffness
from poempel_cad.config import Config
from poempel_cad.materials import FRICTION_RIGID_ON_RIGID, FRICTION_TPU_ON_RIGID
from poempel_cad.params import PlugParams, SocketParams

from . import exact_pieces as ep

#: Control period and the timestep the physics is calibrated at, s.
TIMESTEP_S = 1e-3
#: MuJoCo's ``impratio`` in every scene: its default, 1, with which the rig was calibrated at
#: 5 mm/s. Its friction is soft: a pad pushed slowly creeps over the flank, so the peak force falls
#: with the insertion speed, to 34-43 % of the analytic W at 0.05-0.2 mm/s (docs/simulation.md,
#: "Rate dependence"). Table I and the sweep were measured with it.
IMPRATIO = 1.0
#: The impratio at which the rig's peaks stop depending on speed: within 0.3 % of W from
#: 0.05 to 1 mm/s and 2-3 % above it at 5 mm/s, at levels 3, 7, B and F. The scenes do not use
#: it yet: with it every experiment has to be measured again (docs/diagnosis.md, "Static friction tried").
IMPRATIO_RATE_INDEPENDENT = 100.0
#: Number of latch pads around the ridge.
N_LATCHES = 8
#: Natural frequency of each latch pad on its spring (sets its armature), Hz.
LATCH_FREQUENCY_HZ = 100.0
#: Damping ratio of a latch pad (REFERENCE §6: ≈0.7 gave clean clicks).
LATCH_DAMPING_RATIO = 0.7
#: Inward travel of a latch pad before it hits its inner limit, m (twice the interference).
LATCH_TRAVEL_M = 0.3e-3
#: Half-width of a latch pad (tangential), m; narrower than a socket sector chord.
LATCH_HALF_WIDTH_M = 0.2e-3
#: Sector prisms per socket layer (a multiple of N_LATCHES keeps each pad on a chord centre). The
#: inner vertices sit on the circumscribed radius, so the bore is never intruded; 16 sectors open the
#: polygonal bore by at most r·(1/cos(π/16) − 1) = 48 µm at the corners, between the pads.
SOCKET_SECTORS = 16
#: Collision bits (``contype``/``conaffinity``). Everything else in a scene keeps MuJoCo's default bit
#: 0. The socket pieces only set their own bit in ``contype`` (``conaffinity`` 0), so they collide with
#: nothing but the plug geoms, whose ``conaffinity`` has that bit: the arm, holders and grid never
#: test a pair against the hundreds of socket pieces. The groove bottoms (free radius larger than the
#: shaft can ever reach, see :func:`add_socket`) get a bit only the latch pads accept.
COLLISION_BIT_DEFAULT = 1
COLLISION_BIT_SOCKET = 2
COLLISION_BIT_GROOVE = 4
#: Contact impedance: 0.5 at first touch rising to 0.99 over 10 µm of penetration. The soft start keeps
#: sliding on the bore smooth (with a constant 0.7–0.99 the elliptic cone's normal/friction coupling
#: pushes the pads off the wall and sliding becomes a 110 Hz limit cycle); the stiff end keeps the
#: penetration on a flank at a few µm against the 150 µm interference.
SOLIMP = (0.5, 0.99, 10e-6, 0.5, 2.0)
#: Contact points MuJoCo makes when a groove edge (a line) presses a pad's flank (a plane).
EDGE_CONTACT_POINTS = 2
#: Contact margin of the latch pads, m; their meshes are eroded by the same distance, so the pads
#: collide like the exact ridge. The margin keeps a pad's contact active through the one-step
#: overshoots of the stiff contact (without it the contact drops for a step, the pad springs out and
#: sliding turns into a 110 Hz limit cycle).
CONTACT_MARGIN_M = 20e-6
#: Densities used for the small inertias of the plug parts, kg/m³.
_TPU_DENSITY = 1200.0


@dataclass(frozen=True)
class SnapFitPhysics:
    """Simulation parameters of one plug stiffness level, all derived from the CAD model.

    Attributes
    ----------
    level : int
        Stiffness level 0–15.
    n_latches : int
        Latch pads around the ridge.
    ridge_stiffness_n_per_m : float
        Radial stiffness of the whole ridge ``k_ridge = P/y`` (poempel_cad.stiffness), N/m.
    latch_stiffness_n_per_m : float
        Radial stiffness of one pad, ``k_ridge/n``, N/m.
    interference_m : float
        Radial interference of the ridge crest in the bore, m.
    friction : float
        Coulomb friction of the plug (TPU) on the rigid socket.
    lead_angle_deg, return_angle_deg : float
        Flank angles from the axis, deg.
    latch_armature_kg : float
        Armature of a pad's slide joint, kg.
    latch_damping_n_s_per_m : float
        Viscous damping of a pad's slide joint, N·s/m.
    timestep_s : float
        Timestep the parameters are derived for, s.
    solref : tuple
        Contact and joint-limit solref (time constant s, damping ratio).
    solimp : tuple
        Contact solimp.
    """

    level: int
    n_latches: int
    ridge_stiffness_n_per_m: float
    latch_stiffness_n_per_m: float
    interference_m: float
    friction: float
    lead_angle_deg: float
    return_angle_deg: float
    latch_armature_kg: float
    latch_damping_n_s_per_m: float
    timestep_s: float
    solref: tuple[float, float]
    solimp: tuple[float, ...]

    @property
    def transverse_force_n(self) -> float:
        """Radial force P of the whole ridge at full interference, N."""
        return self.ridge_stiffness_n_per_m * self.interference_m

    def wedge_factor(self, angle_deg: float) -> float:
        t = math.tan(math.radians(angle_deg))
        return (self.friction + t) / (1.0 - self.friction * t)

    @property
    def peak_force_n(self) -> float:
        """Axial force at a groove edge (and at the bore entrance), N: ``n·k·y·wedge(α)`` = W."""
        return self.n_latches * self.latch_stiffness_n_per_m * self.interference_m * self.wedge_factor(self.lead_angle_deg)

    @property
    def drag_force_n(self) -> float:
        """Coulomb drag of the squeezed ridge sliding along the bore, N."""
        return self.friction * self.transverse_force_n

    def flank_normal_force_n(self) -> float:
        """Normal force on one pad's lead flank at full interference, N."""
        a = math.radians(self.lead_angle_deg)
        return self.latch_stiffness_n_per_m * self.interference_m / (math.cos(a) - self.friction * math.sin(a))

    def impedance(self, penetration_m: float) -> float:
        """MuJoCo's impedance ``d(r)`` of the contact at a penetration depth, from :attr:`solimp`."""
        d0, dmax, width, mid, power = self.solimp
        x = min(max(penetration_m / width, 0.0), 1.0)
        if x <= mid:
            y = x ** power / mid ** (power - 1)
        else:
            y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
        return d0 + y * (dmax - d0)

    def contact_force_n(self, penetration_m: float, inv_weight_per_kg: float) -> float:
        """Equilibrium force of one contact point at a penetration, N. MuJoCo's soft constraint holds
        ``R·f = K·d·r`` with ``R = (1 − d)/d·Â`` and ``K = 1/(d_max·τ·ζ)²``, so
        ``f = d²·r / ((1 − d)·Â·(d_max·τ·ζ)²)``."""
        d = self.impedance(penetration_m)
        dmax = self.solimp[1]
        tc, zeta = self.solref
        return d * d * penetration_m / ((1.0 - d) * inv_weight_per_kg * (dmax * tc * zeta) ** 2)

    def flank_penetration_m(self, inv_weight_per_kg: float, n_points: int = EDGE_CONTACT_POINTS) -> float:
        """Penetration of a groove edge into a pad's lead flank at full interference, m: the root of
        ``contact_force_n(r) = f_n/n_points`` (bisection)."""
        f = self.flank_normal_force_n() / n_points
        lo, hi = 0.0, self.interference_m
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.contact_force_n(mid, inv_weight_per_kg) < f else (lo, mid)
        return 0.5 * (lo + hi)

    def spring_offset_m(self, inv_weight_per_kg: float) -> float:
        """Outward offset of the pad's spring reference beyond its joint limit, m: the radial
        interference the contact penetration takes at the peak, ``r/cos α``."""
        return self.flank_penetration_m(inv_weight_per_kg) / math.cos(math.radians(self.lead_angle_deg))


def snapfit_physics(level: int, plug: PlugParams = PlugParams(), socket: SocketParams = SocketParams(),
                    timestep_s: float = TIMESTEP_S, n_latches: int = N_LATCHES) -> SnapFitPhysics:
    """Derive the simulation parameters of stiffness ``level`` from the CAD model (see module doc)."""
    if n_latches < 3:
        raise ValueError(f"n_latches = {n_latches} cannot centre the plug; use at least 3")
    if timestep_s <= 0:
        raise ValueError(f"timestep_s = {timestep_s} must be positive")
    k_ridge = stiffness.ridge_radial_stiffness_n_per_m(level, plug)
    k = k_ridge / n_latches
    omega = 2 * math.pi * LATCH_FREQUENCY_HZ
    if omega * timestep_s > 1.0:
        raise ValueError(f"timestep {timestep_s} s is too long for latches at {LATCH_FREQUENCY_HZ} Hz")
    m = k / omega ** 2
    return SnapFitPhysics(
        level=level, n_latches=n_latches, ridge_stiffness_n_per_m=k_ridge, latch_stiffness_n_per_m=k,
        interference_m=stiffness.radial_undercut_m(plug, socket), friction=FRICTION_TPU_ON_RIGID,
        lead_angle_deg=plug.lead_angle_deg, return_angle_deg=plug.return_angle_deg,
        latch_armature_kg=m, latch_damping_n_s_per_m=2 * LATCH_DAMPING_RATIO * math.sqrt(k * m),
        timestep_s=timestep_s, solref=(2 * timestep_s, 1.0), solimp=SOLIMP)


def configure_options(spec: mujoco.MjSpec, timestep_s: float = TIMESTEP_S, impratio: float | None = None) -> None:
    """Set the global options the snap-fit physics is calibrated with: the timestep, the
    implicitfast integrator, elliptic friction cones and the Newton solver. The constraint Jacobian
    is stored sparse: the same equations (results agree to rounding), but with dozens of latch
    contacts on the 15-dof arm + plug the Newton step runs about 40 % faster than with MuJoCo's
    default (dense below 60 dofs). ``impratio`` is MuJoCo's ratio of frictional to normal
    constraint impedance; None takes :data:`IMPRATIO` when called, so a diagnosis can set that
    module constant before it builds scenes in its process (``docs/static_friction_check.py``; the
    sweep's cache and the seeds' stamps do not record it)."""
    impratio = IMPRATIO if impratio is None else impratio
    if not impratio >= 1.0:
        raise ValueError(f"impratio = {impratio} must be at least 1 (MuJoCo's default is 1)")
    spec.option.timestep = timestep_s
    spec.option.impratio = impratio
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE


# ------------------------------------------------------------------------------------------------
# MjSpec builders
# ------------------------------------------------------------------------------------------------
def _spec_of(body: mujoco.MjsBody | mujoco.MjsFrame, spec: mujoco.MjSpec | None) -> mujoco.MjSpec:
    if spec is not None:
        return spec
    raise ValueError("pass the MjSpec that owns the body as spec=...")


def contact_classes(spec: mujoco.MjSpec, names: tuple[str, str, str], solimp) -> tuple[tuple, bool]:
    """The three default classes of a contact pair: a root (contacts at solref (2·dt, 1) and
    ``solimp``, condim 3, massless geoms, group 3, limit solref (2·dt, 1)) and its socket and plug
    children, named ``names``. Returns ``((root, socket, plug), created)``; existing classes are reused
    as they are (``created`` False), so a caller customises the children only when they are new."""
    found = [spec.find_default(n) for n in names]
    if all(f is not None for f in found):
        return tuple(found), False
    if any(f is not None for f in found):
        raise ValueError(f"default classes {names} exist only partly in the spec")
    dt = spec.option.timestep
    root = spec.add_default(names[0], spec.default)
    root.geom.solref = [2 * dt, 1.0]
    root.geom.solimp = list(solimp)
    root.geom.condim = 3
    root.geom.mass = 0.0  # inertials are explicit
    root.geom.group = 3
    root.joint.solref_limit = [2 * dt, 1.0]
    return (root, spec.add_default(names[1], root), spec.add_default(names[2], root)), True


def _defaults(spec: mujoco.MjSpec, prefix: str) -> tuple:
    """Default classes ``{prefix}snapfit`` (root), ``{prefix}socket_collision`` and
    ``{prefix}plug_collision`` (group 3), created once per prefix."""
    (root, sock, plug), created = contact_classes(
        spec, (f"{prefix}snapfit", f"{prefix}socket_collision", f"{prefix}plug_collision"), SOLIMP)
    if created:
        sock.geom.contype = COLLISION_BIT_SOCKET
        sock.geom.conaffinity = 0
        sock.geom.friction = [FRICTION_RIGID_ON_RIGID, 0.005, 0.0001]
        sock.geom.rgba = [0.75, 0.75, 0.8, 1.0]
        plug.geom.friction = [FRICTION_TPU_ON_RIGID, 0.005, 0.0001]
        plug.geom.priority = 1  # plug contacts use the TPU-on-rigid pair
        plug.geom.contype = COLLISION_BIT_DEFAULT
        plug.geom.conaffinity = COLLISION_BIT_DEFAULT | COLLISION_BIT_SOCKET
        plug.geom.rgba = [0.9, 0.45, 0.1, 1.0]
    return root, sock, plug


def add_socket(body: mujoco.MjsBody, cfg: Config, *, spec: mujoco.MjSpec, prefix: str = "",
               socket: SocketParams = SocketParams(), plug: PlugParams = PlugParams(),
               pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0), n_sectors: int = SOCKET_SECTORS,
               merge_convex: bool = True) -> mujoco.MjsFrame:
    """Add the socket's exact collision pieces to ``body`` (the socket holder, or the world).

    The pieces live in a frame ``{prefix}socket`` placed at ``pos``/``quat`` in ``body``: its origin is
    the centre of the socket's top face, ``+z`` out of the opening. Created names:

    * frame ``{prefix}socket``; site ``{prefix}socket_top`` at its origin;
    * meshes and geoms ``{prefix}socket_wall_{layer}_{sector}`` (class ``{prefix}socket_collision``),
      layer 0 at the bottom of the bore; a layer is a convex run of the profile
      (:func:`poempel_sim.exact_pieces.convex_runs`) with ``merge_convex`` (default), else one profile
      segment.

    Collision filtering: see :data:`COLLISION_BIT_SOCKET`.

    Returns the frame.
    """
    spec = _spec_of(body, spec)
    _, sock_cls, _ = _defaults(spec, prefix)
    frame = body.add_frame(name=f"{prefix}socket", pos=list(pos), quat=list(quat))
    pieces = ep.socket_pieces(cfg, socket, plug, n_sectors=n_sectors, merge_convex=merge_convex)
    runs = ep.convex_runs(ep.socket_profile(cfg, socket, plug)) if merge_convex else None
    # the shaft (radius r_s) is held in the bore lands (radius r_b) over its length, so it cannot reach a
    # wall whose free radius exceeds the land radius by more than the lateral play: such pieces (the groove
    # bottoms) only collide with the latch pads
    r_bore = 0.5 * socket.bore_d_mm * 1e-3
    for i, verts in enumerate(pieces):
        layer, sector = divmod(i, n_sectors)
        name = f"{prefix}socket_wall_{layer}_{sector}"
        spec.add_mesh(name=name, uservert=verts.ravel().tolist())
        g = body.add_geom(default=sock_cls, name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name)
        if runs is not None and min(min(r0, r1) for _, _, r0, r1 in runs[layer]) > r_bore + 0.1e-3:
            g.contype = COLLISION_BIT_GROOVE
        g.set_frame(frame)
    s = body.add_site(name=f"{prefix}socket_top", size=[0.5e-3, 0, 0], group=4)
    s.set_frame(frame)
    return frame


@dataclass(frozen=True)
class PlugHandles:
    """Names created by :func:`add_plug`."""

    prefix: str
    latch_bodies: tuple[str, ...]
    latch_joints: tuple[str, ...]
    latch_geoms: tuple[str, ...]
    crest_site: str
    geoms: tuple[str, ...]


def add_plug(body: mujoco.MjsBody, cfg: Config, *, spec: mujoco.MjSpec, prefix: str = "",
             plug: PlugParams = PlugParams(), socket: SocketParams = SocketParams(),
             phys: SnapFitPhysics | None = None, inv_weight_estimate_per_kg: float | None = None) -> PlugHandles:
    """Add the plug's collision geometry and its latch pads (bodies + radial slide joints) to ``body``.

    ``body``'s frame is the plug frame: origin at the centre of the ridge crest on the axis, ``+z``
    from the collar to the tip. Created names:

    * geoms ``{prefix}plug_collar`` and ``{prefix}plug_shaft`` (cylinders, collar face to tip), class
      ``{prefix}plug_collision``;
    * site ``{prefix}plug_crest`` at the origin;
    * bodies ``{prefix}latch{i}`` (i = 0..n−1, pad i points along angle 2πi/n from ``+x``), each
      with a slide joint ``{prefix}latch{i}`` along its radial axis (position 0 = crest at the ridge
      radius, at the upper joint limit; negative = pressed in) and a mesh geom ``{prefix}latch{i}``
      on mesh ``{prefix}latch_pad``.

    The spring reference of the latch joints is set for ``inv_weight_estimate_per_kg`` (default: the
    pad's own armature); call :func:`compensate_contact_softness` after compiling to use the
    compiled inertias.
    """
    spec = _spec_of(body, spec)
    phys = snapfit_physics(cfg.stiffness_level, plug, socket, spec.option.timestep) if phys is None else phys
    _, _, plug_cls = _defaults(spec, prefix)
    prof = ep.plug_profile(cfg, plug)
    (zc0, zc1, rc, _), (zs0, _, rs, _) = prof.segments[0], prof.segments[1]
    z_tip = prof.segments[-1][1]
    body.add_geom(default=plug_cls, name=f"{prefix}plug_collar", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[rc, 0.5 * (zc1 - zc0), 0], pos=[0, 0, 0.5 * (zc0 + zc1)])
    body.add_geom(default=plug_cls, name=f"{prefix}plug_shaft", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[rs, 0.5 * (z_tip - zs0), 0], pos=[0, 0, 0.5 * (zs0 + z_tip)])
    geoms = [f"{prefix}plug_collar", f"{prefix}plug_shaft"]
    # The plug body's own inertia (a solid TPU cylinder along the shaft) – explicit, small.
    L = z_tip - zc0
    mass = _TPU_DENSITY * math.pi * rs ** 2 * L
    body.explicitinertial = True
    body.mass = mass
    body.ipos = [0, 0, 0.5 * (zc0 + z_tip)]
    body.inertia = [mass * (3 * rs ** 2 + L ** 2) / 12] * 2 + [0.5 * mass * rs ** 2]
    body.add_site(name=f"{prefix}plug_crest", size=[0.5e-3, 0, 0], group=4)

    pad = ep.latch_pad(plug, LATCH_HALF_WIDTH_M, erode_m=CONTACT_MARGIN_M)
    spec.add_mesh(name=f"{prefix}latch_pad", uservert=pad.ravel().tolist())
    pad_mass = _TPU_DENSITY * 2 * LATCH_HALF_WIDTH_M * 0.5e-3 * 1e-3  # ≈ 0.2 mg (a small block)
    inv_w = (1.0 / phys.latch_armature_kg) if inv_weight_estimate_per_kg is None else inv_weight_estimate_per_kg
    offset = phys.spring_offset_m(inv_w)
    names_b, names_j, names_g = [], [], []
    for i in range(phys.n_latches):
        th = 2 * math.pi * i / phys.n_latches
        name = f"{prefix}latch{i}"
        lb = body.add_body(name=name, quat=[math.cos(th / 2), 0, 0, math.sin(th / 2)])
        lb.explicitinertial = True
        lb.mass = pad_mass
        lb.ipos = [0.5 * (pad[:, 0].min() + pad[:, 0].max()), 0, 0]
        lb.inertia = [1e-12, 1e-12, 1e-12]
        j = lb.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0],
                         range=[-LATCH_TRAVEL_M, 0.0], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                         armature=phys.latch_armature_kg)
        j.stiffness = [phys.latch_stiffness_n_per_m, 0.0, 0.0]
        j.damping = [phys.latch_damping_n_s_per_m, 0.0, 0.0]
        j.springref = offset
        j.solref_limit = [2 * spec.option.timestep, 1.0]
        lb.add_geom(default=plug_cls, name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{prefix}latch_pad",
                    margin=CONTACT_MARGIN_M,
                    conaffinity=COLLISION_BIT_DEFAULT | COLLISION_BIT_SOCKET | COLLISION_BIT_GROOVE)
        names_b.append(name), names_j.append(name), names_g.append(name)
    return PlugHandles(prefix, tuple(names_b), tuple(names_j), tuple(names_g), f"{prefix}plug_crest", tuple(geoms))


def latch_inv_weight(model: mujoco.MjModel, latch_body: str) -> float:
    """Approximate inverse mass ``Â`` (1/kg) of a latch–socket contact in a compiled model: the
    latch body's translational ``body_invweight0`` (the socket is fixed or far heavier)."""
    bid = model.body(latch_body).id
    return float(model.body_invweight0[bid, 0])


def compensate_contact_softness(model: mujoco.MjModel, handles: PlugHandles, phys: SnapFitPhysics) -> np.ndarray:
    """Set each latch joint's spring reference in a compiled model from its compiled inverse weight
    (see the module doc); returns the offsets, m."""
    out = []
    for b, j in zip(handles.latch_bodies, handles.latch_joints):
        off = phys.spring_offset_m(latch_inv_weight(model, b))
        model.qpos_spring[model.jnt_qposadr[model.joint(j).id]] = off
        out.append(off)
    return np.array(out)


# ------------------------------------------------------------------------------------------------
# State readers: seated groove and clicks
# ------------------------------------------------------------------------------------------------
def groove_window_m(cfg: Config, socket: SocketParams = SocketParams(),
                    plug: PlugParams = PlugParams()) -> list[tuple[float, float, float]]:
    """For each groove: (upper edge, depth, lower edge) in crest depth, m — the depths between which
    the bore is opened by the groove (its flanks included), and where the crest rests."""
    from poempel_cad import socket as cad_socket
    up, down = cad_socket.groove_land_mm(socket, plug)
    flank = cad_socket.groove_flank_length_mm(socket)
    return [((g - up - flank) * 1e-3, g * 1e-3, (g + down + flank) * 1e-3) for g in cfg.groove_depths_mm]


def seated_groove(depth_m: float, cfg: Config, socket: SocketParams = SocketParams(),
                  plug: PlugParams = PlugParams(), tol_m: float | None = None) -> int | None:
    """Index of the groove the ridge crest sits in at crest depth ``depth_m`` (below the socket top
    face, m), or None. The crest is seated in groove ``i`` when ``|depth − D_i| ≤ tol``; the default
    tolerance is the CAD's free play of the crest in a groove (±0.295 mm) plus 0.05 mm."""
    from poempel_cad import socket as cad_socket
    tol = (cad_socket.free_play_mm(socket, plug) + 0.05) * 1e-3 if tol_m is None else tol_m
    for i, d in enumerate(cfg.groove_depths_mm):
        if abs(depth_m - d * 1e-3) <= tol:
            return i
    return None


class ClickDetector:
    """Detect clicks from the simulator state: latch joint positions and the crest depth.

    A click into groove ``i`` is reported when the pads, pressed in while the ridge slides along the
    bore, spring back out (mean pad position rises above ``-release_frac·y``) while the crest is at
    groove ``i`` (:func:`seated_groove`). The latch positions are low-pass filtered first (first
    order, ``cutoff_hz``) against the ≈50 Hz sliding chatter.

    Parameters
    ----------
    cfg : Config
    interference_m : float
        Radial interference y of the ridge in the bore, m.
    dt_s : float
        Sample period, s.
    """

    def __init__(self, cfg: Config, interference_m: float = stiffness.radial_undercut_m(),
                 dt_s: float = TIMESTEP_S, cutoff_hz: float = 30.0, press_frac: float = 0.5,
                 release_frac: float = 0.2, socket: SocketParams = SocketParams()):
        self.cfg, self.y, self.socket = cfg, interference_m, socket
        self.windows = groove_window_m(cfg, socket)
        self.alpha = 1.0 - math.exp(-2 * math.pi * cutoff_hz * dt_s)
        self.press, self.release = press_frac, release_frac
        self.reset()

    def reset(self) -> None:
        self.q_f = 0.0
        self.pressed = False
        self.events: list[tuple[float, int]] = []
        self.clicked: set[int] = set()

    def update(self, t_s: float, latch_q_m, depth_m: float) -> int | None:
        """Feed one sample; returns the groove index if a click happened at this sample."""
        q = float(sum(latch_q_m)) / len(latch_q_m)  # np.mean of a few values, without its overhead
        self.q_f += self.alpha * (q - self.q_f)
        if self.q_f < -self.press * self.y:
            self.pressed = True
        elif self.pressed and self.q_f > -self.release * self.y:
            self.pressed = False
            g = next((i for i, (lo, _, hi) in enumerate(self.windows) if lo <= depth_m <= hi), None)
            if g is not None:
                self.events.append((t_s, g))
                self.clicked.add(g)
                return g
        return None
