"""The per-step network metrics of a motion run, from one CSR adjacency built in Taichi:
the sampled hop efficiency (one BFS per source, in parallel), the number of components, and
the edges two steps share.

:class:`HopSampler` gives the same estimate, bit for bit, as
``efficiency(graph, "hop", sources=...)`` (:mod:`fmnbench.metrics.path_efficiency`), whose
bit-parallel BFS costs a pass over the active vertices per level: on the FMN (hop diameter
growing like ``sqrt(n)``) the per-source searches are several times cheaper, and parallel.

Cost (measured with ``bench/bench_recording.py``): one source costs about one BFS over the
graph, ``n + 2|E|`` steps; the FMN of n robots has about 3n edges, so a recorded step with
``m`` sources costs about ``7 m n`` memory steps, shared among the threads.
"""

from __future__ import annotations

import os

import numpy as np

from ..core import runtime
from ..core.graph import Graph

__all__ = ["HopSampler", "vertex_labels", "shared_edge_count", "sample_estimate",
           "component_count", "edge_length_array", "edge_lengths_shared", "min_pair_distance"]


def vertex_labels(graph: Graph) -> np.ndarray:
    """int32 new label of each vertex, spatially coherent for memory locality: the Morton order
    of the quad-tree the graph was built from (``graph.meta["tree"]``, an FMN), else the
    Morton order of the points. The metrics do not depend on the labels."""
    tree = graph.meta.get("tree") if isinstance(graph.meta, dict) else None
    order = getattr(tree, "vertex_order", None)
    n = graph.n_nodes
    if order is not None and len(order) == n:
        labels = np.empty(n, dtype=np.int32)
        labels[np.asarray(order)] = np.arange(n, dtype=np.int32)
        return labels
    from .hop_totals import spatial_labels

    return spatial_labels(graph.points)


def sample_estimate(vals: np.ndarray, n: int) -> tuple[float, float]:
    """``(mean, standard error)`` of per-source values ``sum_v 1/d(s, v) / (n - 1)`` from
    ``m = len(vals)`` distinct sources, the standard error with the finite-population
    correction (0 when every vertex is a source, NaN for one source out of more)."""
    m = len(vals)
    mean = float(vals.mean())
    if m < 2:
        return mean, float("nan") if m < n else 0.0
    fpc = (n - m) / (n - 1.0)
    return mean, float(np.sqrt(vals.var(ddof=1) / m * fpc))


class HopSampler:
    """The graph's symmetric CSR adjacency in :func:`vertex_labels` order (built by a parallel
    counting sort), with the searches that use it."""

    def __init__(self, graph: Graph):
        if not isinstance(graph, Graph):
            raise ValueError(f"expected a fmnbench.core.graph.Graph; got {type(graph).__name__}")
        n, m = graph.n_nodes, graph.n_edges
        if 2 * m >= 2**31 or n >= 2**31:
            raise ValueError("graph too large for the int32 kernels (>= 2^31 directed edges)")
        runtime.ensure_init()
        from ..kernels import step_metrics as K

        self._k = K
        self.n = n
        self.labels = vertex_labels(graph)
        self.indptr = np.zeros(n + 1, dtype=np.int32)
        self.indices = np.empty(2 * m, dtype=np.int32)
        if m:
            edges = np.ascontiguousarray(graph.edges, dtype=np.int64)
            K.csr_count(edges, self.labels, self.indptr)
            np.cumsum(self.indptr, out=self.indptr)
            K.csr_fill(edges, self.labels, self.indptr[:-1].copy(), self.indices)

    def source_sums(self, sources) -> np.ndarray:
        """``sum_{v != s reachable} 1 / hops(s, v)`` per source (old vertex ids, any order)."""
        src = np.asarray(sources)
        if src.ndim != 1 or (src.size and not np.issubdtype(src.dtype, np.integer)):
            raise ValueError(f"sources must be a 1-D array of vertex indices; got {src!r}")
        if src.size and (src.min() < 0 or src.max() >= self.n):
            raise ValueError(f"sources must lie in [0, {self.n}); got range "
                             f"[{src.min()}, {src.max()}]")
        out = np.zeros(len(src), dtype=np.float64)
        if len(src) == 0 or len(self.indices) == 0:
            return out
        threads = runtime.settings().get("threads") or os.cpu_count() or 1
        # (the kernel's flat queue of ``slots`` rows of n is indexed in int32)
        slots = int(max(1, min(len(src), 4 * threads, (2**31 - 1) // self.n)))
        seen = np.zeros(slots * ((self.n + 63) // 64), dtype=np.uint64)
        queue = np.empty(slots * self.n, dtype=np.int32)
        self._k.bfs_inverse_sums(self.indptr, self.indices,
                                 np.ascontiguousarray(self.labels[src], dtype=np.int32), slots,
                                 seen, queue, out)
        return out

    def efficiency(self, sources) -> tuple[float, float]:
        """``(estimate, standard error)`` of the hop efficiency from distinct ``sources``, as
        :func:`fmnbench.metrics.efficiency` with those sources."""
        if self.n < 2 or len(sources) == 0:
            return 0.0, 0.0
        return sample_estimate(self.source_sums(sources) / (self.n - 1.0), self.n)

    def n_components(self) -> int:
        """Connected components (isolated vertices count; 0 for no vertices)."""
        if self.n == 0:
            return 0
        return int(self._k.component_count(self.indptr, self.indices,
                                           np.zeros(self.n, dtype=np.int32),
                                           np.empty(self.n, dtype=np.int32)))


def component_count(graph: Graph) -> int:
    """Connected components of ``graph`` (isolated vertices count). For an FMN the build's own
    count (``meta``: ``components_paper`` after rules 1-3 on the leaf graph, less one per
    bridge edge, each of which joins two components), otherwise a BFS
    (:meth:`HopSampler.n_components`)."""
    meta = graph.meta if isinstance(graph.meta, dict) else {}
    if meta.get("connect") in ("bridge", "paper") and "components_paper" in meta:
        return int(meta["components_paper"]) - int(meta.get("n_bridge_edges", 0))
    return HopSampler(graph).n_components()


def shared_edge_count(a: np.ndarray, b: np.ndarray) -> int:
    """``|a ∩ b|`` of two sorted unique int64 key arrays (a parallel binary search)."""
    if len(a) == 0 or len(b) == 0:
        return 0
    runtime.ensure_init()
    from ..kernels import step_metrics as K

    return int(K.shared_keys(np.ascontiguousarray(a, dtype=np.int64),
                             np.ascontiguousarray(b, dtype=np.int64)))


def edge_length_array(graph: Graph) -> np.ndarray:
    """Euclidean length of each edge, ``sqrt(dx^2 + dy^2)`` in a parallel kernel (``Graph.lengths``
    uses ``numpy.hypot``: the two agree to about one unit in the last place)."""
    if graph.n_edges == 0:
        return np.zeros(0)
    runtime.ensure_init()
    from ..kernels import step_metrics as K

    out = np.empty(graph.n_edges, dtype=np.float64)
    K.edge_lengths(np.ascontiguousarray(graph.points, dtype=np.float64),
                   np.ascontiguousarray(graph.edges, dtype=np.int64), out)
    return out


def edge_lengths_shared(graph: Graph, prev_edges=None) -> tuple[np.ndarray, float, float,
                                                                  int | None]:
    """``(lengths, shortest, longest, shared)`` in one pass over the edges: the lengths of
    :func:`edge_length_array` (the same bits), their min and max (NaN-propagating like
    numpy's; NaN for no edges), and how many edges ``graph`` shares with the canonical edge
    array ``prev_edges`` (sorted unique ``i < j`` rows, as a :class:`Graph` holds them; None
    gives None): what a recorded motion step needs for its edge lengths, closest-pair bound
    and churn, without the edge keys and the second pass over the edges."""
    m = graph.n_edges
    if prev_edges is not None:
        prev_edges = np.ascontiguousarray(prev_edges, dtype=np.int64).reshape(-1, 2)
    if m == 0:
        nan = float("nan")
        return np.zeros(0), nan, nan, (0 if prev_edges is not None else None)
    runtime.ensure_init()
    from ..kernels import step_metrics as K

    out = np.empty(m, dtype=np.float64)
    bounds = np.empty(((m + K.EDGE_CHUNK - 1) // K.EDGE_CHUNK, 3), dtype=np.float64)
    n_prev = 0 if prev_edges is None else len(prev_edges)
    prev = prev_edges if n_prev else np.zeros((1, 2), np.int64)  # (no empty ndarrays)
    shared = int(K.edge_lengths_shared(np.ascontiguousarray(graph.points, dtype=np.float64),
                                       np.ascontiguousarray(graph.edges, dtype=np.int64),
                                       prev, n_prev, graph.n_nodes, out, bounds))
    lo, hi = float(bounds[:, 0].min()), float(bounds[:, 1].max())
    if not np.isfinite(bounds[:, 2]).all():  # a NaN or inf length: numpy's min and max
        lo, hi = float(out.min()), float(out.max())
    return out, lo, hi, (shared if prev_edges is not None else None)


#: Points in a cell of the mean-spacing grid above which :func:`min_pair_distance` switches
#: to the hashed grid of side ``upper``.
_DENSE_CELL = 32


def _hashed_min(K, p: np.ndarray, lo: np.ndarray, c: float, wx: float, wy: float) -> float:
    """:func:`min_pair_distance` on the hashed grid of side ``c`` (module kernels ``K``)."""
    if max(wx, wy) / c >= 2.0**30:  # keys would overflow int64
        from scipy.spatial import cKDTree

        d, _ = cKDTree(p).query(p, k=2)
        return float(d[:, 1].min())
    ix = np.floor((p[:, 0] - lo[0]) / c).astype(np.int64)
    iy = np.floor((p[:, 1] - lo[1]) / c).astype(np.int64) + 1
    column = int(iy.max()) + 2
    keys = ix * column + iy
    order = np.argsort(keys, kind="stable")
    best = np.empty(len(p), dtype=np.float64)
    K.hashed_nearest_sq(np.ascontiguousarray(p[order]), np.ascontiguousarray(keys[order]),
                        column, best)
    return float(np.sqrt(best.min()))


#: The leaf search of :func:`min_pair_distance` hands over to the grid when more than this
#: fraction of the points lie near their leaf's boundary (a bound long against the leaves).
_LEAF_GAP_FRACTION = 0.25
#: Up to this many points near a leaf boundary, every pair of them is tried (one kernel).
_ALL_PAIRS_MAX = 2048


def _leaf_min_pair(K, p: np.ndarray, tree, upper: float) -> float | None:
    """:func:`min_pair_distance` from the leaves of ``tree`` (a quad-tree on exactly the points
    ``p``), or None when too many points lie near a leaf boundary. The closest pair lies in
    one leaf (the smallest within-leaf distance, ``d_in``), or in two leaves, and then each of
    its points is within that distance of its own leaf's boundary; so the points whose gap to
    their box's boundary is at most ``min(upper, d_in)`` (few: a band of that width inside
    each leaf's boundary) hold every closer cross-leaf pair, and a search among them alone
    finishes the job. Exact: every value compared is the distance of an actual pair (the
    gaps, in the tree's working frame, only choose the points, with a margin for rounding)."""
    leaves = np.flatnonzero(tree.skip == np.arange(1, tree.n_boxes + 1)).astype(np.int32)
    i32 = np.int32
    lo = np.asarray(tree.work_root_center, dtype=np.float64) - 0.5 * tree.work_root_side
    pair_sq = np.empty(len(leaves), dtype=np.float64)
    gap = np.empty(len(p), dtype=np.float64)
    work = np.ascontiguousarray(tree.work_vertices, dtype=np.float64)
    order = np.ascontiguousarray(tree.vertex_order, dtype=np.int64)
    K.leaf_pair_gaps(p, work, order, leaves,
                     np.ascontiguousarray(tree.vertex_start, dtype=i32),
                     np.ascontiguousarray(tree.vertex_end, dtype=i32),
                     np.ascontiguousarray(tree.level, dtype=i32),
                     np.ascontiguousarray(tree.ix, dtype=np.int64),
                     np.ascontiguousarray(tree.iy, dtype=np.int64),
                     float(lo[0]), float(lo[1]), float(tree.work_root_side), pair_sq, gap)
    d_in = float(np.sqrt(pair_sq.min())) if len(pair_sq) else np.inf
    bound = min(float(upper), d_in)
    # the gaps are in the working frame (an exact power-of-two scaling of the caller's, and a
    # shift): the bound scaled, with slack for the rounding of the shift and the corners
    scale = float(tree.work_root_side) / float(tree.root_side)
    slack = 1e-12 * (float(np.abs(lo).max()) + 2.0 * float(tree.work_root_side))
    near = np.flatnonzero(gap <= bound * scale * (1.0 + 1e-9) + slack)
    if len(near) > _LEAF_GAP_FRACTION * len(p):
        return None
    if len(near) < 2:
        return d_in
    q = np.ascontiguousarray(p[order[near]])
    if len(near) > _ALL_PAIRS_MAX:
        return min(d_in, min_pair_distance(q, bound))
    best = np.empty(len(q), dtype=np.float64)
    K.all_pairs_min_sq(q, best)
    return min(d_in, float(np.sqrt(best.min())))


def min_pair_distance(points, upper: float | None = None, tree=None) -> float:
    """Smallest distance between two of the points (inf for fewer than two), exact.

    ``upper``: any distance between two of the points (e.g. the shortest edge of a graph on
    them). Then every closer pair lies in the same or adjacent cells of a grid of side
    ``c >= upper``, so one pass over each point's 3 x 3 cells finds the closest pair; ``c`` is
    at least the mean spacing, so the grid has at most about ``3 n`` cells; where that grid
    crowds (clusters), cells of side ``upper`` on a hashed grid (sorted keys). Without ``upper``
    (or with points that are not finite) it is scipy's cKDTree.

    ``tree``: a quad-tree built on exactly these points (an FMN's ``meta["tree"]``); with
    ``upper``, the search runs leaf by leaf (:func:`_leaf_min_pair`), which reads the points
    in the tree's order instead of scattering them over a grid: the same value, several times
    faster."""
    p = np.ascontiguousarray(points, dtype=np.float64)
    n = len(p)
    if n < 2:
        return float("inf")
    if upper is None or not np.isfinite(upper) or not np.all(np.isfinite(p)):
        from scipy.spatial import cKDTree

        d, _ = cKDTree(p).query(p, k=2)
        return float(d[:, 1].min())
    if upper <= 0.0:
        return 0.0
    runtime.ensure_init()
    from ..kernels import step_metrics as K

    if (tree is not None and getattr(tree, "vertices", None) is not None
            and np.array_equal(tree.vertices, p)):
        found = _leaf_min_pair(K, p, tree, upper)
        if found is not None:
            return found
    box = np.array([np.inf, np.inf, -np.inf, -np.inf])
    K.bounding_box(p, box)
    lo = box[:2]
    wx, wy = box[2] - box[0], box[3] - box[1]
    if wx == 0.0 and wy == 0.0:
        return 0.0
    c_min = max(np.sqrt(wx * wy / n), max(wx, wy) / n)
    c = max(float(upper) * (1.0 + 1e-9), c_min)  # margin: rounding of the cell indices
    nx, ny = int(wx / c) + 1, int(wy / c) + 1

    cell = np.empty(n, dtype=np.int32)
    ptr = np.zeros(nx * ny + 1, dtype=np.int32)
    inv_c = 1.0 / c
    K.grid_count(p, float(lo[0]), float(lo[1]), inv_c, nx, ny, cell, ptr)
    if c > upper * (1.0 + 2e-9) and int(ptr.max()) > _DENSE_CELL:
        # clustered points (robots stopped at goals): the mean spacing's cells are crowded, so
        # cells of side ``upper`` (a few points each) on a hashed grid
        return _hashed_min(K, p, lo, float(upper) * (1.0 + 1e-9), wx, wy)
    np.cumsum(ptr, out=ptr)
    sorted_xy = np.empty((n, 2), dtype=np.float64)
    sorted_cell = np.empty(n, dtype=np.int32)
    K.grid_fill(p, cell, ptr[:-1].copy(), sorted_xy, sorted_cell)
    best = np.empty(n, dtype=np.float64)
    K.grid_nearest_sq(sorted_xy, sorted_cell, ptr, nx, ny, best)
    return float(np.sqrt(best.min()))
