"""The ``poempel`` command line: one root group that joins the subcommands of each package.

Each package keeps its own commands next to its logic (``poempel_cad.cli``, ``faprodmp.cli``,
``poempel_sim.cli_sim``); this module only assembles them, so the data flow between the packages
stays one way (config -> parts -> meshes -> scene -> episodes -> results).
"""
from __future__ import annotations

import sys

from poempel_sim.blas import pin_before_numpy

# One BLAS thread and one kernel set for every x86-64 CPU with AVX2: with several threads, or the
# kernels OpenBLAS picks for each CPU, the summation order of NumPy's matrix products varies between
# runs and machines, and a contact that is decided at a groove edge can then go either way
# (poempel_sim.blas). It only takes effect before NumPy loads; when NumPy is already loaded (the CLI
# used as a library, e.g. under pytest) the environment is left alone, so that spawned sweep
# workers keep the same BLAS set-up as their parent.
pin_before_numpy()

import click  # noqa: E402

from faprodmp import cli as mp_cli  # noqa: E402
from poempel_cad import cli as cad_cli
from poempel_sim import cli_sim as sim_cli
from poempel_sim.experiments import cli as exp_cli
from poempel_sim.signals import Terminated, exit_status, sigterm_raises


class _Root(click.Group):
    """Root group: an OSError that escapes a command (a path that cannot be read, created or
    written) becomes one line, and usage errors print as one line too (no Usage: block). SIGTERM
    stops a command as Ctrl-C does, cleaning up on the way (:mod:`poempel_sim.signals`). Either is
    reported in one line, with the exit status a shell gives for the signal (130 for Ctrl-C, 143
    for SIGTERM)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as stop:  # SIGTERM or Ctrl-C; click would print "Aborted!" and exit with 1
            raise _StoppedError(stop) from None
        except OSError as e:  # reading or writing a path; the library says what it was doing otherwise
            what = f"{e.strerror or type(e).__name__}: {e.filename}" if e.filename else (str(e) or type(e).__name__)
            raise click.ClickException(f"cannot use a path ({what}); check that inputs exist and give --out "
                                       "a directory that can be created and written") from None

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            with sigterm_raises():
                rv = super().main(*args, standalone_mode=False, **kwargs)
        except click.UsageError as e:
            cmd = e.ctx.command_path if e.ctx else "poempel"
            click.echo(f"Error: {e.format_message()} (see '{cmd} --help')", err=True)
            sys.exit(e.exit_code)
        except click.ClickException as e:
            e.show()
            sys.exit(e.exit_code)
        except click.exceptions.Abort:
            click.echo("Aborted!", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


class _StoppedError(click.ClickException):
    """Ctrl-C or SIGTERM that no command turned into its own message of what it kept."""

    def __init__(self, stop: KeyboardInterrupt):
        what = "terminated (SIGTERM)" if isinstance(stop, Terminated) else "interrupted (Ctrl-C)"
        super().__init__(f"{what} before the command finished; the files it wrote are complete (each is written "
                         "whole or not at all), so run the same command again to finish")
        self.exit_code = exit_status(stop)


@click.group(cls=_Root, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="poempel")
def main() -> None:
    """POEMPEL: printable force-aware insertion benchmark, its MuJoCo scenes and FA-ProDMP."""


for _command in [*cad_cli.COMMANDS, *mp_cli.COMMANDS, *sim_cli.COMMANDS, *exp_cli.COMMANDS]:
    main.add_command(_command)


if __name__ == "__main__":  # pragma: no cover
    main()
