"""One episode on the real scene: a configuration, a controller and a seed → :class:`EpisodeResult`.

The loop runs at the control rate, 1 kHz (:data:`poempel_sim.panda.CONTROL_PERIOD_S`). The physics
timestep is the one the snap-fit physics is calibrated at (:data:`poempel_sim.snapfit_physics.
TIMESTEP_S`, 1 ms); if it were shorter the loop would substep (``control_dt / timestep`` physics
steps per control step, target held).

Controlled point
----------------
Every commanded and actual pose is the pose of site ``plug_tcp``: the plug frame P, origin at the
centre of the plug's ridge crest on its axis, +z along the plug axis towards the tip (the insertion
direction). With the plug on the socket axis, the crest at depth ``d`` below the socket's top face is
the ``plug_tcp`` position ``socket_pos + d·insertion_axis`` (:class:`~poempel_sim.scene.SceneInfo`).

Controllers
-----------
``cartesian``
    :class:`poempel_sim.control.CartesianImpedance` computed in Python between ``mj_step1`` and
    ``mj_step2`` (null space, torque-rate limit, ``qfrc_bias``), torque motors.
``fast``
    The in-MuJoCo spring-damper of :mod:`poempel_sim.fastpath` (mocap target, six site actuators,
    gravcomp); gains from ``controller_config`` are written into the compiled model per episode.

Measured wrench
---------------
The flange force/torque sensor (:class:`poempel_sim.sensing.ToolWrenchSensor`, tool weight
removed, torque about ``plug_tcp``), Franka sign (what the tool exerts on the environment, base
frame), through :class:`poempel_sim.sensing.SensorModel` seeded from the episode's generator.

Snaps seen by policies
----------------------
Besides the :class:`~poempel_sim.episode_types.Observation` fields, a policy's observation carries
``n_clicks``: the number of clicks (:class:`~poempel_sim.episode_types.ClickEvent`) recorded up to the
previous step. Only the simulated demonstrator uses it (it hears the latch snap); the learned methods
use the measured wrench only.

Outcome and divergence
----------------------
Clicks come from :class:`poempel_sim.snapfit_physics.ClickDetector` on the latch joints and the crest
depth. The seated groove is read from the final state: crest depth inside a groove's play, plug on
the axis (lateral offset < :data:`SEATED_LATERAL_TOL_M`) and the latches sprung out. A NaN state,
any MuJoCo warning or a contact penetration beyond :data:`MAX_PENETRATION_M` raises
:class:`~poempel_sim.episode_types.SimulationDiverged` (one line); no result is returned.

The compiled model is cached per (configuration, decomposer, controller) in the process
(:func:`compiled_scene`); episodes on the same scene then only create a new ``MjData``. The cache is
not thread-safe: run parallel episodes in separate processes.
"""
from __future__ import annotations

import copy
import functools
import math
import time
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from poempel_cad.config import Config

from . import panda as P
from . import scene as S
from . import snapfit_physics as sp
from .episode_types import ClickEvent, EpisodeResult, Observation, Policy, SimulationDiverged

#: Contact penetration that ends an episode as diverged, m.
MAX_PENETRATION_M = 1e-3
#: Lateral offset of the plug from the socket axis up to which it counts as seated, m.
SEATED_LATERAL_TOL_M = 0.5e-3
#: Default duration when neither a trajectory nor a duration is given, s.
DEFAULT_DURATION_S = 1.0
#: Control steps of sensor noise drawn at a time (the episode's generator serves nothing else, so
#: this changes no measurement; :class:`~poempel_sim.sensing.SensorModel`).
NOISE_BLOCK = 1000
#: MuJoCo's state that fixes every later step (positions, velocities, actuation, controls, applied
#: forces, mocap, the solver's warm start and the time): what a resumed episode goes on from.
_RESUME_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass
class ResumePoint:
    """Where an episode stopped, for another episode to go on from (``run_episode(resume_from=)``).

    Attributes
    ----------
    physics : ndarray
        ``mj_getState(..., mjSTATE_INTEGRATION)`` after the last step.
    controller : dict
        :meth:`~poempel_sim.control.CartesianImpedance.carried_state` after the last step.
    detector : object
        A copy of the click detector after the last step.
    clicks : list of ClickEvent
    max_penetration_m : float, m
    """

    physics: np.ndarray
    controller: dict
    detector: object
    clicks: list
    max_penetration_m: float


@dataclass
class CompiledScene:
    """A compiled scene and its name lookups (shared by the episodes of one process)."""

    build: S.SceneBuild
    model: mujoco.MjModel
    compile_s: float
    tcp_site: int
    socket_site: int
    latch_qadr: np.ndarray
    home_key: int


@functools.lru_cache(maxsize=16)
def _compiled(code: str, decomposer: str, controller: str) -> CompiledScene:
    t0 = time.perf_counter()
    build = S.build_scene(code, decomposer, controller=controller, visual=False)
    model = S.compile_scene(build)
    return CompiledScene(
        build=build, model=model, compile_s=time.perf_counter() - t0,
        tcp_site=model.site(S.TCP_SITE).id, socket_site=model.site("socket_top").id,
        latch_qadr=np.array([model.jnt_qposadr[model.joint(j).id] for j in S.spring_joints(build)]),
        home_key=model.key("home").id)


def compiled_scene(config: str | Config, decomposer: str = "exact", controller: str = "cartesian") -> CompiledScene:
    """The compiled scene of a configuration (built once per process and key)."""
    cfg = S.as_config(config)
    return _compiled(cfg.code, decomposer, controller)


@functools.lru_cache(maxsize=64)
def _start_q(code: str, decomposer: str, controller: str, start_pos_m: tuple) -> np.ndarray:
    """Arm joints (rad) with ``plug_tcp`` at ``start_pos_m`` in the scene's tool orientation: the IK
    solution seeded from the home keyframe. One line ValueError when it is out of reach."""
    cs = compiled_scene(code, decomposer, controller)
    data = mujoco.MjData(cs.model)
    mujoco.mj_resetDataKeyframe(cs.model, data, cs.home_key)
    q_home = data.qpos[P.arm_qpos_indices(cs.model)].copy()
    try:
        return P.solve_ik(cs.model, data, S.TCP_SITE, np.asarray(start_pos_m), cs.build.info.tcp_quat,
                          q0=q_home, q_ref=q_home, max_iters=400)
    except ValueError as e:
        raise S.SetupRefused(f"configuration {code}: start pose {np.round(np.asarray(start_pos_m) * 1e3, 1)} mm "
                             f"is out of reach ({e})") from None


def _quat_of_mat(mat9, out) -> np.ndarray:
    mujoco.mju_mat2Quat(out, mat9)
    return out


def run_episode(config: str | Config, policy: Policy | None = None, seed: int = 0, *,
                target_pos_m=None, target_quat=None, duration_s: float | None = None,
                controller: str = "cartesian", controller_config=None, sensor_config=None,
                decomposer: str = "exact", record_every: int = 1, start_pos_m=None,
                keep_true_wrench: bool = False, keep_resume_point: bool = False,
                resume_from: EpisodeResult | None = None) -> EpisodeResult:
    """Run one episode from the ``home`` keyframe (pre-insertion pose), or from ``start_pos_m``.

    Parameters
    ----------
    config : str or Config
    policy : Policy, optional
        Called every control step with an :class:`Observation`; returns ``(pos_m, quat)`` or
        ``(pos_m, quat, done)`` for ``plug_tcp``. A policy with the attribute
        ``reads_orientation_and_velocity = False`` is given NaN for ``ee_quat`` and
        ``ee_vel_m_s``, which saves a Jacobian and a quaternion per step; the attribute counts
        on the policy object or its own class, not when inherited.
    seed : int
        Seed of the episode's ``np.random.default_rng`` (sensor noise and bias).
    target_pos_m : ndarray, shape (n, 3), m, optional
        Commanded ``plug_tcp`` positions at 1 kHz (instead of a policy).
    target_quat : ndarray, shape (n, 4) or (4,), optional
        Commanded orientations; default the aligned orientation ``SceneInfo.tcp_quat``.
    duration_s : float, s, optional
        Episode length. Default: the trajectory's length, or :data:`DEFAULT_DURATION_S`. A
        trajectory shorter than the duration holds its last row; with neither a policy nor a
        trajectory the target is the pre-insertion pose (holding).
    controller : {"cartesian", "fast"}
    controller_config : CartesianImpedanceConfig, optional
    sensor_config : SensorModelConfig, optional
        Default ``SensorModelConfig()`` (no noise, 30 Hz second-order low-pass).
    decomposer : {"exact", "mixed", "coacd"}
    record_every : int
        Keep every k-th control step in the time series (outcome uses every step).
    start_pos_m : sequence of 3 floats, m, optional
        Start with ``plug_tcp`` here (orientation ``SceneInfo.tcp_quat``) instead of at the
        pre-insertion pose: the arm starts at the IK solution nearest the home keyframe, and the
        command (and, without a policy, the hold target) starts there. Used when several setups of
        one experiment must share a start pose, as a robot returning to one home pose between
        demonstrations does.
    keep_true_wrench : bool
        Also keep the wrench before the sensor model, at every control step, in
        ``info["true_wrench_n"]`` (shape (steps, 6), N and N·m), so that :func:`resense` can give
        the same episode measured with another seed's noise.
    keep_resume_point : bool
        Also keep, in ``info["resume_point"]``, the :class:`ResumePoint` after the last step
        (needs ``keep_true_wrench``, ``record_every`` 1 and the ``cartesian`` controller).
    resume_from : EpisodeResult, optional
        An episode of the same setup and settings, run with ``keep_resume_point``, whose commands
        were this policy's for every one of its steps. This episode starts where it stopped and
        simulates only the steps after; its first steps are that episode's, measured by this
        episode's own sensor and seed. Physics is deterministic and the sensor does not act on it,
        so the result is bit for bit the one of running every step, *provided that* the policy
        would have sent the same commands and does not read what it was given before (an
        open-loop plan). The caller checks the commands (:class:`~poempel_sim.experiments.
        openloop.OpenLoopMemo`: a CIC replay of a demonstration on the demonstration's own setup);
        ``tests/test_sim_episode.py`` checks the bits.

    Returns
    -------
    EpisodeResult
        ``info`` holds ``steps``, ``wall_s``, ``steps_per_s``, ``controller``, ``decomposer``,
        ``compile_s`` (0 when cached), ``final_depth_m``, ``max_penetration_m``.

    Raises
    ------
    ValueError
        Bad configuration, arguments, or an unreachable configuration (one line).
    SimulationDiverged
        NaN, a MuJoCo warning or penetration > 1 mm (one line).
    """
    from .control import CartesianImpedance, CartesianImpedanceConfig, damping_from_stiffness
    from .sensing import SensorModel, SensorModelConfig, ToolWrenchSensor

    cfg = S.as_config(config)
    if controller not in S.CONTROLLERS:
        raise ValueError(f"controller {controller!r} is unknown; allowed {', '.join(S.CONTROLLERS)}")
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    if policy is not None and target_pos_m is not None:
        raise ValueError("give either a policy or a target trajectory, not both")
    if (keep_resume_point or resume_from is not None) and (controller != "cartesian" or record_every != 1
                                                           or not keep_true_wrench):
        raise ValueError("keep_resume_point and resume_from need controller='cartesian', record_every=1 "
                         "and keep_true_wrench=True")
    if resume_from is not None and ("resume_point" not in resume_from.info or resume_from.config != cfg.code):
        raise ValueError(f"resume_from must be an episode of {cfg.code} run with keep_resume_point=True")
    hits_before = _compiled.cache_info().hits
    cs = compiled_scene(cfg, decomposer, controller)
    compile_s = 0.0 if _compiled.cache_info().hits > hits_before else cs.compile_s
    model, info = cs.model, cs.build.info
    cc = CartesianImpedanceConfig() if controller_config is None else controller_config
    control_dt = P.CONTROL_PERIOD_S
    n_sub = max(1, int(round(control_dt / model.opt.timestep)))

    # target trajectory
    traj_pos = traj_quat = None
    if target_pos_m is not None:
        traj_pos = np.asarray(target_pos_m, dtype=float)
        if traj_pos.ndim != 2 or traj_pos.shape[1] != 3 or len(traj_pos) == 0:
            raise ValueError(f"target_pos_m must have shape (n, 3), got {traj_pos.shape}")
        if target_quat is None:
            traj_quat = np.broadcast_to(info.tcp_quat, (len(traj_pos), 4))
        else:
            traj_quat = np.asarray(target_quat, dtype=float)
            if traj_quat.shape == (4,):
                traj_quat = np.broadcast_to(traj_quat, (len(traj_pos), 4))
            if traj_quat.shape != (len(traj_pos), 4):
                raise ValueError(f"target_quat must have shape ({len(traj_pos)}, 4), got {traj_quat.shape}")
    if duration_s is None:
        duration_s = len(traj_pos) * control_dt if traj_pos is not None else DEFAULT_DURATION_S
    n = int(round(duration_s / control_dt))
    if n < 1:
        raise ValueError(f"duration_s = {duration_s} s is shorter than one control period")

    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, cs.home_key)
    start_p = info.pre_insertion_pos_m
    if start_pos_m is not None:
        start_p = np.asarray(start_pos_m, dtype=float)
        if start_p.shape != (3,) or not np.all(np.isfinite(start_p)):
            raise ValueError(f"start_pos_m must be 3 finite numbers (m), got {start_pos_m!r}")
        data.qpos[P.arm_qpos_indices(model)] = _start_q(cfg.code, decomposer, controller, tuple(start_p))
    if controller == "fast":
        from .fastpath import CartesianTarget
        tgt = CartesianTarget(model, cs.build.fast)
        k = np.array([cc.k_trans_n_per_m] * 3 + [cc.k_rot_nm_per_rad] * 3)
        d = damping_from_stiffness(k, cc.damping_ratio)
        ids = [model.actuator(a).id for a in cs.build.fast.actuator_names]
        model.actuator_biasprm[ids, 1] = -k
        model.actuator_biasprm[ids, 2] = -d
        tgt.set(data, start_p, info.tcp_quat)
        ctl = None
    else:
        ctl = CartesianImpedance(model, S.TCP_SITE, cc)
    mujoco.mj_forward(model, data)
    if ctl is not None:
        ctl.reset(data)
    sensor = ToolWrenchSensor(model, ref_site=S.TCP_SITE)
    smodel = SensorModel(SensorModelConfig() if sensor_config is None else sensor_config, 6, seed=rng,
                         noise_block=NOISE_BLOCK)
    detector = S.click_detector(cs.build, control_dt)   # clicks, or the power plug's "seated" event

    n_rec = (n + record_every - 1) // record_every
    t_log = np.empty(n_rec)
    cmd_pos, cmd_quat = np.empty((n_rec, 3)), np.empty((n_rec, 4))
    act_pos, act_quat = np.empty((n_rec, 3)), np.empty((n_rec, 4))
    wrench_log = np.empty((n_rec, 6))
    true_log = np.empty((n, 6)) if keep_true_wrench else None
    clicks: list[ClickEvent] = []

    tcp, sock = cs.tcp_site, cs.socket_site
    x_pos, x_mat = data.site_xpos[tcp], data.site_xmat[tcp]
    s_pos, s_mat = data.site_xpos[sock], data.site_xmat[sock]
    jacp = np.zeros((3, model.nv))
    vel = np.zeros(3)
    cmd_p = start_p.copy()
    cmd_q = info.tcp_quat.copy()
    wrench = np.zeros(6)
    obs = Observation(0.0, 0, x_pos.copy(), _quat_of_mat(x_mat, np.zeros(4)), np.zeros(3), wrench,
                      cmd_p, cmd_q)
    # a policy that reads neither its orientation nor its velocity is spared their ~3 µs per step
    full_obs = _reads_orientation_and_velocity(policy)
    if not full_obs:
        obs.ee_quat, obs.ee_vel_m_s = np.full(4, np.nan), np.full(3, np.nan)
    warnings, qpos, qvel = data.warning.number, data.qpos, data.qvel  # views into data
    finite_state = _finite_state_check(qpos, qvel)
    lq = cs.latch_qadr  # a view when the latch joints are consecutive (fancy indexing costs ~1 µs)
    latch_q = qpos[lq[0]:lq[-1] + 1] if len(lq) and np.array_equal(lq, np.arange(lq[0], lq[-1] + 1)) else None
    peak_force = 0.0
    max_pen = 0.0
    wall0 = time.perf_counter()
    steps = 0
    r = 0
    if resume_from is not None:
        rp, steps = resume_from.info["resume_point"], int(resume_from.info["steps"])
        if steps >= n:
            raise ValueError(f"resume_from has {steps} steps, not fewer than this episode's {n}")
        mujoco.mj_setState(model, data, rp.physics, _RESUME_STATE)
        ctl.restore_state(rp.controller)
        detector = copy.deepcopy(rp.detector)
        clicks, max_pen, r = list(rp.clicks), rp.max_penetration_m, steps
        t_log[:r], cmd_pos[:r], cmd_quat[:r] = resume_from.t_s, resume_from.commanded_pos_m, resume_from.commanded_quat
        act_pos[:r], act_quat[:r] = resume_from.actual_pos_m, resume_from.actual_quat
        true_log[:r] = resume_from.info["true_wrench_n"]
        for j in range(r):  # this episode's sensor over the first steps, as if it had measured them
            wrench = smodel.step(true_log[j])
            wrench_log[j] = wrench
            f = _force_norm(wrench)
            if f > peak_force:
                peak_force = f
    for k in range(steps, n):
        t = k * control_dt
        # 1. command
        if policy is not None:
            obs.t_s, obs.step = t, k
            obs.ee_pos_m = x_pos.copy()
            if full_obs:
                obs.ee_quat = _quat_of_mat(x_mat, np.zeros(4))
                mujoco.mj_jacSite(model, data, jacp, None, tcp)
                np.dot(jacp, data.qvel, out=vel)
                obs.ee_vel_m_s = vel.copy()
            obs.wrench_n = wrench.copy()
            obs.commanded_pos_m, obs.commanded_quat = cmd_p.copy(), cmd_q.copy()
            obs.n_clicks = len(clicks)  # snaps so far (the simulated operator "hears" them)
            out = policy(obs)
            cmd_p[:] = out[0]
            cmd_q[:] = out[1]
            done = bool(out[2]) if len(out) > 2 else False
        else:
            done = False
            if traj_pos is not None:
                j = min(k, len(traj_pos) - 1)
                cmd_p[:] = traj_pos[j]
                cmd_q[:] = traj_quat[j]
        # 2. physics (control held over the substeps)
        for _ in range(n_sub):
            if ctl is not None:
                mujoco.mj_step1(model, data)
                ctl.compute(data, cmd_p, cmd_q)
                mujoco.mj_step2(model, data)
            else:
                tgt.set(data, cmd_p, cmd_q)
                mujoco.mj_step(model, data)
        steps += 1
        # 3. divergence
        reason = _divergence(warnings, finite_state)
        if data.ncon:
            pen = -min(data.contact.dist.tolist())  # the view holds ncon rows; np.min costs 2 µs more
            if pen > max_pen:
                max_pen = pen
            if pen > MAX_PENETRATION_M and reason is None:
                g1, g2 = data.contact.geom[int(np.argmin(data.contact.dist[:data.ncon]))]
                reason = (f"contact penetration {pen * 1e3:.2f} mm exceeds {MAX_PENETRATION_M * 1e3:g} mm "
                          f"({model.geom(g1).name or g1} / {model.geom(g2).name or g2})")
        if reason is not None:
            raise SimulationDiverged(f"episode {cfg.code} seed {seed} ({controller}) diverged at "
                                     f"t = {data.time:.3f} s: {reason}")
        # 4. sensing (kinematics and sensors of the state the step started from; MuJoCo does not
        #    recompute them after integrating, so pose and wrench are consistent)
        true_w = sensor.read(data)
        if true_log is not None:
            true_log[k] = true_w
        wrench = smodel.step(true_w)
        f = _force_norm(wrench)
        if f > peak_force:
            peak_force = f
        depth = _depth(x_pos, s_pos, s_mat)
        g = detector.update(data.time, qpos[lq] if latch_q is None else latch_q.tolist(), depth)
        if g is not None:
            clicks.append(ClickEvent(float(data.time), int(g)))
        if k % record_every == 0:
            t_log[r] = data.time
            cmd_pos[r], cmd_quat[r] = cmd_p, cmd_q
            act_pos[r] = x_pos
            _quat_of_mat(x_mat, act_quat[r])
            wrench_log[r] = wrench
            r += 1
        if done:
            break
    wall = time.perf_counter() - wall0
    resume_point = {}
    if keep_resume_point:  # before mj_forward, which rewrites what the next mj_step1 would compute
        physics = np.empty(mujoco.mj_stateSize(model, _RESUME_STATE))
        mujoco.mj_getState(model, data, physics, _RESUME_STATE)
        resume_point["resume_point"] = ResumePoint(physics, ctl.carried_state(), copy.deepcopy(detector),
                                                   list(clicks), max_pen)
    mujoco.mj_forward(model, data)
    final_pos = x_pos.copy()
    depth = _depth(final_pos, s_pos, s_mat)
    seated = _seated_groove(cfg, data, cs, depth, final_pos)
    err = float(np.linalg.norm(final_pos - info.target_seated_pos_m))
    return EpisodeResult(
        config=cfg.code, seed=seed, t_s=t_log[:r].copy(), commanded_pos_m=cmd_pos[:r].copy(),
        commanded_quat=cmd_quat[:r].copy(), actual_pos_m=act_pos[:r].copy(), actual_quat=act_quat[:r].copy(),
        wrench_n=wrench_log[:r].copy(), clicks=clicks, seated_groove=seated, target_groove=cfg.target_groove,
        position_error_m=err, peak_force_n=float(peak_force), diverged=False, divergence_reason="",
        info={"steps": steps, "wall_s": wall, "steps_per_s": steps / wall if wall > 0 else float("inf"),
              "controller": controller, "decomposer": decomposer, "compile_s": compile_s,
              "final_depth_m": depth, "max_penetration_m": max_pen,
              **({"true_wrench_n": true_log[:steps].copy(), "record_every": record_every}
                 if true_log is not None else {}), **resume_point})


def _reads_orientation_and_velocity(policy) -> bool:
    """Whether the episode must give ``policy`` its ``ee_quat`` and ``ee_vel_m_s``.

    Only the policy object or its own class can declare ``reads_orientation_and_velocity = False``;
    a subclass does not inherit it. A subclass that reads more than its base (the power-plug
    operator reads the velocity, its base does not) would otherwise be given NaN without a word,
    whereas a subclass that forgets to declare it only loses the saving."""
    if policy is None:
        return True
    own = getattr(policy, "__dict__", {})
    if "reads_orientation_and_velocity" in own:
        return bool(own["reads_orientation_and_velocity"])
    return bool(type(policy).__dict__.get("reads_orientation_and_velocity", True))


def _force_norm(w) -> float:
    """|F| of a wrench (its first three components), N; the peak force of an episode."""
    f0, f1, f2 = w[:3].tolist()  # Python floats: the same pow and sums as numpy's scalars, cheaper
    return math.sqrt(f0 ** 2 + f1 ** 2 + f2 ** 2)


def resense(result: EpisodeResult, seed: int, sensor_config=None) -> EpisodeResult:
    """The episode ``result`` measured by a sensor seeded with ``seed`` instead of its own.

    The sensor model does not act on the physics, so an episode whose commands do not depend on
    the measurement (an open-loop plan) is the same episode under every seed except for the
    measured wrench and its peak. This runs the seed's :class:`~poempel_sim.sensing.SensorModel`
    over the true wrench that ``run_episode(..., keep_true_wrench=True)`` kept, drawing from
    ``np.random.default_rng(seed)`` exactly as :func:`run_episode` does, so the result is the one
    ``run_episode`` with ``seed`` would return (``sensor_config`` must be the one it ran with).
    Closed-loop policies that read the wrench must not be resensed: their commands would differ.

    Raises
    ------
    ValueError
        When ``result`` was run without ``keep_true_wrench``.
    """
    from .sensing import SensorModel, SensorModelConfig

    true_w = result.info.get("true_wrench_n")
    if true_w is None:
        raise ValueError("resense needs an episode run with keep_true_wrench=True")
    every = int(result.info["record_every"])
    smodel = SensorModel(SensorModelConfig() if sensor_config is None else sensor_config, 6,
                         seed=np.random.default_rng(seed), noise_block=NOISE_BLOCK)
    measured = np.empty((len(true_w), 6))
    peak_force = 0.0
    for k in range(len(true_w)):
        w = smodel.step(true_w[k])
        measured[k] = w
        f = _force_norm(w)  # the episode loop's own norm: a vectorised one can differ in the last bit
        if f > peak_force:
            peak_force = f
    return replace(result, seed=seed, wrench_n=measured[::every].copy(),
                   peak_force_n=float(peak_force), clicks=list(result.clicks), info=dict(result.info))


def _depth(pos, s_pos, s_mat) -> float:
    """Crest depth below the socket top face along the socket axis, m."""
    (p0, p1, p2), (s0, s1, s2) = pos.tolist(), s_pos.tolist()  # Python floats: the same IEEE operations
    m = s_mat.tolist()
    return -float((p0 - s0) * m[2] + (p1 - s1) * m[5] + (p2 - s2) * m[8])


_add_reduce = np.add.reduce


def _finite_state_check(qpos, qvel):
    """A function of no arguments that is False when ``qpos`` or ``qvel`` holds a NaN or an inf.

    With as many positions as velocities it is one dot product (0.9 µs against 2.5 µs for two
    sums): a NaN anywhere makes it NaN, an inf makes it inf or NaN (inf·0), and finite entries
    cannot overflow it, because MuJoCo resets a state beyond 1e10 with a warning."""
    if len(qpos) == len(qvel):
        dot = np.dot
        return lambda: math.isfinite(float(dot(qpos, qvel)))
    return lambda: math.isfinite(float(_add_reduce(qpos)) + float(_add_reduce(qvel)))


def _divergence(warnings, finite_state) -> str | None:
    """Why the state is broken, or None: a MuJoCo warning counter (``data.warning.number``) or a
    NaN/inf in the state (``finite_state``, from :func:`_finite_state_check`). Checked every step."""
    if np.count_nonzero(warnings):
        return f"MuJoCo warning {mujoco.mjtWarning(int(np.flatnonzero(warnings)[0])).name}"
    if not finite_state():
        return "NaN in the state"
    return None


def _seated_groove(cfg: Config, data, cs: CompiledScene, depth: float, pos) -> int | None:
    """Groove the plug sits in, from the simulator state (see the module doc)."""
    s_pos = data.site_xpos[cs.socket_site]
    axis = data.site_xmat[cs.socket_site].reshape(3, 3)[:, 2]
    rel = np.asarray(pos) - s_pos
    lateral = float(np.linalg.norm(rel - np.dot(rel, axis) * axis))
    if lateral > SEATED_LATERAL_TOL_M:
        return None
    if cs.build.task == "powerplug":
        return S.seated_index(cs.build, depth)   # 0 = seated at full pin depth
    latch_q = float(np.mean(data.qpos[cs.latch_qadr]))
    if latch_q < -0.5 * cs.build.phys.interference_m:
        return None  # the ridge is squeezed in the bore, not in a groove
    from poempel_cad import socket as cad_socket
    return sp.seated_groove(depth, cfg, tol_m=0.5 * cad_socket.groove_span_mm(cad_socket.SocketParams()) * 1e-3)


def insertion_trajectory(config: str | Config, tip_past_entry_m: float = 0.015, duration_s: float = 3.0,
                         hold_s: float = 0.5, dt_s: float = P.CONTROL_PERIOD_S) -> tuple[np.ndarray, np.ndarray]:
    """A straight insertion along the socket axis at constant speed: the commanded plug *tip* goes
    from the pre-insertion pose (tip 30 mm out) to ``tip_past_entry_m`` past the socket's top face
    in ``duration_s``, then holds for ``hold_s``. Returned as ``plug_tcp`` targets at 1 kHz.

    Returns
    -------
    pos : ndarray, shape (n, 3), m
    quat : ndarray, shape (n, 4)
    """
    info = S.scene_info(config)
    n_move, n_hold = int(round(duration_s / dt_s)), int(round(hold_s / dt_s))
    s = np.r_[np.arange(1, n_move + 1) / n_move, np.ones(n_hold)]
    a, b = info.pre_insertion_pos_m, info.point_at_depth(tip_past_entry_m - info.tip_from_tcp_m)
    pos = a + s[:, None] * (b - a)
    return pos, np.tile(info.tcp_quat, (len(pos), 1))


class StraightInsertion:
    """A :data:`Policy`: push ``plug_tcp`` straight along the socket axis, then let go.

    The command moves at constant speed from the pre-insertion pose to ``tcp_past_entry_m`` past the
    socket's top face in ``push_s`` and stays there for ``dwell_s`` (the wound-up spring carries the plug
    on); then, within ``release_s``, it moves back to where the plug
    actually is (the impedance spring unloads, the ridge settles into the groove it is in) and holds
    there until ``push_s + release_s + hold_s``, when it reports done.
    """

    def __init__(self, config: str | Config, tcp_past_entry_m: float = 0.015, push_s: float = 3.0,
                 dwell_s: float = 0.5, release_s: float = 0.2, hold_s: float = 0.3):
        self.info = S.scene_info(config)
        self.a = self.info.pre_insertion_pos_m
        self.b = self.info.point_at_depth(tcp_past_entry_m)
        self.push_s, self.dwell_s, self.release_s, self.hold_s = push_s, dwell_s, release_s, hold_s
        self._release_from = None

    @property
    def duration_s(self) -> float:
        return self.push_s + self.dwell_s + self.release_s + self.hold_s

    def __call__(self, obs: Observation):
        t = obs.t_s
        if t < self.push_s + self.dwell_s:
            s = min(1.0, t / self.push_s)
            return self.a + s * (self.b - self.a), self.info.tcp_quat, False
        if self._release_from is None:
            self._release_from = obs.commanded_pos_m.copy()
        s = min(1.0, (t - self.push_s - self.dwell_s) / self.release_s)
        pos = self._release_from + s * (obs.ee_pos_m - self._release_from)
        return pos, self.info.tcp_quat, t >= self.duration_s - 0.5 * P.CONTROL_PERIOD_S
