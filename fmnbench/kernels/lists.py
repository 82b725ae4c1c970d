"""Taichi kernels for the interaction lists of the adaptive (non-level-restricted) quad-tree.

Everything starts from the colleague table ``col`` (B, 9): ``col[b, s]`` is the box at b's
level whose integer offset from b is (dx, dy) = (s // 3 - 1, s % 3 - 1), or -1 where the tree
has no such box (``col[b, 4] == b``). It is built level by level (:func:`colleagues`), since
the colleagues of b are children of the colleagues of parent(b).

The FMM builds them with :func:`colleagues_level` (colleague rows from slot/quadrant arithmetic,
each box's touching coarser leaves, the sizes of lists 2 and 4) and :func:`fill_24` /
:func:`list_3_rows` (which fill non-empty rows only); :func:`colleagues` and :func:`lists_24`
are the direct definitions they are tested against (list 3 has one walk: the tests run
:func:`list_3_rows` over every row).

The reference lists are CSR arrays over boxes, built in two passes (``fill == 0`` counts,
``fill == 1`` writes at ``out[ptr[t]:]``) with a deterministic order (colleague slots,
children by quadrant, pre-order walks). ``nsrc[b]`` is the number of sources in box b; boxes
without sources never enter a list, and only boxes with targets get lists.

* list 2 of b: same-level children of the colleagues of parent(b) not touching b (M2L);
* list 3 of a leaf b: boxes c with level(c) > level(b), c not touching b, parent(c) touching b
  (M2P, or P2P when c holds few sources); they lie in the subtrees of b's colleagues;
* list 4 of b: leaves c with level(c) < level(b), c touching parent(b) but not b (P2L, or P2P);
  such a leaf is a colleague of the ancestor of b at its own level;
* list 1 of a leaf b: the tree's adjacent leaves plus b itself (P2P).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .tree import _touch
from .types import i32_1d, i32_2d, i64_1d

#: Width of the ``coarse`` table: a box touches at most 8 coarser leaves (they are disjoint,
#: aligned and outside it, so each holds one of its 8 same-level neighbour cells).
COARSE_MAX = 8


@ti.func
def _child_step(s: ti.i32, q: ti.i32, qx: ti.i32, qy: ti.i32):
    """Offset (dx, dy) from a box, of quadrant (qx, qy) in its parent, to child q of the
    parent's colleague in slot s (exact: no coordinates needed).

    The loops over the 9 slots and 4 children that call it run at run time: unrolled, their
    36 copies cost a fresh process ~0.1 s of Taichi's front end and LLVM's compile per kernel
    for a few milliseconds of warm work (``bench/bench_cold_kernels.py``)."""
    return 2 * (s // 3 - 1) + (q & 1) - qx, 2 * (s % 3 - 1) + (q >> 1) - qy


@ti.func
def _colleague_row(b: ti.i32, level: ti.template(), ix: ti.template(), iy: ti.template(),
                   parent: ti.template(), children: ti.template(), is_leaf: ti.template(),
                   nsrc: ti.template(), col: ti.template(), coarse: ti.template(),
                   cnt2: ti.template(), cnt4: ti.template(), overflow: ti.template(),
                   busy: ti.template()):
    """The rows of box b in the tables of :func:`colleagues_level` (which come filled with
    -1), from its parent's; and ``busy[b]``: whether b's rows hold any box. A box whose
    parent's rows are empty has empty rows (every entry comes from them), so it skips the
    walk over them."""
    a = parent[b]
    n2 = 0
    n4 = 0
    filled = 0
    if a < 0:
        col[b, 4] = b
        filled = 1
    elif busy[a] != 0:
        qx = ti.cast(ix[b] & 1, ti.i32)
        qy = ti.cast(iy[b] & 1, ti.i32)
        for s in range(9):
            n = col[a, s]
            if n >= 0:
                for q in range(4):
                    c = children[n, q]
                    if c >= 0 and nsrc[c] > 0:
                        dx, dy = _child_step(s, q, qx, qy)
                        if -1 <= dx <= 1 and -1 <= dy <= 1:
                            col[b, (dx + 1) * 3 + dy + 1] = c
                            filled = 1
                        else:
                            n2 += 1
        k = 0
        for s in range(9):
            if s != 4:
                n = col[a, s]
                if n >= 0:
                    if is_leaf[n] and nsrc[n] > 0:
                        if _touch(level, ix, iy, n, b):
                            if k < COARSE_MAX:
                                coarse[b, k] = n
                            else:
                                overflow[0] = 1
                            k += 1
                        else:
                            n4 += 1
        for m in range(COARSE_MAX):
            n = coarse[a, m]
            if n >= 0:
                if _touch(level, ix, iy, n, b):
                    if k < COARSE_MAX:
                        coarse[b, k] = n
                    else:
                        overflow[0] = 1
                    k += 1
                else:
                    n4 += 1
        if k > 0:
            filled = 1
    cnt2[b] = n2
    cnt4[b] = n4
    busy[b] = filled


@ti.kernel
def colleagues_level(
    ids: i32_1d,
    lo: ti.i32,
    hi: ti.i32,
    serial: ti.i32,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    parent: i32_1d,
    children: i32_2d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    col: i32_2d,
    coarse: i32_2d,
    cnt2: i32_1d,
    cnt4: i32_1d,
    overflow: i32_1d,
    busy: i32_1d,
):
    """For the boxes ids[lo:hi], from their parents' rows (``col`` and ``coarse`` come filled
    with -1; the rows of the boxes ids[lo:hi] get their entries): the colleague rows ``col``
    restricted to boxes holding sources (every list holds only such boxes, and they are the
    children of the parent's colleagues holding sources, so with few sources most rows stay
    empty and the walks of :func:`list_3_rows` stop at once; the root keeps ``col[0, 4] =
    0``);
    ``coarse[b]``, the leaves with sources coarser than b that touch b (-1 padded), ordered
    by level from the finest, then by colleague slot; and the sizes of lists 2 and 4
    (``cnt2``, ``cnt4`` by box); ``busy[b]``, whether b's rows hold any box (the boxes
    below one without are skipped: their rows are empty too).

    The leaves coarser than b touching parent(b) are parent(b)'s leaf colleagues and
    ``coarse[parent(b)]``; those touching b go to ``coarse[b]``, the others are list 4 of b
    (in that order, which is the order of the ancestor walk of :func:`lists_24`).

    With ``serial`` 0, ids[lo:hi] is one level and its boxes run in parallel; with ``serial`` 1,
    ids[lo:hi] may span several levels (sorted by level: parents first) and run in order on one
    thread, so the small top levels share one launch. ``serial`` is a runtime flag, not a
    template, so one compiled kernel serves both (each instance costs a process its front-end
    transform and its JIT)."""
    for w in range(ti.select(serial != 0, 1, hi - lo)):  # one item, or one per row
        for t in range(ti.select(serial != 0, 0, w), ti.select(serial != 0, hi - lo, w + 1)):
            _colleague_row(ids[lo + t], level, ix, iy, parent, children, is_leaf, nsrc, col,
                           coarse, cnt2, cnt4, overflow, busy)


@ti.kernel
def fill_24(
    rows: i32_1d,
    boxes: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    parent: i32_1d,
    children: i32_2d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    col: i32_2d,
    coarse: i32_2d,
    ptr2: i64_1d,
    ptr4: i64_1d,
    out2: i32_1d,
    out4: i32_1d,
):
    """Lists 2 and 4 of the boxes boxes[rows[r]] (rows: positions t in ``boxes``, written
    at ``out2[ptr2[t]:]`` and ``out4[ptr4[t]:]``), in the order of :func:`lists_24`, from
    the tables of :func:`colleagues_level`."""
    for r in range(rows.shape[0]):
        t = rows[r]
        b = boxes[t]
        a = parent[b]
        if a >= 0:
            qx = ti.cast(ix[b] & 1, ti.i32)
            qy = ti.cast(iy[b] & 1, ti.i32)
            n2 = ptr2[t]
            for s in range(9):
                n = col[a, s]
                if n >= 0:
                    for q in range(4):
                        c = children[n, q]
                        if c >= 0:
                            dx, dy = _child_step(s, q, qx, qy)
                            if dx < -1 or dx > 1 or dy < -1 or dy > 1:
                                if nsrc[c] > 0:
                                    out2[n2] = c
                                    n2 += 1
            n4 = ptr4[t]
            for s in range(9):
                if s != 4:
                    n = col[a, s]
                    if n >= 0:
                        if is_leaf[n] and nsrc[n] > 0:
                            if not _touch(level, ix, iy, n, b):
                                out4[n4] = n
                                n4 += 1
            for m in range(COARSE_MAX):
                n = coarse[a, m]
                if n >= 0:
                    if not _touch(level, ix, iy, n, b):
                        out4[n4] = n
                        n4 += 1


@ti.kernel
def list_3_rows(
    rows: i32_1d,
    leaves: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    children: i32_2d,
    skip: i32_1d,
    col: i32_2d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    fill: ti.i32,
    ptr: i64_1d,
    cnt: i32_1d,
    out: i32_1d,
):
    """List 3 of each leaf b = leaves[rows[r]]: by pre-order walks of the subtrees of b's
    non-leaf colleagues, the children apart from b of the boxes that touch b. ``rows`` are
    positions t in ``leaves``: the counting pass takes all rows, the filling pass those with a
    non-empty list."""
    for r in range(rows.shape[0]):
        t = rows[r]
        b = leaves[t]
        n = 0
        for s in range(9):
            if s != 4:
                root = col[b, s]
                if root >= 0:
                    if is_leaf[root] == 0:
                        i = root
                        end = skip[root]
                        while i < end:
                            if _touch(level, ix, iy, i, b):
                                if is_leaf[i]:
                                    i = skip[i]
                                else:
                                    for q in range(4):
                                        c = children[i, q]
                                        if c >= 0:
                                            if nsrc[c] > 0 and _touch(level, ix, iy, c, b) == 0:
                                                if fill:
                                                    out[ptr[t] + n] = c
                                                n += 1
                                    i += 1
                            else:
                                i = skip[i]
        if not fill:
            cnt[t] = n


@ti.kernel
def colleagues(
    ids: i32_1d,
    lo: ti.i32,
    hi: ti.i32,
    parent: i32_1d,
    children: i32_2d,
    ix: i64_1d,
    iy: i64_1d,
    col: i32_2d,
):
    """Rows of ``col`` for the boxes ids[lo:hi] (one level), from their parents' rows."""
    for t in range(hi - lo):
        b = ids[lo + t]
        a = parent[b]
        for s in range(9):
            col[b, s] = -1
        if a < 0:
            col[b, 4] = b
        else:
            for s in range(9):
                n = col[a, s]
                if n >= 0:
                    for q in range(4):
                        c = children[n, q]
                        if c >= 0:
                            dx = ti.cast(ix[c] - ix[b], ti.i32)
                            dy = ti.cast(iy[c] - iy[b], ti.i32)
                            if -1 <= dx <= 1 and -1 <= dy <= 1:
                                col[b, (dx + 1) * 3 + dy + 1] = c


@ti.kernel
def lists_24(
    boxes: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    parent: i32_1d,
    children: i32_2d,
    col: i32_2d,
    is_leaf: i32_1d,
    nsrc: i32_1d,
    fill: ti.i32,
    ptr2: i64_1d,
    ptr4: i64_1d,
    cnt2: i32_1d,
    cnt4: i32_1d,
    out2: i32_1d,
    out4: i32_1d,
):
    """Lists 2 and 4 of each box in ``boxes``; rows are indexed by position t in ``boxes``."""
    for t in range(boxes.shape[0]):
        b = boxes[t]
        p = parent[b]
        n2 = 0
        n4 = 0
        if p >= 0:
            for s in range(9):
                n = col[p, s]
                if n >= 0:
                    # a colleague of parent(b): its children apart from b are list 2
                    for q in range(4):
                        c = children[n, q]
                        if c >= 0:
                            dx = ti.abs(ix[c] - ix[b])
                            dy = ti.abs(iy[c] - iy[b])
                            if nsrc[c] > 0 and (dx > 1 or dy > 1):
                                if fill:
                                    out2[ptr2[t] + n2] = c
                                n2 += 1
            # list 4: leaf colleagues of parent(b) and of its ancestors that touch parent(b)
            # but not b
            a = p
            while a >= 0:
                for s in range(9):
                    if s != 4:
                        n = col[a, s]
                        if n >= 0:
                            if is_leaf[n] and nsrc[n] > 0:
                                if _touch(level, ix, iy, n, p) and not _touch(level, ix, iy, n, b):
                                    if fill:
                                        out4[ptr4[t] + n4] = n
                                    n4 += 1
                a = parent[a]
        cnt2[t] = n2
        cnt4[t] = n4
