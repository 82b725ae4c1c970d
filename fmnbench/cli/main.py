"""The ``fmnbench`` command: one module per subcommand, heavy imports inside the commands."""

from __future__ import annotations

import sys

import click

from ..core import runtime
from .registry_help import RegistryHelp


class FmnbenchGroup(RegistryHelp, click.Group):
    """Turns the library's ``ValueError`` (bad input), an ``OSError`` (a file or folder that
    cannot be read or written) and a ``MemoryError`` into one line ``Error: ...`` and exit
    code 2, never a traceback. Its help names the registry's figures."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except ValueError as exc:
            _fail(str(exc))
        except OSError as exc:
            where = f" {exc.filename!r}" if exc.filename else ""
            _fail(f"cannot use{where}: {exc.strerror or exc}")
        except MemoryError:
            _fail("out of memory; try fewer points or robots")


def _fail(message: str):
    click.echo(f"Error: {' '.join(message.split())}", err=True)
    sys.exit(2)


@click.group(cls=FmnbenchGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--arch", type=click.Choice(["cpu"]), default="cpu", show_default=True,
              help="Taichi backend: only cpu (the kernels rely on CPU behaviour; no other "
                   "backend is tested).")
@click.option("--threads", type=int, default=None,
              help="CPU threads for Taichi, 1 to the CPU count (default: all cores).")
@click.version_option(package_name="fmnbench")
def cli(arch, threads):
    """Fast multipole networks: quad-tree, FMM and FMN in Taichi, with baselines,
    scaling studies, motion runs and the paper's figures.

    Figures and studies: fmnbench reproduce NAME, NAME one of {figures} or all
    (reproduce --help says what each is); scale, motion, resilience, routing and track are
    commands of their own.
    """
    runtime.configure(arch=arch, threads=threads)


def _register():
    # Each subcommand module imports only click at the top; heavy imports live in the commands.
    from .graph import graph
    from .motion import motion
    from .reproduce import reproduce
    from .resilience import resilience
    from .scale import scale

    for command in (graph, scale, reproduce, motion, resilience):
        cli.add_command(command)
    from .routing import routing  # issue 23

    cli.add_command(routing)

    from .track import track  # issue 21: recorded trajectories

    cli.add_command(track)


_register()


def main():
    cli(prog_name="fmnbench")


if __name__ == "__main__":
    main()
