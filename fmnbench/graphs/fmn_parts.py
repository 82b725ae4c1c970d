"""Parts shared by the FMN rules (:mod:`fmnbench.graphs.fmn_rules`) and the stable FMN with
following cliques (:mod:`fmnbench.graphs.fmn_follow`): the edge assembly, rule 3's nearest
vertices and components over cliques (rule 4's bridges: :mod:`fmnbench.graphs.fmn_bridges`)."""

from __future__ import annotations

import numpy as np

from ..core import csr
from ..core.graph import Kind, canonical_edges
from ..tree.build import QuadTree

#: Guard against cliques of huge numbers of coincident points (depth-capped leaves).
MAX_EDGES = 200_000_000

def nearest_others(K, tree: QuadTree, ids: np.ndarray) -> np.ndarray:
    """Canonical edges from each vertex of ``ids`` to its nearest other vertex (rule 3; ties
    to the lowest id), by the tree's nearest-vertex kernel."""
    ids = np.asarray(ids, np.int64)
    if len(ids) == 0:
        return np.zeros((0, 2), np.int64)
    order = tree.vertex_order
    pos = np.empty(len(order), np.int32)
    pos[order] = np.arange(len(order), dtype=np.int32)
    nearest = np.zeros(len(ids), np.int64)
    K.nearest_vertex(np.ascontiguousarray(pos[ids]), sorted_work(tree), order,
                     np.ascontiguousarray(tree.work_center),
                     np.ascontiguousarray(tree.work_side), tree.vertex_start,
                     tree.vertex_end, tree.is_leaf.astype(np.int32), tree.skip, nearest)
    _check_found(nearest, "nearest vertex")
    return canonical_edges(np.stack([ids, nearest], axis=1))[0]


def group_components(n_groups: int, group_of, pairs, isolated):
    """Components of rules 1-3 of a stable FMN on the graph of its cliques (``group_of``: the
    clique per vertex, cliques numbered below ``n_groups``), and a component label per
    vertex (components numbered by their smallest clique, as scipy's connected_components
    numbers them), by the union-find kernel."""
    from ..kernels import fmn as K

    if len(group_of) == 0:
        return 0, np.zeros(0, np.int64)
    group_of = np.asarray(group_of)
    e = np.ascontiguousarray(pairs, dtype=np.int32).reshape(-1, 2)
    if len(isolated):
        e = np.concatenate([e, group_of[isolated].astype(np.int32)])
    root = np.arange(n_groups, dtype=np.int32)
    if len(e):
        K.union_roots(np.ascontiguousarray(e), root)
    box_label = (np.cumsum(root == np.arange(n_groups, dtype=np.int32)) - 1)[root]
    label = box_label[group_of]
    return int(np.count_nonzero(np.bincount(label))), label

def sorted_work(tree: QuadTree) -> np.ndarray:
    """The tree's working vertices in its (Morton) vertex order, C-contiguous; a tree view
    that holds them (:class:`fmnbench.graphs.fmn_follow` keeps one per rebuild) gives its
    own."""
    held = getattr(tree, "sorted_work", None)
    return held if held is not None else _take_rows(tree.work_vertices, tree.vertex_order)


def _take_rows(a: np.ndarray, order: np.ndarray) -> np.ndarray:
    """``a[order]`` for an (n, 2) float64 array, C-contiguous (rows moved as 16-byte items)."""
    return (np.ascontiguousarray(a, np.float64).view(np.complex128).reshape(-1).take(order)
            .view(np.float64).reshape(-1, 2))


def _rows_where(a: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``a[mask]`` for an (n, 2) int64 array (rows moved as 16-byte items: as bytes, never
    through a float type)."""
    a = np.ascontiguousarray(a, np.int64)
    return a.view(np.dtype((np.void, 16))).reshape(-1)[mask].view(np.int64).reshape(-1, 2)


def _check_found(ids: np.ndarray, what: str) -> None:
    """The kernels always find a candidate; an index -1 would be written out of bounds."""
    if ids.size and int(ids.min()) < 0:
        raise RuntimeError(f"FMN {what} search found no candidate (internal error)")


#: :func:`_assemble` buckets at least this many rule 2-4 edges by the kernels of
#: :mod:`fmnbench.kernels.edges`, fewer by NumPy (the rows are sorted after either).
SCATTER_KERNEL_MIN = 20_000


def _assemble(K, n, leaves, vs, ve, order, other, other_kinds, cliques=True):
    """Canonical sorted edges: leaf cliques (when ``cliques``) generated per vertex row, plus
    ``other`` edges (rules 2-4) scattered to their smaller endpoint. ``leaves`` are the boxes
    whose ranges ``vs:ve`` of ``order`` hold the vertices.
    Rows are filled in parallel, each by one thread (each leaf's id sort by one thread), so
    the result does not depend on the thread count."""
    from ..kernels import edges as KE

    other = np.ascontiguousarray(other, dtype=np.int64)
    other_kinds = np.ascontiguousarray(other_kinds, dtype=np.int8)
    n_rows = max(n, 1)
    ext_second = np.empty(max(len(other), 1), np.int64)
    ext_kind = np.empty(max(len(other), 1), np.int8)
    if len(other) < SCATTER_KERNEL_MIN:  # few edges: a stable sort costs less than 2 launches
        lo, hi = other.min(axis=1), other.max(axis=1)
        by = np.argsort(lo, kind="stable")
        ext_ptr = csr.offsets(np.bincount(lo, minlength=n_rows)[:n])
        ext_second[: len(other)] = hi[by]
        ext_kind[: len(other)] = other_kinds[by]
    else:
        ext_count = np.zeros(n_rows, np.int64)
        KE.bucket_by_first(other, other_kinds, 0, ext_count, ext_second, ext_kind)
        ext_ptr = csr.offsets(ext_count[:n])
        KE.bucket_by_first(other, other_kinds, 1, ext_ptr[:-1].copy(), ext_second, ext_kind)
    if n == 0:
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int8)
    ids_sorted = np.empty(max(len(order), 1), np.int64)
    rows = np.empty((n, 4), np.int32)  # per vertex: row length, mates' start and end, 0
    leaves = np.ascontiguousarray(leaves, dtype=np.int32)
    if len(leaves):
        K.leaf_rows(leaves, vs, ve, order, ext_ptr, int(cliques), ids_sorted, rows)
    out_ptr = csr.offsets(rows[:, 0])
    m = int(out_ptr[-1])
    edges = np.empty((max(m, 1), 2), np.int64)
    kinds = np.empty(max(m, 1), np.int8)
    K.merge_rows(rows, ids_sorted, ext_ptr, ext_second, ext_kind, out_ptr, edges, kinds)
    return edges[:m], kinds[:m]


def _lengths(points, pairs):
    if points.dtype == np.float64 and points.flags.c_contiguous:  # rows as 16-byte items
        d = _take_rows(points, pairs[:, 0]) - _take_rows(points, pairs[:, 1])
    else:
        d = points[pairs[:, 0]] - points[pairs[:, 1]]
    return np.hypot(d[:, 0], d[:, 1])


def previous_adjacent(previous, group_of):
    """The ``adjacent`` edges of ``previous`` (rows in increasing (lower, higher) order, as
    a Graph's) and the groups (cliques) of their two ends under ``group_of``."""
    old = _rows_where(previous.edges, np.asarray(previous.kinds) == Kind.ADJACENT)
    group_of = np.asarray(group_of)
    return old, group_of[old[:, 0]].astype(np.int64), group_of[old[:, 1]].astype(np.int64)


def keep_previous_adjacent(adjacent, pairs, n_groups, group_of, previous, work, h,
                           old_groups=None) -> None:
    """Sticky adjacency, in place: the closest pair ``adjacent[i]`` of the cliques ``pairs[i]``
    (a < b) is replaced by the shortest previous ``adjacent`` edge of ``previous`` joining the
    same two cliques (``group_of``: the clique per vertex) whose length is within ``(1 + h)``
    of it (ties: lower id, higher id). ``old_groups``: :func:`previous_adjacent`'s answer,
    when the caller has it."""
    old, a, b = old_groups if old_groups is not None else previous_adjacent(previous, group_of)
    if not len(old) or not len(pairs):
        return
    lo_b, hi_b = np.minimum(a, b), np.maximum(a, b)
    pk = pairs[:, 0].astype(np.int64) * n_groups + pairs[:, 1]
    if len(pk) < 2 or (pk[1:] > pk[:-1]).all():  # sorted already (the following rule's pairs)
        from ..kernels import clique_pairs as KC

        # each edge's pair found in its row of pairs (by the lower clique): a short search
        ptr = csr.offsets(np.bincount(pairs[:, 0], minlength=n_groups)[:n_groups])
        j = np.empty(len(old), np.int64)
        KC.pair_slots(ptr, np.ascontiguousarray(pairs[:, 1], np.int64), lo_b, hi_b, j)
        hit = j >= 0
        old, slot = _rows_where(old, hit), j[hit]
    else:
        ek = lo_b * n_groups + hi_b
        ok = np.argsort(pk)
        j = np.minimum(np.searchsorted(pk, ek, sorter=ok), len(pk) - 1)
        hit = (pk[ok[j]] == ek) & (lo_b != hi_b)
        old, slot = old[hit], ok[j[hit]]
    length = _lengths(work, old)
    keep = length <= (1 + h) * _lengths(work, adjacent)[slot]
    _put_shortest(adjacent, _rows_where(old, keep), slot[keep], length[keep])


def _put_shortest(adjacent, old, slot, length) -> None:
    """In place: ``adjacent[s]`` becomes the shortest row of ``old`` with ``slot == s``
    (``length``: the rows' lengths), the first among equal ones: the rows are in increasing
    (lower, higher) order, so that is the lowest pair (a lexsort's answer)."""
    least = np.full(len(adjacent), np.inf)
    np.minimum.at(least, slot, length)
    at = np.flatnonzero(length == least[slot])
    first = np.full(len(adjacent), len(old), np.int64)
    np.minimum.at(first, slot[at], at)
    won = np.flatnonzero(first < len(old))
    adjacent[won] = old[first[won]]
