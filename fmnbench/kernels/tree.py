"""Taichi kernels of the adaptive quad-tree: Morton keys, level splitting, adjacency.

Boxes are addressed by their level ``l`` and integer coordinates ``(ix, iy)`` on the dyadic
grid of that level; a point's 60-bit Morton key interleaves its level-30 cell coordinates, so
the points of any box are one contiguous run of the key-sorted points. Adjacency tests run on
exact integers (level-30 cell units), which is the 1e-4 tolerance rule made exact for dyadic
boxes.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import taichi as ti

from .types import f64_2d, i32_1d, i32_2d, i64_1d, i64_2d, u64_1d

MAX_LEVEL = 30


@ti.func
def _spread_bits(v: ti.u64) -> ti.u64:
    # Insert a zero bit between each of the low 32 bits of v.
    x = v & ti.u64(0x00000000FFFFFFFF)
    x = (x | (x << ti.u64(16))) & ti.u64(0x0000FFFF0000FFFF)
    x = (x | (x << ti.u64(8))) & ti.u64(0x00FF00FF00FF00FF)
    x = (x | (x << ti.u64(4))) & ti.u64(0x0F0F0F0F0F0F0F0F)
    x = (x | (x << ti.u64(2))) & ti.u64(0x3333333333333333)
    x = (x | (x << ti.u64(1))) & ti.u64(0x5555555555555555)
    return x


@ti.func
def _cell(t: ti.f64) -> ti.u64:
    # ceil(t * 2^30) - 1, clamped: a point exactly on a split line goes to the lower/left cell.
    n = ti.static(float(1 << MAX_LEVEL))
    c = ti.ceil(t * n) - 1.0
    c = ti.max(0.0, ti.min(c, n - 1.0))
    return ti.cast(c, ti.u64)


@ti.kernel
def morton_keys(pts: f64_2d, lox: ti.f64, loy: ti.f64, padx: ti.f64, pady: ti.f64,
                side: ti.f64, keys: u64_1d):
    """Keys of points in the root square of ``side`` whose lower-left corner lies ``pad`` below
    the bounding box corner ``lo``. Computed from ``p - lo`` only, so an exact translation of
    all points (and of ``lo``) gives the same keys."""
    for i in range(pts.shape[0]):
        cx = _cell(((pts[i, 0] - lox) + padx) / side)
        cy = _cell(((pts[i, 1] - loy) + pady) / side)
        keys[i] = _spread_bits(cx) | (_spread_bits(cy) << ti.u64(1))


@ti.func
def _lower_bound(keys: ti.template(), lo: ti.i32, hi: ti.i32, target: ti.u64) -> ti.i32:
    l, h = lo, hi
    while l < h:
        m = (l + h) // 2
        if keys[m] < target:
            l = m + 1
        else:
            h = m
    return l


@ti.kernel
def split_level(
    vkeys: u64_1d,
    ekeys: u64_1d,
    prefix: u64_1d,
    vrange: i32_2d,
    erange: i32_2d,
    level: ti.i32,
    threshold: i32_1d,
    vbounds: i32_2d,
    ebounds: i32_2d,
    split: i32_1d,
):
    """For each box of one level: split or not (above ``threshold[b]`` vertices or extra
    points: the leaf size, or the split hysteresis of :func:`fmnbench.tree.stable_quadtree`);
    if split, the child ranges by quadrant.

    ``vbounds[b, q]`` is the first key-sorted vertex of quadrant q (q = xbit + 2*ybit) and
    ``vbounds[b, 4]`` the end of the box's range; likewise ``ebounds`` for extra points.
    ``split[b]``: the number of non-empty children of a box that splits (>= 1), else 0.
    """
    for b in range(prefix.shape[0]):
        nv = vrange[b, 1] - vrange[b, 0]
        ne = erange[b, 1] - erange[b, 0]
        s = 0
        if (nv > threshold[b] or ne > threshold[b]) and level < MAX_LEVEL:
            shift = ti.u64(2 * (MAX_LEVEL - level - 1))
            for q in ti.static(range(4)):
                target = (prefix[b] * ti.u64(4) + ti.u64(q)) << shift
                vbounds[b, q] = _lower_bound(vkeys, vrange[b, 0], vrange[b, 1], target)
                ebounds[b, q] = _lower_bound(ekeys, erange[b, 0], erange[b, 1], target)
            vbounds[b, 4] = vrange[b, 1]
            ebounds[b, 4] = erange[b, 1]
            for q in ti.static(range(4)):
                if vbounds[b, q + 1] > vbounds[b, q] or ebounds[b, q + 1] > ebounds[b, q]:
                    s += 1
        split[b] = s


@ti.kernel
def split_top(vkeys: u64_1d, ekeys: u64_1d, leaf_size: ti.i32, max_boxes: ti.i32, cap: ti.i32,
              prefix: u64_1d, bix: i64_1d, biy: i64_1d, parent: i64_1d, vrange: i32_2d,
              erange: i32_2d, child: i64_2d, level_start: i32_1d) -> ti.i32:
    """The top levels of the split on one thread in one launch: what :func:`split_level` and
    :func:`emit_children` give level by level with a uniform ``leaf_size``, for the levels
    that hold at most ``max_boxes`` boxes while the rows stay within ``cap``.

    Row 0 (the root) is set by the caller; rows are boxes in breadth-first order (global
    ids), ``child[b, q]`` the row of b's child q or -1 for every processed box, and the boxes
    of level l are rows ``level_start[l]:level_start[l + 1]``. Returns the number of levels
    processed: their children (the next level, possibly empty) are rows
    ``level_start[L]:level_start[L + 1]``."""
    ti.loop_config(serialize=True)
    done = 0
    for _ in range(1):
        lo = 0
        hi = 1
        n = 1
        lev = 0
        level_start[0] = 0
        while hi > lo and hi - lo <= max_boxes and n + 4 * (hi - lo) <= cap:
            for b in range(lo, hi):
                for q in range(4):  # run-time loops here: one inlined _lower_bound pair
                    child[b, q] = -1
                nv = vrange[b, 1] - vrange[b, 0]
                ne = erange[b, 1] - erange[b, 0]
                if (nv > leaf_size or ne > leaf_size) and lev < MAX_LEVEL:
                    shift = ti.u64(2 * (MAX_LEVEL - lev - 1))
                    vb = ti.Vector([0, 0, 0, 0, 0], dt=ti.i32)
                    eb = ti.Vector([0, 0, 0, 0, 0], dt=ti.i32)
                    for q in range(4):
                        target = (prefix[b] * ti.u64(4) + ti.u64(q)) << shift
                        vb[q] = _lower_bound(vkeys, vrange[b, 0], vrange[b, 1], target)
                        eb[q] = _lower_bound(ekeys, erange[b, 0], erange[b, 1], target)
                    vb[4] = vrange[b, 1]
                    eb[4] = erange[b, 1]
                    for q in range(4):
                        if vb[q + 1] > vb[q] or eb[q + 1] > eb[q]:
                            child[b, q] = n
                            prefix[n] = prefix[b] * ti.u64(4) + ti.u64(q)
                            bix[n] = 2 * bix[b] + (q & 1)
                            biy[n] = 2 * biy[b] + (q >> 1)
                            parent[n] = b
                            vrange[n, 0] = vb[q]
                            vrange[n, 1] = vb[q + 1]
                            erange[n, 0] = eb[q]
                            erange[n, 1] = eb[q + 1]
                            n += 1
            lev += 1
            level_start[lev] = hi
            level_start[lev + 1] = n
            lo = hi
            hi = n
        done = lev
    return done


@ti.kernel
def emit_children(
    split: i32_1d,
    first: i64_1d,
    vbounds: i32_2d,
    ebounds: i32_2d,
    prefix: u64_1d,
    ix: i64_1d,
    iy: i64_1d,
    parent_base: ti.i64,
    id_base: ti.i64,
    child_id: i64_2d,
    c_prefix: u64_1d,
    c_ix: i64_1d,
    c_iy: i64_1d,
    c_parent: i64_1d,
    c_vrange: i32_2d,
    c_erange: i32_2d,
):
    """The next level's boxes from :func:`split_level`'s output: box b's non-empty children,
    in quadrant order, go to rows ``first[b]`` on (``first``: exclusive prefix sum of
    ``split``) with their key prefix, cell, parent ``parent_base + b`` and point ranges;
    ``child_id[b, q]`` gets ``id_base`` + the child's row, or -1."""
    for b in range(split.shape[0]):
        k = first[b]
        for q in ti.static(range(4)):
            child_id[b, q] = -1
            if split[b] > 0:
                if vbounds[b, q + 1] > vbounds[b, q] or ebounds[b, q + 1] > ebounds[b, q]:
                    child_id[b, q] = id_base + k
                    c_prefix[k] = prefix[b] * ti.u64(4) + ti.u64(q)
                    c_ix[k] = 2 * ix[b] + (q & 1)
                    c_iy[k] = 2 * iy[b] + (q >> 1)
                    c_parent[k] = parent_base + b
                    c_vrange[k, 0] = vbounds[b, q]
                    c_vrange[k, 1] = vbounds[b, q + 1]
                    c_erange[k, 0] = ebounds[b, q]
                    c_erange[k, 1] = ebounds[b, q + 1]
                    k += 1


@ti.kernel
def preorder_boxes(order: i64_1d, rank: i64_1d, level_bfs: i32_1d, ix_bfs: i64_1d,
                   iy_bfs: i64_1d, parent_bfs: i64_1d, children_bfs: i64_2d, vrange: i32_2d,
                   erange: i32_2d, level: i32_1d, ix: i64_1d, iy: i64_1d, parent: i32_1d,
                   children: i32_2d, vstart: i32_1d, vend: i32_1d, estart: i32_1d,
                   eend: i32_1d, skip: i32_1d):
    """The breadth-first boxes renumbered in pre-order (``order[i]``: the breadth-first id
    of pre-order box i): every per-box array gathered, parent and child ids mapped through
    ``rank`` (the inverse of ``order``), and ``skip[i]`` = i + the size of i's subtree."""
    for i in range(order.shape[0]):
        rank[order[i]] = i
    for i in range(order.shape[0]):
        o = order[i]
        level[i] = level_bfs[o]
        ix[i] = ix_bfs[o]
        iy[i] = iy_bfs[o]
        p = parent_bfs[o]
        parent[i] = -1
        if p >= 0:
            parent[i] = ti.cast(rank[p], ti.i32)
        for q in ti.static(range(4)):
            c = children_bfs[o, q]
            children[i, q] = -1
            if c >= 0:
                children[i, q] = ti.cast(rank[c], ti.i32)
        vstart[i] = vrange[o, 0]
        vend[i] = vrange[o, 1]
        estart[i] = erange[o, 0]
        eend[i] = erange[o, 1]
        skip[i] = 1
    # subtree sizes: in reverse pre-order every child comes before its parent
    ti.loop_config(serialize=True)
    for k in range(order.shape[0] - 1):
        i = order.shape[0] - 1 - k
        skip[parent[i]] += skip[i]
    for i in range(order.shape[0]):
        skip[i] += i


@ti.func
def _touch(
    level: ti.template(), ix: ti.template(), iy: ti.template(), a: ti.i32, b: ti.i32
) -> ti.i32:
    # Closed squares touch (corners included), exact on the level-30 integer grid.
    sa = MAX_LEVEL - level[a]
    sb = MAX_LEVEL - level[b]
    ax0 = ix[a] << sa
    ax1 = (ix[a] + 1) << sa
    ay0 = iy[a] << sa
    ay1 = (iy[a] + 1) << sa
    bx0 = ix[b] << sb
    bx1 = (ix[b] + 1) << sb
    by0 = iy[b] << sb
    by1 = (iy[b] + 1) << sb
    return int(ax0 <= bx1 and bx0 <= ax1 and ay0 <= by1 and by0 <= ay1)


@ti.kernel
def adjacent_leaves(
    leaf_ids: i32_1d,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    is_leaf: i32_1d,
    skip: i32_1d,
    ptr: i64_1d,
    fill: ti.i32,
    cap: ti.i32,
    counts: i32_1d,
    out: i32_1d,
):
    """Leaves touching each given leaf (itself excluded), by a stackless pre-order walk.

    ``counts[t]`` gets the number of neighbours; with ``fill != 0`` the first ``cap`` of them
    go to ``out[ptr[t]:]`` in ascending box order (pre-order ids), which keeps the lists
    deterministic. Two passes (count, then fill with ``cap`` = the count) build a CSR; one
    pass into fixed-size rows (``ptr[t] = cap t``) does when no leaf has more than ``cap``.
    """
    nboxes = level.shape[0]
    for t in range(leaf_ids.shape[0]):
        b = leaf_ids[t]
        i = 0
        cnt = 0
        while i < nboxes:
            if _touch(level, ix, iy, i, b):
                if is_leaf[i]:
                    if i != b:
                        if fill and cnt < cap:
                            out[ptr[t] + cnt] = i
                        cnt += 1
                    i = skip[i]
                else:
                    i += 1
            else:
                i = skip[i]
        counts[t] = cnt


@ti.func
def _gallop(keys: ti.template(), n: ti.i32, guess: ti.i32, target: ti.u64) -> ti.i32:
    # The first index with keys[i] >= target (or n), searched outwards from ``guess``: a few
    # steps when the answer lies near it.
    g = ti.max(0, ti.min(guess, n))
    lo, hi = 0, n
    step = 1
    if g < n and keys[g] < target:
        lo = g + 1
        while True:
            p = lo + step - 1
            if p >= n:
                break
            if keys[p] < target:
                lo = p + 1
                step *= 2
            else:
                hi = p
                break
    else:
        hi = g
        while True:
            p = hi - step
            if p < 0:
                break
            if keys[p] >= target:
                hi = p
                step *= 2
            else:
                lo = p + 1
                break
    return _lower_bound(keys, lo, hi, target)


@ti.kernel
def box_bounds(
    vkeys: u64_1d,
    ekeys: u64_1d,
    nv: ti.i32,
    ne: ti.i32,
    level: i32_1d,
    ix: i64_1d,
    iy: i64_1d,
    vguess: i32_1d,
    vguess_end: i32_1d,
    eguess: i32_1d,
    eguess_end: i32_1d,
    threshold: i32_1d,
    start: u64_1d,
    vbounds: i32_2d,
    ebounds: i32_2d,
):
    """For each box ``(level, ix, iy)``: its first level-30 key ``start[b]`` and, in the
    sorted keys, the start ``vbounds[b, 0]`` and end ``vbounds[b, 4]`` of its points (likewise
    ``ebounds``), searched outwards from the guesses (the box's range in an earlier sorting
    of nearly the same keys); for a box that splits (as in :func:`split_level`) also where
    its quadrants q = 1..3 begin, ``vbounds[b, q]`` (other boxes' are left unset)."""
    for b in range(level.shape[0]):
        sh = ti.u64(MAX_LEVEL - level[b])
        s = _spread_bits(ti.cast(ix[b], ti.u64) << sh) | (
            _spread_bits(ti.cast(iy[b], ti.u64) << sh) << ti.u64(1))
        width = ti.u64(1) << (ti.u64(2) * sh)
        start[b] = s
        v0 = _gallop(vkeys, nv, vguess[b], s)
        v4 = _gallop(vkeys, nv, vguess_end[b], s + width)
        e0 = _gallop(ekeys, ne, eguess[b], s)
        e4 = _gallop(ekeys, ne, eguess_end[b], s + width)
        vbounds[b, 0] = v0
        vbounds[b, 4] = v4
        ebounds[b, 0] = e0
        ebounds[b, 4] = e4
        if (v4 - v0 > threshold[b] or e4 - e0 > threshold[b]) and level[b] < MAX_LEVEL:
            quarter = width >> ti.u64(2)
            for q in ti.static(range(1, 4)):
                vbounds[b, q] = _lower_bound(vkeys, v0, v4, s + ti.u64(q) * quarter)
                ebounds[b, q] = _lower_bound(ekeys, e0, e4, s + ti.u64(q) * quarter)
