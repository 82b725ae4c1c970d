"""Topology control, the cone-based and nearest-neighbour families (Yao and Θ graphs; CBTC, Li,
Halpern, Bahl, Wang & Wattenhofer; k-NN), each ``fb.NAME(points, ...) -> Graph``:

* :func:`yao` -- around each ``u``, cones ``[2πi/k, 2π(i+1)/k)`` from +x; ``u`` links to its
  first in-range neighbour per cone under the link order; undirected union.
* :func:`theta` -- as Yao, but per cone the in-range neighbour of smallest projection on the
  cone's bisector (ties by the link order).
* :func:`cbtc` -- each ``u`` takes the smallest radius ``<= r`` at which every cone of angle
  ``alpha`` around it holds a neighbour (else ``r``); symmetric closure; optional shrink-back.
* :func:`knn` -- arcs to the ``k`` first in-range neighbours under the link order; the OR-graph,
  or the mutual (AND) graph.

Under a radio range the candidates are the rows of ``UDG(r)``
(:mod:`fmnbench.graphs.topology_links`). Without one, Yao and Θ scan rings of grid cells around
each node (a Taichi kernel) until no unscanned point can beat a cone's choice, and k-NN takes
the nearest points, widened for the nodes where ties or a short row leave the answer open.
A point coinciding with ``u`` counts in cone 0.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..core import runtime
from ..core.graph import Graph
from .topology_links import (
    cone_choices,
    cone_of,
    points_and_radius,
    ragged,
    settle,
    udg_lists,
)

__all__ = ["yao", "theta", "cbtc", "knn"]


def _count(k, name: str, least: int) -> int:
    if isinstance(k, bool) or not isinstance(k, numbers.Integral):
        if isinstance(k, float) and k.is_integer():
            k = int(k)
        else:
            raise ValueError(f"{name} must be an integer >= {least}; got {k!r}")
    if k < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {k}")
    return int(k)


def _run(pts, work, r, frame, k0: int, solve) -> np.ndarray:
    """Arcs from ``solve`` over rows of ``UDG(r)`` (settled at once) or of widening nearest
    points (``r`` None)."""
    n = len(pts)
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    if r is not None:
        parts = [solve(udg_lists(pts, work, r, frame), np.arange(n))[1]]
    else:
        parts = settle(work, min(k0, n - 1), solve)
    return np.concatenate(parts) if parts else np.zeros((0, 2), dtype=np.int64)


def _per_cone(lists, work, k: int, bisector: bool) -> np.ndarray:
    """Per (node, cone) of complete rows, flattened: the chosen row entry (Yao: first in row
    order; Θ: smallest projection on the bisector, then first) or -1."""
    n = len(lists.indptr) - 1
    rows = lists.rows()
    e = len(lists.nbr)
    dx = work[lists.nbr, 0] - work[rows, 0]
    dy = work[lists.nbr, 1] - work[rows, 1]
    cone = cone_of(dx, dy, k)
    key = rows * k + cone
    pos = np.arange(e, dtype=np.int64)
    first = np.full(n * k, e, dtype=np.int64)
    if bisector:
        phi = (cone + 0.5) * (2 * math.pi / k)
        proj = dx * np.cos(phi) + dy * np.sin(phi)
        best = np.full(n * k, np.inf)
        np.minimum.at(best, key, proj)
        at_best = proj == best[key]
        np.minimum.at(first, key[at_best], pos[at_best])
    else:
        np.minimum.at(first, key, pos)
    return np.where(first < e, first, -1)


def _cone_graph(points, k, r, bisector: bool, name: str) -> Graph:
    least = 3 if bisector else 1
    k = _count(k, "k", least)
    pts, work, r, frame = points_and_radius(points, r)

    n = len(pts)
    if n < 2:
        arcs = np.zeros((0, 2), dtype=np.int64)
    elif r is None:  # every point is a candidate: rings of grid cells (Taichi)
        best = cone_choices(work, k, bisector)
        take = best >= 0
        arcs = np.stack([np.repeat(np.arange(n), k).reshape(n, k)[take], best[take]], axis=1)
    else:  # the rows of UDG(r)
        lists = udg_lists(pts, work, r, frame)
        chosen = _per_cone(lists, work, k, bisector)
        take = chosen >= 0
        arcs = np.stack([np.repeat(np.arange(n), k)[take], lists.nbr[chosen[take]]], axis=1)
    label = f"{name}{k}" if r is None else f"{name}{k}({r:g})"
    return Graph.from_edges(pts, arcs, name=label, meta={"r": r, "k": k})


def yao(points, k=6, r=None) -> Graph:
    """Yao graph: each ``u`` links to its first in-range neighbour (link order) in each of the
    ``k`` cones ``[2πi/k, 2π(i+1)/k)``; undirected union. Name ``"YAO6"`` or ``"YAO6(r)"``."""
    return _cone_graph(points, k, r, bisector=False, name="YAO")


def theta(points, k=6, r=None) -> Graph:
    """Θ graph: as :func:`yao`, but per cone the in-range neighbour of smallest projection on the
    cone's bisector (ties by the link order); ``k >= 3`` (narrower cones than a half-plane, so a
    projection bounds the distance). Name ``"THETA6"`` or ``"THETA6(r)"``."""
    return _cone_graph(points, k, r, bisector=True, name="THETA")


def knn(points, k, r=None, mutual: bool = False) -> Graph:
    """k-nearest-neighbour graph: arcs from each ``u`` to its ``k`` first in-range neighbours
    under the link order; the undirected OR-graph, or with ``mutual`` the AND-graph (both arcs).
    Name ``"KNN4"`` / ``"MKNN4"`` (``"(r)"`` appended under a radio range)."""
    k = _count(k, "k", 1)
    pts, work, r, frame = points_and_radius(points, r)
    n = len(pts)

    def solve(lists, idx):
        lens = np.diff(lists.indptr)
        take = np.minimum(lens, k)
        kth = lists.indptr[:-1] + take - 1
        d2k = np.where(take > 0, lists.d2[np.maximum(kth, 0)] if len(lists.d2) else 0.0, 0.0)
        settled = np.isinf(lists.complete) | ((take == k) & (d2k <= lists.complete))
        rows = np.repeat(np.arange(len(idx)), take)
        pos = ragged(lists.indptr[:-1], take)
        ok = settled[rows]
        arcs = np.stack([idx[rows[ok]], lists.nbr[pos[ok]]], axis=1)
        return settled, arcs

    arcs = _run(pts, work, r, frame, k + 4, solve)
    if mutual and len(arcs):
        key_fwd = arcs[:, 0] * np.int64(n) + arcs[:, 1]
        key_rev = arcs[:, 1] * np.int64(n) + arcs[:, 0]
        arcs = arcs[np.isin(key_fwd, key_rev)]
    base = ("MKNN" if mutual else "KNN") + str(k)
    label = base if r is None else f"{base}({r:g})"
    return Graph.from_edges(pts, arcs, name=label, meta={"r": r, "k": k, "mutual": mutual})


def cbtc(points, r, alpha=2 * math.pi / 3, shrink_back: bool = False) -> Graph:
    """Cone-based topology control within ``r``: each ``u`` grows its radius over its in-range
    neighbours (in the link order, equal distances together) until every cone of angle
    ``alpha`` around it holds a neighbour, i.e. no angular gap between neighbours exceeds
    ``alpha`` (else it keeps all of them: radius ``r``); the symmetric closure of those links.
    With ``shrink_back``, a node that never achieved that coverage drops its farthest
    neighbours (a distance group at a time) while its α-coverage (the union of the cones of
    angle ``alpha`` centred on its neighbours) stays the same. ``0 < alpha <= 2π``;
    ``r`` must be finite. Name ``"CBTC(α, r)"``."""
    if r is None:
        raise ValueError("cbtc needs a finite radio range r (nodes without full coverage keep "
                         "every neighbour within r)")
    if isinstance(alpha, bool) or not isinstance(alpha, numbers.Real) or not (
            0 < float(alpha) <= 2 * math.pi):
        raise ValueError(f"alpha must be an angle in (0, 2π]; got {alpha!r}")
    alpha = float(alpha)
    pts, work, r, frame = points_and_radius(points, r)
    n = len(pts)
    arcs = np.zeros((0, 2), dtype=np.int64)
    if n >= 2:
        lists = udg_lists(pts, work, r, frame)
        e = len(lists.nbr)
        count = np.zeros(n, dtype=np.int64)
        if e:
            from ..kernels.topology import cbtc_count

            runtime.ensure_init()
            cbtc_count(work, lists.indptr, lists.nbr, lists.d2, alpha, int(bool(shrink_back)),
                       np.zeros(e), np.zeros(e, dtype=np.int64), np.zeros(e, dtype=np.int8),
                       count)
        rows = np.repeat(np.arange(n), count)
        pos = ragged(lists.indptr[:-1], count)
        arcs = np.stack([rows, lists.nbr[pos]], axis=1)
    label = f"CBTC({alpha:.3g}, {r:g})" + ("+SB" if shrink_back else "")
    return Graph.from_edges(pts, arcs, name=label,
                            meta={"r": r, "alpha": alpha, "shrink_back": bool(shrink_back)})
