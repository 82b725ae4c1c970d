"""The topology-control field's measures of a geometric graph: physical degree, interference
(sender and receiver), power cost and geometric crossings (stretch: :mod:`.path_stretch`).

Transmission radius
-------------------
A node ``u`` transmits at the radius ``r_u`` of its longest incident link. A node with no link
does not transmit: ``r_u = 0``, its physical degree is 0 and it interferes with no node. A node
whose links all have length 0 (coincident points) does transmit, at radius 0, and reaches the
nodes at its own location. Every comparison ``|uw| <= r`` is made on squared f64 distances
``dx * dx + dy * dy`` in the working frame of :func:`fmnbench.core.validate.frame_of` (an exact
power-of-two scaling, so the answers do not change when the points are rescaled by ``2**k``
and do not overflow at 1e160); integer lattices are therefore compared exactly, ties included.

Measures
--------
* :func:`physical_degree` -- per node, ``|{w != u : |uw| <= r_u}|`` (coincident nodes count).
* :func:`interference` -- ``kind="sender"``: per link ``uv``, the coverage
  ``Cov(uv) = |{w : |wu| <= |uv| or |wv| <= |uv|}|`` (u and v included; Burkhart et al. 2004);
  ``kind="receiver"``: per node ``v``, ``I(v) = |{u != v : |uv| <= r_u}|`` (von Rickenbach et
  al. 2005). :func:`interference_summary` gives their max and mean.
* :func:`power_cost` -- ``sum_u r_u ** alpha``; ``alpha = 2`` is the paper's omnidirectional
  energy (:func:`fmnbench.metrics.path_efficiency.energy_omni`).
* :func:`crossings` -- pairs of links that cross *properly*: their relative interiors meet in
  one point and each link has its endpoints strictly on both sides of the other's line. Links
  sharing an endpoint never count; nor do links that only touch (an endpoint on the other link,
  T-junctions), collinear overlapping links or zero-length links. Orientation signs are exact
  (an f64 filter with Shewchuk's error bound, exact rational arithmetic where it cannot tell).

The counts run in the range kernels of :mod:`fmnbench.kernels.ranges` on a box tree
(:mod:`.box_tree`), so they scale to 1e6 nodes.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..core import runtime
from ..core.graph import Graph
from ..core.validate import check_choice, check_instance, frame_of
from .box_tree import point_tree, segment_tree

__all__ = ["transmission_radii", "physical_degree", "interference", "interference_summary",
           "power_cost", "power_sum_log2", "energy_log10", "crossings"]

INTERFERENCE_KINDS = ("sender", "receiver")


def _graph(g) -> Graph:
    return check_instance(g, Graph, "g", "fmnbench.Graph")


def _work_points(g: Graph):
    frame = frame_of(g.points, warn=False)
    return frame, np.ascontiguousarray(frame.to_work(g.points), dtype=np.float64)


def _sq(w: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    d = w[i] - w[j]
    return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]


def _radii2(g: Graph, w: np.ndarray):
    """Per node, the squared working length of its longest link, and whether it has a link."""
    r2 = np.zeros(g.n_nodes)
    if g.n_edges:
        l2 = _sq(w, g.edges[:, 0], g.edges[:, 1])
        np.maximum.at(r2, g.edges[:, 0], l2)
        np.maximum.at(r2, g.edges[:, 1], l2)
    return r2, np.bincount(g.edges.ravel(), minlength=g.n_nodes) > 0


def transmission_radii(g: Graph) -> np.ndarray:
    """``r_u``: the length of each node's longest incident link (0 for a node with none)."""
    g = _graph(g)
    frame, w = _work_points(g)
    r2, _ = _radii2(g, w)
    return np.asarray(frame.length_to_caller(np.sqrt(r2)), dtype=np.float64)


def _disc_query(tree, centres: np.ndarray, r2: np.ndarray, skip: np.ndarray, n_out: int,
                scatter: bool) -> np.ndarray:
    """:func:`ranges.disc_union_counts`: per query counts, or (``scatter``) per item hits."""
    runtime.ensure_init()
    from ..kernels import ranges

    out = np.zeros(n_out, dtype=np.int64)
    if len(r2):
        ranges.disc_union_counts(tree.nodes, tree.n_leaves, tree.leaf, tree.px, tree.py,
                                 tree.ids, np.ascontiguousarray(centres),
                                 np.ascontiguousarray(r2), skip, int(scatter), out)
    return out


def physical_degree(g: Graph) -> np.ndarray:
    """Per node ``u``: ``|{w != u : |uw| <= r_u}|`` (int64; 0 for a node without links)."""
    g = _graph(g)
    _, w = _work_points(g)
    r2, linked = _radii2(g, w)
    out = np.zeros(g.n_nodes, dtype=np.int64)
    idx = np.flatnonzero(linked)
    if len(idx):
        centres = np.concatenate([w[idx], w[idx]], axis=1)
        out[idx] = _disc_query(point_tree(w), centres, r2[idx], idx.astype(np.int64), len(idx),
                               False)
    return out


def interference(g: Graph, kind: str = "sender") -> np.ndarray:
    """``kind="sender"``: per link (aligned with ``g.edges``), its coverage ``Cov(uv)``;
    ``kind="receiver"``: per node ``v``, ``I(v) = |{u != v : |uv| <= r_u}|`` (int64 arrays;
    see the module notes)."""
    g = _graph(g)
    check_choice(kind, INTERFERENCE_KINDS, "kind")
    _, w = _work_points(g)
    if kind == "sender":
        if g.n_edges == 0:
            return np.zeros(0, dtype=np.int64)
        u, v = g.edges[:, 0], g.edges[:, 1]
        centres = np.concatenate([w[u], w[v]], axis=1)
        skip = np.full(g.n_edges, -1, dtype=np.int64)
        return _disc_query(point_tree(w), centres, _sq(w, u, v), skip, g.n_edges, False)
    r2, linked = _radii2(g, w)
    idx = np.flatnonzero(linked).astype(np.int64)
    centres = np.concatenate([w[idx], w[idx]], axis=1)
    return _disc_query(point_tree(w), centres, r2[idx], idx, g.n_nodes, True)


def interference_summary(g: Graph, kind: str = "sender") -> dict:
    """``{"kind", "max", "mean"}`` of :func:`interference` (0 and 0.0 when it is empty)."""
    values = interference(g, kind)
    if len(values) == 0:
        return {"kind": kind, "max": 0, "mean": 0.0}
    return {"kind": kind, "max": int(values.max()), "mean": float(values.mean())}


def _check_alpha(alpha) -> float:
    if isinstance(alpha, bool) or not isinstance(alpha, numbers.Real) or not (
            math.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha must be a finite number > 0; got {alpha!r}")
    return float(alpha)


def _sum_log2(x2: np.ndarray, alpha: float, exponent: int):
    """``(m, k)`` with ``sum sqrt(x2) ** alpha = m * 2**k`` for squared working lengths ``x2``
    of a frame with this ``exponent`` (caller lengths = working lengths * 2**-exponent)."""
    top = float(x2.max()) if len(x2) else 0.0
    if top == 0.0:
        return 0.0, 0.0
    # sqrt(x2) = 2**e * s with s <= 1: the terms s**alpha cannot overflow
    e = math.frexp(math.sqrt(top))[1]
    s = np.ldexp(np.sqrt(x2), -e)
    return math.fsum(s ** alpha), alpha * (e - exponent)


def power_sum_log2(g: Graph, alpha=2.0):
    """``(m, k)`` with ``power_cost(g, alpha) = m * 2**k`` and ``m`` a finite f64 (0 for no
    links), so that costs beyond the f64 range (points at 1e160) can still be reported."""
    g = _graph(g)
    alpha = _check_alpha(alpha)
    frame, w = _work_points(g)
    r2, _ = _radii2(g, w)
    return _sum_log2(r2, alpha, frame.exponent)


def energy_log10(g: Graph, energy: str = "omni"):
    """``log10`` of the unidirectional (``"uni"``, sum of squared link lengths) or the
    omnidirectional (``"omni"``) energy, finite even where the energy itself overflows or
    underflows f64 (points at 1e160 or 1e-170); None when it is 0 (no links)."""
    g = _graph(g)
    check_choice(energy, ("uni", "omni"), "energy")
    frame, w = _work_points(g)
    if energy == "omni":
        x2 = _radii2(g, w)[0]
    else:
        x2 = _sq(w, g.edges[:, 0], g.edges[:, 1])
    m, k = _sum_log2(x2, 2.0, frame.exponent)
    return None if m == 0.0 else math.log10(m) + k * math.log10(2.0)


def power_cost(g: Graph, alpha=2.0) -> float:
    """``sum_u r_u ** alpha`` over the nodes (0 for a node without links); ``alpha = 2`` is the
    omnidirectional energy. Computed in the working frame and scaled back; ``inf`` only when
    the cost itself exceeds the f64 range (then :func:`power_sum_log2` gives it)."""
    m, k = power_sum_log2(g, alpha)
    if m == 0.0:
        return 0.0
    log2 = math.log2(m) + k
    if log2 >= 1024:
        return math.inf
    if float(k).is_integer():
        return math.ldexp(m, int(k))
    return float(2.0 ** log2)


def _exact_orient(p: list, a: int, b: int, c: int) -> int:
    (ax, ay), (bx, by), (cx, cy) = p[a], p[b], p[c]
    det = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return (det > 0) - (det < 0)


def _exact_crossings(w: np.ndarray, edges: np.ndarray, pairs: np.ndarray) -> int:
    """Proper crossings among ``pairs`` of link indices, in exact rational arithmetic."""
    from fractions import Fraction

    used = np.unique(edges[pairs.ravel()].ravel())
    exact = {int(i): (Fraction(float(w[i, 0])), Fraction(float(w[i, 1]))) for i in used}
    count = 0
    for e, f in pairs.tolist():
        a, b = edges[e].tolist()
        c, d = edges[f].tolist()
        s1, s2 = _exact_orient(exact, a, b, c), _exact_orient(exact, a, b, d)
        if s1 * s2 < 0:
            s3, s4 = _exact_orient(exact, c, d, a), _exact_orient(exact, c, d, b)
            count += s3 * s4 < 0
    return count


def crossings(g: Graph) -> int:
    """The number of pairs of links that cross properly (see the module notes; 0 for a plane
    embedding such as a Delaunay graph)."""
    g = _graph(g)
    m = g.n_edges
    if m < 2:
        return 0
    _, w = _work_points(g)
    seg = np.ascontiguousarray(np.concatenate([w[g.edges[:, 0]], w[g.edges[:, 1]]], axis=1))
    ends = np.ascontiguousarray(g.edges)
    tree = segment_tree(seg)
    runtime.ensure_init()
    from ..core.csr import offsets
    from ..kernels import ranges

    sure = np.zeros(m, dtype=np.int64)
    unsure = np.zeros(m, dtype=np.int64)
    none = np.zeros((0, 2), dtype=np.int64)
    ranges.crossing_pairs(tree.nodes, tree.n_leaves, tree.leaf, tree.ids, seg, ends, 0, sure,
                          unsure, sure, none)
    total = int(sure.sum())
    n_unsure = int(unsure.sum())
    if n_unsure:
        offs = offsets(unsure)
        pairs = np.zeros((n_unsure, 2), dtype=np.int64)
        ranges.crossing_pairs(tree.nodes, tree.n_leaves, tree.leaf, tree.ids, seg, ends, 1,
                              sure, unsure, offs, pairs)
        total += _exact_crossings(w, g.edges, pairs)
    return total
