"""A minimal insertion test rig: the socket fixed in the world, the plug on a driven prismatic joint.

The rig calibrates and checks the snap-fit physics without the robot. Bodies and joints:

* frame ``rig`` (turned for the horizontal orientation: socket axis along world ``+x``);
* socket pieces of :func:`poempel_sim.snapfit_physics.add_socket` in the frame ``socket`` (origin at
  the top face, ``+z`` out of the opening), fixed to the world body; force sensor ``socket_force``
  at site ``socket_top`` (the force the world exerts on the socket, socket frame);
* body ``carriage`` on slide joint ``drive`` along the socket's ``−z`` axis (``drive`` position
  = depth of the ridge crest below the top face, m), with position servo ``drive`` (stiffness
  :data:`DRIVE_KP_N_PER_M`, damping ratio 1 on the drive armature);
* body ``plug`` on two lateral slide joints ``lateral_x``/``lateral_y`` (stiffness
  :data:`LATERAL_K_N_PER_M`): the plug's small lateral compliance, so it centres itself in the bore;
  the plug frame is the body frame (origin at the ridge crest centre, ``+z`` towards the tip);
* the latch pads of :func:`poempel_sim.snapfit_physics.add_plug`.

:func:`run_insertion` drives the plug in at constant speed past the target groove, stops the drive,
releases it and lets the plug settle; :func:`analyse_insertion` extracts peaks, click drops and the
seated depth. :func:`main` regenerates the table and the figure in ``docs/simulation.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from poempel_cad import stiffness
from poempel_cad.config import Config
from poempel_cad.params import PlugParams, SocketParams

from . import exact_pieces as ep
from . import snapfit_physics as sp

#: Position-servo stiffness of the drive, N/m (0.2 mm lag at 40 N).
DRIVE_KP_N_PER_M = 2.0e5
#: Reflected inertia of the drive (armature of the drive joint), kg; sets ω = √(kp/m) = 1000 rad/s.
DRIVE_ARMATURE_KG = 0.2
#: Lateral compliance of the plug mount, N/m, and its armature, kg.
LATERAL_K_N_PER_M = 2.0e3
LATERAL_ARMATURE_KG = 0.05
#: Carriage mass (it hangs in gravity; keep small), kg.
CARRIAGE_MASS_KG = 1e-3
#: Mass given to the socket body (its weight is removed from the sensor reading), kg.
SOCKET_MASS_KG = 1e-3
#: Insertion speed, m/s.
SPEED_M_S = 5e-3
#: Start: the plug tip this far above the socket top face, m.
START_GAP_M = 0.5e-3
#: After the drive stops and releases, settle for this long, s.
SETTLE_S = 0.3


def add_socket_mount(spec: mujoco.MjSpec, horizontal: bool) -> tuple[mujoco.MjsBody, list]:
    """The rig's socket body ``socket_mount`` (welded to the world, a body of its own so that a force
    sensor can read it), socket axis up or, ``horizontal``, along world +x (gravity sideways).
    Returns the body and its quaternion."""
    rig_quat = [1.0, 0.0, 0.0, 0.0] if not horizontal else [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]
    mount = spec.worldbody.add_body(name="socket_mount", quat=rig_quat)
    mount.explicitinertial = True
    mount.mass = SOCKET_MASS_KG
    mount.inertia = [1e-9] * 3
    return mount, rig_quat


def build_rig(cfg: Config, *, horizontal: bool = False, plug: PlugParams = PlugParams(),
              socket: SocketParams = SocketParams(), timestep_s: float = sp.TIMESTEP_S,
              n_sectors: int = sp.SOCKET_SECTORS, impratio: float | None = None
              ) -> tuple[mujoco.MjSpec, sp.PlugHandles, sp.SnapFitPhysics]:
    """The rig's MjSpec for configuration ``cfg`` (uses its stiffness level and groove layout;
    ``impratio``: MuJoCo's friction impedance ratio, :func:`~poempel_sim.snapfit_physics.configure_options`)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"insertion_rig_{cfg.code}"
    sp.configure_options(spec, timestep_s, impratio)
    spec.compiler.degree = False
    phys = sp.snapfit_physics(cfg.stiffness_level, plug, socket, timestep_s)
    world = spec.worldbody
    mount, rig_quat = add_socket_mount(spec, horizontal)
    sp.add_socket(mount, cfg, spec=spec, socket=socket, plug=plug, n_sectors=n_sectors)
    spec.add_sensor(name="socket_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="socket_top")
    # carriage: plug frame z = socket -z, so rotate by pi about x relative to the socket frame
    rot = np.zeros(4)
    mujoco.mju_mulQuat(rot, np.array(rig_quat), np.array([0.0, 1.0, 0.0, 0.0]))
    carriage = world.add_body(name="carriage", quat=rot.tolist())
    carriage.explicitinertial = True
    carriage.mass = CARRIAGE_MASS_KG
    carriage.inertia = [1e-8] * 3
    carriage.add_joint(name="drive", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                       armature=DRIVE_ARMATURE_KG)
    body = carriage.add_body(name="plug")
    for name, axis in (("lateral_x", [1, 0, 0]), ("lateral_y", [0, 1, 0])):
        j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, armature=LATERAL_ARMATURE_KG)
        j.stiffness = [LATERAL_K_N_PER_M, 0.0, 0.0]
        j.damping = [2 * math.sqrt(LATERAL_K_N_PER_M * LATERAL_ARMATURE_KG), 0.0, 0.0]
    handles = sp.add_plug(body, cfg, spec=spec, plug=plug, socket=socket, phys=phys)
    kv = 2 * math.sqrt(DRIVE_KP_N_PER_M * DRIVE_ARMATURE_KG)
    act = spec.add_actuator(name="drive", target="drive", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=DRIVE_KP_N_PER_M, kv=kv)
    act.group = 1
    return spec, handles, phys


@dataclass
class InsertionTrace:
    """Time series of one rig insertion (one sample per timestep).

    Attributes
    ----------
    t_s : ndarray, shape (n,), s
    depth_m : ndarray, shape (n,), m
        Depth of the ridge crest below the socket top face.
    force_n : ndarray, shape (n,), N
        Axial force of the plug on the socket, positive pushing in (socket force sensor, its own
        weight removed).
    drive_force_n : ndarray, shape (n,), N
        Force of the drive servo on the carriage.
    latch_q_m : ndarray, shape (n, n_latches), m
        Latch joint positions (0 = free, negative = pressed in).
    released_at : int
        Sample index at which the drive was released.
    clicks : list of (time_s, groove)
        Clicks reported by :class:`poempel_sim.snapfit_physics.ClickDetector`.
    """

    cfg: Config
    horizontal: bool
    t_s: np.ndarray
    depth_m: np.ndarray
    force_n: np.ndarray
    drive_force_n: np.ndarray
    latch_q_m: np.ndarray
    released_at: int
    clicks: list = field(default_factory=list)
    phys: sp.SnapFitPhysics | None = None
    wall_s: float = 0.0


class RigDrive:
    """The rig's push, shared by the snap-fit and the power-plug rigs: the drive starts at
    ``q0_m``, is commanded along a ramp at ``speed_m_s`` to ``stop_m``, holds there ``hold_s``, is
    released (actuator group 1 disabled) and the plug settles ``settle_s``.

    Iterate :meth:`steps` for one ``mj_step`` each; :meth:`socket_force_n` is then the push the
    socket takes along its axis, N.

    Attributes
    ----------
    n_steps, released_at : int
        Steps of the whole programme, and the step at which the drive is released.
    drive_q, act : int
        The drive joint's qpos address and the drive actuator's id.
    weight_z_n : float, N
        The socket mount's weight along its ``+z`` axis: the world's hold on the socket carries it
        too, so it is added back to the sensor's reading.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, q0_m: float, stop_m: float, *,
                 speed_m_s: float, hold_s: float, settle_s: float, timestep_s: float):
        self.model, self.data = model, data
        self.q0_m, self.stop_m, self.speed_m_s, self.timestep_s = q0_m, stop_m, speed_m_s, timestep_s
        self.drive_q = model.jnt_qposadr[model.joint("drive").id]
        self.act = model.actuator("drive").id
        self._force_adr = model.sensor("socket_force").adr[0]
        mount = model.body("socket_mount").id
        data.qpos[self.drive_q] = q0_m
        data.ctrl[self.act] = q0_m
        mujoco.mj_forward(model, data)
        z_axis = data.xmat[mount].reshape(3, 3)[:, 2]
        self.weight_z_n = float(model.body_subtreemass[mount] * (model.opt.gravity @ z_axis))
        self._n_ramp = int(math.ceil((stop_m - q0_m) / speed_m_s / timestep_s))
        self.released_at = self._n_ramp + int(round(hold_s / timestep_s))
        self.n_steps = self.released_at + int(round(settle_s / timestep_s))

    def steps(self):
        """Yield each step's index after stepping; RuntimeError (one line) when the simulation diverges."""
        model, data = self.model, self.data
        for i in range(self.n_steps):
            if i < self._n_ramp:
                data.ctrl[self.act] = min(self.q0_m + self.speed_m_s * (i + 1) * self.timestep_s, self.stop_m)
            elif i == self.released_at:
                model.opt.disableactuator = 1 << 1  # release the drive (actuator group 1)
            mujoco.mj_step(model, data)
            if not np.isfinite(data.qacc).all() or data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                raise RuntimeError(f"simulation diverged at t = {data.time:.3f} s")
            yield i

    def socket_force_n(self) -> float:
        """The push on the socket along its axis now, N: the world holds the socket against it, so
        the sensor's +z is the push along -z, plus the mount's own weight."""
        return float(self.data.sensordata[self._force_adr + 2] + self.weight_z_n)


def run_insertion(cfg: Config, *, horizontal: bool = False, speed_m_s: float = SPEED_M_S,
                  target_groove: int | None = None, hold_s: float = 0.05, settle_s: float = SETTLE_S,
                  plug: PlugParams = PlugParams(), socket: SocketParams = SocketParams(),
                  timestep_s: float = sp.TIMESTEP_S, impratio: float | None = None) -> InsertionTrace:
    """Drive the plug in at ``speed_m_s`` until its crest reaches the target groove's depth (default:
    the configuration's target groove), hold ``hold_s``, release the drive and settle ``settle_s``.
    ``impratio``: MuJoCo's friction impedance ratio (:data:`poempel_sim.snapfit_physics.IMPRATIO`)."""
    import time
    wall = time.perf_counter()
    spec, handles, phys = build_rig(cfg, horizontal=horizontal, plug=plug, socket=socket, timestep_s=timestep_s,
                                    impratio=impratio)
    model = spec.compile()
    sp.compensate_contact_softness(model, handles, phys)
    data = mujoco.MjData(model)
    g = cfg.target_groove if target_groove is None else target_groove
    d_stop = cfg.groove_depths_mm[g] * 1e-3
    tip = ep.plug_profile(cfg, plug).segments[-1][1]
    q0 = -(tip + START_GAP_M)
    latch_q = np.array([model.jnt_qposadr[model.joint(j).id] for j in handles.latch_joints])
    drive = RigDrive(model, data, q0, d_stop, speed_m_s=speed_m_s, hold_s=hold_s, settle_s=settle_s,
                     timestep_s=timestep_s)
    n = drive.n_steps
    t = np.empty(n); depth = np.empty(n); force = np.empty(n); fdrive = np.empty(n)
    lq = np.empty((n, len(latch_q)))
    det = sp.ClickDetector(cfg, phys.interference_m, timestep_s, socket=socket)
    for i in drive.steps():
        t[i] = data.time
        depth[i] = data.qpos[drive.drive_q]
        force[i] = drive.socket_force_n()
        fdrive[i] = data.actuator_force[drive.act]
        lq[i] = data.qpos[latch_q]
        det.update(t[i], lq[i], depth[i])
    released = drive.released_at
    return InsertionTrace(cfg, horizontal, t, depth, force, fdrive, lq, released, det.events, phys,
                          time.perf_counter() - wall)


@dataclass(frozen=True)
class InsertionResult:
    """What one rig insertion showed, against the analytic model.

    Attributes
    ----------
    level : int
    horizontal : bool
    analytic_peak_n : float
        Analytic mating force W (poempel_cad.stiffness.insertion_force_n).
    edge_depths_m : tuple of float
        Depths of the edges the ridge is pushed past: the foot of the entrance chamfer and the lower
        edge of every groove before the target.
    peak_n : tuple of float
        Peak force at each of those edges, N.
    click_drop : tuple of float
        For each groove up to the target, ``1 − F_min/F_before``: F_before the largest force in the
        1 mm before the groove's upper edge, F_min the smallest from there to 1 mm past the groove
        depth (or to where the drive stopped).
    seated_depth_m : float
        Crest depth after the drive stopped at the target groove, was released and the plug settled.
    target_depth_m : float
    clicks : tuple of int
        Grooves reported by the ClickDetector, in order.
    wall_s : float
        Wall-clock time of the run, s.
    """

    level: int
    horizontal: bool
    analytic_peak_n: float
    edge_depths_m: tuple
    peak_n: tuple
    click_drop: tuple
    seated_depth_m: float
    target_depth_m: float
    clicks: tuple
    wall_s: float

    @property
    def peak_error(self) -> np.ndarray:
        """Relative error of each edge peak against W."""
        return np.asarray(self.peak_n) / self.analytic_peak_n - 1.0

    @property
    def seated_error_m(self) -> float:
        return self.seated_depth_m - self.target_depth_m


def analyse_insertion(trace: InsertionTrace, socket: SocketParams = SocketParams()) -> InsertionResult:
    """Peaks at the edges, click drops and the seated depth of a rig insertion (see InsertionResult)."""
    cfg = trace.cfg
    mm = 1e-3
    windows = sp.groove_window_m(cfg, socket)
    depths = [d * mm for d in cfg.groove_depths_mm]
    d_stop = float(np.max(trace.depth_m[: trace.released_at]))
    n_grooves = int(np.searchsorted(depths, d_stop + 1e-6))
    ramp = slice(0, trace.released_at)
    depth, force = trace.depth_m[ramp], trace.force_n[ramp]

    def window(lo, hi):
        sel = (depth >= lo) & (depth <= hi)
        if not sel.any():
            raise RuntimeError(f"no samples between {lo / mm:.2f} and {hi / mm:.2f} mm")
        return force[sel]

    from poempel_cad import socket as cad_socket
    entrance = cad_socket.entrance_depth_mm(socket) * mm
    edges = [entrance] + [windows[i][2] for i in range(n_grooves - 1)]
    peaks = tuple(float(window(e - 0.6 * mm, e + 0.6 * mm).max()) for e in edges)
    drops = []
    for i in range(n_grooves):
        top = windows[i][0]
        before = window(top - 1.0 * mm, top).max()
        after = window(top, min(depths[i] + 1.0 * mm, d_stop)).min()
        drops.append(float(1.0 - after / before))
    return InsertionResult(cfg.stiffness_level, trace.horizontal, stiffness.insertion_force_n(cfg.stiffness_level),
                           tuple(edges), peaks, tuple(drops), float(trace.depth_m[-1]), depths[n_grooves - 1],
                           tuple(g for _, g in trace.clicks), trace.wall_s)


def sweep(levels=range(16), *, groove_layout: int = 2, horizontal=(False, True)) -> list[InsertionResult]:
    """Insert every level to the last groove of ``groove_layout``, vertical and horizontal."""
    out = []
    for hz in horizontal:
        for level in levels:
            cfg = Config(stiffness_level=level, groove_layout=groove_layout,
                         target_groove=len(Config(groove_layout=groove_layout, target_groove=0).groove_depths_mm) - 1)
            out.append(analyse_insertion(run_insertion(cfg, horizontal=hz)))
    return out
