"""The incremental rebuild of a quad-tree on the grid of the previous step's tree.

:func:`fmnbench.tree.stable_quadtree` calls :func:`rebuild` when its tracked root is the
previous root moved (``previous_root == (0, 0, 0)``: every box ``(level, ix, iy)`` of the
previous tree is a box of the new grid). The result is the tree the full build
(:func:`fmnbench.tree.build._build`) gives on the same root and split thresholds, array for array;
only the work differs:

* *boxes*: each previous box's new vertex and extra-point ranges by a binary search of its
  key range in the new sorted keys (all boxes at once, in NumPy), hence its new split
  decision; a previous box survives while every ancestor splits and it is not empty. Boxes
  that split gain the non-empty quadrants missing from the previous tree, and only those new
  boxes are split further, generation by generation (they are not boxes of the previous tree,
  so their threshold is ``leaf_size``). The new boxes are merged into the surviving ones in
  pre-order by their keys; ``skip`` is one more binary search (the first box at or past the
  end of a box's key range).
* *adjacency*: built afresh by the full build's level-by-level kernels, which are faster
  than renumbering the previous rows and walking those near a change.
"""

from __future__ import annotations

import time

import numpy as np

from ..core import csr
from ..core.validate import INT32_MAX
from .build import MAX_LEVEL, RADIX_MIN, QuadTree, _raw_keys, _tree, leaf_adjacency, morton_sort

#: :func:`_sorted_ranked` ranks the keys' top this many bits.
RANK_BITS = 16


def _sorted_ranked(keys):
    """``(order, keys[order])`` of :func:`fmnbench.tree.build.morton_sort`, sorting in its stead
    the keys with their top :data:`RANK_BITS` bits replaced by their rank among the top bits
    present, a map that keeps the order of any two keys and their equality, hence the same
    stable order. Why: a tracked root that doubled holds the points in a part of it (a
    centred square uses 4 of the 16 two-level prefixes), so the radix sort's first pass,
    on the top bits, fills a few large buckets; ranked, they spread as for a fitted root
    (about half the sort's time at 1e6 points)."""
    if len(keys) < RADIX_MIN:
        return morton_sort(keys)
    shift = np.uint64(2 * MAX_LEVEL - RANK_BITS)
    top = (keys >> shift).astype(np.int64)
    present = np.bincount(top, minlength=1 << RANK_BITS) > 0
    rank = (np.cumsum(present) - 1).astype(np.uint64)
    order, _ = morton_sort((rank[top] << shift) | (keys & ((np.uint64(1) << shift) - np.uint64(1))))
    return order, keys[order]


def _spread(v):
    """Insert a zero bit between each of the low 32 bits of the uint64 array ``v``."""
    x = v & np.uint64(0x00000000FFFFFFFF)
    for s, m in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF), (4, 0x0F0F0F0F0F0F0F0F),
                 (2, 0x3333333333333333), (1, 0x5555555555555555)):
        x = (x | (x << np.uint64(s))) & np.uint64(m)
    return x


def _key_range(level, ix, iy):
    """``(start, width)``: the first level-30 Morton key of boxes ``(level, ix, iy)`` and the
    number of keys they span (uint64)."""
    sh = (MAX_LEVEL - np.asarray(level, np.int64)).astype(np.uint64)
    start = (_spread(np.asarray(ix).astype(np.uint64) << sh)
             | (_spread(np.asarray(iy).astype(np.uint64) << sh) << np.uint64(1)))
    return start, np.uint64(1) << (np.uint64(2) * sh)


def _splits(rng, limit, level):
    return (((rng[:, 1] - rng[:, 0]) > limit) | ((rng[:, 3] - rng[:, 2]) > limit)) & (
        level < MAX_LEVEL)


def _quadrants(vkeys, ekeys, start, width, rng):
    """(n, 4, 4): the ranges (vertex start, end, extra start, end) of the four quadrants of
    boxes with key ranges ``[start, start + width)`` and point ranges ``rng`` (as those)."""
    n = len(start)
    quarter = width >> np.uint64(2)
    inner = start[:, None] + quarter[:, None] * np.arange(1, 4, dtype=np.uint64)[None, :]
    bounds = np.empty((n, 5, 2), np.int64)  # quadrant boundaries, vertices and extra points
    bounds[:, 0] = rng[:, [0, 2]]
    bounds[:, 4] = rng[:, [1, 3]]
    bounds[:, 1:4, 0] = np.searchsorted(vkeys, inner.ravel()).reshape(n, 3)
    bounds[:, 1:4, 1] = np.searchsorted(ekeys, inner.ravel()).reshape(n, 3)
    out = np.empty((n, 4, 4), np.int64)
    out[:, :, 0], out[:, :, 1] = bounds[:, :4, 0], bounds[:, 1:, 0]
    out[:, :, 2], out[:, :, 3] = bounds[:, :4, 1], bounds[:, 1:, 1]
    return out


def rebuild(previous: QuadTree, vertices, extra, leaf_size, frame, wv, we, root, k,
            root_box, t0) -> QuadTree:
    """The tree of :func:`fmnbench.tree.build._build` for the points in ``root``, a square of the
    grid of ``previous``'s (the same boxes ``(level, ix, iy)``), with the split thresholds of
    :func:`fmnbench.tree.stable_quadtree` for hysteresis ``k`` (0: ``leaf_size`` everywhere)
    from ``previous``; see the module docstring."""
    from ..kernels import tree as K

    vkeys_raw, ekeys_raw = _raw_keys(K, wv, we, root)
    t1 = time.perf_counter()
    vorder, vkeys = _sorted_ranked(vkeys_raw)
    eorder, ekeys = _sorted_ranked(ekeys_raw)
    t2 = time.perf_counter()

    P = previous
    nP = P.n_boxes
    p_level = P.level.astype(np.int64)
    p_leaf = P.skip == np.arange(1, nP + 1)
    if k > 0:
        limit = np.where(p_leaf, min(leaf_size + k, INT32_MAX), max(leaf_size - k, 1))
    else:
        limit = np.full(nP, leaf_size)
    limit = limit.astype(np.int32)
    # Each previous box's new ranges, searched from its previous ones, and its quadrants'.
    p_start = np.empty(nP, np.uint64)
    vb = np.empty((nP, 5), np.int32)
    eb = np.empty((nP, 5), np.int32)
    K.box_bounds(vkeys if len(vkeys) else np.zeros(1, np.uint64),
                 ekeys if len(ekeys) else np.zeros(1, np.uint64), len(vkeys), len(ekeys),
                 P.level, P.ix, P.iy, P.vertex_start, P.vertex_end, P.extra_start,
                 P.extra_end, limit, p_start, vb, eb)
    p_width = np.uint64(1) << (np.uint64(2) * (MAX_LEVEL - p_level).astype(np.uint64))
    p_rng = np.stack([vb[:, 0], vb[:, 4], eb[:, 0], eb[:, 4]], axis=1)
    p_split = _splits(p_rng, limit, p_level)
    empty = (p_rng[:, 1] == p_rng[:, 0]) & (p_rng[:, 3] == p_rng[:, 2])
    empty[0] = False  # the root stays, even without points
    # Dead: below a box that does not split, or in an empty box (a run of pre-order ids each).
    cut_from = np.concatenate([np.flatnonzero(~p_split) + 1, np.flatnonzero(empty)])
    cut_to = np.concatenate([P.skip[~p_split], P.skip[empty]])
    cover = np.cumsum(np.bincount(cut_from, minlength=nP + 1)[:nP + 1]
                      - np.bincount(cut_to, minlength=nP + 1)[:nP + 1])[:nP]
    alive = cover == 0
    keep = np.flatnonzero(alive)  # previous ids of the kept boxes, in pre-order

    # New boxes: non-empty quadrants of kept splitting boxes that the previous tree lacks,
    # then their subtrees, generation by generation (ids nP, nP + 1, ... in creation order).
    front = np.flatnonzero(alive & p_split)
    quads = np.stack([vb[front, :4], vb[front, 1:], eb[front, :4], eb[front, 1:]], axis=2)
    fresh = ((quads[:, :, 1] > quads[:, :, 0]) | (quads[:, :, 3] > quads[:, :, 2])) & (
        P.children[front] < 0)
    fb, fq = np.nonzero(fresh)
    parent_id = front[fb]
    q = fq.astype(np.int64)
    g_level = p_level[parent_id] + 1
    g_ix = 2 * P.ix[parent_id] + (q & 1)
    g_iy = 2 * P.iy[parent_id] + (q >> 1)
    g_rng = quads[fb, fq]
    new = {"level": [], "ix": [], "iy": [], "parent": [], "rng": []}
    next_id = nP
    while len(g_level):
        n = len(g_level)
        for name, arr in zip(new, (g_level, g_ix, g_iy, parent_id, g_rng)):
            new[name].append(arr)
        ids = next_id + np.arange(n)
        next_id += n
        spl = np.flatnonzero(_splits(g_rng, leaf_size, g_level))
        if len(spl) == 0:
            break
        start, width = _key_range(g_level[spl], g_ix[spl], g_iy[spl])
        quads = _quadrants(vkeys, ekeys, start, width, g_rng[spl])
        nonempty = (quads[:, :, 1] > quads[:, :, 0]) | (quads[:, :, 3] > quads[:, :, 2])
        fb, fq = np.nonzero(nonempty)
        src = spl[fb]
        q = fq.astype(np.int64)
        parent_id = ids[src]
        g_level = g_level[src] + 1
        g_ix = 2 * g_ix[src] + (q & 1)
        g_iy = 2 * g_iy[src] + (q >> 1)
        g_rng = quads[fb, fq]
    n_new = next_id - nP
    if n_new:
        n_level, n_ix, n_iy, n_parent, n_rng = (np.concatenate(new[name]) for name in new)
    else:
        n_level = n_ix = n_iy = n_parent = np.zeros(0, np.int64)
        n_rng = np.zeros((0, 4), np.int64)
    n_start, n_width = _key_range(n_level, n_ix, n_iy)
    t3 = time.perf_counter()

    # Pre-order: the kept boxes are in pre-order already; a new box goes after every kept box
    # with a smaller key or the same key (kept boxes with its first key are its ancestors: a
    # kept box inside a new box would make the new box a previous box), new boxes among
    # themselves by key, ancestors first.
    o = np.lexsort((n_level, n_start))
    k_start = p_start[keep]
    pos = np.searchsorted(k_start, n_start[o], side="right")
    nB = len(keep) + n_new
    at_new = np.empty(n_new, np.int64)
    at_new[o] = pos + np.arange(n_new)
    at_keep = np.arange(len(keep)) + np.searchsorted(pos, np.arange(len(keep)), side="right")
    final = np.full(nP + n_new, -1, np.int64)  # previous ids, then new ids -> box ids
    final[keep] = at_keep
    final[nP:] = at_new

    def merged(kept, added, dtype):
        out = np.empty((nB,) + kept.shape[1:], dtype)
        out[at_keep] = kept
        out[at_new] = added
        return out

    level = merged(p_level[keep], n_level, np.int32)
    ix = merged(P.ix[keep], n_ix, np.int64)
    iy = merged(P.iy[keep], n_iy, np.int64)
    start = merged(k_start, n_start, np.uint64)
    width = merged(p_width[keep], n_width, np.uint64)
    rng = merged(p_rng[keep], n_rng, np.int32)
    parent = merged(np.where(keep > 0, final[P.parent[keep]], -1), final[n_parent], np.int32)
    children = np.full((nB, 4), -1, np.int32)
    quad = (ix[1:] & 1) + 2 * (iy[1:] & 1)
    children[parent[1:], quad] = np.arange(1, nB, dtype=np.int32)
    skip = np.searchsorted(start, start + width).astype(np.int32)
    t4 = time.perf_counter()

    # Adjacency: the full build's (level by level; the walk for a small tree). Renumbering
    # the previous rows and walking only the rows near a change was measured slower than
    # the level kernels (1e5 scenario robots: 6.2 vs 3.4 ms, 1e6: 38 vs 11 ms).
    ptr, idx = leaf_adjacency(K, np.ascontiguousarray(level, np.int32), ix, iy, children,
                              skip)
    t5 = time.perf_counter()

    timings = {"keys": t1 - t0, "sort": t2 - t1, "split": t3 - t2, "order": t4 - t3,
               "adjacency": t5 - t4, "total": t5 - t0}
    boxes = {"level": level, "ix": ix, "iy": iy, "parent": parent, "children": children,
             "skip": skip,
             "vertex_start": np.ascontiguousarray(rng[:, 0]),
             "vertex_end": np.ascontiguousarray(rng[:, 1]),
             "extra_start": np.ascontiguousarray(rng[:, 2]),
             "extra_end": np.ascontiguousarray(rng[:, 3]),
             "adjacent_ptr": ptr, "adjacent_idx": idx}
    return _tree(vertices, extra, leaf_size, frame, wv, we, root, root_box, vorder, eorder,
                 boxes, timings)


def _rows_of(ptr, rows, counts=None):
    """The positions ``ptr[r] .. ptr[r + 1] - 1`` of the CSR rows ``rows``, row after row."""
    rows = np.asarray(rows, np.int64)
    counts = (ptr[rows + 1] - ptr[rows]) if counts is None else np.asarray(counts, np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    first = csr.offsets(counts)[:-1]
    return np.arange(total) + np.repeat(ptr[rows] - first, counts)
