"""A bounding-box tree over points or segments, for the range kernels of
:mod:`fmnbench.kernels.ranges` (disc counts, disc scatters, segment crossings).

Items (points, or segments by their boxes) are sorted along a Morton curve through their box
centres and cut into leaves of :data:`LEAF` consecutive items; the tree above the leaves is an
implicit complete binary tree in heap order (node ``k``: children ``2k``, ``2k + 1``), each
node's box the union of its children's, built level by level in numpy. The boxes come from the
items themselves, so queries are exact whatever the order; the order only makes boxes tight
(clustered or repeated points give looser boxes, never wrong answers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Items per leaf (8 to 16 were within noise of each other on 1e5 uniform points).
LEAF = 8
_BITS = 21  # Morton bits per axis: 2^42 cells


def _spread21(v: np.ndarray) -> np.ndarray:
    """21-bit integers with a zero bit inserted above each bit (uint64)."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF),
                        (4, 0x0F0F0F0F0F0F0F0F), (2, 0x3333333333333333),
                        (1, 0x5555555555555555)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_order(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Positions sorting the (finite) coordinates along a Morton curve (stable on ties)."""
    if len(x) == 0:
        return np.zeros(0, dtype=np.int64)
    lo_x, lo_y = float(x.min()), float(y.min())
    span = max(float(x.max()) - lo_x, float(y.max()) - lo_y)
    cells = float(2**_BITS - 1)
    scale = cells / span if span > 0 and np.isfinite(cells / span) else 0.0
    qx = np.minimum((x - lo_x) * scale, cells).astype(np.uint64)
    qy = np.minimum((y - lo_y) * scale, cells).astype(np.uint64)
    key = _spread21(qx) | (_spread21(qy) << np.uint64(1))
    return np.argsort(key, kind="stable").astype(np.int64)


@dataclass(frozen=True)
class BoxTree:
    """``nodes`` (2 n_leaves, 4) boxes in heap order; ``ids`` the item ids in sorted order;
    ``px``, ``py`` the sorted items' points (point trees; empty for segment trees)."""

    nodes: np.ndarray
    n_leaves: int
    ids: np.ndarray
    px: np.ndarray
    py: np.ndarray
    leaf: int = LEAF


def _build(lo: np.ndarray, hi: np.ndarray, order: np.ndarray):
    """Heap-ordered node boxes over items with boxes ``[lo, hi]`` sorted by ``order``."""
    n = len(order)
    n_real = max(1, -(-n // LEAF))
    n_leaves = 1 << (n_real - 1).bit_length()
    nodes = np.empty((2 * n_leaves, 4))
    nodes[:, :2] = np.inf
    nodes[:, 2:] = -np.inf
    if n:
        starts = np.arange(0, n, LEAF)
        slo, shi = lo[order], hi[order]
        leaves = nodes[n_leaves:n_leaves + len(starts)]
        for k in (0, 1):
            leaves[:, k] = np.minimum.reduceat(slo[:, k], starts)
            leaves[:, 2 + k] = np.maximum.reduceat(shi[:, k], starts)
    width = n_leaves
    while width > 1:
        half = width // 2
        kids = nodes[width:2 * width]
        nodes[half:width, :2] = np.minimum(kids[0::2, :2], kids[1::2, :2])
        nodes[half:width, 2:] = np.maximum(kids[0::2, 2:], kids[1::2, 2:])
        width = half
    return nodes, n_leaves


def point_tree(points: np.ndarray) -> BoxTree:
    """The tree over (N, 2) finite points (item id = row)."""
    x = np.ascontiguousarray(points[:, 0])
    y = np.ascontiguousarray(points[:, 1])
    order = morton_order(x, y)
    nodes, n_leaves = _build(points, points, order)
    return BoxTree(nodes, n_leaves, order, np.ascontiguousarray(x[order]),
                   np.ascontiguousarray(y[order]))


def segment_tree(seg: np.ndarray) -> BoxTree:
    """The tree over (E, 4) segments ``(ax, ay, bx, by)`` by their boxes (item id = row)."""
    lo = np.minimum(seg[:, :2], seg[:, 2:])
    hi = np.maximum(seg[:, :2], seg[:, 2:])
    mid = 0.5 * (lo + hi)
    order = morton_order(mid[:, 0], mid[:, 1])
    nodes, n_leaves = _build(lo, hi, order)
    empty = np.zeros(0)
    return BoxTree(nodes, n_leaves, order, empty, empty)
