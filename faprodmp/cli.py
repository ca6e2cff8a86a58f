"""Command-line commands of this package (joined into ``poempel`` by ``poempel_sim.cli``).

``poempel mp fit``, ``poempel mp condition`` and ``poempel mp plot``. The logic lives in the library;
user errors (ValueError there) become one-line ``click.ClickException`` here.
"""
from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from .io import FORCE_COLUMNS, POSITION_COLUMNS, load_demos, load_model, save_model


class _Positive(click.ParamType):
    """A finite float > 0 (click's FloatRange lets nan and inf through)."""
    name = "float"

    def convert(self, value, param, ctx):
        import math
        try:
            v = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not (math.isfinite(v) and v > 0):
            self.fail(f"{value!r} must be a finite number > 0", param, ctx)
        return v


POSITIVE = _Positive()


def _user_errors(fn):
    """Turn library ValueErrors into one-line ClickExceptions."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ValueError as exc:
            raise click.ClickException(str(exc).splitlines()[0] if str(exc) else repr(exc)) from None
    return wrapper


def _parse_assignments(items, names, kind):
    """``["z=-30", "x=1.5"]`` -> (dims, values); names must be known."""
    dims, values = [], []
    for item in items:
        if "=" not in item:
            raise ValueError(f"--{kind} {item!r}: expected NAME=VALUE, e.g. z=-30 (names: {', '.join(names)})")
        name, val = item.split("=", 1)
        name = name.strip()
        if name not in names:
            raise ValueError(f"--{kind} {item!r}: unknown {kind} dimension {name!r}; choose from "
                             f"{', '.join(names)}")
        try:
            v = float(val)
        except ValueError:
            raise ValueError(f"--{kind} {item!r}: {val!r} is not a number") from None
        if not np.isfinite(v):
            raise ValueError(f"--{kind} {item!r}: value must be finite")
        if name in dims:
            raise ValueError(f"--{kind} {name!r} given twice")
        dims.append(name)
        values.append(v)
    return dims, values


def _load_fa(path):
    from .faprodmp import FAProDMP
    model = load_model(path)
    if not isinstance(model, FAProDMP):
        raise ValueError(f"{path}: is a {model.kind}; this command needs an FAProDMP model (poempel mp fit)")
    return model


def _condition(model, t, forces, positions, force_noise, position_noise):
    fd, fv = _parse_assignments(forces, model.force_names, "force")
    pd, pv = _parse_assignments(positions, model.position_names, "position")
    if not fd and not pd:
        raise ValueError("give at least one --force NAME=VALUE or --position NAME=VALUE")
    if not model.t0_ <= t <= model.t0_ + model.tau:
        raise ValueError(f"--t {t}: outside the movement [{model.t0_:g}, {model.t0_ + model.tau:g}] s; "
                         "give a time within it")
    return model.condition(t, positions=pv or None, forces=fv or None, position_dims=pd or None,
                           force_dims=fd or None, position_noise=position_noise, force_noise=force_noise)


@click.group("mp", context_settings={"help_option_names": ["-h", "--help"]})
def mp() -> None:
    """Movement primitives: fit, condition and plot Force-Aware ProDMPs."""


@mp.command("fit")
@click.option("--demos", "demos", required=True, type=click.Path(path_type=Path),
              help="Directory of demo_traj_*.csv files (the FA-ProDMP authors' format).")
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Model file to write (.npz).")
@click.option("--n-basis", default=20, show_default=True, type=click.IntRange(2, 500))
@click.option("--n-points", default=1000, show_default=True, type=click.IntRange(3, 10**6),
              help="Resample every demo to this many points.")
@click.option("--tau", default=1.0, show_default=True, type=POSITIVE,
              help="Duration, s.")
@click.option("--dt", default=1e-3, show_default=True, type=POSITIVE,
              help="Basis grid step, s.")
@click.option("--alpha", default=25.0, show_default=True, type=POSITIVE)
@click.option("--alpha-phase", default=2.0, show_default=True, type=POSITIVE)
@click.option("--bandwidth", default=2.0, show_default=True, type=POSITIVE)
@click.option("--position-columns", default=",".join(POSITION_COLUMNS), show_default=True)
@click.option("--force-columns", default=",".join(FORCE_COLUMNS), show_default=True)
@click.option("--position-floor", default=1e-8, show_default=True, type=click.FloatRange(min=0),
              help="Covariance floor of positions, m².")
@click.option("--force-floor", default=1e-2, show_default=True, type=click.FloatRange(min=0),
              help="Covariance floor of forces, N².")
@click.option("--force-noise", default=4.0, show_default=True, type=click.FloatRange(min=0),
              help="Observation noise of force conditioning, N².")
@_user_errors
def fit_cmd(demos, out, n_basis, n_points, tau, dt, alpha, alpha_phase, bandwidth, position_columns,
            force_columns, position_floor, force_floor, force_noise):
    """Fit an FA-ProDMP (positions + forces) to a directory of demonstrations."""
    from .faprodmp import FAProDMP
    pcols = [c.strip() for c in position_columns.split(",") if c.strip()]
    fcols = [c.strip() for c in force_columns.split(",") if c.strip()]
    if not fcols:
        raise ValueError("--force-columns: give at least one force column")
    T, Y = load_demos(demos, n_points, pcols, fcols, min_demos=2)
    short = lambda cols: [c.rsplit("_", 1)[-1] if len({x.rsplit('_', 1)[-1] for x in cols}) == len(cols)
                          else c for c in cols]
    model = FAProDMP(len(pcols), len(fcols), position_names=short(pcols), force_names=short(fcols),
                     position_floor=position_floor, force_floor=force_floor, force_noise=force_noise,
                     n_basis=n_basis, tau=tau, dt=dt, alpha=alpha, alpha_phase=alpha_phase,
                     bandwidth=bandwidth)
    model.fit(T * tau, Y)
    save_model(model, out)
    rmse = np.sqrt(np.mean([(model.reconstruct(i, T * tau) - Y[i]) ** 2 for i in range(len(Y))], axis=1))
    click.echo(f"fitted FA-ProDMP on {len(Y)} demos x {n_points} points, K={n_basis}: "
               f"worst position RMSE {1e3 * rmse[:, :len(pcols)].max(initial=0):.3f} mm, "
               f"worst force RMSE {rmse[:, len(pcols):].max():.3f} N -> {out}")


def _table(model, times):
    mu, sd = model.mean(times), model.std(times)
    cols = [f"pos_{n}[m]" for n in model.position_names] + [f"F_{n}[N]" for n in model.force_names]
    lines = ["t[s]      " + " ".join(f"{c:>20s}" for c in cols)]
    for i, t in enumerate(times):
        cells = []
        for d in range(model.n_dims):
            fmt = "{:+.5f}±{:.5f}" if d < model.n_pos else "{:+.3f}±{:.3f}"
            cells.append(f"{fmt.format(mu[i, d], sd[i, d]):>20s}")
        lines.append(f"{t:<9.4f} " + " ".join(cells))
    return "\n".join(lines)


@mp.command("condition")
@click.argument("model_path", metavar="MODEL", type=click.Path(path_type=Path))
@click.option("--t", "t", required=True, type=float, help="Conditioning time, s.")
@click.option("--force", "forces", multiple=True, help="NAME=VALUE in N, e.g. z=-30 (repeatable).")
@click.option("--position", "positions", multiple=True, help="NAME=VALUE in m (repeatable).")
@click.option("--force-noise", type=click.FloatRange(min=0), default=None,
              help="Observation noise, N² (default: the model's, (2 N)²).")
@click.option("--position-noise", type=click.FloatRange(min=0), default=None,
              help="Observation noise, m² (default: the model's).")
@click.option("--at", "at", multiple=True, type=float,
              help="Times to print the conditioned mean at, s (default: t and the end).")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the conditioned model (.npz) or, for .json, the printed means.")
@_user_errors
def condition_cmd(model_path, t, forces, positions, force_noise, position_noise, at, out):
    """Condition a fitted model on forces and/or positions at time --t; print the new means."""
    model = _load_fa(model_path)
    cond = _condition(model, t, forces, positions, force_noise, position_noise)
    times = np.array(sorted(set(at))) if at else np.array([t, model.t0_ + model.tau])
    click.echo("prior:")
    click.echo(_table(model, times))
    click.echo("conditioned:")
    click.echo(_table(cond, times))
    if out is not None:
        if out.suffix == ".json":
            doc = {"t": t, "times": times.tolist(), "names": cond.names,
                   "mean": cond.mean(times).tolist(), "std": cond.std(times).tolist(),
                   "prior_mean": model.mean(times).tolist(), "prior_std": model.std(times).tolist()}
            from .io import write_text_atomic
            write_text_atomic(out, json.dumps(doc, indent=1))
        else:
            save_model(cond, out)
        click.echo(f"-> {out}")


@mp.command("plot")
@click.argument("model_path", metavar="MODEL", type=click.Path(path_type=Path))
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path), help="PNG file.")
@click.option("--condition-force", "forces", multiple=True, help="NAME=VALUE in N, e.g. z=-30.")
@click.option("--condition-position", "positions", multiple=True, help="NAME=VALUE in m.")
@click.option("--t", "t", type=float, default=None, help="Conditioning time, s.")
@click.option("--force-noise", type=click.FloatRange(min=0), default=None, help="N² (default the model's).")
@click.option("--demos", type=click.Path(path_type=Path), default=None,
              help="Also draw these demonstrations.")
@_user_errors
def plot_cmd(model_path, out, forces, positions, t, force_noise, demos):
    """Plot the distribution (Figure 3 of the paper when conditioned) to a PNG."""
    from .plots import plot_conditioning
    model = _load_fa(model_path)
    if (forces or positions) and t is None:
        raise ValueError("--condition-force/--condition-position need --t")
    if t is not None and not (forces or positions):
        raise ValueError("--t needs --condition-force or --condition-position")
    cond = _condition(model, t, forces, positions, force_noise, None) if t is not None else model
    demo_data = None
    if demos is not None:
        pcols = [f"ee_pos_{n}" for n in model.position_names]
        fcols = [f"ee_wrench_desired_{n}" for n in model.force_names]
        T, Y = load_demos(demos, 1000, pcols, fcols)
        demo_data = (model.t0_ + T * model.tau, Y)
    title = (f"conditioned on {', '.join(list(forces) + list(positions))} at t = {t:g} s"
             if t is not None else "FA-ProDMP distribution")
    plot_conditioning(model, cond, [] if t is None else t, demos=demo_data, out=out, title=title)
    click.echo(f"-> {out}")


COMMANDS: list = [mp]
