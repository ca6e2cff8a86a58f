"""Command-line commands of this package (joined into ``poempel`` by ``poempel_sim.cli``).

``poempel scene CONFIG``  write the self-contained MuJoCo scene folder of a configuration.
``poempel view CONFIG``   open it in MuJoCo's passive viewer, the arm holding the pre-insertion pose.

The logic lives in :mod:`poempel_sim.scene_export`, :mod:`poempel_sim.scene` and
:mod:`poempel_sim.episode`; user errors become one-line :class:`click.ClickException`.
"""
from __future__ import annotations

import os
import time

import click

from poempel_cad.cli import OUTPUT_DIR

from . import scene as S

_CONFIG_HELP = "six hex digits P S H O X Y, e.g. 3A0077"


def _user_error(e: Exception) -> click.ClickException:
    return click.ClickException(str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__)


@click.command("scene")
@click.argument("config", metavar="CONFIG")
@click.option("--out", "out_dir", default="scenes", show_default=True, type=OUTPUT_DIR,
              help="Parent folder; the scene is written to OUT/CONFIG/.")
@click.option("--decomposer", type=click.Choice(S.DECOMPOSERS), default="mixed", show_default=True,
              help="exact: exact pieces for socket and plug, primitives for the rest; mixed: exact pieces "
                   "for socket and plug, coacd for the holders; coacd: coacd also for the socket.")
@click.option("--quiet", is_flag=True, help="No progress output.")
def scene_command(config: str, out_dir: str, decomposer: str, quiet: bool) -> None:
    """Write the MuJoCo scene of CONFIG (scene.xml + STL assets) to OUT/CONFIG/."""
    from .decompose import DecompositionError
    from .scene_export import export_scene
    try:
        res = export_scene(config, out_dir, decomposer, progress=not quiet)
    except (ValueError, DecompositionError) as e:
        raise _user_error(e) from None
    if res.unchanged:
        click.echo(f"{res.scene_xml} is up to date (manifest matches; nothing rewritten) in {res.seconds:.2f} s")
        return
    pieces = ", ".join(f"{k} {v}" for k, v in res.n_collision_pieces.items())
    cached = ""
    if res.coacd_cache_hits:
        n_hit = sum(res.coacd_cache_hits.values())
        cached = f"; coacd cache {n_hit}/{len(res.coacd_cache_hits)} hit"
    if res.visual_cache_hits:
        cached += f"; mesh cache {sum(res.visual_cache_hits.values())}/{len(res.visual_cache_hits)} hit"
    click.echo(f"wrote {res.scene_xml} ({res.n_meshes} meshes; collision pieces: {pieces}{cached}) "
               f"in {res.seconds:.2f} s")


def _display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@click.command("view")
@click.argument("config", metavar="CONFIG")
@click.option("--decomposer", type=click.Choice(S.DECOMPOSERS), default="exact", show_default=True)
def view_command(config: str, decomposer: str) -> None:
    """Open the scene of CONFIG in MuJoCo's passive viewer (the arm holds the pre-insertion pose)."""
    try:
        cfg = S.as_config(config)
    except ValueError as e:
        raise _user_error(e) from None
    if not _display_available():
        raise click.ClickException("no display: `poempel view` needs a graphical session (DISPLAY or "
                                   "WAYLAND_DISPLAY is not set); write the scene with `poempel scene "
                                   f"{cfg.code}` and open scene.xml where a display is available")
    try:
        build = S.build_scene(cfg, decomposer, visual=True)
    except ValueError as e:
        raise _user_error(e) from None
    import mujoco
    from .control import CartesianImpedance
    model = S.compile_scene(build)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    ctl = CartesianImpedance(model, S.TCP_SITE)
    ctl.reset(data)
    try:
        import mujoco.viewer
        viewer = mujoco.viewer.launch_passive(model, data)
    except Exception as e:  # GL / windowing failures: one line, no traceback
        raise click.ClickException(f"cannot open the viewer ({type(e).__name__}: "
                                   f"{str(e).strip().splitlines()[0] if str(e).strip() else 'no detail'})") from None
    info = build.info
    with viewer:
        while viewer.is_running():
            t0 = time.perf_counter()
            with viewer.lock():
                for _ in range(16):
                    mujoco.mj_step1(model, data)
                    ctl.compute(data, info.pre_insertion_pos_m, info.tcp_quat)
                    mujoco.mj_step2(model, data)
            viewer.sync()
            time.sleep(max(0.0, 16 * model.opt.timestep - (time.perf_counter() - t0)))


COMMANDS: list = [scene_command, view_command]
