"""The adaptive quad-tree of FMMLIB2D, built by the kernels in :mod:`fmnbench.kernels.tree`.

Rules (FMMLIB2D's, which the paper used):

* the root is the square whose side is the larger extent of the bounding box of all tree
  points (vertices and extra points), centred on that box (side 1 if all points coincide);
  the tree is built in the working frame of :func:`fmnbench.core.validate.frame_of` (an exact
  power-of-two scaling, and a shift for boxes far from the origin), and a point's cell is
  computed from its offset to the box corner, so trees are identical under rescaling by 2**k
  and under exact translations; ``root_center``, ``center``, ``side`` are in the caller's
  coordinates, ``work_*`` in the working frame (the FMM and FMN kernels use those);
* a box is split into its four children while it holds more than ``leaf_size`` vertices or
  more than ``leaf_size`` extra points (counted separately), up to level 30; children holding
  no point are dropped; a point on a split line goes to the lower/left child;
* ``leaf_size`` defaults from the precision ``eps`` by FMMLIB2D's table.

Boxes are numbered in pre-order (root 0, each box before its descendants, children in
quadrant order q = xbit + 2*ybit), so the subtree of box b is ``b .. skip[b]-1`` and the
vertices of box b are ``vertex_order[vertex_start[b]:vertex_end[b]]``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core import csr, runtime
from ..core.validate import (
    Frame,
    as_points,
    check_count,
    check_eps,
    check_leaf_size,
    frame_and_box,
)

MAX_LEVEL = 30

#: FMMLIB2D's precision → leaf size table (eps upper bounds, leaf sizes).
LEAF_SIZE_TABLE = (
    (0.5, 3),
    (0.5e-1, 5),
    (0.5e-2, 8),
    (0.5e-3, 10),
    (0.5e-6, 15),
    (0.5e-9, 20),
    (0.5e-12, 25),
    (0.5e-15, 45),
)


def leaf_size_for_eps(eps: float) -> int:
    """Leaf size for precision ``eps``: the entry of the loosest table precision that is at
    least as strict as ``eps`` (e.g. 0.4e-3 → the 0.5e-6 entry, 15; below 0.5e-15: 45)."""
    eps = check_eps(eps)
    for bound, size in LEAF_SIZE_TABLE:
        if bound <= eps * (1 + 1e-12):
            return size
    return LEAF_SIZE_TABLE[-1][1]


@dataclass(frozen=True, eq=False)
class QuadTree:
    """An adaptive quad-tree over vertices (graph nodes / targets) and extra points, built
    complete by :func:`quadtree` (``timings``: its stage wall seconds)."""

    vertices: np.ndarray  # (N, 2) input vertices
    extra_points: np.ndarray  # (M, 2) ambient points that shape the tree only
    leaf_size: int
    root_center: np.ndarray  # (2,)
    root_side: float
    level: np.ndarray  # (B,) int32
    ix: np.ndarray  # (B,) int64 integer coordinates on the level's dyadic grid
    iy: np.ndarray
    parent: np.ndarray  # (B,) int32, -1 for the root
    children: np.ndarray  # (B, 4) int32 by quadrant, -1 where absent
    skip: np.ndarray  # (B,) int32: first box after the subtree (pre-order)
    vertex_order: np.ndarray  # (N,) int64 vertex ids sorted by Morton key
    extra_order: np.ndarray  # (M,) int64
    vertex_start: np.ndarray  # (B,) int32 ranges into vertex_order
    vertex_end: np.ndarray
    extra_start: np.ndarray
    extra_end: np.ndarray
    adjacent_ptr: np.ndarray  # (B+1,) int64 CSR over boxes (non-leaves have empty rows)
    adjacent_idx: np.ndarray  # adjacent leaf ids, ascending within a row
    timings: dict = field(default_factory=dict)
    frame: Frame = field(default_factory=Frame)  # caller -> working coordinates
    work_vertices: np.ndarray | None = None  # vertices in the working frame (None: the same)
    work_extra: np.ndarray | None = None
    work_root_center: np.ndarray | None = None  # the root in the working frame (None: same)
    work_root_side: float | None = None
    #: The key anchor of the root, caller units: ``(lo_x, lo_y, pad_x, pad_y)``; the root
    #: square's corner lies ``pad`` below ``lo`` (the keys are computed from ``p - lo``).
    root_anchor: np.ndarray | None = None
    #: A tree of :func:`stable_quadtree` whose root tracks the previous tree's: ``(s, nx,
    #: ny)``, the previous root is this root shrunk by ``2**s`` with its corner ``(nx, ny) *
    #: root_side / 2**(s + 1)`` above this root's corner (``(0, 0, 0)``: the same square,
    #: moved; see :func:`remap_boxes`); None when the root was fitted afresh (or for
    #: :func:`quadtree`).
    previous_root: tuple | None = None

    def __post_init__(self):
        for name, same in (("work_vertices", self.vertices), ("work_extra", self.extra_points),
                           ("work_root_center", self.root_center),
                           ("work_root_side", self.root_side)):
            if getattr(self, name) is None:
                object.__setattr__(self, name, same)

    # ---- derived views -------------------------------------------------------------------
    @property
    def n_boxes(self) -> int:
        return int(self.level.size)

    @property
    def is_leaf(self) -> np.ndarray:
        return (self.children < 0).all(axis=1)

    @property
    def leaves(self) -> np.ndarray:
        return np.flatnonzero(self.is_leaf).astype(np.int32)

    @property
    def work_side(self) -> np.ndarray:
        """(B,) box sides in the working frame."""
        # the root side over 2**level, as a table of the levels (the same divisions)
        by_level = self.work_root_side / np.exp2(np.arange(MAX_LEVEL + 1, dtype=np.float64))
        return by_level[self.level]

    @property
    def work_center(self) -> np.ndarray:
        """(B, 2) box centres in the working frame."""
        s = self.work_side
        lo = self.work_root_center - self.work_root_side / 2
        # lo + (i + 0.5) s per axis, in place in the two columns (the same roundings)
        out = np.empty((len(s), 2))
        out[:, 0] = self.ix
        out[:, 1] = self.iy
        out += 0.5
        out *= s[:, None]
        out += lo
        return out

    @property
    def side(self) -> np.ndarray:
        """(B,) box sides in the caller's units."""
        return self.frame.length_to_caller(self.work_side)

    @property
    def center(self) -> np.ndarray:
        """(B, 2) box centres in the caller's coordinates."""
        return self.frame.to_caller(self.work_center)

    @property
    def n_vertices_in(self) -> np.ndarray:
        return self.vertex_end - self.vertex_start

    @property
    def n_extra_in(self) -> np.ndarray:
        return self.extra_end - self.extra_start

    @property
    def depth(self) -> int:
        return int(self.level.max()) if self.level.size else 0

    def box_vertices(self, b: int) -> np.ndarray:
        """Vertex ids in box ``b`` (Morton order)."""
        return self.vertex_order[self.vertex_start[b] : self.vertex_end[b]]

    def box_extra_points(self, b: int) -> np.ndarray:
        return self.extra_order[self.extra_start[b] : self.extra_end[b]]

    def adjacent(self, b: int) -> np.ndarray:
        return self.adjacent_idx[self.adjacent_ptr[b] : self.adjacent_ptr[b + 1]]

    def adjacent_leaf_pairs(self) -> np.ndarray:
        """(P, 2) pairs of touching leaves, a < b, sorted."""
        rows = np.repeat(np.arange(self.n_boxes), np.diff(self.adjacent_ptr))
        pairs = np.stack([rows, self.adjacent_idx.astype(np.int64)], axis=1)
        return pairs[pairs[:, 0] < pairs[:, 1]]

    def leaf_of_vertex(self) -> np.ndarray:
        """(N,) the leaf box holding each vertex."""
        # Leaves in pre-order cover the Morton-sorted vertices in order, one run each.
        leaves = self.leaves
        out = np.empty(len(self.vertices), dtype=np.int32)
        runs = self.vertex_end[leaves] - self.vertex_start[leaves]
        out[self.vertex_order] = np.repeat(leaves, runs)
        return out

    def leaf_rectangles(self) -> np.ndarray:
        """(L, 4) x0, y0, x1, y1 of each leaf (for plots)."""
        leaves = self.leaves
        c, s = self.center[leaves], self.side[leaves]
        return np.column_stack([c[:, 0] - s / 2, c[:, 1] - s / 2, c[:, 0] + s / 2, c[:, 1] + s / 2])

    def summary(self) -> dict:
        return {
            "n_vertices": int(len(self.vertices)),
            "n_extra_points": int(len(self.extra_points)),
            "leaf_size": self.leaf_size,
            "n_boxes": self.n_boxes,
            "n_leaves": int(self.is_leaf.sum()),
            "depth": self.depth,
            "n_adjacent_leaf_pairs": int(len(self.adjacent_idx) // 2),
        }


#: Below this many keys :func:`morton_sort` uses NumPy's sorts: bench/bench_sort.py puts the
#: crossover near 3e5 point keys (box keys, nearly sorted runs that NumPy's timsort merges
#: fast, a little higher); from 1e6 on the radix kernels are clearly faster.
RADIX_MIN = 1 << 19
#: Bits of the first (global) radix pass, at most: it splits the keys into up to
#: ``2**RADIX_BITS`` buckets of about ``2**BUCKET_LOG2`` keys each, sorted in cache.
RADIX_BITS = 11
BUCKET_LOG2 = 12
#: Buckets and sub-buckets of at most this many keys are insertion-sorted.
INSERTION_MAX = 48
#: Keys per chunk of the global pass (at least), and chunks (at most): each chunk counts and
#: scatters its own keys, so the chunk loop spreads over the CPU threads.
RADIX_CHUNK = 1 << 16
RADIX_CHUNKS = 16


def morton_argsort(keys: np.ndarray) -> np.ndarray:
    """``np.argsort(keys, kind="stable")`` (int64) for uint64 keys (see :func:`morton_sort`)."""
    return morton_sort(keys)[0]


def morton_sort(keys: np.ndarray, radix_min: int | None = None):
    """``(order, keys[order])`` with ``order = np.argsort(keys, kind="stable")`` (int64) for
    uint64 keys (60-bit Morton keys, box keys).

    From ``radix_min`` keys on (default :data:`RADIX_MIN`) a radix sort in Taichi
    (:mod:`fmnbench.kernels.sort`) on the bits that differ between keys (``OR ^ AND``): one
    stable counting pass, parallel over chunks, by the top (at most :data:`RADIX_BITS`) of
    them splits the keys into buckets of about ``2**BUCKET_LOG2``; then each bucket, on one
    thread and in cache, is split by its own top 8 differing bits and the pieces are
    insertion-sorted (up to :data:`INSERTION_MAX` keys) or LSD-sorted by the bits that differ
    within them (:func:`fmnbench.kernels.sort.sort_buckets`). Every step is stable, so ties
    keep their input order. Below ``radix_min``: :func:`numpy_sort`. Scratch besides the
    two results: two int32 index arrays of ``len(keys)`` (the bucket pass borrows ``order``'s
    memory for its keys).
    """
    keys = np.ascontiguousarray(keys, dtype=np.uint64)
    n = len(keys)
    if n < (RADIX_MIN if radix_min is None else max(int(radix_min), 2)):
        return numpy_sort(keys)
    varying = int(np.bitwise_or.reduce(keys) ^ np.bitwise_and.reduce(keys))
    if varying == 0:
        return np.arange(n, dtype=np.int64), keys.copy()
    check_count(n, "keys")
    runtime.ensure_init()
    from ..kernels import sort as S

    lo, hi = (varying & -varying).bit_length() - 1, varying.bit_length() - 1
    bits = max(1, min(RADIX_BITS, hi - lo + 1, n.bit_length() - BUCKET_LOG2))
    chunk = max(RADIX_CHUNK, -(-n // RADIX_CHUNKS))
    n_chunks = -(-n // chunk)
    hist = np.empty(max(n_chunks, 512) << bits, np.int32)
    sorted_keys, order = np.empty(n, np.uint64), np.empty(n, np.int64)
    idx, tmp_idx = np.empty(n, np.int32), np.empty(n, np.int32)
    S.radix_pass(keys, order, 1, hi + 1 - bits, bits, chunk, hist, sorted_keys, idx)
    # after the pass the last chunk's slots are the ends of the buckets
    ends = hist[(n_chunks - 1) << bits : n_chunks << bits].copy()
    S.sort_buckets(ends, 8, INSERTION_MAX, sorted_keys, idx, order.view(np.uint64), tmp_idx,
                   hist, order)
    return order, sorted_keys


def numpy_argsort(keys: np.ndarray) -> np.ndarray:
    """``np.argsort(keys, kind="stable")`` for uint64 keys (60-bit Morton keys, box keys)."""
    return numpy_sort(keys)[0]


def numpy_sort(keys: np.ndarray):
    """``(order, keys[order])`` with ``order = np.argsort(keys, kind="stable")`` (int64).

    Each key's top bits and its index share one uint64 (the index in the low
    ``(n - 1).bit_length()`` bits), and NumPy's unstable sort of 64-bit integers (SIMD
    quicksort, about 2x faster than the stable argsort of nearly sorted keys) orders them by
    (top bits, index); the index is unique, so that order is the same for any sort. When the
    keys have bits to spare it is the stable order itself; otherwise only keys whose top bits
    are equal can be out of order, and a stable sort by the full key (near-linear: one run
    with a few short descents) repairs them, equal keys staying by index.
    """
    keys = np.ascontiguousarray(keys, dtype=np.uint64)
    n = len(keys)
    if n < 2:
        return np.arange(n, dtype=np.int64), keys.copy()
    b = (n - 1).bit_length()
    drop = max(0, int(keys.max()).bit_length() + b - 64)
    packed = keys >> np.uint64(drop)
    packed <<= np.uint64(b)
    packed |= np.arange(n, dtype=np.uint64)
    packed.sort()
    order = (packed & np.uint64((1 << b) - 1)).view(np.int64)
    ordered = keys.take(order)
    if drop:
        top = packed >> np.uint64(b)
        if not (top[1:] != top[:-1]).all():
            by = np.argsort(ordered, kind="stable")
            order, ordered = order.take(by), ordered.take(by)
    return order, ordered


def quadtree(points, leaf_size=None, eps: float = 0.5e-3, extra_points=None) -> QuadTree:
    """Build the adaptive quad-tree of ``points`` (vertices) and ``extra_points``.

    ``leaf_size`` defaults to FMMLIB2D's value for ``eps``; see the module docstring.
    """
    vertices, extra, leaf_size = _tree_inputs(points, extra_points, leaf_size, eps)
    runtime.ensure_init()
    t0 = time.perf_counter()
    frame, lo, hi = frame_and_box(vertices, extra)
    wv, we = frame.to_work(vertices), frame.to_work(extra)
    return _build(vertices, extra, leaf_size, frame, wv, we, _fitted_root(frame, lo, hi), None,
                  None, t0)


def _tree_inputs(points, extra_points, leaf_size, eps):
    vertices = as_points(points, "points")
    extra = as_points(np.zeros((0, 2)) if extra_points is None else extra_points, "extra_points")
    check_count(len(vertices), "points")
    check_count(len(extra), "extra_points")
    leaf_size = leaf_size_for_eps(eps) if leaf_size is None else check_leaf_size(leaf_size)
    return vertices, extra, leaf_size


def _fitted_root(frame, lo, hi):
    """FMMLIB2D's root in the working frame: ``(lo, pad, side, center)``, the square of the
    larger extent of the box [lo, hi] centred on it, its corner ``pad`` below ``lo``."""
    if lo is not None:
        lo, hi = frame.to_work(lo[None])[0], frame.to_work(hi[None])[0]  # the working box
        center = (lo + hi) / 2
        ext = hi - lo
        side = float(ext.max())
    else:
        lo, center, ext, side = np.zeros(2), np.zeros(2), np.zeros(2), 1.0
    if side <= 0.0:
        side = 1.0  # all points coincide: any square works; the depth cap ends the splitting
    pad = (side - ext) / 2  # the root square's corner lies pad below the box corner lo
    return lo, pad, side, center


def _build(vertices, extra, leaf_size, frame, wv, we, root, thresholds, root_box, t0):
    """The tree of the working points ``wv``, ``we`` in the root ``(lo, pad, side, center)``.

    ``thresholds(level, ix, iy)`` (None: ``leaf_size`` everywhere) gives the leaf size of each
    box of a level; ``root_box`` is stored as :attr:`QuadTree.previous_root`."""
    from ..kernels import tree as K

    vkeys_raw, ekeys_raw = _raw_keys(K, wv, we, root)
    t1 = time.perf_counter()
    vorder, vkeys = morton_sort(vkeys_raw)
    eorder, ekeys = morton_sort(ekeys_raw)
    # Taichi needs non-empty buffers; a one-element dummy is never read when ranges are empty.
    vkeys_k = vkeys if len(vkeys) else np.zeros(1, np.uint64)
    ekeys_k = ekeys if len(ekeys) else np.zeros(1, np.uint64)
    t2 = time.perf_counter()

    # Level-by-level split in breadth-first order.
    lv = [np.zeros(1, np.int32)]
    pre = [np.zeros(1, np.uint64)]
    bix = [np.zeros(1, np.int64)]
    biy = [np.zeros(1, np.int64)]
    par = [np.full(1, -1, np.int64)]
    vr = [np.array([[0, len(vertices)]], np.int32)]
    er = [np.array([[0, len(extra)]], np.int32)]
    child_rows = []  # per level: (nb, 4) child index (global BFS id) or -1
    offset = 1
    level = 0
    finished = False
    if thresholds is None:
        level, offset, finished = _split_top(K, vkeys_k, ekeys_k, leaf_size, lv, pre, bix, biy,
                                             par, vr, er, child_rows)
    while not finished:
        nb = len(pre[-1])
        vb = np.empty((nb, 5), np.int32)  # rows of boxes that do not split stay unread
        eb = np.empty((nb, 5), np.int32)
        split = np.empty(nb, np.int32)
        th = (np.full(nb, leaf_size, np.int32) if thresholds is None else
              np.ascontiguousarray(thresholds(level, bix[-1], biy[-1]), dtype=np.int32))
        K.split_level(vkeys_k, ekeys_k, pre[-1], vr[-1], er[-1], level, th, vb, eb, split)
        first = np.zeros(nb + 1, np.int64)
        np.cumsum(split, out=first[1:])
        n_new = int(first[-1])
        ids = np.empty((nb, 4), np.int64)
        new = [np.empty(n_new, np.uint64), np.empty(n_new, np.int64), np.empty(n_new, np.int64),
               np.empty(n_new, np.int64), np.empty((n_new, 2), np.int32),
               np.empty((n_new, 2), np.int32)]
        if n_new:
            K.emit_children(split, first, vb, eb, pre[-1], bix[-1], biy[-1], offset - nb, offset,
                            ids, *new)
        else:
            ids.fill(-1)
        child_rows.append(ids)
        if n_new == 0:
            break
        lv.append(np.full(n_new, level + 1, np.int32))
        for lst, arr in zip((pre, bix, biy, par, vr, er), new):
            lst.append(arr)
        offset += n_new
        level += 1
    t3 = time.perf_counter()

    level_arr = np.concatenate(lv)
    prefix = np.concatenate(pre)
    parent_bfs = np.concatenate(par)
    children_bfs = np.concatenate(child_rows)
    vrange = np.concatenate(vr)
    erange = np.concatenate(er)
    ix, iy = np.concatenate(bix), np.concatenate(biy)

    # Pre-order: sort by the key prefix padded to level 30, ancestors first. The boxes come
    # level by level, so a stable sort by the padded key alone puts an ancestor (same padded
    # key as its first descendants) before them.
    full = prefix << (2 * (MAX_LEVEL - level_arr)).astype(np.uint64)
    # Each level's keys come sorted (children in their parents' order, by quadrant): NumPy's
    # stable sort (timsort) merges those runs ~5x faster than morton_argsort's radix passes
    # sort them from scratch; the radix kernels for very large trees.
    order = np.ascontiguousarray(np.argsort(full, kind="stable") if len(full) < RADIX_MIN
                                 else morton_argsort(full), dtype=np.int64)
    nb = order.size
    boxes = {"level": np.empty(nb, np.int32), "ix": np.empty(nb, np.int64),
             "iy": np.empty(nb, np.int64), "parent": np.empty(nb, np.int32),
             "children": np.empty((nb, 4), np.int32), "skip": np.empty(nb, np.int32),
             "vertex_start": np.empty(nb, np.int32), "vertex_end": np.empty(nb, np.int32),
             "extra_start": np.empty(nb, np.int32), "extra_end": np.empty(nb, np.int32)}
    K.preorder_boxes(order, np.empty(nb, np.int64), np.ascontiguousarray(level_arr, np.int32),
                     ix, iy, parent_bfs, np.ascontiguousarray(children_bfs, np.int64),
                     np.ascontiguousarray(vrange), np.ascontiguousarray(erange),
                     boxes["level"], boxes["ix"], boxes["iy"], boxes["parent"],
                     boxes["children"], boxes["vertex_start"], boxes["vertex_end"],
                     boxes["extra_start"], boxes["extra_end"], boxes["skip"])
    t4 = time.perf_counter()

    adjacent_ptr, adjacent_idx = leaf_adjacency(K, boxes["level"], boxes["ix"], boxes["iy"],
                                                boxes["children"], boxes["skip"])
    t5 = time.perf_counter()
    timings = {"keys": t1 - t0, "sort": t2 - t1, "split": t3 - t2, "order": t4 - t3,
               "adjacency": t5 - t4, "total": t5 - t0}
    boxes["adjacent_ptr"], boxes["adjacent_idx"] = adjacent_ptr, adjacent_idx
    return _tree(vertices, extra, leaf_size, frame, wv, we, root, root_box, vorder, eorder,
                 boxes, timings)


def _raw_keys(K, wv, we, root):
    """The Morton keys of the working points ``wv``, ``we`` in ``root``, unsorted."""
    lo, pad, side, _ = root

    def keys_of(p):
        keys = np.empty(len(p), dtype=np.uint64)
        if len(p):
            K.morton_keys(p, float(lo[0]), float(lo[1]), float(pad[0]), float(pad[1]), side,
                          keys)
        return keys

    return keys_of(wv), keys_of(we)


#: The split's top levels run in one serial launch (:func:`fmnbench.kernels.tree.split_top`)
#: while a level holds at most this many boxes and all rows fit in ``TOP_SPLIT_ROWS``: a
#: launch costs more than the work of a small level.
TOP_SPLIT_BOXES = 1024
TOP_SPLIT_ROWS = 8192


def _split_top(K, vkeys, ekeys, leaf_size, lv, pre, bix, biy, par, vr, er, child_rows):
    """Replace the root-only level lists by the top levels split in one launch; returns
    ``(next level, rows so far, finished)`` for the level loop."""
    cap = TOP_SPLIT_ROWS
    if cap < 5 or TOP_SPLIT_BOXES < 1:  # not even the root and its children fit
        return 0, 1, False
    prefix = np.zeros(cap, np.uint64)
    ix = np.zeros(cap, np.int64)
    iy = np.zeros(cap, np.int64)
    parent = np.full(cap, -1, np.int64)
    vrange = np.zeros((cap, 2), np.int32)
    erange = np.zeros((cap, 2), np.int32)
    vrange[0], erange[0] = vr[0][0], er[0][0]
    child = np.empty((cap, 4), np.int64)
    start = np.zeros(MAX_LEVEL + 3, np.int32)
    levels = int(K.split_top(vkeys, ekeys, leaf_size, TOP_SPLIT_BOXES, cap, prefix, ix, iy,
                             parent, vrange, erange, child, start))
    if levels == 0:  # the root alone is over the limits: the level loop does it all
        return 0, 1, False
    for lst in (lv, pre, bix, biy, par, vr, er):
        lst.clear()
    last = levels if start[levels + 1] > start[levels] else levels - 1
    for lev in range(last + 1):
        a, b = int(start[lev]), int(start[lev + 1])
        lv.append(np.full(b - a, lev, np.int32))
        for lst, arr in zip((pre, bix, biy, par, vr, er),
                            (prefix, ix, iy, parent, vrange, erange)):
            lst.append(arr[a:b].copy())
        if lev < levels:
            child_rows.append(child[a:b].copy())
    return levels, int(start[levels + 1]), last < levels


def _tree(vertices, extra, leaf_size, frame, wv, we, root, root_box, vorder, eorder, boxes,
          timings) -> QuadTree:
    """The :class:`QuadTree` of the per-box arrays ``boxes`` (pre-order) in ``root``."""
    lo, pad, side, center = root
    return QuadTree(
        vertices=vertices,
        extra_points=extra,
        leaf_size=leaf_size,
        root_center=np.asarray(frame.to_caller(center), dtype=np.float64),
        root_side=float(frame.length_to_caller(side)),
        vertex_order=vorder.astype(np.int64),
        extra_order=eorder.astype(np.int64),
        **boxes,
        timings=timings,
        frame=frame,
        work_vertices=wv,
        work_extra=we,
        work_root_center=np.asarray(center, dtype=np.float64),
        work_root_side=side,
        root_anchor=np.concatenate([frame.to_caller(np.asarray(lo, np.float64)[None])[0],
                                    frame.length_to_caller(np.asarray(pad, np.float64))]),
        previous_root=root_box,
    )


def sorted_work_vertices(tree: QuadTree) -> np.ndarray:
    """``tree.work_vertices[tree.vertex_order]`` (C-contiguous), made once per tree: the
    FMM's targets and the FMN's vertices in Morton order are this one array (callers only
    read it)."""
    got = tree.__dict__.get("_sorted_work_vertices")
    if got is None:
        rows = np.ascontiguousarray(tree.work_vertices, np.float64).view(np.complex128)
        got = rows.reshape(-1).take(tree.vertex_order).view(np.float64).reshape(-1, 2)
        tree.__dict__["_sorted_work_vertices"] = got
    return got


def box_keys(level, ix, iy) -> np.ndarray:
    """One int64 per box (level, ix, iy): boxes of lower levels first, then row-major (the
    clique keys of :func:`fmnbench.graphs.fmn_rules.leaf_keys`)."""
    lev = np.asarray(level, np.int64)
    return (np.left_shift(1, 2 * lev) - 1) // 3 + np.asarray(ix, np.int64) * np.left_shift(
        1, lev) + np.asarray(iy, np.int64)


#: First key of each level 0..MAX_LEVEL + 1.
_LEVEL_FIRST_KEY = box_keys(np.arange(MAX_LEVEL + 2), 0, 0)


def boxes_of_keys(keys):
    """``(level, ix, iy)`` of :func:`box_keys` values (the inverse map)."""
    keys = np.asarray(keys, np.int64)
    level = np.searchsorted(_LEVEL_FIRST_KEY, keys, side="right") - 1
    r = keys - _LEVEL_FIRST_KEY[level]
    return level, r >> level, r & (np.left_shift(1, level) - 1)


def remap_boxes(level, ix, iy, previous_root):
    """Boxes ``(level, ix, iy)`` of a previous tree as boxes of a tree whose
    :attr:`QuadTree.previous_root` is ``previous_root = (s, nx, ny)``: ``(level + s, ix +
    nx * 2**level / 2, iy + ny * 2**level / 2)`` and whether that is a box of the grid (the
    offsets are integers: always below the previous root)."""
    s, nx, ny = (int(v) for v in previous_root)
    level = np.asarray(level, np.int64)
    ox, oy = np.left_shift(nx, level), np.left_shift(ny, level)
    valid = ((ox | oy) & 1) == 0
    return (level + s, np.asarray(ix, np.int64) + (ox >> 1), np.asarray(iy, np.int64) + (oy >> 1),
            valid)


#: Neighbour slots per leaf in the one-pass adjacency (leaves have 7-8 on average and at most
#: 13 in the scenario and uniform trees up to 1e6 points; a leaf with more is walked again).
ADJ_SLOTS = 16

#: :func:`_adjacency` runs consecutive levels holding together at most this many non-leaf
#: boxes in one serial launch (a launch costs more than a small level's work).
ADJACENCY_SERIAL_BOXES = 4096

#: Trees of at most this many boxes get their adjacency by the walk from the root
#: (:func:`_adjacency_walk`, the same rows): warm it is as fast there (1000 points, 321 boxes:
#: 0.43 vs 0.63 ms CPU; 3000 points, 960 boxes: 0.65 vs 0.73; 1e4, 2967 boxes: 1.28 vs 1.08,
#: loaded), and its one small kernel costs a fresh process ~0.2 s less to prepare than the
#: level-by-level kernels (``adjacency_level`` is the tree's largest).
ADJACENCY_WALK_BOXES = 2048


def leaf_adjacency(K, level, ix, iy, children, skip):
    """The CSR of :func:`_adjacency`, by the walk for small trees
    (``ADJACENCY_WALK_BOXES``), level by level for the others."""
    if 1 < len(level) <= ADJACENCY_WALK_BOXES:
        return _adjacency_walk(K, level, ix, iy, children, skip)
    return _adjacency(K, level, ix, iy, children, skip)


def _adjacency(K, level, ix, iy, children, skip):
    """CSR over boxes of the touching leaves of each leaf (rows of non-leaves are empty), each
    row in ascending box id, level by level from the colleague rows
    (:func:`fmnbench.kernels.adjacency.adjacency_level`): a leaf's touching leaves are its
    leaf colleagues, the coarser leaves touching it and the finer ones in its non-leaf
    colleagues' subtrees. The levels holding few non-leaf boxes share serial launches
    (``ADJACENCY_SERIAL_BOXES``). Rows go to ``ADJ_SLOTS`` fixed slots per leaf; the few
    leaves with more neighbours are walked again (from the root, :func:`leaf_rows`' kernel)
    straight into their final rows. Identical to :func:`_adjacency_walk`."""
    from ..kernels import adjacency as A

    n_boxes = len(level)
    if n_boxes == 1:
        return np.zeros(2, np.int64), np.zeros(0, np.int32)
    is_leaf = skip == np.arange(1, n_boxes + 1, dtype=skip.dtype)  # no box below
    inner = np.flatnonzero(~is_leaf)
    inner_level = level[inner].astype(np.uint8)
    by_level = np.argsort(inner_level, kind="stable")  # a radix sort: parents first
    ids = np.ascontiguousarray(inner[by_level], dtype=np.int32)
    bounds = np.searchsorted(inner_level[by_level], np.arange(int(inner_level.max()) + 2))
    leaves = np.flatnonzero(is_leaf).astype(np.int32)
    bits = np.packbits(is_leaf, bitorder="little")
    leafbits = np.zeros((len(bits) + 3) // 4 * 4, np.uint8)  # bit b of word b // 32: leaf b
    leafbits[: len(bits)] = bits
    leafbits = leafbits.view("<i4").astype(np.int32, copy=False)
    row = np.empty(n_boxes, np.int32)  # a box's row in the tables, or a leaf's slot row
    # NumPy's scatter: as fast as a kernel launch here, and no kernel to prepare per process
    row[ids] = np.arange(len(ids), dtype=np.int32)
    row[leaves] = np.arange(len(leaves), dtype=np.int32)
    col = np.empty((len(ids), 9), np.int32)
    coarse = np.empty((len(ids), A.COARSE_MAX), np.int32)
    col[0], coarse[0] = -1, -1  # the root's: itself alone
    col[0, 4] = 0
    C = ADJ_SLOTS
    counts = np.zeros(n_boxes, np.int32)
    slots = np.empty(len(leaves) * C, np.int32)
    lo = 0
    for lev in range(len(bounds) - 1):
        hi = int(bounds[lev + 1])
        if lev + 2 < len(bounds) and int(bounds[lev + 2]) - lo <= ADJACENCY_SERIAL_BOXES:
            continue  # the next level joins this serial launch
        if hi > lo:
            serial = int(hi - lo <= ADJACENCY_SERIAL_BOXES)
            A.adjacency_level(lo, hi, serial, level, ix, iy, children, skip, leafbits, row, col,
                              coarse, C, counts, slots)
        lo = hi
    ptr = csr.offsets(counts)
    out = np.empty(max(int(ptr[-1]), 1), np.int32)
    A.compact_rows(leaves, slots, C, counts, ptr, out)
    over = np.flatnonzero(counts > C).astype(np.int32)
    if len(over):  # rare: those leaves again, straight into their final rows
        K.adjacent_leaves(over, level, ix, iy, is_leaf.astype(np.int32), skip,
                          np.ascontiguousarray(ptr[over]), 1, int(counts[over].max()),
                          np.zeros(len(over), np.int32), out)
    return ptr, out[: int(ptr[-1])]


def _adjacency_walk(K, level, ix, iy, children, skip):
    """:func:`_adjacency` by a walk from the root for every leaf (:func:`leaf_rows`): the
    previous build, the reference it is tested against."""
    is_leaf = (children < 0).all(axis=1)
    leaves = np.flatnonzero(is_leaf).astype(np.int32)
    row_counts = np.zeros(len(level), np.int64)
    counts, out = leaf_rows(K, leaves, level, ix, iy, is_leaf.astype(np.int32), skip)
    row_counts[leaves] = counts
    return csr.offsets(row_counts), out


def leaf_rows(K, leaves, level, ix, iy, is_leaf, skip):
    """``(counts, rows)``: the touching leaves of each of the leaves ``leaves`` (int32 box
    ids, ``is_leaf`` an int32 flag per box), row after row, each row in box order, by a walk
    from the root per leaf (for a few leaves, as in :mod:`fmnbench.tree.incremental`).

    One walk per leaf into ``ADJ_SLOTS`` fixed slots, then a second walk only for the leaves
    with more neighbours than that, instead of a count pass and a fill pass for all."""
    n_leaves = len(leaves)
    if n_leaves == 0:
        return np.zeros(0, np.int32), np.zeros(0, np.int32)
    C = ADJ_SLOTS
    slots = np.empty((n_leaves, C), np.int32)
    counts = np.zeros(n_leaves, np.int32)
    K.adjacent_leaves(leaves, level, ix, iy, is_leaf, skip, C * np.arange(n_leaves + 1), 1, C,
                      counts, slots.reshape(-1))
    out = slots[np.arange(C)[None, :] < counts[:, None]]  # row by row, each in box order
    over = np.flatnonzero(counts > C)
    if len(over):  # rare: walk those leaves again with room for all their neighbours
        full = csr.offsets(counts)  # each leaf's row in the final list
        keep = np.ones(n_leaves, bool)
        keep[over] = False
        mask = (np.arange(C)[None, :] < counts[:, None]) & keep[:, None]
        out = np.empty(int(full[-1]), np.int32)
        out[(full[:-1, None] + np.arange(C)[None, :])[mask]] = slots[mask]
        optr = csr.offsets(counts[over])
        obuf = np.empty(int(optr[-1]), np.int32)
        K.adjacent_leaves(leaves[over], level, ix, iy, is_leaf, skip, optr, 1,
                          int(counts[over].max()), np.zeros(len(over), np.int32), obuf)
        within = np.arange(len(obuf)) - np.repeat(optr[:-1], counts[over])
        out[np.repeat(full[over], counts[over]) + within] = obuf
    return counts, out
