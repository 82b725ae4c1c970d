"""Network metrics of the paper (Section "Comparison"): efficiency, per-edge and per-energy
efficiency, energies, degree distribution, betweenness, components.

Efficiency (Latora-Marchiori) of a graph with n vertices::

    eff(G) = 1 / (n (n - 1)) * sum_{j != k} 1 / d_jk = 1 / C(n, 2) * sum_{j < k} 1 / d_jk

with ``d_jk`` the hop count (``metric="hop"``) or the length of a shortest path with Euclidean
edge lengths (``metric="euclidean"``); unreachable pairs contribute 0 and ``n < 2`` gives 0.0.
This is what the paper's words and networkx's ``global_efficiency`` define. The paper's
equation (1) as printed, ``C(n, 2)^-1 * sum_{j != k} 1 / d_jk`` over *ordered* pairs, is exactly
twice this; we follow the words (ratios and differences between families, hence every verdict,
are the same either way).
The all-pairs sums run in Taichi kernels (:mod:`fmnbench.kernels.paths`) on the graph
relabelled along a space-filling curve (for memory locality). Hop: bit-parallel BFS, batches
of sources in parallel; for the exact efficiency (512 sources per batch) one launch relabels
the graph, builds its adjacency and runs the BFS, each unordered pair is counted once (by the
batch of its lower label) and a batch's BFS stops when the vertices of its own and later
batches are reached (the batch totals are added with ``math.fsum``); per source, 256 sources
per batch on the graph relabelled and converted in numpy. Euclidean: one bucket-queue search
per source, each thread taking a spatially compact run of sources, and each search starting
from the upper bounds ``w(s, x) + d(x, v)`` given by the rows of the source's neighbours
searched before it in the run (runs go outward from the centre, so these are the neighbours
nearer the centre), and only the vertices below those bounds (about a fifth on uniform points)
are searched. The per-source sums are added in numpy in a fixed order, so results are
deterministic.
"""

from __future__ import annotations

import hashlib
import math
import numbers
import os
import time

import numpy as np

from ..core import csr, runtime
from ..core.graph import Graph
from ..core.validate import check_choice
from .hop_totals import hop_batch_totals as _numpy_hop_totals
from .hop_totals import spatial_labels as _morton_labels

__all__ = [
    "efficiency",
    "efficiency_per_edge",
    "efficiency_per_energy",
    "source_inverse_sums",
    "energy_uni",
    "energy_omni",
    "degree_distribution",
    "betweenness",
    "n_components",
    "summary",
]

METRICS = ("hop", "euclidean")
ENERGIES = ("uni", "omni")

#: Scratch memory the kernels may use (bytes); bounds the number of parallel slots.
_SCRATCH_BYTES = 256 * 2**20


def _check_graph(graph) -> Graph:
    if not isinstance(graph, Graph):
        raise ValueError(f"expected a fmnbench.core.graph.Graph; got {type(graph).__name__}")
    return graph


def _n_slots(n_src: int, n: int, bytes_per_entry: int) -> int:
    threads = runtime.settings().get("threads") or os.cpu_count() or 1
    want = max(1, 4 * int(threads))
    cap = max(1, _SCRATCH_BYTES // max(1, n * bytes_per_entry))
    return int(max(1, min(n_src, want, cap)))


#: Inputs up to this many bytes have their labels and search order remembered (the last one
#: of each): a sweep measures many graphs on the same points, with every vertex a source.
_MEMO_MAX_BYTES = 1 << 20
_memo: dict = {}


def _remembered(name: str, arrays: tuple, extra, compute):
    """``compute()``, or its result for the same ``arrays`` (by content) and ``extra`` as the
    last call under ``name`` (a read-only array; small inputs only)."""
    if sum(a.nbytes for a in arrays) > _MEMO_MAX_BYTES:
        return compute()
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    key = (h.digest(), extra)
    last = _memo.get(name)
    if last is not None and last[0] == key:
        return last[1]
    out = compute()
    out.setflags(write=False)
    _memo[name] = (key, out)
    return out


def _spatial_labels(points: np.ndarray) -> np.ndarray:
    """New int32 label of each vertex: its rank along a Morton (Z-order) curve through the
    points, so that vertices near in the plane are near in memory (measured: the BFS and
    Dijkstra kernels run faster on the relabelled graph). Efficiency does not depend on the
    labels. Identity when the points are not all finite. Remembered for the last points
    (:func:`_remembered`)."""
    p = np.asarray(points, dtype=np.float64)
    return _remembered("labels", (p,), None, lambda: _morton_labels(p))


def _csr32(graph: Graph, weighted: bool, labels: np.ndarray | None = None):
    """Symmetric CSR adjacency with int32 indices (neighbour order within a row is irrelevant
    to the kernels, so a stable counting-style argsort replaces a full lexsort), of the graph
    with vertex ``v`` renamed ``labels[v]`` when given."""
    n, m = graph.n_nodes, graph.n_edges
    if 2 * m >= 2**31 or n >= 2**31:
        raise ValueError("graph too large for the int32 kernels (>= 2^31 directed edges)")
    e = graph.edges
    if labels is not None:
        e = labels[e]
    src = np.concatenate([e[:, 0], e[:, 1]]).astype(np.int32)
    dst = np.concatenate([e[:, 1], e[:, 0]]).astype(np.int32)
    # numpy's stable sort is a radix sort for 16-bit keys (several times faster)
    order = np.argsort(src.astype(np.uint16) if n <= 2**16 else src, kind="stable")
    indptr = csr.offsets(np.bincount(src, minlength=n), np.int32)
    indices = np.ascontiguousarray(dst[order])
    w = None
    if weighted:
        lw = graph.lengths()
        w = np.ascontiguousarray(np.concatenate([lw, lw])[order])
    return indptr, indices, w


def source_inverse_sums(
    graph: Graph, metric: str = "hop", sources=None, per_source: bool = True
) -> np.ndarray:
    """For each source ``s`` (all vertices by default): ``sum_{v != s reachable} 1 / d(s, v)``.

    With ``per_source=False`` only ``.sum()`` of the result is meaningful (the hop kernel then
    stores batch totals, which is faster).

    Raises ValueError for ``metric="euclidean"`` when an edge has length 0 (coincident
    endpoints would give an infinite inverse distance).
    """
    graph = _check_graph(graph)
    check_choice(metric, METRICS, "metric")
    n = graph.n_nodes
    if sources is None:
        src = np.arange(n, dtype=np.int32)
    else:
        src = _as_sources(sources, n)
    if len(src) == 0 or n == 0:
        return np.zeros(len(src))
    if graph.n_edges == 0:
        return np.zeros(len(src), dtype=np.float64)
    if metric == "hop" and sources is None and not per_source:
        out = np.zeros(n, dtype=np.float64)
        totals = _hop_batch_totals(graph)
        out[: len(totals)] = totals
        return out
    runtime.ensure_init()
    from ..kernels import paths

    # the kernels run on the spatially relabelled graph, sources in increasing new label (so
    # that a BFS batch or a slot's run of sources is spatially compact); out is mapped back
    labels = _spatial_labels(graph.points)
    src = labels[src]
    by_label = np.argsort(src, kind="stable")
    src = np.ascontiguousarray(src[by_label])
    res = np.zeros(len(src), dtype=np.float64)
    if metric == "hop":
        indptr, indices, _ = _csr32(graph, weighted=False, labels=labels)
        n_batches = -(-len(src) // paths.BATCH)
        slots = _n_slots(n_batches, n, 24 * paths.WORDS)
        vis = np.zeros((slots, n * paths.WORDS), dtype=np.uint64)
        front = np.zeros((slots, n * paths.WORDS), dtype=np.uint64)
        nxt = np.zeros((slots, n * paths.WORDS), dtype=np.uint64)
        paths.msbfs_inverse_sums(indptr, indices, src, vis, front, nxt, res, int(per_source))
    else:
        indptr, indices, w = _csr32(graph, weighted=True, labels=labels)
        if np.any(w <= 0):
            raise ValueError(
                "euclidean efficiency needs positive edge lengths; the graph has zero-length "
                "edges (coincident points)"
            )
        pts = graph.points[np.argsort(labels)]  # in the new labels' order
        _weighted_sums(paths, indptr, indices, w, src, n, _dial_buckets(w), res, pts)
    out = np.empty(len(src), dtype=np.float64)
    out[by_label] = res
    return out


#: Graphs of at most this many vertices get their exact hop totals from NumPy
#: (:mod:`.hop_totals`, the same numbers) until the kernel has run in the process or NumPy
#: has spent :data:`_NUMPY_HOP_BUDGET_S` on them: the kernel's compile in a fresh process
#: (~0.15 s CPU) is a hundred times its run on 1000 vertices, the NumPy BFS ~15 ms there.
_NUMPY_HOP_MAX = 2048
#: NumPy seconds after which the kernel is worth its compile (about that compile's cost).
_NUMPY_HOP_BUDGET_S = 0.2
#: The process's choice so far: NumPy seconds spent, whether the kernel has run.
_hop_path = {"numpy_s": 0.0, "kernel": False}


def _hop_points(graph: Graph) -> np.ndarray:
    """The (n, 2) float64 points the hop totals' relabelling reads: the first two coordinates
    (none: zeros, all keys 0, the identity order)."""
    p = graph.points
    if p.dtype != np.float64 or p.ndim != 2 or p.shape[1] != 2:
        q = np.asarray(p, dtype=np.float64)
        ok = q.ndim == 2 and q.shape[1] >= 2
        p = q[:, :2] if ok else np.zeros((graph.n_nodes, 2))
    return p


def _numpy_hop_first(n: int) -> bool:
    """Whether the exact hop totals of ``n`` vertices come from NumPy (same numbers)."""
    return (n <= _NUMPY_HOP_MAX and not _hop_path["kernel"]
            and _hop_path["numpy_s"] < _NUMPY_HOP_BUDGET_S)


def _hop_batch_totals(graph: Graph, engine: str | None = None) -> np.ndarray:
    """The BFS batches' sums of ``1 / d`` (hop) over the pairs they count; their sum is the sum
    over all ordered pairs. Needs ``n >= 1`` and at least one edge. ``engine``: ``"numpy"``
    (:func:`.hop_totals.hop_batch_totals`), ``"kernel"`` or None (NumPy for small graphs
    while the kernel has not run in this process and within NumPy's time budget, else the
    kernel, see :data:`_NUMPY_HOP_MAX`); both give the same numbers, bit for bit."""
    chosen = engine is None
    if chosen:
        engine = "numpy" if _numpy_hop_first(graph.n_nodes) else "kernel"
    if engine == "numpy":
        t = time.perf_counter()
        # when chosen here, NumPy gives up at the budget's end (a long path's many levels)
        deadline = t + _NUMPY_HOP_BUDGET_S - _hop_path["numpy_s"] if chosen else None
        out = _numpy_hop_totals(_hop_points(graph), graph.edges, deadline)
        _hop_path["numpy_s"] += time.perf_counter() - t
        if out is not None:
            return out
    _hop_path["kernel"] = True
    return _kernel_hop_totals(graph)


def _kernel_hop_totals(graph: Graph) -> np.ndarray:
    """:func:`_hop_batch_totals` by one launch of :func:`paths.hop_half_totals`, which
    relabels the graph and builds its adjacency itself (a numpy CSR build and relabelling
    cost more than the BFS on 1000 vertices)."""
    n, m = graph.n_nodes, graph.n_edges
    runtime.ensure_init()
    from ..kernels import paths

    p = _hop_points(graph)
    data = np.empty(2 * n + 2 * m, dtype=np.int64)
    data[: 2 * n].view(np.float64).reshape(n, 2)[:] = p
    data[2 * n :].reshape(m, 2)[:] = graph.edges
    n_batches = -(-n // paths.HBATCH)
    slots = _n_slots(n_batches, n, 16 * paths.HWORDS + 8)
    size = paths.hop_work_size(n, m, slots)
    if size >= 2**31 or 2 * n * slots * paths.HWORDS >= 2**31:
        raise ValueError("graph too large for the int32-indexed hop kernel")
    work = np.empty(size, dtype=np.int32)
    vis = np.empty((slots, 2 * n, paths.HWORDS), dtype=np.uint64)
    out = np.empty(n_batches, dtype=np.float64)
    paths.hop_half_totals(data, work, vis, out)
    return out


#: Largest bucket ring for the Dial kernel; beyond it (longest edge above about 4000 bucket
#: widths) finding the next bucket would cost more than the heap kernel's sifting.
_DIAL_MAX_BUCKETS = 4096
#: Bucket width of the Dial kernel: this quantile of the edge lengths (measured on RGG,
#: Gabriel and Delaunay graphs of 1000 points: quantiles 0.025 to 0.2 are within noise of each
#: other and 10-15% faster than the shortest edge; wider buckets re-queue more vertices).
_DIAL_WIDTH_QUANTILE = 0.05


def _dial_buckets(w: np.ndarray):
    """``(nb, inv_delta)`` for :func:`paths.dial_reuse_inverse_sums`, or None when the ring
    would exceed :data:`_DIAL_MAX_BUCKETS` buckets."""
    k = int(_DIAL_WIDTH_QUANTILE * (len(w) - 1))
    delta = float(np.partition(w, k)[k])
    span = float(w.max()) / delta
    if not np.isfinite(span) or span + 3 > _DIAL_MAX_BUCKETS:
        return None
    nb = max(64, 1 << (int(np.ceil(span)) + 2).bit_length())
    return nb, 1.0 / delta


#: Bytes of distance rows that :func:`_reuse_sums` keeps for reuse (all slots together).
_REUSE_ROW_BYTES = 128 * 2**20
#: Runs of sources in :func:`_reuse_sums`, whatever the thread count: a distance bounded
#: through an earlier source's row rounds differently from the search's own sum, so the
#: results depend on how the sources are cut into runs, and must not depend on the threads
#: (serial, process and Dask sweeps give identical bits). Four runs keep 2 threads busy; more
#: runs cut more neighbours off from the rows of their run.
_REUSE_SLOTS = 4


def _reuse_order(src: np.ndarray, points, slots: int) -> np.ndarray:
    """Positions into ``src``: ``slots`` runs of (nearly) equal length, each an angular sector
    about the centre of the points' bounding box, sources within a run by increasing distance
    from the centre. Searched in that order, a source's neighbours nearer the centre have their
    rows ready, and the vertices whose shortest paths start with one of the others lie mostly
    in the cap beyond the source (measured on 1000 uniform points, RGG(0.14), 4 sectors: 21 % of
    the vertices searched again, against 54 % for runs along the Morton order). Identity when
    the points are not given or not all finite. Remembered for the last inputs."""
    if points is None:
        return np.arange(len(src))
    p = np.asarray(points, dtype=np.float64)
    return _remembered("reuse_order", (np.asarray(src), p), int(slots),
                       lambda: _sector_order(src, p, slots))


def _sector_order(src: np.ndarray, p: np.ndarray, slots: int) -> np.ndarray:
    idx = np.arange(len(src))
    if p.ndim != 2 or p.shape[1] < 2 or not np.all(np.isfinite(p[:, :2])):
        return idx
    p = p[:, :2]
    c = 0.5 * (p.min(axis=0) + p.max(axis=0))
    q = p[src] - c
    radius = np.hypot(q[:, 0], q[:, 1])
    by_angle = np.argsort(np.arctan2(q[:, 1], q[:, 0]), kind="stable")
    run = np.empty(len(src), dtype=np.int64)
    run[by_angle] = (np.arange(len(src)) * slots) // max(1, len(src))
    return np.lexsort((idx, radius, run))


def _reuse_sums(paths, indptr, indices, w, src, n: int, dial, out: np.ndarray,
                points=None) -> None:
    """Per-source Euclidean sums into ``out`` with :func:`paths.dial_reuse_inverse_sums`:
    the sources are cut into one run per slot (:func:`_reuse_order`, with ``points`` the
    vertices' points), and each source's search starts from the rows of its neighbours
    processed before it in its run."""
    nb, inv_delta = dial
    n_src = len(src)
    slots = int(max(1, min(n_src, _REUSE_SLOTS, _SCRATCH_BYTES // (16 * (n + nb)))))
    perm = _reuse_order(src, points, slots)
    src = np.ascontiguousarray(src[perm], dtype=np.int32)
    # run t: positions ceil(t * n_src / slots) .. (the runs of _reuse_order)
    start = ((np.arange(slots + 1) * n_src + slots - 1) // slots).astype(np.int32)
    owner = np.full(n, -1, dtype=np.int32)
    order = np.zeros(n, dtype=np.int32)
    for t in range(slots):
        part = src[start[t]:start[t + 1]]
        owner[part] = t
        order[part] = np.arange(len(part), dtype=np.int32)
    longest = int(np.diff(start).max())
    n_rows = int(max(1, min(longest, _REUSE_ROW_BYTES // (8 * n * slots))))
    rows = np.empty(slots * n_rows * n, dtype=np.float64)
    dist = np.empty(slots * n, dtype=np.float64)
    nxt = np.empty(slots * (n + nb), dtype=np.int32)
    prv = np.empty(slots * (n + nb), dtype=np.int32)
    bits = np.empty(slots * (nb // 64), dtype=np.uint64)
    cand = np.empty(slots * max(1, int(np.diff(indptr).max())), dtype=np.int32)
    res = np.zeros(n_src, dtype=np.float64)
    paths.dial_reuse_inverse_sums(
        indptr, indices, w, src, start, owner, order, rows, n_rows, dist, nxt, prv, bits, cand,
        n, nb, inv_delta, res
    )
    out[perm] = res


def _weighted_sums(paths, indptr, indices, w, src, n: int, dial, out: np.ndarray,
                   points=None) -> None:
    """Per-source Euclidean sums into ``out``: :func:`_reuse_sums` (bucket queue) when
    ``dial`` (from :func:`_dial_buckets`) is not None, else the heap kernel."""
    if dial is not None:
        _reuse_sums(paths, indptr, indices, w, src, n, dial, out, points)
        return
    slots = _n_slots(len(src), n, 24)
    dist = np.zeros(slots * n, dtype=np.float64)
    hkey = np.zeros(slots * n, dtype=np.float64)
    hvert = np.zeros(slots * n, dtype=np.int32)
    pos = np.full(slots * n, -1, dtype=np.int32)
    paths.dijkstra_inverse_sums(indptr, indices, w, src, dist, hkey, hvert, pos, n, out)


def _as_sources(sources, n: int) -> np.ndarray:
    arr = np.asarray(sources)
    if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"sources must be a 1-D array of vertex indices; got {arr!r}")
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        raise ValueError(f"sources must lie in [0, {n}); got range [{arr.min()}, {arr.max()}]")
    return np.ascontiguousarray(arr, dtype=np.int32)


def efficiency(graph: Graph, metric: str = "hop", sources=None, seed=None):
    """Global efficiency ``1 / C(n, 2) * sum_{j<k} 1 / d_jk`` (0.0 for n < 2).

    ``metric``: ``"hop"`` (every edge has length 1) or ``"euclidean"`` (edge lengths).

    ``sources``: None (exact, every vertex is a source; returns a float), an int ``m`` (estimate
    from ``m`` distinct sources drawn uniformly with ``numpy.random.default_rng(seed)``) or an
    array of distinct vertex indices. With sources, returns ``(estimate, standard_error)``: the
    mean over sources ``s`` of ``sum_v 1/d(s,v) / (n - 1)`` (an unbiased estimate of the
    efficiency, by symmetry of ``d``) and its standard error with the finite-population
    correction (0 when every vertex is a source).
    """
    graph = _check_graph(graph)
    check_choice(metric, METRICS, "metric")
    n = graph.n_nodes
    if sources is None:
        if n < 2:
            return 0.0
        if metric == "hop" and graph.n_edges > 0:
            return math.fsum(_hop_batch_totals(graph)) / (n * (n - 1.0))
        sums = source_inverse_sums(graph, metric, per_source=False)
        return float(sums.sum() / (n * (n - 1.0)))
    if isinstance(sources, numbers.Integral) and not isinstance(sources, bool):
        m = int(sources)
        if m < 1:
            raise ValueError(f"sources must be >= 1 when given as a count; got {m}")
        m = min(m, n)
        src = np.random.default_rng(seed).choice(n, size=m, replace=False) if n else []
    else:
        src = _as_sources(sources, n)
        if len(np.unique(src)) != len(src):
            raise ValueError("sources must be distinct vertex indices")
    if n < 2 or len(src) == 0:
        return 0.0, 0.0
    vals = source_inverse_sums(graph, metric, src) / (n - 1.0)
    m = len(vals)
    mean = float(vals.mean())
    if m < 2:
        return mean, float("nan") if m < n else 0.0
    fpc = (n - m) / (n - 1.0)
    se = float(np.sqrt(vals.var(ddof=1) / m * fpc))
    return mean, se


def efficiency_per_edge(graph: Graph, metric: str = "hop") -> float:
    """``efficiency / |E|`` (0.0 when there are no edges)."""
    graph = _check_graph(graph)
    if graph.n_edges == 0:
        return 0.0
    return efficiency(graph, metric) / graph.n_edges


def energy_uni(graph: Graph) -> float:
    """Unidirectional energy: ``sum over edges of length^2``."""
    graph = _check_graph(graph)
    l = graph.lengths()
    # fsum: exactly rounded, so independent of BLAS threads and of the edge order; inf or 0
    # only where the energy itself leaves the f64 range (field_measures.energy_log10 gives it)
    with np.errstate(over="ignore", under="ignore"):
        return math.fsum(l * l)


def energy_omni(graph: Graph) -> float:
    """Omnidirectional energy: ``sum over vertices of (longest incident edge)^2``; isolated
    vertices contribute 0."""
    graph = _check_graph(graph)
    if graph.n_edges == 0:
        return 0.0
    l = graph.lengths()
    longest = np.zeros(graph.n_nodes)
    np.maximum.at(longest, graph.edges[:, 0], l)
    np.maximum.at(longest, graph.edges[:, 1], l)
    with np.errstate(over="ignore", under="ignore"):  # as in energy_uni
        return math.fsum(longest * longest)


def efficiency_per_energy(graph: Graph, metric: str = "hop", energy: str = "uni") -> float:
    """``efficiency / energy_uni`` or ``/ energy_omni`` (0.0 when the energy is 0)."""
    graph = _check_graph(graph)
    check_choice(energy, ENERGIES, "energy")
    e = energy_uni(graph) if energy == "uni" else energy_omni(graph)
    if e == 0.0:
        return 0.0
    return efficiency(graph, metric) / e


def degree_distribution(graph: Graph) -> np.ndarray:
    """``counts[d]`` = number of vertices of degree ``d`` (length max degree + 1; empty for n=0)."""
    graph = _check_graph(graph)
    if graph.n_nodes == 0:
        return np.zeros(0, dtype=np.int64)
    return np.bincount(graph.degrees()).astype(np.int64)


def betweenness(graph: Graph) -> np.ndarray:
    """Normalised (hop) betweenness centrality of each vertex, via networkx."""
    import networkx as nx

    graph = _check_graph(graph)
    bc = nx.betweenness_centrality(graph.to_networkx(), normalized=True)
    return np.array([bc[i] for i in range(graph.n_nodes)], dtype=np.float64)


def n_components(graph: Graph) -> int:
    """Number of connected components (isolated vertices count; 0 for an empty graph), by
    the union-find kernel of the FMN's components (importing ``scipy.sparse.csgraph`` would
    cost a fresh process more than the count)."""
    graph = _check_graph(graph)
    n = graph.n_nodes
    if n == 0:
        return 0
    from ..kernels import fmn as K

    root = np.arange(n, dtype=np.int32)
    if graph.n_edges:
        runtime.ensure_init()
        K.union_roots(np.ascontiguousarray(graph.edges, dtype=np.int32), root)
    return int(np.count_nonzero(root == np.arange(n, dtype=np.int32)))


def summary(graph: Graph) -> dict:
    """A JSON-ready dict of the metrics above. A ratio whose denominator is 0 (per edge of an
    edgeless graph, per unit of a zero energy) is None, with a line in ``notes`` saying why."""
    graph = _check_graph(graph)
    n, m = graph.n_nodes, graph.n_edges
    hop = efficiency(graph, "hop")
    has_zero = m > 0 and bool(np.any(graph.lengths() == 0))
    euc = None if has_zero else efficiency(graph, "euclidean")
    e_uni, e_omni = energy_uni(graph), energy_omni(graph)

    undefined = []

    def per(x, d, name, why):  # x / 0 is undefined (0/0 of an edgeless graph): None, noted
        if x is None:
            return None
        if d:
            return float(x / d)
        undefined.append((name, why))
        return None

    no_edges, no_energy = "the graph has no edges", "the graph's energy is 0"
    out = {
        "name": graph.name,
        "nodes": n,
        "edges": m,
        "components": n_components(graph),
        "mean_degree": float(2.0 * m / n) if n else 0.0,
        "efficiency_hop": hop,
        "efficiency_euclidean": euc,
        "efficiency_per_edge_hop": per(hop, m, "efficiency_per_edge_hop", no_edges),
        "efficiency_per_edge_euclidean": per(euc, m, "efficiency_per_edge_euclidean", no_edges),
        "energy_uni": e_uni,
        "energy_omni": e_omni,
        **{f"efficiency_per_energy_{e}_{k}": per(x, ev, f"efficiency_per_energy_{e}_{k}",
                                                 no_energy)
           for k, x in (("hop", hop), ("euclidean", euc))
           for e, ev in (("uni", e_uni), ("omni", e_omni))},
        "degree_distribution": degree_distribution(graph).tolist(),
        "kind_counts": graph.kind_counts(),
    }
    if undefined:
        out["notes"] = [f"{name}: {why}, so the ratio is undefined (x / 0), written null"
                        for name, why in undefined]
    return out
