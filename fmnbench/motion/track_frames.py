"""One frame of ``fmnbench track`` for one family: the graph built on the frame's agents and
what is measured on that graph alone.

:func:`measure` gives a :class:`Measured` (the canonical edges, the build time, the range
violation, the components and the exact hop efficiency); the bookkeeping that needs the
frames before it (agent ids, survival, lifetimes) is :func:`fmnbench.motion.track_run.run_track`'s.
The plain families' frames are independent of each other, so :func:`measure_frames` (a chunk
of frames, from a :class:`BuildSpec` that pickles) may run in a worker process
(:mod:`fmnbench.motion.track_workers`) and give the same numbers as in the parent.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

import numpy as np

STABLE = re.compile(r"^fmn\(h=([0-9.eE+-]+)\)$")


@dataclass(frozen=True)
class BuildSpec:
    """What every family's builder needs besides the frame (picklable)."""

    range_r: float | None = None
    eps: float = 0.5e-3
    leaf_size: int | None = None
    extra: np.ndarray | None = None


@dataclass
class Measured:
    """A family's graph on one frame, by what the bookkeeping and the rows need."""

    edges: np.ndarray  # (E, 2) int64, canonical: rows i < j, sorted
    build_s: float
    range_violation: float  # NaN without a range
    components: int
    efficiency: float  # hop, exact
    graph: object = None  # the Graph itself where it was built in this process


def builder(name: str, spec: BuildSpec):
    """``build(x, previous)`` of the family ``name`` (previous: the stable FMN's mapped
    previous graph and whether the agents are the same, else None)."""
    from ..graphs.fmn_rules import DEFAULT_SPLIT_HYSTERESIS, fmn
    from ..graphs.proximity import delaunay, gabriel, restrict, rgg

    range_r, eps, leaf_size, extra = spec.range_r, spec.eps, spec.leaf_size, spec.extra
    kw = dict(eps=eps, leaf_size=leaf_size, extra_points=extra)
    variants = {"fmn": {}, "fmn-paper": dict(connect="paper"), "fmn-star": dict(clique="star"),
                "fmn-mst": dict(clique="mst"), "fmn-gabriel": dict(clique="gabriel"),
                "fmn-edge": dict(adjacency="edge"), "fmn-colleague": dict(adjacency="colleague"),
                "rfmn": {}}
    if name in variants:
        opts = {**kw, **variants[name]}
        if name == "rfmn":
            return lambda x, prev: restrict(fmn(x, **opts), range_r)
        return lambda x, prev: fmn(x, **opts)
    m = STABLE.match(name)
    if m:
        h = float(m.group(1))

        def stable(x, prev):
            if prev is None:
                return fmn(x, **kw)
            graph, same = prev
            if same:
                return fmn(x, previous=graph, hysteresis=h, **kw)
            from ..tree.stable import stable_quadtree

            tree = stable_quadtree(x, graph.meta["tree"], DEFAULT_SPLIT_HYSTERESIS,
                                   leaf_size=leaf_size, eps=eps, extra_points=extra,
                                   incremental=False)
            return fmn(x, tree=tree, previous=graph, hysteresis=h)
        return stable
    if name == "gabriel":
        return lambda x, prev: gabriel(x)
    if name == "delaunay":
        return lambda x, prev: delaunay(x)
    if name == "rgg":
        return lambda x, prev: rgg(x, range_r)
    if name == "rd":
        return lambda x, prev: restrict(delaunay(x), range_r)
    if name == "rg":
        return lambda x, prev: restrict(gabriel(x), range_r)
    raise ValueError(f"unknown family {name!r}")  # pragma: no cover (check_families)


def measure(graph, build_s: float, range_r) -> Measured:
    """The graph-only quantities of a frame's ``graph`` (built in ``build_s`` seconds)."""
    from ..metrics import path_efficiency as metrics

    rv = float("nan")
    if range_r is not None:
        lengths = graph.lengths()
        rv = float(np.mean(lengths > range_r)) if len(lengths) else 0.0
    # an FMN with bridges is connected by construction (rule 4)
    comps = (1 if graph.meta.get("connect") == "bridge" and len(graph.edges)
             else metrics.n_components(graph))
    return Measured(np.asarray(graph.edges, dtype=np.int64), build_s, rv, int(comps),
                    float(metrics.efficiency(graph, "hop")), graph)


def build_and_measure(build, x: np.ndarray, previous, range_r) -> Measured:
    """``build(x, previous)`` timed, then :func:`measure`."""
    t0 = time.perf_counter()
    g = build(x, previous)
    return measure(g, time.perf_counter() - t0, range_r)


def measure_frames(names, spec: BuildSpec, xys, builders=None, keep_graphs=True) -> list:
    """Per frame of ``xys`` (agents x 2 positions): ``{family: Measured}`` of the plain
    (not stable) families ``names``; ``keep_graphs=False`` drops the graphs (what a worker
    sends back)."""
    builders = builders or {f: builder(f, spec) for f in names}
    out = []
    for x in xys:
        row = {}
        for f in names:
            m = build_and_measure(builders[f], x, None, spec.range_r)
            if not keep_graphs:
                m.graph = None
            row[f] = m
        out.append(row)
    return out
