"""Command-line commands of this package (joined into ``poempel`` by ``poempel_sim.cli``).

The logic lives in :mod:`poempel_cad.build` and :mod:`poempel_cad.config`; these commands only parse
arguments and turn every user error (a ``ValueError`` from the library) into a one-line
``click.ClickException``.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import click

from .config import DEFAULT_CONFIG, GROOVE_LAYOUTS_MM, ROLL_STEP_DEG, TILT_STEP_DEG, Config, decode, describe, encode

DEFAULT_OUT = "stl_out"


def _decode(code: str) -> Config:
    try:
        return decode(code)
    except ValueError as exc:
        raise click.ClickException(str(exc)) from None


def _short_check_summary(result) -> list[str]:
    lines = []
    width = max(len(n) for n in result.parts)
    for name, part in result.parts.items():
        wall = next((c.value for c in part.checks if c.name == "min_wall_measured"), None)
        over = next((c.value for c in part.checks if c.name == "max_overhang"), None)
        lines.append(f"  {name:<{width}} {part.material.name:<8} {len(part.checks):>2} checks passed, "
                     f"wall ≥ {wall:.2f} mm, overhang ≤ {over:.1f}°, {part.manifold.volume() / 1000:.2f} cm³")
    return lines



class OutputDir(click.Path):
    """An output directory, checked before any work: the part of the path that exists must be a
    directory that can be written (a temporary file is made and removed there; nothing stays)."""

    def __init__(self):
        super().__init__(file_okay=False)

    def convert(self, value, param, ctx):
        value = super().convert(value, param, ctx)
        p = Path(value).absolute()
        while not p.exists() and p != p.parent:
            p = p.parent
        if not p.is_dir():
            self.fail(f"{value!r}: {p} is not a directory; give a directory that can be created", param, ctx)
        try:  # os.access says yes to root even where nothing can be created (/proc, read-only mounts)
            with tempfile.TemporaryFile(dir=p):
                pass
        except OSError as e:
            self.fail(f"{value!r}: {p} cannot be written ({e.strerror}); give a directory you can write to",
                      param, ctx)
        return value


OUTPUT_DIR = OutputDir()

@click.command("cad")
@click.argument("config", default=DEFAULT_CONFIG, metavar="[CONFIG]")
@click.option("--out", "out_dir", default=DEFAULT_OUT, show_default=True, type=OUTPUT_DIR,
              help="Output directory; files go to OUT/<CONFIG>/.")
@click.option("--part", "parts", multiple=True, metavar="NAME",
              help="Build only this part (repeatable): plug, socket, and any registered part. Default: all.")
def cad_command(config: str, out_dir: str, parts: tuple[str, ...]) -> None:
    """Build, check and export the printable parts of CONFIG (default 3A0077).

    Writes OUT/<CONFIG>/<part>.stl (binary, mm, print orientation), parts.json (materials, print
    settings, parameters, check results, analytic forces), insertion_profile.json (the insertion
    sweep, when the socket is built) and assembly.md. Nothing is written unless every check passes.
    """
    from . import build
    from .checks import CheckError
    cfg = _decode(config)
    try:
        names = build.resolve_parts(parts, cfg)
        result = build.build_config(cfg, names)
    except ValueError as exc:
        raise click.ClickException(str(exc)) from None
    except CheckError as exc:
        raise click.ClickException(f"nothing written: {exc}") from None
    paths = build.write_build(result, out_dir)
    click.echo(f"POEMPEL {encode(cfg)}: {len(result.parts)} part(s) -> {Path(out_dir) / encode(cfg)}")
    for line in _short_check_summary(result):
        click.echo(line)
    if result.sweep is not None:
        found = ", ".join(f"{g.found_depth_mm:.2f}" for g in result.sweep.grooves)
        click.echo(f"  insertion sweep: clicks at {found} mm (designed {', '.join(f'{d:g}' for d in cfg.groove_depths_mm)}),"
                   f" {build.insertion_force_n(cfg.stiffness_level):.1f} N per click")
    click.echo(f"  wrote {len(paths)} files")


@click.command("describe")
@click.argument("config")
def describe_command(config: str) -> None:
    """Print what the six-digit CONFIG string (P S H O X Y) means."""
    click.echo(describe(_decode(config)))


def _index(option: str, value: str, n: int, step_deg: float | None = None, hex_ok: bool = False) -> int:
    """Parse an index 0..n-1 (or a hex digit, or a multiple of step_deg in degrees)."""
    text = value.strip()
    allowed = f"0–{n - 1}"
    if hex_ok:
        allowed += f" or a hex digit 0–{n - 1:X}"
    if step_deg is not None:
        allowed += " or degrees " + "/".join(f"{i * step_deg:g}" for i in range(n))
    try:
        if hex_ok and len(text) == 1:
            i = int(text, 16)
        else:
            v = float(text)
            if step_deg is not None and v >= n:
                v = v / step_deg
            if v != int(v):
                raise ValueError
            i = int(v)
    except (ValueError, OverflowError):  # OverflowError: 'inf'
        raise click.ClickException(f"{option} {value!r} is invalid; allowed {allowed}") from None
    if not 0 <= i < n:
        raise click.ClickException(f"{option} {value!r} is invalid; allowed {allowed}")
    return i


@click.command("encode")
@click.option("--plug", default="3", show_default=True, help="Plug stiffness level, 0–15 or hex 0–F.")
@click.option("--layout", default="2", show_default=True, help="Socket groove layout, 0–3.")
@click.option("--target", default="3", show_default=True,
              help="Target groove as the click number, 1-based: 1 up to the layout's groove count (≤ 4).")
@click.option("--roll", default="0", show_default=True, help="Plug holder roll: index 0–3 or degrees 0/90/180/270.")
@click.option("--tilt", default="0", show_default=True, help="Plug tilt: index 0–3 or degrees 0/30/60/90.")
@click.option("--yaw", default="0", show_default=True, help="Socket holder yaw: index 0–3 or degrees 0/90/180/270.")
@click.option("--socket-tilt", default="0", show_default=True,
              help="Socket tilt from vertical: index 0–3 or degrees 0/30/60/90.")
@click.option("--x", "grid_x", default="7", show_default=True, help="Grid column, 0–15 or hex 0–F.")
@click.option("--y", "grid_y", default="7", show_default=True, help="Grid row, 0–15 or hex 0–F.")
@click.option("--power-plug", "resistance", default=None, metavar="LEVEL",
              help="Power-plug task instead of plug and socket: the socket's resistance level 0–15 or hex "
                   "0–F (then --plug, --layout and --target are not used).")
def encode_command(plug: str, layout: str, target: str, roll: str, tilt: str, yaw: str, socket_tilt: str,
                   grid_x: str, grid_y: str, resistance: str | None) -> None:
    """Build a configuration string from its settings and print it."""
    holders = dict(holder_roll=_index("--roll", roll, 4, ROLL_STEP_DEG),
                   plug_tilt=_index("--tilt", tilt, 4, TILT_STEP_DEG),
                   socket_yaw=_index("--yaw", yaw, 4, ROLL_STEP_DEG),
                   socket_tilt=_index("--socket-tilt", socket_tilt, 4, TILT_STEP_DEG),
                   grid_x=_index("--x", grid_x, 16, hex_ok=True), grid_y=_index("--y", grid_y, 16, hex_ok=True))
    if resistance is not None:
        cfg = Config(stiffness_level=_index("--power-plug", resistance, 16, hex_ok=True), task="powerplug",
                     groove_layout=0, target_groove=0, **holders)
        click.echo(encode(cfg))
        return
    lay = _index("--layout", layout, len(GROOVE_LAYOUTS_MM))
    n_grooves = len(GROOVE_LAYOUTS_MM[lay])
    try:
        click_no = int(target)
    except ValueError:
        click_no = 0
    if not 1 <= click_no <= n_grooves:
        raise click.ClickException(f"--target {target!r} is invalid for groove layout {lay} "
                                   f"({n_grooves} grooves); allowed 1–{n_grooves}")
    cfg = Config(stiffness_level=_index("--plug", plug, 16, hex_ok=True), groove_layout=lay,
                 target_groove=click_no - 1, **holders)
    click.echo(encode(cfg))


@click.command("stiffness-set")
@click.option("--out", "out_dir", default=DEFAULT_OUT, show_default=True, type=OUTPUT_DIR,
              help="Output directory; files go to OUT/stiffness-set/.")
def stiffness_set_command(out_dir: str) -> None:
    """Export all 16 plugs (levels 0–F) as a calibration set, with their stiffness table.

    Writes OUT/stiffness-set/plug_level_<X>.stl, stiffness_table.json and stiffness_table.md.
    """
    from . import build
    from .checks import CheckError
    try:
        files = build.build_stiffness_set()
    except CheckError as exc:
        raise click.ClickException(f"nothing written: {exc}") from None
    target = Path(out_dir) / "stiffness-set"
    from .export import write_all_atomic
    write_all_atomic({target / n: b for n, b in files.items()})
    click.echo(f"stiffness set: 16 plugs -> {target}")
    for row in build.stiffness_set_table():
        click.echo(f"  level {row['level']}: {row['material']:<8} bore Ø{row['bore_d_mm']:.2f} mm, "
                   f"wall {row['wall_mm']:.2f} mm, {row['insertion_force_n']:5.1f} N")


COMMANDS: list = [cad_command, describe_command, encode_command, stiffness_set_command]
