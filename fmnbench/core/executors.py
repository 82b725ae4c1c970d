"""Where the trials of a sweep run: in this process, in a pool of local processes, or on a
Dask cluster. Every trial is one task; results come back as they finish and the caller (the
sweep) saves each into its :class:`fmnbench.core.results.TrialStore` at once, so resuming works the
same whichever executor ran the trials, and the numbers are identical (each trial draws from
its own seeded stream, wherever it runs).

* ``serial`` (the API's default): one trial after another, here.
* ``auto`` (the CLI's default): ``processes`` with one worker per core (one Taichi thread
  each) for a sweep of at least :data:`AUTO_MIN_TASKS_PER_WORKER` trials per worker still to
  compute on a machine of two or more cores, else ``serial`` (:meth:`ExecutorSpec.resolved`,
  called by :func:`fmnbench.experiments.sweep.run_sweep`; other studies run ``auto``
  serially).
  Worth it because a serial trial keeps the second core only partly busy (its Python and
  numpy parts are single-threaded, and a worker's start, about 3 s, is a few trials' time).
* ``processes``: a :class:`concurrent.futures.ProcessPoolExecutor` (``spawn``: Taichi is never
  forked), ``workers`` processes.
* ``dask``: ``dask.distributed`` (``pip install fmnbench[dask]``): a running cluster when
  ``scheduler`` is given (``tcp://host:8786``), else a ``LocalCluster`` of ``workers``
  processes. A task lost with its worker is rescheduled by Dask.

In a worker, Taichi initialises once, lazily, with ``threads`` CPU threads.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

EXECUTORS = ("serial", "processes", "dask", "auto")
#: ``auto`` runs processes when each worker gets at least this many trials (a worker's start,
#: Taichi's and the kernels' preparation, costs about two trials of fig5).
AUTO_MIN_TASKS_PER_WORKER = 4


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity where the OS says, else the count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _run_task(fn: Callable, threads: int | None, arg):
    """A trial in a worker: Taichi configured on first use (threads per worker), then ``fn``."""
    from . import runtime

    if not runtime.settings()["initialised"] and threads != runtime.settings()["threads"]:
        runtime.configure(threads=threads)
    return fn(arg)


@dataclass(frozen=True)
class ExecutorSpec:
    """Which executor runs a sweep's trials (validated in the constructor)."""

    kind: str = "serial"
    workers: int | None = None  # processes / LocalCluster workers (default: CPU count)
    threads: int | None = 1  # Taichi threads per worker (serial: the process's own setting)
    scheduler: str | None = None  # dask: address of a running scheduler

    def __post_init__(self):
        if self.kind not in EXECUTORS:
            raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}; "
                             f"got {self.kind!r}")
        if self.workers is not None and (isinstance(self.workers, bool)
                                         or int(self.workers) != self.workers
                                         or self.workers < 1):
            raise ValueError(f"workers must be a whole number >= 1; got {self.workers!r}")
        if self.kind == "auto" and self.workers is not None:
            raise ValueError("--workers needs --executor processes or dask")
        if self.scheduler is not None and self.kind != "dask":
            raise ValueError("a scheduler address needs --executor dask")
        if self.kind == "dask":
            try:
                import distributed  # noqa: F401
            except ImportError:
                raise ValueError("--executor dask needs dask.distributed: "
                                 "pip install 'fmnbench[dask]'") from None

    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def resolved(self, n_tasks: int) -> ExecutorSpec:
        """The executor that runs ``n_tasks`` tasks: this one, or for ``auto`` processes (one
        per usable core, one Taichi thread each) when there are at least
        :data:`AUTO_MIN_TASKS_PER_WORKER` tasks per core and two or more cores, else serial."""
        if self.kind != "auto":
            return self
        cores = usable_cores()
        if cores >= 2 and n_tasks >= AUTO_MIN_TASKS_PER_WORKER * cores:
            return ExecutorSpec("processes", cores, 1)
        return ExecutorSpec("serial", None, self.threads)

    def describe(self) -> str:
        """``serial`` or e.g. ``processes x2`` (for summaries and progress bars)."""
        return self.kind if self.kind in ("serial", "auto") else (
            f"{self.kind} x{self.n_workers()}" if self.scheduler is None
            else f"dask at {self.scheduler}")

    def map(self, fn: Callable, items: Iterable) -> Iterator[tuple]:
        """``(item, fn(item))`` for every item, in the order they finish. ``fn`` must be a
        module-level function (it is pickled to the workers)."""
        items = list(items)
        if not items:
            return
        if self.kind in ("serial", "auto"):  # auto: only a sweep resolves it (resolved())
            for it in items:
                yield it, fn(it)
        elif self.kind == "processes":
            yield from self._map_processes(fn, items)
        else:
            yield from self._map_dask(fn, items)

    def _map_processes(self, fn, items):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=min(self.n_workers(), len(items)),
                                 mp_context=mp.get_context("spawn")) as pool:
            futures = {pool.submit(_run_task, fn, self.threads, it): it for it in items}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()

    def _map_dask(self, fn, items):
        from distributed import Client, LocalCluster, as_completed

        with contextlib.ExitStack() as stack:
            if self.scheduler is not None:
                client = stack.enter_context(Client(self.scheduler))
            else:
                cluster = stack.enter_context(LocalCluster(
                    n_workers=min(self.n_workers(), len(items)), threads_per_worker=1,
                    processes=True, dashboard_address=None))
                client = stack.enter_context(Client(cluster))
            futures = [client.submit(_run_task, fn, self.threads, it, pure=False)
                       for it in items]
            which = {f.key: it for f, it in zip(futures, items)}
            for fut, result in as_completed(futures, with_results=True):
                yield which[fut.key], result
