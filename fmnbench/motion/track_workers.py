"""The plain families' frames of ``fmnbench track`` measured on several cores.

A plain family's graph on a frame depends on that frame alone, so chunks of
:data:`CHUNK_FRAMES` frames (fewer if large) are measured
(:func:`fmnbench.motion.track_frames.measure_frames`) wherever a core is free: in this
process, and in ``workers - 1`` worker processes (fresh Pythons: Taichi is never forked; one
Taichi thread each). :func:`measured_frames` yields the frames in their order with their
measures; everything that depends on the frames before (agent ids, survival, lifetimes, the
stable FMN) stays with the caller, in order, so the results are those of the serial run, bit
for bit (the kernels' results do not depend on the thread count or the process).

Why this shape: a worker's start (a fresh Python, Taichi's start and its kernels' preparation)
costs about as much as 150 frames of 1000 agents, so this process does not wait for it:
it measures chunks itself meanwhile, and a worker is given chunks only once it says it is
ready (after measuring the first frame once, which prepares its kernels), at most
:data:`WORKER_DEPTH` at a time, so that it never waits for this process and this one waits at
the end for at most that many of its chunks. A file whose frames after the first hold fewer
than :data:`START_MIN_AGENT_FRAMES` agents in all starts no worker. Memory: at most
:data:`PENDING_PER_CORE` chunks per core are in flight (read, not yet handed back), and the
frames read ahead (about that many agents).
"""

from __future__ import annotations

import itertools
import os
import traceback
from collections import deque

from .track_frames import BuildSpec, builder, measure_frames

#: Frames per chunk (a 1000-agent fmn frame is ~5 ms of one core) ...
CHUNK_FRAMES = 8
#: ... or fewer, once they hold this many agents (large frames: this process waits at the
#: end for at most a worker's :data:`WORKER_DEPTH` chunks).
CHUNK_AGENTS = 8000
#: Chunks a ready worker holds at once (one measured, one waiting in its pipe).
WORKER_DEPTH = 2
#: Workers start only when the frames after the first hold at least this many agents in all
#: (read ahead to know): a worker's start (about a second of a core: Python, Taichi, its
#: kernels) is about 150 frames of 1000 agents; fewer would be done before it is ready.
START_MIN_AGENT_FRAMES = 150_000
#: Chunks in flight per core (this process's included) before this process waits.
PENDING_PER_CORE = 4


def auto_workers(cores: int, load: float | None = None) -> int:
    """``--workers auto``: ``cores``, or 1 when the machine is already busy (the 1-minute
    load average, or ``load``, at least ``cores - 0.5``): there a worker's start and its
    frames take time from this process rather than from idle cores."""
    if load is None:
        try:
            load = os.getloadavg()[0]
        except (AttributeError, OSError):  # pragma: no cover (not POSIX)
            load = 0.0
    return 1 if cores < 2 or load >= cores - 0.5 else int(cores)


def _worker_main(conn, names, spec: BuildSpec, warm_xy, threads: int) -> None:
    """A worker process: prepare the kernels on ``warm_xy``, say ready, then measure every
    chunk it is sent (None: stop)."""
    try:
        from ..core import runtime

        if not runtime.settings()["initialised"]:
            runtime.configure(threads=threads)
        builders = {f: builder(f, spec) for f in names}
        _prepare_hop_kernel(builders[names[0]](warm_xy, None))
        measure_frames(names, spec, [warm_xy], builders, keep_graphs=False)
        conn.send(("ready",))
        while True:
            msg = conn.recv()
            if msg is None:
                break
            cid, xys = msg
            conn.send(("done", cid, measure_frames(names, spec, xys, builders,
                                                   keep_graphs=False)))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        pass
    except BaseException:  # report it to the parent, which raises it
        try:
            conn.send(("error", traceback.format_exc()))
        except OSError:  # pragma: no cover (parent gone)
            pass
    finally:
        conn.close()


def _prepare_hop_kernel(graph) -> None:
    """Compile the exact hop efficiency's kernel now: a process with many frames to measure
    would spend NumPy's first-frames budget (for a process that may measure only a few, see
    :func:`fmnbench.metrics.path_efficiency._hop_batch_totals`) before compiling it anyway."""
    from ..metrics import path_efficiency

    if graph.n_nodes >= 2 and graph.n_edges:
        path_efficiency._hop_batch_totals(graph, engine="kernel")


def _serve(fd: int) -> None:
    """The worker process's entry (``python -c``, see :class:`_Worker`)."""
    from multiprocessing.connection import Connection

    conn = Connection(fd)
    try:
        names, spec, warm_xy, threads = conn.recv()
    except EOFError:  # pragma: no cover (parent gone before it spoke)
        return
    _worker_main(conn, names, spec, warm_xy, threads)


class _Worker:
    """A worker process started as ``python -c`` on one end of a socket pair (not
    multiprocessing's spawn, which would run the caller's main module again in it)."""

    def __init__(self, names, spec, warm_xy, threads):
        import socket
        import subprocess
        import sys
        from multiprocessing.connection import Connection

        ours, theirs = socket.socketpair()
        fd = theirs.fileno()
        self.proc = subprocess.Popen(
            [sys.executable, "-c",
             f"from fmnbench.motion.track_workers import _serve; _serve({fd})"],
            pass_fds=(fd,), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        theirs.close()
        self.conn = Connection(ours.detach())
        self.conn.send((tuple(names), spec, warm_xy, threads))
        self.ready = False
        self.held = 0  # chunks sent, not yet back

    def stop(self) -> None:
        """Ask it to stop, then end it: nothing of it is awaited any more (its Python's and
        Taichi's shutdown would only delay the caller)."""
        import subprocess

        try:
            if self.ready:
                self.conn.send(None)
        except OSError:  # pragma: no cover (already gone)
            pass
        try:
            self.proc.wait(timeout=0.05 if self.ready else 0.0)
        except subprocess.TimeoutExpired:
            self.proc.terminate()
            self.proc.wait(timeout=5)
        self.conn.close()


class _Entry:
    __slots__ = ("frames", "results")

    def __init__(self, frames, results=None):
        self.frames, self.results = frames, results


def measured_frames(frames, names, spec: BuildSpec, workers: int,
                    chunk_frames: int = CHUNK_FRAMES, threads: int = 1, on_start=None,
                    here: bool = True, start_min: int | None = None):
    """``(frame, {family: Measured})`` for every frame of the iterable ``frames``, in order,
    the plain families ``names`` measured by this process and ``workers - 1`` worker
    processes (module docstring). Only what this process measured keeps its graphs
    (``Measured.graph``; else None). ``on_start(n)`` is called when ``n`` workers start.
    ``here=False``: this process measures nothing, every chunk waits for a worker (tests).
    Workers start when the frames after the first hold ``start_min`` agents in all (default
    :data:`START_MIN_AGENT_FRAMES`)."""
    from multiprocessing.connection import wait

    if workers < 2:
        raise ValueError(f"workers must be >= 2 here; got {workers}")
    if start_min is None:
        start_min = START_MIN_AGENT_FRAMES
    builders = {f: builder(f, spec) for f in names}
    it = iter(frames)
    pending: deque[_Entry] = deque()
    limit = PENDING_PER_CORE * workers
    by_id = {}
    pool: list[_Worker] | None = None
    ids = itertools.count()

    def collect(block: bool) -> None:
        busy = [w for w in pool or () if w.held or not w.ready]
        if not busy:
            return
        for conn in wait([w.conn for w in busy], timeout=None if block else 0):
            w = next(w for w in busy if w.conn is conn)
            try:
                msg = conn.recv()
            except EOFError:
                raise RuntimeError(f"a track worker process exited (code "
                                   f"{w.proc.poll()}); rerun with --workers 1") from None
            if msg[0] == "ready":
                w.ready = True
            elif msg[0] == "done":
                w.held -= 1
                by_id.pop(msg[1]).results = msg[2]
            else:
                raise RuntimeError(f"a track worker process failed:\n{msg[1]}")

    def read() -> list:
        out, agents = [], 0
        for fr in itertools.islice(it, chunk_frames):  # at most chunk_frames, ...
            out.append(fr)
            agents += len(fr.ids)
            if agents >= CHUNK_AGENTS:  # ... fewer when the frames are large
                break
        return out

    try:
        # the first chunk is the first frame alone (its kernels' preparation: a run's warm
        # rate leaves out just that frame, as in the serial run)
        chunk, ahead = list(itertools.islice(it, 1)), deque()
        if chunk:
            agents = 0
            while here and agents < start_min:
                nxt = read()
                if not nxt:
                    break
                ahead.append(nxt)
                agents += sum(len(fr.ids) for fr in nxt)
            if not here or agents >= start_min:  # the workers start before any work
                pool = [_Worker(names, spec, chunk[0].xy, threads)
                        for _ in range(workers - 1)]
                if on_start is not None:
                    on_start(len(pool))
                if here:  # a long run here too (see _prepare_hop_kernel)
                    _prepare_hop_kernel(builders[names[0]](chunk[0].xy, None))
        while chunk or pending:
            collect(block=False)
            while pending and pending[0].results is not None:
                e = pending.popleft()
                yield from zip(e.frames, e.results)
            if not chunk:
                if pending:
                    collect(block=True)
                continue
            if len(pending) >= limit:
                collect(block=True)
                continue
            free = [w for w in pool or () if w.ready and w.held < WORKER_DEPTH]
            if not free and not here:
                collect(block=True)
                continue
            if free:
                w = min(free, key=lambda w: w.held)
                cid = next(ids)
                e = by_id[cid] = _Entry(chunk)
                w.conn.send((cid, [fr.xy for fr in chunk]))
                w.held += 1
            else:
                e = _Entry(chunk, measure_frames(names, spec, [fr.xy for fr in chunk],
                                                 builders))
            pending.append(e)
            chunk = ahead.popleft() if ahead else read()
    finally:
        for w in pool or ():
            w.stop()
