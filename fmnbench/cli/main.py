"""The ``fmnbench`` command: one module per subcommand, heavy imports inside the commands."""

from __future__ import annotations

import sys

import click

from .. import runtime


class FmnbenchGroup(click.Group):
    """Turns ``ValueError`` raised by the library into a one-line usage error (exit code 2)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except ValueError as exc:
            click.echo(f"Error: {exc}", err=True)
            sys.exit(2)


@click.group(cls=FmnbenchGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--arch", type=click.Choice(["cpu"]), default="cpu", show_default=True,
              help="Taichi backend: only cpu (the kernels rely on CPU behaviour; no other "
                   "backend is tested).")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="CPU threads for Taichi (default: all cores).")
@click.version_option(package_name="fmnbench")
def cli(arch, threads):
    """Fast multipole networks: quad-tree, FMM and FMN in Taichi, with baselines,
    scaling studies, motion runs and the paper's figures."""
    runtime.configure(arch=arch, threads=threads)


def _register():
    # Each subcommand module imports only click at the top; heavy imports live in the commands.
    from .graph import graph
    from .motion import motion
    from .reproduce import reproduce
    from .scale import scale

    for command in (graph, scale, reproduce, motion):
        cli.add_command(command)


_register()


def main():
    cli(prog_name="fmnbench")


if __name__ == "__main__":
    main()
