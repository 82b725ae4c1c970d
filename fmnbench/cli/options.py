"""Options shared by the commands that run trial sweeps: where the trials run."""

from __future__ import annotations

import click

EXECUTOR_CHOICES = ("auto", "serial", "processes", "dask")


def executor_options(command):
    """Add ``--executor``, ``--workers`` and ``--scheduler`` to a command."""
    command = click.option(
        "--scheduler", default=None, metavar="ADDRESS",
        help="Join a running Dask cluster (e.g. tcp://host:8786); implies --executor dask.")(
        command)
    command = click.option(
        "--workers", type=int, default=None,
        help="Worker processes for --executor processes / a local Dask cluster "
             "(default: the CPU count).")(command)
    command = click.option(
        "--executor", type=click.Choice(EXECUTOR_CHOICES), default=None,
        help="Where the trials run: auto (the default: one worker process per core when a "
             "sweep has at least 4 trials per core to compute, else here), here one by one "
             "(serial), in local processes, or on Dask (a LocalCluster unless --scheduler is "
             "given). Results are identical; each worker's Taichi uses --threads threads "
             "(auto: 1).")(command)
    return command


def make_executor(executor, workers, scheduler):
    """The :class:`fmnbench.core.executors.ExecutorSpec` of the options (ValueError if bad)."""
    from fmnbench.core import runtime
    from fmnbench.core.executors import ExecutorSpec

    if scheduler is not None and executor not in (None, "dask"):
        raise ValueError(f"--scheduler needs --executor dask; got --executor {executor}")
    kind = "dask" if scheduler is not None else (executor or "auto")
    if workers is not None and kind in ("serial", "auto"):
        raise ValueError("--workers needs --executor processes or dask")
    return ExecutorSpec(kind, workers, runtime.settings()["threads"] or 1, scheduler)
