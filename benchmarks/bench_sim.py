"""Steps per second of the simulation in contact: physics only, Python controller, fast path.

Run ``/work/venv/bin/python benchmarks/bench_sim.py [CONFIG] [--simple]``. Prints the median and
spread (min..max) of steps/s over repeats, and the ratios to physics only. Targets: Python
controller >= 0.35x, fast path >= 0.8x physics only.

Main measurement (:func:`run_scene_benchmark`): the **inserting scene** of a configuration (default
3A0077, the compiled models :func:`poempel_sim.episode.compiled_scene` uses). The plug is driven by
the Python impedance controller along the straight insertion (:func:`poempel_sim.episode.
insertion_trajectory`) until its ridge crest is :data:`START_DEPTH_M` inside the bore (latches
pressed, in sliding contact); from that state each timed run continues the insertion for
``n_steps`` (1 kHz: the plug slides down the bore and clicks through grooves):

(a) physics only: ``mj_step`` with the controller's last torques held;
(b) the Python :class:`~poempel_sim.control.CartesianImpedance` between ``mj_step1``/``mj_step2``;
(c) the actuator fast path: the same state copied into the ``fast`` model, the mocap target moved
    along the same trajectory, ``mj_step``.

The paths take turns within each repeat (:func:`_interleaved`), because this machine's speed
changes within minutes.

Second measurement (:func:`run_episode_benchmark`): one whole episode, ``run_episode``, against
the same episode's physics alone, to show what the episode loop adds to the controller (the
wrench sensor, the sensor model, the click detector, the checks and the time series).

``--simple`` adds the older measurement on the arm pressing a tool onto a table
(:func:`run_benchmark`).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from poempel_sim import panda as P
from poempel_sim.control import CartesianImpedance
from poempel_sim.fastpath import CartesianTarget, add_cartesian_actuators, rollout_targets

TIP_OFFSET_M = 0.08  # tool tip distance along the flange z axis, m


def contact_scene_spec() -> mujoco.MjSpec:
    """The arm at home pressing a 0.35 kg tool with a sphere tip onto a table."""
    spec = P.panda_spec()
    tool = spec.body(P.FLANGE_BODY).add_body(name="tool")
    tool.add_geom(name="tool_body", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.03, 0],
                  pos=[0, 0, 0.03], mass=0.3)
    tool.add_geom(name="tool_tip", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01],
                  pos=[0.0, 0.0, TIP_OFFSET_M - 0.01], mass=0.05)
    tool.add_site(name="tip", pos=[0.0, 0.0, TIP_OFFSET_M])
    tip_z = 0.59028 - TIP_OFFSET_M
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.05],
                            pos=[0.3, 0.0, tip_z - 0.05])
    return spec


def _rate(fn, n_steps, n_repeats, restore):
    rates = []
    for _ in range(n_repeats):
        restore()
        t0 = time.perf_counter()
        fn(n_steps)
        rates.append(n_steps / (time.perf_counter() - t0))
    return np.array(rates)


def _interleaved(paths: dict, n_steps: int, n_repeats: int) -> dict:
    """Steps/s of each ``name: (fn, restore)`` path, the paths taking turns within each repeat.

    This virtual machine's speed changes by up to 2x within minutes; taking turns lets such a
    change fall on every path alike, so the ratios stay meaningful.
    """
    rates = {name: [] for name in paths}
    for _ in range(n_repeats):
        for name, (fn, restore) in paths.items():
            rates[name].append(_rate(fn, n_steps, 1, restore)[0])
    return {name: np.array(r) for name, r in rates.items()}


def run_benchmark(make_spec=contact_scene_spec, site: str = "tip", *, n_steps: int = 3000,
                  n_repeats: int = 5, settle_steps: int = 1000,
                  press_m=(0.0, 0.0, -0.01)) -> dict:
    """Measure steps/s of the three paths on a scene in contact.

    Parameters
    ----------
    make_spec : callable() -> mujoco.MjSpec
        Scene builder with the arm and keyframe ``home``.
    site : str
        Controlled site.
    n_steps, n_repeats : int
        Steps per timed run and number of runs.
    settle_steps : int
        Steps under the Python controller before timing, to establish contact.
    press_m : array_like, shape (3,), m
        Target offset from the initial site position (into the contact).

    Returns
    -------
    dict
        ``{"physics", "python", "fast", "rollout"}`` arrays of steps/s, plus ``"ncon"``.
    """
    m = make_spec().compile()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    ctl = CartesianImpedance(m, site)
    ctl.reset(d)
    x0, q0 = ctl.site_pose(d)
    xt = x0 + np.asarray(press_m)
    for _ in range(settle_steps):
        mujoco.mj_step1(m, d)
        ctl.compute(d, xt, q0)
        mujoco.mj_step2(m, d)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    ncon = d.ncon

    def restore():
        mujoco.mj_setState(m, d, state, full)

    def physics(n):
        for _ in range(n):
            mujoco.mj_step(m, d)

    def python(n):
        step1, step2, compute = mujoco.mj_step1, mujoco.mj_step2, ctl.compute
        for _ in range(n):
            step1(m, d)
            compute(d, xt, q0)
            step2(m, d)

    res = {"physics": _rate(physics, n_steps, n_repeats, restore),
           "python": _rate(python, n_steps, n_repeats, restore)}

    # fast path on the same scene, started from the same arm state
    spec = make_spec()
    h = add_cartesian_actuators(spec, site=site, target_pos_m=xt, target_quat=q0)
    mf = spec.compile()
    df = mujoco.MjData(mf)
    mujoco.mj_resetDataKeyframe(mf, df, mf.key("home").id)
    df.qpos[:] = d.qpos  # same joints; the fast model only adds actuators and a mocap body
    mujoco.mj_forward(mf, df)
    tgt = CartesianTarget(mf, h)
    for _ in range(settle_steps):
        mujoco.mj_step(mf, df)
    state_f = np.zeros(mujoco.mj_stateSize(mf, full))
    mujoco.mj_getState(mf, df, state_f, full)

    def restore_f():
        mujoco.mj_setState(mf, df, state_f, full)

    def fast(n):
        mp, mq, mid = df.mocap_pos, df.mocap_quat, tgt.mocap_id
        for _ in range(n):
            mp[mid] = xt  # a moving target costs the same
            mq[mid] = q0
            mujoco.mj_step(mf, df)

    pos = np.tile(xt, (n_steps, 1))
    quat = np.tile(q0, (n_steps, 1))

    def roll(n):
        rollout_targets(mf, df, pos[:n], quat[:n], sensors=False)

    res["fast"] = _rate(fast, n_steps, n_repeats, restore_f)
    res["rollout"] = _rate(roll, n_steps, n_repeats, restore_f)
    res["ncon"] = ncon
    return res


#: Crest depth below the socket top face at which the timed runs start, m (half-way to the first
#: groove of the default layout: the latches are pressed and slide on the bore).
START_DEPTH_M = 2.5e-3


def run_scene_benchmark(config: str = "3A0077", *, n_steps: int = 1000, n_repeats: int = 5,
                        start_depth_m: float = START_DEPTH_M, decomposer: str = "exact") -> dict:
    """Measure steps/s of the three paths on the inserting scene (see the module doc).

    Returns
    -------
    dict
        ``{"physics", "python", "fast"}`` arrays of steps/s (one per repeat), and ``"ncon"``,
        ``"nefc"`` (at the start state), ``"ngeom"``, ``"start_step"``, ``"clicks_in_run"`` (latch
        releases seen in one Python-controller run).
    """
    from poempel_sim import episode as E
    from poempel_sim import scene as S

    cs = E.compiled_scene(config, decomposer, "cartesian")
    m, info = cs.model, cs.build.info
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, cs.home_key)
    mujoco.mj_forward(m, d)
    ctl = CartesianImpedance(m, S.TCP_SITE)
    ctl.reset(d)
    traj, _ = E.insertion_trajectory(config)
    q_d = info.tcp_quat
    k0 = None
    for k in range(len(traj)):
        mujoco.mj_step1(m, d)
        ctl.compute(d, traj[k], q_d)
        mujoco.mj_step2(m, d)
        if info.depth_of(d.site_xpos[cs.tcp_site]) >= start_depth_m:
            k0 = k + 1
            break
    if k0 is None:
        raise RuntimeError(f"the plug of {config} never reached {start_depth_m * 1e3:.1f} mm depth")
    seg = traj[np.minimum(np.arange(k0, k0 + n_steps), len(traj) - 1)]
    # the state with the motor torques (ctrl): (a) holds the controller's last ones, whichever
    # path ran before it
    full = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    tau_prev = ctl.limiter.prev.copy()   # torque-rate limiter state
    mujoco.mj_forward(m, d)
    ncon, nefc = d.ncon, d.nefc

    def restore():
        mujoco.mj_setState(m, d, state, full)
        ctl.limiter.reset(tau_prev)

    def physics(n):
        step = mujoco.mj_step
        for _ in range(n):
            step(m, d)

    def python(n):
        step1, step2, compute = mujoco.mj_step1, mujoco.mj_step2, ctl.compute
        for k in range(n):
            step1(m, d)
            compute(d, seg[k], q_d)
            step2(m, d)

    # latch releases during one Python run (that the timed runs really pass grooves)
    restore()
    qa = cs.latch_qadr
    pressed, clicks = False, 0
    for k in range(n_steps):
        mujoco.mj_step1(m, d)
        ctl.compute(d, seg[k], q_d)
        mujoco.mj_step2(m, d)
        q = float(np.mean(d.qpos[qa]))
        if q < -0.5 * cs.build.phys.interference_m:
            pressed = True
        elif pressed and q > -0.2 * cs.build.phys.interference_m:
            pressed, clicks = False, clicks + 1

    # fast path: the same physical state in the fast model (same joints; it adds a mocap target)
    csf = E.compiled_scene(config, decomposer, "fast")
    mf = csf.model
    df = mujoco.MjData(mf)
    mujoco.mj_resetDataKeyframe(mf, df, csf.home_key)
    restore()
    df.qpos[:], df.qvel[:], df.time = d.qpos, d.qvel, d.time
    tgt = CartesianTarget(mf, csf.build.fast)
    tgt.set(df, seg[0], q_d)
    mujoco.mj_forward(mf, df)
    state_f = np.zeros(mujoco.mj_stateSize(mf, full))
    mujoco.mj_getState(mf, df, state_f, full)

    def restore_f():
        mujoco.mj_setState(mf, df, state_f, full)

    def fast(n):
        mp, mq, mid, step = df.mocap_pos, df.mocap_quat, tgt.mocap_id, mujoco.mj_step
        for k in range(n):
            mp[mid] = seg[k]
            mq[mid] = q_d
            step(mf, df)

    res = _interleaved({"physics": (physics, restore), "python": (python, restore), "fast": (fast, restore_f)},
                       n_steps, n_repeats)
    res.update(ncon=ncon, nefc=nefc, ngeom=m.ngeom, start_step=k0, clicks_in_run=clicks)
    return res


def run_episode_benchmark(config: str = "3A0077", *, n_repeats: int = 5, decomposer: str = "exact") -> dict:
    """Steps/s of one whole episode, :func:`poempel_sim.episode.run_episode`, against its own physics.

    The episode is the straight insertion (:func:`poempel_sim.episode.insertion_trajectory`, 3 s
    push and 0.5 s hold, 3500 steps) with the experiments' controller and sensor settings
    (:func:`poempel_sim.experiments.backends.scene_settings`). Its references, measured in the same
    run on the same 3500 steps:

    (a') physics only: ``mj_step`` with the motor torques the controller produced, replayed;
    (b') the Python impedance between ``mj_step1``/``mj_step2``, as in (b);
    (d)  ``run_episode``: (b') plus the wrench sensor, the sensor model (noise, low-pass), the
         click detector, the divergence and penetration checks and the time series.

    Returns
    -------
    dict
        ``{"replay", "controlled", "episode"}`` arrays of steps/s, ``"steps"``, and ``"same"``:
        whether the three loops end in the same state (they must).
    """
    from poempel_sim import episode as E
    from poempel_sim import scene as S
    from poempel_sim.experiments.backends import scene_settings

    kw = scene_settings()
    cs = E.compiled_scene(config, decomposer, "cartesian")
    m = cs.model
    traj, quat = E.insertion_trajectory(config)
    n = len(traj)
    d = mujoco.MjData(m)
    ctl = CartesianImpedance(m, S.TCP_SITE, kw["controller_config"])
    act = P.arm_actuator_ids(m)
    ctrl = np.empty((n, len(act)))

    def restore():
        mujoco.mj_resetDataKeyframe(m, d, cs.home_key)
        mujoco.mj_forward(m, d)
        ctl.reset(d)

    def controlled(n_steps):
        step1, step2, compute = mujoco.mj_step1, mujoco.mj_step2, ctl.compute
        for k in range(n_steps):
            step1(m, d)
            compute(d, traj[k], quat[k])
            step2(m, d)

    restore()
    for k in range(n):  # the torques to replay
        mujoco.mj_step1(m, d)
        ctl.compute(d, traj[k], quat[k])
        mujoco.mj_step2(m, d)
        ctrl[k] = d.ctrl[act]
    q_end = d.qpos.copy()

    def replay(n_steps):
        c, step = d.ctrl, mujoco.mj_step
        for k in range(n_steps):
            c[act] = ctrl[k]
            step(m, d)

    def episode(n_steps):
        E.run_episode(config, target_pos_m=traj[:n_steps], target_quat=quat[:n_steps], seed=0, **kw)

    episode(10)  # compile and cache outside the timing
    res = _interleaved({"replay": (replay, restore), "controlled": (controlled, restore),
                        "episode": (episode, lambda: None)}, n, n_repeats)
    # the three loops simulate the same motion: the replay ends in the controlled loop's state, and
    # the episode's last recorded pose is that loop's last one (kinematics of the last step's start)
    restore()
    replay(n)
    same = np.array_equal(d.qpos, q_end)
    restore()
    controlled(n)
    r = E.run_episode(config, target_pos_m=traj, target_quat=quat, seed=0, **kw)
    same = same and np.array_equal(r.actual_pos_m[-1], d.site_xpos[cs.tcp_site])
    res.update(steps=n, same=bool(same))
    return res


_LABELS = {"physics": "(a) physics only", "python": "(b) Python impedance + step",
           "fast": "(c) fast path, mocap loop", "rollout": "(c') fast path, rollout"}
_EPISODE_LABELS = {"replay": "(a') physics only, replayed", "controlled": "(b') Python impedance + step",
                   "episode": "(d) run_episode"}


def _table(res: dict, labels: dict = _LABELS, ref_key: str = "physics") -> None:
    ref = np.median(res[ref_key])
    print(f"{'path':<30}{'median steps/s':>16}{'min..max':>22}{'ratio':>8}")
    for key, label in labels.items():
        if key not in res:
            continue
        r = res[key]
        print(f"{label:<30}{np.median(r):>16,.0f}{f'{r.min():,.0f}..{r.max():,.0f}':>22}"
              f"{np.median(r) / ref:>8.2f}")


def main(argv=None) -> None:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="3A0077")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--simple", action="store_true", help="also the arm-on-a-table scene")
    a = ap.parse_args(argv)
    res = run_scene_benchmark(a.config, n_steps=a.steps, n_repeats=a.repeats)
    print(f"inserting scene {a.config}: {res['ngeom']} geoms; start at crest depth "
          f"{START_DEPTH_M * 1e3:.1f} mm (step {res['start_step']}) with {res['ncon']} contacts, "
          f"{res['nefc']} constraint rows; {a.steps} steps per run ({res['clicks_in_run']} latch releases), "
          f"{a.repeats} runs")
    _table(res)
    print("targets: (b)/(a) >= 0.35, (c)/(a) >= 0.80")
    res = run_episode_benchmark(a.config)
    print(f"\nwhole episode of {a.config} (straight insertion, {res['steps']} steps, the experiments' "
          f"sensor and controller settings; same final state: {res['same']})")
    _table(res, _EPISODE_LABELS, "replay")
    print(f"per step: episode loop {1e6 / np.median(res['episode']):.0f} us, of which physics "
          f"{1e6 / np.median(res['replay']):.0f} us and the impedance "
          f"{1e6 / np.median(res['controlled']) - 1e6 / np.median(res['replay']):.0f} us")
    if a.simple:
        res = run_benchmark()
        print(f"\nsimple scene (arm pressing a tool on a table): {res['ncon']} contacts")
        _table(res)


if __name__ == "__main__":
    main()
