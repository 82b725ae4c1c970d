"""Topology control, the spanning and proximity families (Santi 2005; Li, Hou & Sha 2003;
Wattenhofer & Zollinger 2004), each ``fb.NAME(points, ...) -> Graph``:

* :func:`emst` -- minimum spanning forest of ``UDG(r)`` under the link order.
* :func:`rng` -- relative neighbourhood graph: ``uv`` kept iff ``|uv| <= r`` and no ``w`` with
  ``max(|uw|, |vw|) < |uv|`` (open lune).
* :func:`beta_skeleton` -- lune-based β-skeleton, ``1 <= β <= 2`` (β = 1: the Gabriel graph;
  β = 2: the RNG).
* :func:`xtc` -- XTC: ``uv`` survives iff no ``w`` ranks better than ``v`` for ``u`` and better
  than ``u`` for ``v`` (ranks by the link order).
* :func:`lmst` -- local MST: each ``u`` keeps its own links of the MST of ``UDG(r)`` induced on
  ``u`` and its in-range neighbours; union or intersection of the two ends' choices.

The link order and ``r`` follow :mod:`fmnbench.graphs.topology_links` (``r`` None: unlimited;
in range as :func:`fmnbench.rgg`). The first four are subgraphs of every Delaunay triangulation
(MSF ⊆ XTC ⊆ RNG ⊆ closed-disc Gabriel, and β-skeletons with β >= 1 ⊆ Gabriel), so they test
Qhull's Delaunay edges against every point near each link's lune (a Taichi kernel over a
uniform grid, stopping at the first witness); everything runs on the distinct locations, and
repeated points hang off their first occurrence by zero-length links as in
:mod:`fmnbench.graphs.proximity` (under the link order that is the exact answer for EMST and
XTC; for the RNG and β-skeletons it is the same convention as the Gabriel graph's).
"""

from __future__ import annotations

import numpy as np

from ..core import runtime
from ..core.graph import Graph
from ..core.validate import check_choice
from .proximity import _lift, gabriel, restrict
from .topology_links import (
    delaunay_pairs,
    distinct_locations,
    in_range,
    lune_filter,
    order_ranks,
    points_and_radius,
    shared,
    udg_lists,
)

__all__ = ["emst", "rng", "beta_skeleton", "xtc", "lmst"]

_EMPTY = np.zeros((0, 2), dtype=np.int64)


def _label(base: str, r) -> str:
    return base if r is None else f"{base}({r:g})"


def _candidates(points, r):
    """``(pts, upts, rep, inv, cand, r)``: Delaunay edges of the distinct working locations
    ``upts``, restricted to ``UDG(r)``."""
    pts, _, r, _ = points_and_radius(points, r)
    upts, rep, inv = distinct_locations(pts)
    cand = delaunay_pairs(upts) if len(upts) >= 2 else _EMPTY
    cand = cand[in_range(pts, rep[cand[:, 0]], rep[cand[:, 1]], r)]
    return pts, upts, rep, inv, cand, r


def _graph(pts, edges_u, rep, inv, name, meta):
    return Graph.from_edges(pts, _lift(edges_u, rep, inv), name=name, meta=meta)


def emst(points, r=None) -> Graph:
    """Minimum spanning forest of ``UDG(r)`` under the link order (``r`` None: the EMST), name
    ``"EMST"`` or ``"EMST(r)"``."""
    pts, upts, rep, inv, cand, r = _candidates(points, r)
    tree_u = _EMPTY
    if len(cand):
        import scipy.sparse as sp
        from scipy.sparse.csgraph import minimum_spanning_tree

        m = len(upts)
        a = sp.csr_matrix((order_ranks(upts, cand), (cand[:, 0], cand[:, 1])), shape=(m, m))
        t = minimum_spanning_tree(a).tocoo()
        tree_u = np.stack([t.row, t.col], axis=1).astype(np.int64)
    return _graph(pts, tree_u, rep, inv, _label("EMST", r), {"r": r})


def rng(points, r=None) -> Graph:
    """Relative neighbourhood graph within ``r``: ``uv`` kept iff no ``w`` lies in its open lune
    (``max(|uw|, |vw|) < |uv|``); name ``"RNG"`` or ``"RNG(r)"``."""
    pts, upts, rep, inv, cand, r = _candidates(points, r)

    keep = lune_filter(upts, cand, 0)
    return _graph(pts, keep, rep, inv, _label("RNG", r), {"r": r})


def beta_skeleton(points, beta, r=None) -> Graph:
    """Lune-based β-skeleton within ``r``, ``1 <= beta <= 2``: ``uv`` kept iff no ``w`` lies in
    the open intersection of the two discs of radius ``β|uv|/2`` centred at
    ``(1 - β/2)u + (β/2)v`` and ``(β/2)u + (1 - β/2)v``. β = 2 is :func:`rng`; β = 1 is
    :func:`fmnbench.gabriel` restricted to ``r``, with its CLOSED diametral disc (the open disc
    would keep both diagonals of a lattice square, a graph no triangulation contains).
    Name ``"BETA(β)"`` or ``"BETA(β, r)"``."""
    if isinstance(beta, bool) or not isinstance(beta, (int, float, np.floating, np.integer)):
        raise ValueError(f"beta must be a real number in [1, 2]; got {beta!r}")
    beta = float(beta)
    if not 1.0 <= beta <= 2.0:
        raise ValueError(f"beta must be in [1, 2] (the lune-based skeletons); got {beta:g}")
    if beta in (1.0, 2.0):
        # the ends are the named graphs exactly (ties included): β = 1 with the CLOSED disc
        g = rng(points, r) if beta == 2.0 else gabriel(points)
        if beta == 1.0 and r is not None:
            g = restrict(g, r)
        name = f"BETA({beta:g})" if r is None else f"BETA({beta:g}, {r:g})"
        return Graph(g.points, g.edges, None, name, {"r": r, "beta": beta})
    pts, upts, rep, inv, cand, r = _candidates(points, r)

    # |w - c1|² < (β|uv|/2)²  <=>  |uw|² < β (w - u)·(v - u); likewise from v
    keep = lune_filter(upts, cand, 2, beta)
    name = f"BETA({beta:g})" if r is None else f"BETA({beta:g}, {r:g})"
    return _graph(pts, keep, rep, inv, name, {"r": r, "beta": beta})


def xtc(points, r=None) -> Graph:
    """XTC within ``r``: ``uv`` survives iff no ``w`` has ``uw`` before ``uv`` and ``vw`` before
    ``uv`` in the link order (equal to :func:`rng` in general position); name ``"XTC"`` or
    ``"XTC(r)"``."""
    pts, upts, rep, inv, cand, r = _candidates(points, r)

    keep = lune_filter(upts, cand, 1)
    return _graph(pts, keep, rep, inv, _label("XTC", r), {"r": r})


def _local_mst_arcs(pts, work, r: float, frame) -> np.ndarray:
    """Every node's own links of its local MST, as ``(min id, max id)`` arcs (both variants'
    input; shared inside :func:`topology_links.sharing`)."""
    lists = udg_lists(pts, work, r, frame)
    e = len(lists.nbr)
    keep = np.zeros(e, dtype=np.int8)
    if e:
        from ..kernels.topology import local_mst_keep

        runtime.ensure_init()
        local_mst_keep(work, lists.indptr, lists.nbr, frame.length_to_work(r), np.zeros(e),
                       np.zeros(e, dtype=np.int64), np.zeros(e, dtype=np.int64),
                       np.zeros(e, dtype=np.int8), keep)
    src = lists.rows()[keep == 1]
    dst = lists.nbr[keep == 1]
    return np.stack([np.minimum(src, dst), np.maximum(src, dst)], axis=1)


def lmst(points, r, variant: str = "union") -> Graph:
    """Local minimum spanning tree (Li, Hou & Sha 2003) within ``r``: each ``u`` builds the MST,
    under the link order, of ``UDG(r)`` induced on ``u`` and its in-range neighbours and keeps
    its own links of it; ``variant="union"`` keeps a link either end chose, ``"intersection"``
    one both chose. ``r`` None: every node sees all points, so both variants are the EMST.
    Name ``"LMST(r)"`` or ``"LMST-I(r)"``."""
    check_choice(variant, ("union", "intersection"), "variant")
    tag = "LMST" if variant == "union" else "LMST-I"
    if r is None:
        g = emst(points)
        return Graph(g.points, g.edges, None, tag, {"r": None, "variant": variant})
    pts, work, r, frame = points_and_radius(points, r)
    n = len(pts)
    arcs = shared("lmst", pts, r, lambda: _local_mst_arcs(pts, work, r, frame))
    if variant == "intersection" and len(arcs):
        # a link both ends chose appears twice among the arcs
        key = arcs[:, 0] * np.int64(n) + arcs[:, 1]
        uniq, counts = np.unique(key, return_counts=True)
        both = uniq[counts == 2]
        arcs = np.stack([both // n, both % n], axis=1)
    return Graph.from_edges(pts, arcs, name=f"{tag}({r:g})", meta={"r": r, "variant": variant})
