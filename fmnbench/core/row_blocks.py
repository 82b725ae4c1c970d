"""Per-row NumPy work over blocks of rows on a few threads (NumPy's loops release the GIL).

For rules that act on each row alone (a robot's update in ``Simulation.advance``), blocks of
rows give the same values in any order, bit for bit; a block small enough for its temporaries
to stay in cache is also faster on one thread. :func:`for_blocks` runs a function on every
block, on as many threads as Taichi uses (``--threads`` / ``FMNBENCH_THREADS``, else every
core), serially for short inputs."""

from __future__ import annotations

import os
import threading

_pool = {"executor": None, "workers": 0}
_lock = threading.Lock()


def _forget_pool_in_child() -> None:
    # A forked worker process has none of its parent's threads: it starts its own pool.
    global _lock
    _pool["executor"], _pool["workers"] = None, 0
    _lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool_in_child)


def block_workers() -> int:
    """Threads for :func:`for_blocks`: Taichi's thread setting, else the usable cores."""
    from .executors import usable_cores
    from .runtime import thread_setting

    return int(thread_setting() or usable_cores())


def _executor(workers: int):
    from concurrent.futures import ThreadPoolExecutor

    with _lock:
        if _pool["executor"] is None or _pool["workers"] != workers:
            if _pool["executor"] is not None:
                _pool["executor"].shutdown(wait=True)
            _pool["executor"] = ThreadPoolExecutor(workers, thread_name_prefix="fmnbench-rows")
            _pool["workers"] = workers
        return _pool["executor"]


def for_blocks(fn, n: int, block: int, threaded: bool = True, min_blocks: int = 4) -> list:
    """``[fn(slice(a, min(n, a + block))) for a in range(0, n, block)]``, in that order; on
    :func:`block_workers` threads when ``threaded`` and there are at least ``min_blocks``
    blocks (``fn`` must then touch only its own rows). The first exception of a block (in
    block order) is raised after every block has finished."""
    if block < 1:
        raise ValueError(f"block must be >= 1; got {block}")
    slices = [slice(a, min(n, a + block)) for a in range(0, n, block)]
    workers = min(block_workers(), len(slices))
    if not threaded or workers < 2 or len(slices) < min_blocks:
        return [fn(s) for s in slices]
    futures = [_executor(workers).submit(fn, s) for s in slices]
    errors = [f.exception() for f in futures]
    for e in errors:
        if e is not None:
            raise e
    return [f.result() for f in futures]
