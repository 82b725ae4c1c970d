"""Shared machinery of the topology-control families (``topology_spanning``, ``topology_cones``).

The link order
--------------
Every family ranks links by one total order: ``(|uv|², max id, min id)`` compared
lexicographically, with ``|uv|²`` the f64 sum of squares in the working frame (exact under
rescaling by powers of two). Seen from one node ``u`` the order is simply ``(|uv|², v)``: of two
links at the same distance the one to the smaller id comes first. So ties (lattices,
formations) have one answer.

Neighbour lists
---------------
:class:`Lists` holds, for every node, its neighbours sorted by that order (CSR) and how far the
row is known to be complete: every point ``w`` with ``|uw|² <= complete[u]`` is in ``u``'s row.
Under a radio range ``r`` the rows are the unit-disk graph ``UDG(r)`` (complete in range); without
one they are the ``K`` nearest points, and callers widen the rows that do not settle their
question (:func:`widen`), down to every point.

Sharing
-------
Inside ``with sharing():`` the families reuse what they computed for the same points and range:
the rows of ``UDG(r)`` (:func:`udg_lists`) and LMST's local choices (:func:`shared`), so a study
that builds LMST, LMST∩, Yao, Θ, CBTC and k-NN at one ``r`` finds the unit-disk rows once. The
results are the same arrays either way (nothing writes to the shared rows).

In range means ``|uv| <= r`` measured like :func:`fmnbench.rgg` (``hypot`` of the caller's
coordinates), so ``UDG(r)`` is ``rgg(points, r)`` exactly.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np

from ..core.validate import as_points, check_radius, frame_of
from .proximity import (
    _coplanar_edges,
    _path_edges,
    _triangulate,
    _unique_gabriel_edges,
    _work_unique,
)

_EMPTY = np.zeros((0, 2), dtype=np.int64)
#: Relative slack on k-d tree radii and completeness bounds (the tree's rounding differs from ours).
SLACK = 1e-9


def points_and_radius(points, r):
    """Checked caller points, their working coordinates and the radius (None = unlimited)."""
    pts = as_points(points)
    r = None if r is None else check_radius(r)
    frame = frame_of(pts)
    return pts, frame.to_work(pts), r, frame


def sq_dist(work: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|ab|²`` in the working frame (the first key of the link order)."""
    d = work[a] - work[b]
    return d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]


def in_range(pts: np.ndarray, a: np.ndarray, b: np.ndarray, r: float | None) -> np.ndarray:
    """``|ab| <= r`` as :func:`fmnbench.rgg` measures it (all True when ``r`` is None)."""
    if r is None:
        return np.ones(np.shape(a), dtype=bool)
    d = pts[a] - pts[b]
    return np.hypot(d[..., 0], d[..., 1]) <= r


def order_ranks(work: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Rank 1..E of each edge under the link order (for scipy's MST: distinct, exact weights)."""
    d2 = sq_dist(work, edges[:, 0], edges[:, 1])
    hi, lo = edges.max(axis=1), edges.min(axis=1)
    order = np.lexsort((lo, hi, d2))
    rank = np.empty(len(edges), dtype=np.float64)
    rank[order] = np.arange(1, len(edges) + 1, dtype=np.float64)
    return rank


# ---- neighbour lists ------------------------------------------------------------------------
@dataclass
class Lists:
    """Per-node neighbours sorted by ``(|uv|², v)``: row ``u`` is ``nbr[indptr[u]:indptr[u+1]]``
    with squared distances ``d2``; ``complete[u]``: every ``w`` with ``|uw|² <= complete[u]``
    is in the row (``inf``: the row holds every candidate)."""

    indptr: np.ndarray
    nbr: np.ndarray
    d2: np.ndarray
    complete: np.ndarray

    def rows(self) -> np.ndarray:
        """The row (node) of each entry."""
        return np.repeat(np.arange(len(self.indptr) - 1), np.diff(self.indptr))


def _sorted(indptr, nbr, d2, complete) -> Lists:
    """Grouped rows sorted in place by ``(d2, nbr)`` (Taichi, one row per thread)."""
    if len(nbr):
        from ..core import runtime
        from ..kernels.topology import sort_rows

        runtime.ensure_init()
        sort_rows(indptr, nbr, d2)
    return Lists(indptr, nbr, d2, complete)


def _grouped(n, src, dst, d2, complete) -> Lists:
    """Rows from arcs ``src -> dst`` (a counting sort by ``src``, then each row sorted)."""
    import scipy.sparse as sp

    counts = np.bincount(src, minlength=n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    if len(src):
        order = sp.csr_matrix((np.arange(1, len(src) + 1, dtype=np.float64), (src, dst)),
                              shape=(n, n)).data.astype(np.int64) - 1
        dst, d2 = dst[order], d2[order]
    return _sorted(indptr, np.ascontiguousarray(dst, dtype=np.int64),
                   np.ascontiguousarray(d2, dtype=np.float64), complete)


_SHARED: ContextVar[dict | None] = ContextVar("topology_shared", default=None)


@contextmanager
def sharing():
    """A block in which the families share their unit-disk rows and LMST's local choices
    (module notes); nested blocks share the outermost one's."""
    token = _SHARED.set({}) if _SHARED.get() is None else None
    try:
        yield
    finally:
        if token is not None:
            _SHARED.reset(token)


def shared(kind: str, pts: np.ndarray, r, compute):
    """``compute()``, or inside :func:`sharing` the value it gave for ``kind``, these points
    (by value) and ``r``."""
    memo = _SHARED.get()
    if memo is None:
        return compute()
    key = (kind, pts.shape, pts.tobytes(), r)
    if key not in memo:
        memo[key] = compute()
    return memo[key]


def udg_lists(pts: np.ndarray, work: np.ndarray, r: float, frame) -> Lists:
    """Rows of the unit-disk graph ``UDG(r)`` (complete: ``complete`` is ``inf``); shared
    inside :func:`sharing`."""
    return shared("udg", pts, r, lambda: _udg_lists(pts, work, r, frame))


def _udg_lists(pts: np.ndarray, work: np.ndarray, r: float, frame) -> Lists:
    from scipy.spatial import cKDTree

    n = len(pts)
    pairs = _EMPTY
    if n >= 2:
        rw = min(frame.length_to_work(r), 2.0 * max(frame.side, 1.0))
        pairs = cKDTree(work).query_pairs(rw * (1 + SLACK) + 1e-300, output_type="ndarray")
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        pairs = pairs[in_range(pts, pairs[:, 0], pairs[:, 1], r)]
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    return _grouped(n, src, dst, sq_dist(work, src, dst), np.full(n, np.inf))


def knn_lists(tree, work: np.ndarray, idx: np.ndarray, k: int) -> Lists:
    """Rows (one per node of ``idx``, in that order) of the ``k`` nearest other points; ``k >=
    n - 1`` gives every point (complete rows)."""
    n = len(work)
    idx = np.asarray(idx, dtype=np.int64)
    m = len(idx)
    if k >= n - 1 or m == 0:
        src = np.repeat(idx, n)
        dst = np.tile(np.arange(n, dtype=np.int64), m).reshape(m, n)
        complete = np.full(m, np.inf)
    else:
        dist, dst = tree.query(work[idx], k=k + 1, workers=-1)
        dst = dst.astype(np.int64)
        src = np.repeat(idx, k + 1)
        # every point nearer than the last one returned is in the row (slack for rounding)
        complete = (dist[:, -1] * (1 - SLACK)) ** 2
    width = dst.shape[1] if m else 0
    dst = dst.ravel()
    valid = src != dst
    counts = valid.reshape(m, width).sum(axis=1) if m else np.zeros(0, dtype=np.int64)
    indptr = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    src, dst = src[valid], dst[valid]
    return _sorted(indptr, dst, sq_dist(work, src, dst), complete)


def settle(work: np.ndarray, k: int, solve, chunk: int = 20_000_000):
    """Run ``solve(lists, idx) -> (settled mask over idx, result)`` on the ``k`` nearest points
    of every node, then again with 4x wider rows on the nodes it left unsettled, down to rows
    of every point (always settled); returns the list of results."""
    from scipy.spatial import cKDTree

    n = len(work)
    tree = cKDTree(work) if n else None
    idx = np.arange(n, dtype=np.int64)
    out = []
    while len(idx):
        if k >= n - 1:  # every point: rows of n entries, a chunk at a time
            step = max(1, chunk // max(n, 1))
            for s in range(0, len(idx), step):
                part = idx[s:s + step]
                out.append(solve(knn_lists(tree, work, part, n), part)[1])
            break
        settled, res = solve(knn_lists(tree, work, idx, k), idx)
        out.append(res)
        idx = idx[~settled]
        k *= 4
    return out


def ragged(start: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The positions ``start[i], ..., start[i] + count[i] - 1`` for every ``i``, concatenated."""
    count = np.asarray(count, dtype=np.int64)
    within = np.arange(count.sum(), dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
    return within + np.repeat(np.asarray(start, dtype=np.int64), count)


def grid_of(work: np.ndarray):
    """A uniform grid of about two points per cell over the points' box: ``(x0, y0, h, cells,
    cell_start, cell_pts)`` with cell ``ix * cells + iy`` holding ``cell_pts[cell_start[c]:
    cell_start[c + 1]]``."""
    n = len(work)
    lo = work.min(axis=0)
    side = float((work.max(axis=0) - lo).max())
    cells = max(1, int(math.sqrt(n / 2.0)))
    h = side / cells if side > 0 else 1.0
    ix = np.minimum((work[:, 0] - lo[0]) / h, cells - 1).astype(np.int64)
    iy = np.minimum((work[:, 1] - lo[1]) / h, cells - 1).astype(np.int64)
    cid = ix * cells + iy
    cell_pts = np.argsort(cid, kind="stable").astype(np.int64)
    cell_start = np.zeros(cells * cells + 1, dtype=np.int64)
    np.cumsum(np.bincount(cid, minlength=cells * cells), out=cell_start[1:])
    return float(lo[0]), float(lo[1]), h, cells, cell_start, cell_pts


def lune_filter(upts: np.ndarray, cand: np.ndarray, mode: int, beta: float = 0.0) -> np.ndarray:
    """The candidate links no point removes (``kernels.topology.lune_killed``: mode 0 RNG,
    1 XTC, 2 β-skeleton), scanning the grid of :func:`grid_of`."""
    if len(cand) == 0 or len(upts) < 3:
        return cand
    from ..core import runtime
    from ..kernels.topology import lune_killed

    x0, y0, h, cells, cell_start, cell_pts = grid_of(upts)
    killed = np.zeros(len(cand), dtype=np.int8)
    runtime.ensure_init()
    lune_killed(upts, np.ascontiguousarray(cand, dtype=np.int64), cell_start, cell_pts,
                x0, y0, h, cells, cells, mode, float(beta), killed)
    return cand[killed == 0]


def cone_choices(work: np.ndarray, k: int, bisector: bool) -> np.ndarray:
    """Per node, its Yao (or Θ) choice per cone over all points, ``(n, k)`` ids or -1
    (``kernels.topology.cone_choice`` on the grid of :func:`grid_of`)."""
    from ..core import runtime
    from ..kernels.topology import cone_choice

    n = len(work)
    x0, y0, h, cells, cell_start, cell_pts = grid_of(work)
    phi = (np.arange(k) + 0.5) * (2 * math.pi / k)
    best_s = np.full((n, k), np.inf)
    best_d2 = np.full((n, k), np.inf)
    best_w = np.full((n, k), -1, dtype=np.int64)
    x1, y1 = (float(c) for c in work.max(axis=0))
    runtime.ensure_init()
    cone_choice(work, cell_start, cell_pts, x0, y0, x1, y1, h, cells, cells, k,
                k / (2 * math.pi), int(bisector), np.cos(phi), np.sin(phi), np.zeros((n, k)),
                best_s, best_d2, best_w)
    return best_w


# ---- Delaunay candidates ---------------------------------------------------------------------
def delaunay_pairs(upts: np.ndarray) -> np.ndarray:
    """Each Delaunay edge of distinct working points once (from Qhull's neighbour table, no
    sort); the degenerate cases (collinear, left-out near-coincident points) as in
    :mod:`fmnbench.graphs.proximity`. Holds every Gabriel edge, hence every RNG, XTC and MST
    link under the link order, whichever triangulation Qhull picked for cocircular points."""
    tri = _triangulate(upts)
    if tri is None:
        return _path_edges(upts)
    s = np.asarray(tri.simplices, dtype=np.int64)
    nb = np.asarray(tri.neighbors, dtype=np.int64)
    own = np.arange(len(s))
    parts = []
    for k in range(3):
        once = (nb[:, k] < 0) | (nb[:, k] > own)
        parts.append(np.stack([s[once, (k + 1) % 3], s[once, (k + 2) % 3]], axis=1))
    e = np.concatenate(parts)
    if len(tri.coplanar):
        e = np.concatenate([e, _coplanar_edges(tri), _unique_gabriel_edges(upts)])
        e = np.unique(np.sort(e, axis=1), axis=0)
    return e


def distinct_locations(pts: np.ndarray):
    """``(upts, rep, inverse)``: distinct working locations (see ``proximity``); without
    repeated points (checked by one sort) ``upts`` is the working copy of ``pts`` itself."""
    n = len(pts)
    if n >= 2:
        order = np.lexsort((pts[:, 1], pts[:, 0]))
        s = pts[order]
        if not ((s[1:, 0] == s[:-1, 0]) & (s[1:, 1] == s[:-1, 1])).any():
            ids = np.arange(n, dtype=np.int64)
            return frame_of(pts, warn=False).to_work(pts), ids, ids
    return _work_unique(pts)


# ---- cones -----------------------------------------------------------------------------------
def cone_of(dx: np.ndarray, dy: np.ndarray, k: int) -> np.ndarray:
    """Cone ``i`` of direction ``(dx, dy)``, cones ``[2πi/k, 2π(i+1)/k)`` from +x. Directions
    along the axes and diagonals (lattice links) are placed exactly, not by rounded angles."""
    t = np.arctan2(dy, dx)
    t = np.where(t < 0, t + 2 * math.pi, t)
    c = np.minimum(np.floor(t * (k / (2 * math.pi))).astype(np.int64), k - 1)
    # exact multiples of π/4: octant m, cone floor(m k / 8) in integers
    ax, ay = np.abs(dx), np.abs(dy)
    special = (dy == 0) | (dx == 0) | (ax == ay)
    if special.any():
        m = np.select(
            [(dy == 0) & (dx > 0), (dx == dy) & (dx > 0), (dx == 0) & (dy > 0),
             (dx == -dy) & (dy > 0), (dy == 0) & (dx < 0), (dx == dy) & (dx < 0),
             (dx == 0) & (dy < 0), (dx == -dy) & (dy < 0)],
            np.arange(8), default=-1)
        hit = m >= 0
        c = np.where(hit, (np.maximum(m, 0) * k) // 8, c)
    return c
