"""Taichi kernels of the tree's leaf adjacency from colleague rows (no walk from the root).

The colleague row of a box b (s = (dx + 1) * 3 + dy + 1) holds the box at b's level offset
by (dx, dy) from b, or -1 (slot 4 is b itself); the colleagues of b's children are children
of b's colleagues, so :func:`adjacency_level` works level by level from the parents: for
each non-leaf box a, the children of a's colleagues on a 6 x 6 grid give the colleague rows
of a's children by slot arithmetic, and the leaves touching each leaf child c of a are,
exactly:

* c's same-level colleagues that are leaves;
* the coarser leaves touching c: a leaf colleague of a touching c (decided by slot and
  quadrant alone), or one of the leaves coarser than a that touch a (a's ``coarse`` row)
  that touches c;
* the finer leaves touching c: they lie inside c's non-leaf colleagues, found by pruned
  pre-order walks of those subtrees only.

These "sources" (at most 8: each holds one of c's 8 same-level neighbour cells) are disjoint
pre-order ranges, so visiting them in ascending box id gives the row in ascending box id,
exactly the rows of :func:`fmnbench.kernels.tree.adjacent_leaves` (the walk from the root).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .lists import COARSE_MAX
from .tree import MAX_LEVEL
from .types import i32_1d, i32_2d, i64_1d


def _touches(s: int, q: int) -> bool:
    """Whether the colleague in slot s != 4 of a box touches the box's child q (plain Python,
    for ``ti.static``)."""
    sx, sy = s // 3 - 1, s % 3 - 1
    qx, qy = q & 1, q >> 1
    return s != 4 and sx in (0, 2 * qx - 1) and sy in (0, 2 * qy - 1)


#: The 8 neighbour cells (dx, dy) of a box; a sorting network for 8 values (19 exchanges).
_CELLS = tuple((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)
_SORT8 = ((0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7), (0, 1), (2, 3),
          (4, 5), (6, 7), (2, 4), (3, 5), (1, 4), (3, 6), (1, 2), (3, 4), (5, 6))
_BIG = 2**31 - 1


#: The cells of the 6 x 6 grid (see :func:`adjacency_level`) that the children of the
#: colleague in slot s fill and the kernel reads (1..4 on both axes): (q, gx, gy) per child q.
#: A table, so that the unrolled loop's transform visits no index arithmetic.
_CHILD_CELLS = tuple(
    tuple((q, gx, gy) for q in range(4)
          for gx, gy in [(2 * (s // 3) + (q & 1), 2 * (s % 3) + (q >> 1))]
          if 1 <= gx <= 4 and 1 <= gy <= 4)
    for s in range(9))

#: The grid's start: no box in any cell.
_NO_BOXES_6X6 = [[-1] * 6 for _ in range(6)]

#: Bit q of ``_TOUCH_MASK[s]``: whether the colleague in slot s touches child q.
_TOUCH_MASK = tuple(sum(1 << q for q in range(4) if _touches(s, q)) for s in range(9))


@ti.func
def _leaf(leafbits: ti.template(), b: ti.i32) -> ti.i32:
    # Bit b of the packed leaf flags (a small array that stays in cache, unlike ``skip``).
    return (leafbits[b >> 5] >> (b & 31)) & 1


@ti.func
def _touch_extent(level: ti.template(), ix: ti.template(), iy: ti.template(), i: ti.i32,
                  x0: ti.i64, x1: ti.i64, y0: ti.i64, y1: ti.i64) -> ti.i32:
    # Box i touches the closed square [x0, x1] x [y0, y1] (level-30 units): ``_touch``.
    si = MAX_LEVEL - level[i]
    return int((ix[i] << si) <= x1 and x0 <= ((ix[i] + 1) << si)
               and (iy[i] << si) <= y1 and y0 <= ((iy[i] + 1) << si))


@ti.kernel
def adjacency_level(
    lo: ti.i32,
    hi: ti.i32,
    serial: ti.i32,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    children: i32_2d,
    skip: i32_1d,
    leafbits: i32_1d,
    row: i32_1d,
    col: i32_2d,
    coarse: i32_2d,
    cap: ti.i32,
    counts: i32_1d,
    slots: i32_1d,
):
    """For the non-leaf boxes a of table rows lo..hi-1, whose rows are set: the rows of
    their non-leaf children, and the touching leaves of their leaf children.

    The tables have a row per non-leaf box, the boxes by level (parents first; the root in
    row 0), ``row[b]`` the row of box b:
    ``col[r]``, the box's colleague row; ``coarse[r]``, the leaves coarser than the box that
    touch it (-1 padded, at most 8: each holds one of its neighbour cells). A leaf c, the
    ``row[c]``-th leaf, gets ``counts[c]``, the number of leaves touching it, and the first
    ``cap`` of them, in ascending box id, at ``slots[cap row[c]:]``.

    With ``serial`` 0, rows lo..hi-1 are one level, run in parallel; with ``serial`` 1 they may
    span several levels, run in order on one thread so that small levels share one launch.
    ``serial`` is a runtime flag, not a template, so one compiled kernel serves both (each
    instance costs a process its front-end transform and its JIT)."""
    for w in range(ti.select(serial != 0, 1, hi - lo)):  # one item, or one per row
        for t in range(ti.select(serial != 0, 0, w), ti.select(serial != 0, hi - lo, w + 1)):
            ra = lo + t  # box a's row
            # the children of a's colleagues on a 6 x 6 grid of a's children's level (a's own
            # children at 2..3; only the cells 1..4 next to those are set and read), and which
            # colleagues are leaves
            g = ti.Matrix(_NO_BOXES_6X6, ti.i32)
            leafcol = ti.Vector.zero(ti.i32, 9)
            for s in ti.static(range(9)):
                n = col[ra, s]
                if n >= 0:
                    if _leaf(leafbits, n):
                        leafcol[s] = 1
                    else:
                        for q, gx, gy in ti.static(_CHILD_CELLS[s]):
                            g[gx, gy] = children[n, q]
            for q in range(4):  # a runtime loop: one copy of the body, not four
                qx = q & 1
                qy = q >> 1
                c = g[2 + qx, 2 + qy]
                if c >= 0:
                    sc = MAX_LEVEL - level[c]
                    x0 = ix[c] << sc
                    x1 = (ix[c] + 1) << sc
                    y0 = iy[c] << sc
                    y1 = (iy[c] + 1) << sc
                    rc = row[c]
                    if _leaf(leafbits, c) == 0:  # not a leaf: its rows
                        for dx in ti.static(range(3)):
                            for dy in ti.static(range(3)):
                                col[rc, dx * 3 + dy] = g[1 + qx + dx, 1 + qy + dy]
                        k = 0
                        for s in ti.static(range(9)):
                            if (ti.static(_TOUCH_MASK[s]) >> q) & 1:
                                if leafcol[s]:
                                    coarse[rc, k] = col[ra, s]
                                    k += 1
                        for m in range(COARSE_MAX):
                            n = coarse[ra, m]
                            if n < 0:
                                break
                            if _touch_extent(level, ix, iy, n, x0, x1, y0, y1):
                                coarse[rc, k] = n
                                k += 1
                        while k < COARSE_MAX:
                            coarse[rc, k] = -1
                            k += 1
                    else:  # a leaf: its row
                        # one source per neighbour cell of c (a same-level box, or the coarser
                        # leaf holding the cell, or none: BIG), sorted; equal ones are one
                        src = ti.Vector.zero(ti.i32, 8)
                        for k in ti.static(range(8)):
                            # neighbour cell k of c: its place on the 6 x 6 grid
                            dx, dy = ti.static(_CELLS[k])
                            gx = 2 + qx + dx
                            gy = 2 + qy + dy
                            sl = (gx // 2) * 3 + gy // 2  # the slot of the colleague holding it
                            src[k] = g[gx, gy]
                            if sl != 4:
                                if leafcol[sl]:
                                    src[k] = col[ra, sl]
                            if src[k] < 0:
                                src[k] = _BIG
                        if coarse[ra, 0] >= 0:  # leaves coarser than a: in cells still free
                            for m in range(COARSE_MAX):
                                n = coarse[ra, m]
                                if n < 0:
                                    break
                                if _touch_extent(level, ix, iy, n, x0, x1, y0, y1):
                                    done = 0
                                    for k in ti.static(range(8)):
                                        if done == 0 and src[k] == _BIG:
                                            src[k] = n
                                            done = 1
                        for u, v in ti.static(_SORT8):
                            src[u], src[v] = ti.min(src[u], src[v]), ti.max(src[u], src[v])
                        base = ti.cast(rc, ti.i64) * cap
                        cnt = 0
                        prev = -1
                        for k in range(8):
                            n = src[k]
                            if n == _BIG:
                                break
                            if n != prev:
                                prev = n
                                if _leaf(leafbits, n):
                                    if cnt < cap:
                                        slots[base + cnt] = n
                                    cnt += 1
                                else:  # the leaves touching c in n's subtree, in pre-order
                                    i = n + 1
                                    end = skip[n]
                                    while i < end:
                                        if _touch_extent(level, ix, iy, i, x0, x1, y0, y1):
                                            if _leaf(leafbits, i):
                                                if cnt < cap:
                                                    slots[base + cnt] = i
                                                cnt += 1
                                            i += 1
                                        else:
                                            i = skip[i]
                        counts[c] = cnt


@ti.kernel
def compact_rows(leaves: i32_1d, slots: i32_1d, cap: ti.i32, counts: i32_1d, ptr: i64_1d,
                 out: i32_1d):
    """The fixed row ``slots[cap t:]`` of leaf b = leaves[t] (its ``counts[b]`` entries, when
    they fit) to ``out[ptr[b]:]``."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        n = counts[b]
        if n <= cap:
            base = ti.cast(t, ti.i64) * cap
            for k in range(n):
                out[ptr[b] + k] = slots[base + k]
