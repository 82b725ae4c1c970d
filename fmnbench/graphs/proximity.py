"""Conventional topologies the paper compares FMNs with (numpy/scipy only).

* :func:`rgg` -- random geometric (disk) graph ``RGG(xi; r)``: all pairs at distance ``<= r``.
* :func:`delaunay` -- the Delaunay graph ``D(xi)``.
* :func:`gabriel` -- the Gabriel graph ``G(xi)`` (closed diametral disks).
* :func:`restrict` -- ``R<name>(r) = graph ∩ RGG(r)``, e.g. ``RD(r)``, ``RG(r)``, ``RFMN(r)``.
* :func:`emst_edges`, :func:`connectivity_threshold` -- the Euclidean minimum spanning tree and
  its longest edge, the smallest ``r`` for which ``RGG(xi; r)`` is connected.

Degenerate inputs
-----------------
Qhull cannot triangulate fewer than three distinct points or points on one line, and it silently
drops repeated points. Every function here therefore works on the *distinct* locations first:

* N < 2: no edges.
* Distinct locations all on one line (exactly, or so nearly that Qhull refuses them): the
  graph is the path through the locations sorted by their projection on the line's direction.
  That path is the Delaunay graph, the Gabriel graph and the EMST of collinear points.
* Repeated points: the graph is built on the distinct locations, with each location represented
  by its first occurrence; every further copy is joined to its representative by a zero-length
  edge. Edges between distinct locations only touch the representatives, so every copy is
  connected through its representative.

For the Gabriel graph "closed disk" means: an edge ``(u, v)`` is removed when some *other
location* lies in the closed disk with diameter ``uv`` (a location on the circle removes it).
Copies of ``u`` or ``v`` sit on the circle too; counting them literally would delete every edge at
a repeated point, so coincident points are treated as one location (the rule above) and the
zero-length copy edges are kept (their disk is a single point holding only the copies).

Extreme scales
--------------
Every function computes in the working frame of :func:`fmnbench.core.validate.frame_of` (an exact
power-of-two scaling, plus an exact shift for point sets far from the origin), and Qhull gets
the points relative to their bounding box corner, scaled to a unit box; so the graphs are
identical, and lengths exactly scaled, when the points are rescaled by ``2**k`` or translated
exactly. Returned graphs keep the caller's points; lengths come from those points.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np

from ..core.graph import Graph
from ..core.validate import PrecisionWarning, as_points, check_instance, check_radius, frame_of

__all__ = [
    "rgg",
    "delaunay",
    "gabriel",
    "restrict",
    "emst_edges",
    "connectivity_threshold",
    "delaunay_edges",
    "gabriel_edges",
]

_EMPTY = np.zeros((0, 2), dtype=np.int64)


def _edge_lengths(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    if len(edges) == 0:
        return np.zeros(0)
    d = points[edges[:, 0]] - points[edges[:, 1]]
    return np.hypot(d[:, 0], d[:, 1])


# --------------------------------------------------------------------------------------------
# Random geometric graph


def rgg(points, r) -> Graph:
    """``RGG(points; r)``: every pair at Euclidean distance ``<= r``.

    Candidate pairs come from ``scipy.spatial.cKDTree.query_pairs`` with a slightly enlarged
    radius and are then filtered with the same ``hypot`` lengths as :meth:`Graph.lengths`, so
    ``rgg(p, r)`` and ``restrict(g, r)`` agree exactly at the boundary.
    """
    pts = as_points(points)
    r = check_radius(r)
    n = len(pts)
    edges = _EMPTY
    if n >= 2:
        from scipy.spatial import cKDTree

        frame = frame_of(pts)
        work = frame.to_work(pts)
        # The query radius in working units, capped at the box diagonal (every pair).
        rw = min(frame.length_to_work(r), 2.0 * max(frame.side, 1.0))
        tree = cKDTree(work)
        pairs = tree.query_pairs(rw * (1 + 1e-9) + 1e-300, output_type="ndarray")
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        if len(pairs):
            pairs = pairs[_edge_lengths(pts, pairs) <= r]
        edges = pairs
    return Graph.from_edges(pts, edges, name=f"RGG({r:g})", meta={"r": r})


# --------------------------------------------------------------------------------------------
# Delaunay / Gabriel machinery on distinct locations


def _unique(pts: np.ndarray):
    """Distinct locations: ``(upts, rep, inverse)`` with ``upts = pts[rep]`` (``rep`` the first
    occurrence of each location, in order of first occurrence) and
    ``pts[i] == upts[inverse[i]]``."""
    if len(pts) == 0:
        return pts, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    _, first, inv = np.unique(pts, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    # renumber in order of first occurrence (stable, deterministic)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    rep = first[order].astype(np.int64)
    return pts[rep], rep, rank[inv].astype(np.int64)


def _copy_edges(rep: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    """Zero-length edges joining every repeated point to its representative."""
    idx = np.arange(len(inverse), dtype=np.int64)
    r = rep[inverse]
    dup = idx != r
    return np.stack([r[dup], idx[dup]], axis=1)


def _exactly_collinear(upts: np.ndarray) -> bool:
    if len(upts) <= 2:
        return True
    p0 = upts[0]
    d = upts - p0
    far = int(np.argmax(np.abs(d).sum(axis=1)))
    a = d[far]
    cross = a[0] * d[:, 1] - a[1] * d[:, 0]
    return bool(np.all(cross == 0.0))


def _unit_box(upts: np.ndarray) -> np.ndarray:
    """Working points relative to their bounding box corner, scaled by a power of two to a box
    of side in [1/2, 1): what Qhull gets (identical under rescaling and exact translation)."""
    if len(upts) == 0:
        return upts
    lo = np.array([upts[:, 0].min(), upts[:, 1].min()])
    d = upts - lo
    side = float(max(d[:, 0].max(), d[:, 1].max()))
    return np.ldexp(d, -math.frexp(side)[1]) if side > 0 else d


def _path_edges(upts: np.ndarray) -> np.ndarray:
    """The path through (nearly) collinear points, sorted along their principal direction."""
    m = len(upts)
    if m < 2:
        return _EMPTY
    upts = _unit_box(upts)
    c = upts - upts.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    proj = c @ vt[0]
    order = np.lexsort((upts[:, 1], upts[:, 0], proj)).astype(np.int64)
    return np.stack([order[:-1], order[1:]], axis=1)


def _qhull(q: np.ndarray):
    """scipy's Delaunay of ``q`` in its unit box, or None when Qhull refuses it."""
    from scipy.spatial import Delaunay

    try:
        from scipy.spatial import QhullError
    except ImportError:  # scipy < 1.11
        from scipy.spatial.qhull import QhullError  # type: ignore
    try:
        tri = Delaunay(_unit_box(q))
    except (QhullError, ValueError):
        return None
    return tri if len(tri.simplices) else None


#: Largest sine of the turn between consecutive links of the path through Qhull-refused points
#: for which they count as collinear (rounded onto a line): the path is then their graph.
_COLLINEAR_SINE = 1e-9


def _nearly_collinear(upts: np.ndarray) -> bool:
    """Whether the path through the points turns by at most :data:`_COLLINEAR_SINE` at every
    point: true for collinear points rounded to f64 (the turns are rounding noise), false for
    points spanning many scales (a tight cluster is two-dimensional at its own scale)."""
    q = _unit_box(upts)
    e = _path_edges(upts)
    order = np.concatenate([e[:, 0], e[-1:, 1]])
    d = np.diff(q[order], axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    norms = np.hypot(d[:-1, 0], d[:-1, 1]) * np.hypot(d[1:, 0], d[1:, 1])
    return bool(np.all(np.abs(cross) <= _COLLINEAR_SINE * norms))


def _triangulate(upts: np.ndarray):
    """Delaunay triangulation of distinct locations (working frame): scipy's (triangulated in
    :func:`_unit_box` coordinates), or None when they are (nearly) collinear, with a
    :class:`PrecisionWarning` when Qhull refuses points that are not exactly collinear. Points
    Qhull refuses that are not nearly collinear (many scales: a tight cluster and far points)
    get the exact triangulation of :mod:`.exact_delaunay` (or a clear error if too many), and
    so do the points Qhull leaves out of its triangulation (near-coincident or far smaller
    than the box: "coplanar"), inserted exactly into Qhull's triangles (up to
    ``EXACT_MAX`` of them; beyond, each is joined to its nearest vertex, a limitation)."""
    if len(upts) < 3 or _exactly_collinear(upts):
        return None
    from .exact_delaunay import EXACT_MAX, exact_triangles, unit_scaled

    tri = _qhull(upts)
    if tri is not None and (len(tri.coplanar) == 0 or len(tri.coplanar) > EXACT_MAX):
        return tri
    if tri is not None or not _nearly_collinear(upts):
        from types import SimpleNamespace

        simplices = exact_triangles(unit_scaled(upts), _qhull, first=tri)
        return SimpleNamespace(simplices=simplices, coplanar=np.zeros((0, 3), dtype=np.int64))
    warnings.warn(
        f"Qhull cannot triangulate these {len(upts)} distinct locations: they are collinear "
        "to within float64 resolution; the Delaunay/Gabriel graph and EMST fall back to the "
        "path through them", PrecisionWarning, stacklevel=4)
    return None


def _coplanar_edges(tri) -> np.ndarray:
    """Qhull may leave near-coincident (but distinct) points out of the triangulation
    ("coplanar" points): join each to its nearest triangulation vertex so that no location is
    isolated. (The Delaunay graph then also gets the exactly verified Gabriel edges at those
    points; it may still miss other Delaunay edges there, a limitation for such inputs.)"""
    cop = np.asarray(tri.coplanar, dtype=np.int64).reshape(-1, 3)
    if len(cop) == 0:
        return _EMPTY
    return np.stack([cop[:, 0], cop[:, 2]], axis=1)


def _simplex_edges(simplices: np.ndarray) -> np.ndarray:
    s = np.asarray(simplices, dtype=np.int64)
    e = np.concatenate([s[:, [0, 1]], s[:, [1, 2]], s[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def _unique_delaunay_edges(upts: np.ndarray) -> np.ndarray:
    tri = _triangulate(upts)
    if tri is None:
        return _path_edges(upts)
    e = np.concatenate([_simplex_edges(tri.simplices), _coplanar_edges(tri)])
    if len(tri.coplanar):
        # points Qhull left out: add the (exactly verified) Gabriel edges at them, which are
        # Delaunay edges of the full set, so that G stays a subgraph of D
        e = np.concatenate([e, _unique_gabriel_edges(upts)])
    return e


def _unique_gabriel_edges(upts: np.ndarray) -> np.ndarray:
    tri = _triangulate(upts)
    if tri is None:
        return _path_edges(upts)
    s = np.asarray(tri.simplices, dtype=np.int64)
    edges, bad = [], []
    for k in range(3):
        w = s[:, k]
        u = s[:, (k + 1) % 3]
        v = s[:, (k + 2) % 3]
        a = upts[u] - upts[w]
        b = upts[v] - upts[w]
        dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
        edges.append(np.stack([np.minimum(u, v), np.maximum(u, v)], axis=1))
        # apex on or inside the closed diametral disk <=> angle at w >= 90 degrees <=> dot <= 0
        bad.append(dot <= 0.0)
    e = np.concatenate(edges)
    b = np.concatenate(bad)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    killed = np.zeros(len(uniq), dtype=bool)
    np.logical_or.at(killed, inv.reshape(-1), b)
    keep = uniq[~killed]
    cop = _coplanar_edges(tri)
    if len(cop):
        # Qhull left near-coincident points out of the triangulation (rare). Candidates: the
        # Delaunay edges plus, for each left-out point c with nearest vertex q, the edges from c
        # to q and to q's Delaunay neighbours; every candidate is then checked exactly against
        # all points near its diametral disk.
        de = _simplex_edges(s)
        nbrs = {}
        for a, b in de.tolist():
            nbrs.setdefault(a, set()).add(b)
            nbrs.setdefault(b, set()).add(a)
        extra = []
        for c, q in cop.tolist():
            for x in {q} | nbrs.get(q, set()):
                extra.append((min(c, x), max(c, x)))
        for c1, c2 in itertools.combinations(cop[:, 0].tolist(), 2):
            extra.append((min(c1, c2), max(c1, c2)))
        cand = np.unique(np.concatenate([de, np.array(extra, dtype=np.int64)]), axis=0)
        keep = _verify_gabriel(upts, cand)
    return keep


def _verify_gabriel(upts, cand) -> np.ndarray:
    """Exact closed-disk test of candidate edges against all points (k-d tree range query)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(upts)
    alive = np.ones(len(cand), dtype=bool)
    for idx, (a, b) in enumerate(cand.tolist()):
        u, v = upts[a], upts[b]
        rad = 0.5 * float(np.hypot(*(u - v)))
        for k in tree.query_ball_point(0.5 * (u + v), rad * (1 + 1e-9) + 1e-300):
            if k != a and k != b:
                w = upts[k]
                if (u[0] - w[0]) * (v[0] - w[0]) + (u[1] - w[1]) * (v[1] - w[1]) <= 0.0:
                    alive[idx] = False
                    break
    return cand[alive]


def _lift(edges_unique: np.ndarray, rep: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    e = rep[np.asarray(edges_unique, dtype=np.int64).reshape(-1, 2)]
    return np.concatenate([e, _copy_edges(rep, inverse)])


def _work_unique(pts: np.ndarray):
    """Distinct locations of ``pts`` in the working frame: ``(upts, rep, inverse)``."""
    _, rep, inv = _unique(pts)
    work = frame_of(pts).to_work(pts)
    return work[rep], rep, inv


def delaunay_edges(points) -> np.ndarray:
    """Delaunay edges as an (E, 2) array (not canonicalised); see the module notes."""
    upts, rep, inv = _work_unique(as_points(points))
    return _lift(_unique_delaunay_edges(upts), rep, inv)


def gabriel_edges(points) -> np.ndarray:
    """Gabriel edges as an (E, 2) array (not canonicalised); see the module notes."""
    upts, rep, inv = _work_unique(as_points(points))
    return _lift(_unique_gabriel_edges(upts), rep, inv)


def delaunay(points) -> Graph:
    """The Delaunay graph ``D(points)`` (name ``"D"``).

    For points in general position this is the edge set of scipy's (Qhull's) Delaunay
    triangulation; with cocircular points Qhull picks one triangulation. Degenerate inputs
    (N < 3, collinear, repeated points) follow the module notes and never raise a Qhull error.
    """
    pts = as_points(points)
    return Graph.from_edges(pts, delaunay_edges(pts), name="D")


def gabriel(points) -> Graph:
    """The Gabriel graph ``G(points)`` (name ``"G"``): pairs whose CLOSED diametral disk holds
    no other location.

    Computed from the Delaunay triangulation: a Delaunay edge ``uv`` is Gabriel iff for each
    apex ``w`` of its (one or two) triangles ``(u - w)·(v - w) > 0`` strictly (``== 0`` puts
    ``w`` on the circle). This two-apex test is exact for the closed disk even when several
    points are cocircular (e.g. the diagonals of a square grid are removed).
    """
    pts = as_points(points)
    return Graph.from_edges(pts, gabriel_edges(pts), name="G")


def restrict(graph: Graph, r) -> Graph:
    """``graph ∩ RGG(r)``: the edges of length ``<= r``, kinds kept; name ``"R<name>(<r>)"``."""
    check_instance(graph, Graph, "graph", "fmnbench.Graph")
    r = check_radius(r)
    keep = graph.lengths() <= r
    kinds = None if graph.kinds is None else graph.kinds[keep]
    meta = dict(graph.meta)
    meta["r"] = r
    meta["restricted_from"] = graph.name
    return Graph(graph.points, graph.edges[keep], kinds, f"R{graph.name}({r:g})", meta)


# --------------------------------------------------------------------------------------------
# Euclidean MST and connectivity threshold


def emst_edges(points) -> np.ndarray:
    """Edges of a Euclidean minimum spanning tree, (N - 1, 2) int64 with i < j (empty for N < 2).

    The EMST is a subgraph of the Delaunay graph, so the MST is taken over the Delaunay edges of
    the distinct locations (weights replaced by their rank, which keeps the order, so tiny
    lengths never turn into scipy's implicit zeros); repeated points hang off their
    representative with zero-length edges.
    """
    pts = as_points(points)
    n = len(pts)
    if n < 2:
        return _EMPTY.copy()
    upts, rep, inv = _work_unique(pts)
    m = len(upts)
    tree_u = _EMPTY
    if m >= 2:
        e = _unique_delaunay_edges(upts)
        e = np.unique(np.sort(e, axis=1), axis=0)
        lengths = _edge_lengths(upts, e)
        order = np.argsort(lengths, kind="stable")
        w = np.empty(len(e))
        w[order] = np.arange(1, len(e) + 1, dtype=np.float64)
        import scipy.sparse as sp
        from scipy.sparse.csgraph import minimum_spanning_tree

        a = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(m, m)).tocsr()
        t = minimum_spanning_tree(a).tocoo()
        tree_u = np.stack([t.row, t.col], axis=1).astype(np.int64)
    out = _lift(tree_u, rep, inv)
    out.sort(axis=1)
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def connectivity_threshold(points) -> float:
    """The longest EMST edge: the smallest ``r`` with ``RGG(points; r)`` connected.

    0.0 for N < 2 (and when all points coincide)."""
    pts = as_points(points)
    e = emst_edges(pts)
    if len(e) == 0:
        return 0.0
    frame = frame_of(pts, warn=False)
    # Measured in the working frame (no overflow) and scaled back exactly.
    return float(frame.length_to_caller(_edge_lengths(frame.to_work(pts), e).max()))
