"""The stable FMN whose cliques follow their members (``fmn(previous=, hysteresis=h)``, the
default ``cliques="follow"``; the older rule, cliques on the leaf grid, is
:func:`fmnbench.graphs.fmn_rules.stable_fmn_edges`).

Why: on the grid, a clique is a leaf box that moves only with the swarm's mean displacement, so
where robots move relative to the mean (converging to goals, rotating) they run through their
boxes and change clique every few steps, whatever the margin. Here a clique carries its own
square box (centre, side; world coordinates), which moves with its members:

1. *carried cliques*: each previous clique's box moves by the mean displacement of its
   members; a member stays while it lies in the moved box grown by ``h`` times its side on every
   side (closed). A clique keeping at least two members is carried (its box and its order);
   the others' vertices are free;
2. *fresh cliques*: the free vertices of each leaf of the new tree form one clique, the leaf's
   box. Cliques are full (labelled ``clique``); carried ones first, in their previous order,
   then fresh ones in leaf order;
3. ``adjacent``: two cliques are adjacent when their closed boxes touch, or when their boxes
   grown by ``h`` times their sides touch and a previous ``adjacent`` edge joins their members;
   each adjacent pair gets one edge: the shortest previous ``adjacent`` edge joining them if its
   length is within ``(1 + h)`` of the cliques' closest pair (ties: squared length, lower id,
   higher id), else that closest pair;
4. ``isolated``: a vertex alone in its clique with no adjacent edge gets one to its nearest
   other vertex; 5. ``bridge`` (``connect="bridge"``): Kruskal over the components, as the plain
   FMN, so the result is connected.

A previous FMN without clique boxes (a plain one) gives its leaves as the previous cliques,
so with unmoved points and tree the result is the plain FMN's. The graph's meta holds
``clique_of`` (clique number per vertex) and ``clique_box`` ((C, 3): centre x, y, side) for the
next step.
"""

from __future__ import annotations

import time

import numpy as np

from ..core import csr, runtime
from ..core.graph import Graph
from ..tree.build import QuadTree


def clique_state(graph: Graph):
    """``(clique_of, clique_box, previous positions)`` of an FMN: its carried state when it is
    a following stable FMN, else its leaves (a plain or grid-stable FMN)."""
    tree = graph.meta.get("tree") if isinstance(graph.meta, dict) else None
    if not isinstance(tree, QuadTree):
        raise ValueError("previous must be an FMN (its meta holds the tree)")
    prev_x = np.asarray(tree.vertices, np.float64)
    if len(prev_x) != graph.n_nodes:
        prev_x = np.asarray(graph.vertices, np.float64)
    if "clique_of" in graph.meta:
        return (np.asarray(graph.meta["clique_of"], np.int64),
                np.asarray(graph.meta["clique_box"], np.float64).reshape(-1, 3), prev_x)
    clique_of = np.full(graph.n_nodes, -1, np.int64)
    return clique_of, fresh_cliques(tree, clique_of, 0), prev_x


def fresh_cliques(tree: QuadTree, group: np.ndarray, first: int) -> np.ndarray:
    """Rule 2, in place: the free vertices (``group < 0``) of each leaf form one clique,
    numbered from ``first`` in leaf order; returns their (C, 3) boxes (the leaves)."""
    free = np.flatnonzero(group < 0)
    leaf = tree.leaf_of_vertex()[free]
    present = np.bincount(leaf, minlength=1) > 0  # np.unique's values and inverse, unsorted
    used = np.flatnonzero(present)
    group[free] = first + (np.cumsum(present) - 1)[leaf]
    side = tree.root_side / 2.0 ** tree.level[used].astype(np.float64)
    lo = np.asarray(tree.root_center, np.float64) - tree.root_side / 2
    cx = lo[0] + (tree.ix[used] + 0.5) * side
    cy = lo[1] + (tree.iy[used] + 0.5) * side
    return np.stack([cx, cy, side], axis=1).reshape(-1, 3)


def carried_cliques(x, clique_of, box, prev_x, h):
    """Rule 1: (clique per vertex, -1 for free ones; boxes of the carried cliques)."""
    n = len(x)
    n_old = len(box)
    had = clique_of >= 0
    every = bool(had.all())  # a following FMN's previous state: no gathers needed
    c = clique_of if every else clique_of[had]
    xs, ps = (x, prev_x) if every else (x[had], prev_x[had])
    count = np.bincount(c, minlength=n_old).astype(np.float64)
    mean = np.stack([np.bincount(c, xs[:, 0] - ps[:, 0], n_old),
                     np.bincount(c, xs[:, 1] - ps[:, 1], n_old)], axis=1)
    centre = box[:, :2] + mean / np.maximum(count, 1)[:, None]
    half = box[:, 2][c] * (0.5 + h)
    near = ((np.abs(xs[:, 0] - centre[:, 0][c]) <= half)
            & (np.abs(xs[:, 1] - centre[:, 1][c]) <= half))
    if every:
        inside = near
    else:
        inside = np.zeros(n, bool)
        inside[had] = near
    kept = np.bincount(clique_of[inside], minlength=n_old)
    live = kept >= 2
    number = np.cumsum(live) - 1
    out = np.full(n, -1, np.int64)
    stays = inside.copy()
    stays[inside] = live[clique_of[inside]]
    out[stays] = number[clique_of[stays]]
    moved = np.concatenate([centre, box[:, 2:]], axis=1)[live]
    return out, moved


def touching(box_a, box_b, grow=0.0):
    """Whether squares (centre x, y, side) touch once grown by ``grow`` times their sides on
    every side (closed)."""
    reach = (box_a[:, 2] + box_b[:, 2]) * (0.5 + grow)
    return (np.abs(box_a[:, :2] - box_b[:, :2]) <= reach[:, None]).all(axis=1)


def candidate_pairs(box, h):
    """(P, 2) pairs a < b of squares that may touch once grown by ``h`` (a superset of the
    touching pairs): squares are binned by the octave of their side, and each pair of bins is
    searched with the reach of its largest sides (k-d trees, Chebyshev distance), so a few
    large squares do not widen the search among the small ones."""
    from scipy.spatial import cKDTree

    if len(box) < 2:
        return np.zeros((0, 2), np.int64)
    octave = np.floor(np.log2(box[:, 2])).astype(np.int64)
    bins = [np.flatnonzero(octave == o) for o in np.unique(octave)]
    trees = [cKDTree(box[b, :2]) for b in bins]
    top = [float(box[b, 2].max()) for b in bins]
    out = []
    for i, bi in enumerate(bins):
        for j in range(i, len(bins)):
            reach = (top[i] + top[j]) * (0.5 + h) * (1 + 1e-12)
            if i == j:
                p = trees[i].query_pairs(reach, p=np.inf, output_type="ndarray")
                out.append(bi[p.reshape(-1, 2)])
                continue
            hits = trees[i].sparse_distance_matrix(trees[j], reach, p=np.inf,
                                                   output_type="ndarray")
            out.append(np.stack([bi[hits["i"]], bins[j][hits["j"]]], axis=1))
    pairs = np.concatenate(out).astype(np.int64) if out else np.zeros((0, 2), np.int64)
    return np.sort(pairs, axis=1)


#: Pairs per clique that :func:`touching_clique_pairs`'s one launch holds; the cliques with
#: more are searched again into a buffer of their own.
ROW_CAP = 8


def adjacent_clique_pairs(box, h, joined):
    """Rule 3's pairs a < b of cliques (sorted by ``a * C + b``): their boxes touch, or
    touch once grown by ``h`` and the pair's key is in ``joined`` (keys ``a * C + b``,
    a < b, in any order, repeats allowed). The touching ones by
    :func:`touching_clique_pairs`, the joined ones tested pair by pair (the same pairs as
    :func:`_adjacent_pairs_kdtree`, the tests' reference); only the few joined ones that
    touch once grown, not closed, are sorted, and merged into the touching ones' rows."""
    from ..kernels import clique_pairs as KC

    g = len(box)
    if g < 2:
        return np.zeros((0, 2), np.int64)
    closed = touching_clique_pairs(box)
    joined = np.ascontiguousarray(joined, np.int64)
    if not len(joined):
        return closed
    grown = np.empty(len(joined), np.int32)  # (the closed ones are in closed already)
    KC.joined_grown(np.ascontiguousarray(box, np.float64), joined, g, 0.5 + h, grown)
    extra = np.sort(joined[grown == 1])
    if not len(extra):
        return closed
    extra = extra[np.concatenate([[True], extra[1:] != extra[:-1]])]
    # each extra pair's row in the merged pairs: its place among the closed ones' keys
    at = np.searchsorted(closed[:, 0] * g + closed[:, 1], extra) + np.arange(len(extra))
    mine = np.zeros(len(closed) + len(extra), bool)
    mine[at] = True
    out = np.empty((len(mine), 2), np.int64)
    out[at, 0], out[at, 1] = extra // g, extra % g
    rows = out.view(np.dtype((np.void, 16))).reshape(-1)  # rows moved as 16-byte items
    rows[~mine] = np.ascontiguousarray(closed, np.int64).view(rows.dtype).reshape(-1)
    return out


def _max_by_bin(values, bin_of, nb):
    """The largest of the non-negative floats ``values`` in each bin (0 in an empty one): as
    their bit patterns (int64, ordered as the floats are when >= 0), since NumPy's
    ``maximum.at`` is ten times faster on integers than on floats."""
    bits = np.ascontiguousarray(values, np.float64).view(np.int64)
    out = np.zeros(nb, np.int64)
    np.maximum.at(out, bin_of, bits)
    return out.view(np.float64)


def touching_clique_pairs(box):
    """The pairs a < b of squares (centre x, y, side) that touch (closed), sorted by (a, b):
    by the kernel :func:`fmnbench.kernels.clique_pairs.touching_pairs` on a grid per octave
    of side."""
    from ..kernels import clique_pairs as KC

    runtime.ensure_init()
    g = len(box)
    octave = np.floor(np.log2(box[:, 2])).astype(np.int64)
    octave -= octave.min()
    present = np.bincount(octave) > 0  # np.unique's inverse, by counting (octaves are few)
    bin_of = (np.cumsum(present) - 1)[octave]
    nb = int(present.sum())
    size = np.bincount(bin_of, minlength=nb).astype(np.int64)
    top = _max_by_bin(box[:, 2], bin_of, nb)
    x0, y0 = box[:, 0].min(), box[:, 1].min()
    span = np.stack([_max_by_bin(box[:, 0] - x0, bin_of, nb),
                     _max_by_bin(box[:, 1] - y0, bin_of, nb)], axis=1)
    # cells of the reach to the bin's largest side, coarser where that would make more than
    # about eight cells per box (a bin's boxes spread over a wide area or a long line)
    area = np.sqrt((span[:, 0] + top) * (span[:, 1] + top) / (4 * size))
    cell = np.maximum(np.maximum(top, area), (span.sum(axis=1) + top) / (4 * size))
    col = np.floor((box[:, 0] - x0) / cell[bin_of]).astype(np.int64)
    row = np.floor((box[:, 1] - y0) / cell[bin_of]).astype(np.int64)
    cols = np.zeros(nb, np.int64)
    rows = np.zeros(nb, np.int64)
    np.maximum.at(cols, bin_of, col + 1)
    np.maximum.at(rows, bin_of, row + 1)
    first = csr.offsets(cols * rows)
    cell_id = first[bin_of] + col * rows[bin_of] + row
    cell_ptr = csr.offsets(np.bincount(cell_id, minlength=int(first[-1])))
    srt = np.empty(g, np.int64)  # boxes by cell, in increasing number (a stable argsort)
    KC.group_order(cell_id, cell_ptr[:-1].copy(), srt)
    args = (np.ascontiguousarray(box, np.float64), cell_ptr, srt.astype(np.int32), top, cell,
            cols, rows, first, size, float(x0), float(y0))
    counts = np.zeros(g, np.int64)
    out = np.empty((g * ROW_CAP, 2), np.int32)
    KC.touching_pairs(*args, np.arange(g, dtype=np.int64), ROW_CAP, counts, counts, out)
    held = np.minimum(counts, ROW_CAP)
    held[counts > ROW_CAP] = 0
    # rows (a, b) of two int32 moved as one int64 item
    pairs = out.view(np.int64).reshape(g, ROW_CAP)[np.arange(ROW_CAP) < held[:, None]]
    over = np.flatnonzero(counts > ROW_CAP)
    if len(over):  # rows too long for the buffer: searched again, put in their place
        start = csr.offsets(counts[over])
        more = np.empty((int(start[-1]), 2), np.int32)
        KC.touching_pairs(*args, over.astype(np.int64), 0, start, np.zeros(len(over), np.int64),
                          more)
        at = csr.offsets(counts)
        mine = np.zeros(int(at[-1]), bool)
        mine[np.repeat(at[over], counts[over]) + np.arange(int(start[-1]))
             - np.repeat(start[:-1], counts[over])] = True
        full = np.empty(int(at[-1]), np.int64)
        full[mine] = more.view(np.int64).reshape(-1)
        full[~mine] = pairs
        pairs = full
    return pairs.view(np.int32).reshape(-1, 2).astype(np.int64)


def _adjacent_pairs_kdtree(box, h, joined):
    """:func:`adjacent_clique_pairs` by k-d trees over the box centres (:func:`candidate_pairs`;
    the tests' reference for the kernel)."""
    g = len(box)
    joined = np.unique(joined)
    pairs = candidate_pairs(box, h)
    if len(pairs):
        near = touching(box[pairs[:, 0]], box[pairs[:, 1]])
        if len(joined):
            key = pairs[:, 0] * g + pairs[:, 1]
            at = np.minimum(np.searchsorted(joined, key), len(joined) - 1)
            near |= (joined[at] == key) & touching(box[pairs[:, 0]], box[pairs[:, 1]], h)
        pairs = pairs[near]
        pairs = pairs[np.argsort(pairs[:, 0] * g + pairs[:, 1])]
    return pairs


class _TreeViews:
    """``tree`` with its derived views (``is_leaf``, ``leaves``, ``work_side``,
    ``work_center``: each a pass over all boxes on every read) and its working vertices in
    vertex order (``sorted_work``, :func:`fmnbench.graphs.fmn_parts.sorted_work`) computed
    once; the following rule's stages read them several times. Everything else is the
    tree's."""

    _MEMO = ("is_leaf", "leaves", "work_side", "work_center", "sorted_work")

    def __init__(self, tree: QuadTree):
        self._tree = tree
        self._memo = {}

    def __getattr__(self, name):
        if name not in _TreeViews._MEMO:
            return getattr(self._tree, name)
        if name not in self._memo:
            if name == "leaves":
                self._memo[name] = np.flatnonzero(self.is_leaf).astype(np.int32)
            elif name == "sorted_work":
                from .fmn_parts import _take_rows

                self._memo[name] = _take_rows(self._tree.work_vertices, self._tree.vertex_order)
            else:
                self._memo[name] = getattr(self._tree, name)
        return self._memo[name]


def follow_fmn_edges(tree: QuadTree, previous: Graph, h: float, connect: str = "bridge"):
    """Edges, kinds and info of the following stable FMN (module notes) of ``tree``'s
    vertices given the FMN ``previous`` of the same robots one step earlier."""
    from ..kernels import clique_pairs as KC
    from ..kernels import fmn as K
    from .fmn_bridges import bridged_edges
    from .fmn_parts import (
        MAX_EDGES,
        _check_found,
        _take_rows,
        group_components,
        nearest_others,
        previous_adjacent,
    )
    from .fmn_sticky import keep_sticky_adjacent

    runtime.ensure_init()
    t0 = time.perf_counter()
    tree = _TreeViews(tree)
    x = np.asarray(tree.vertices, np.float64)
    work = np.ascontiguousarray(tree.work_vertices, np.float64)
    n = len(x)
    old_of, old_box, prev_x = clique_state(previous)
    if len(old_of) != n:
        raise ValueError(f"previous has {len(old_of)} vertices; points have {n}")
    group, box = carried_cliques(x, old_of, old_box, prev_x, h)
    n_carried = len(box)
    box = np.concatenate([box, fresh_cliques(tree, group, n_carried)])
    g = len(box)
    count = np.bincount(group, minlength=g)
    gend = np.cumsum(count).astype(np.int32)
    gstart = (gend - count).astype(np.int32)
    order = np.empty(n, np.int64)  # vertices by clique, each clique's in increasing id
    KC.group_order(np.ascontiguousarray(group, np.int64), gstart.astype(np.int64), order)
    total = int((count * (count - 1) // 2).sum())
    if total > MAX_EDGES:
        raise ValueError(f"the cliques would have {total} edges; the input has too many "
                         "coincident points (or a leaf_size far too large) for an FMN")
    sorted_pts = _take_rows(work, order)
    t1 = time.perf_counter()

    # 3. adjacent cliques: touching boxes, or grown boxes touching and joined before
    old_groups = previous_adjacent(previous, group)
    _, a, b = old_groups
    joined = (np.minimum(a, b) * g + np.maximum(a, b))[a != b]  # pair keys, unsorted
    pairs = adjacent_clique_pairs(box, h, joined)
    adjacent = np.zeros((len(pairs), 2), np.int64)
    if len(pairs):
        K.closest_pairs(np.ascontiguousarray(pairs, np.int32), gstart, gend, sorted_pts, order,
                        adjacent)
        _check_found(adjacent, "closest pair")
        keep_sticky_adjacent(adjacent, pairs, g, work, h, old_groups)
    t2 = time.perf_counter()

    # 4. vertices alone in their clique without an adjacent edge
    linked = np.zeros(g, bool)
    linked[pairs.ravel()] = True
    lonely = order[gstart[(count == 1) & ~linked]] if n > 1 else np.zeros(0, np.int64)
    isolated = nearest_others(K, tree, lonely)
    t3 = time.perf_counter()

    # 5. bridges over the components of 1-4 (cliques stand for their vertices)
    n_comp, label = group_components(g, group, pairs, isolated)
    info = {"components_paper": n_comp, "n_bridge_edges": 0, "hysteresis": h,
            "clique_of": group, "clique_box": box, "n_carried_cliques": n_carried,
            "n_carried_members": int(count[:n_carried].sum())}
    edges, kinds, t4 = bridged_edges(K, work, np.arange(g, dtype=np.int32), gstart, gend, order,
                                     adjacent, isolated, label, connect, info, tree=tree)
    t5 = time.perf_counter()
    info["timings"] = dict(prepare=t1 - t0, adjacent=t2 - t1, isolated=t3 - t2, bridge=t4 - t3,
                           assemble=t5 - t4)
    return edges, kinds, info
