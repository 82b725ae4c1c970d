"""Taichi kernels of the FMN rules: closest pairs of adjacent leaves, the nearest other vertex
of isolated vertices (a pruned stackless walk of the quad-tree), and the assembly of sorted
edge rows with the leaf cliques generated in place.

Vertices are addressed by their position in the Morton-sorted order (``sorted_pts``);
``vertex_order`` maps positions back to input ids. Ties in distance go to the pair with the
smaller (min id, max id), so results do not depend on thread scheduling. The searches start
with no pair (index -1, distance +inf) and the first candidate always replaces it, so an
overflowing or NaN distance can never leave an index at -1.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from ..core.graph import Kind
from .types import f64_1d, f64_2d, i8_1d, i32_1d, i32_2d, i64_1d, i64_2d

#: Vertices whose leaf mates :func:`merge_rows` touches ahead of merging their rows.
PREFETCH = 16

#: Kind code of the leaf-clique edges, a compile-time constant of :func:`merge_rows`.
_CLIQUE = int(Kind.CLIQUE)


@ti.func
def _better(d: ti.f64, lo: ti.i64, hi: ti.i64, bd: ti.f64, blo: ti.i64, bhi: ti.i64) -> ti.i32:
    # blo < 0: no pair yet, any candidate is better.
    return int(blo < 0 or d < bd or (d == bd and (lo < blo or (lo == blo and hi < bhi))))


@ti.func
def _closer(sorted_pts: ti.template(), vertex_order: ti.template(), x: ti.f64, y: ti.f64,
            u: ti.i64, j: ti.i32, bd: ti.f64, blo: ti.i64, bhi: ti.i64, best: ti.i64):
    """The best pair so far ``(bd, blo, bhi)`` and its other vertex ``best``, updated with the
    pair of vertex u (at x, y) and the vertex at sorted position j."""
    dx = sorted_pts[j, 0] - x
    dy = sorted_pts[j, 1] - y
    d = dx * dx + dy * dy
    uj = vertex_order[j]
    lo, hi = ti.min(u, uj), ti.max(u, uj)
    if _better(d, lo, hi, bd, blo, bhi):
        bd, blo, bhi, best = d, lo, hi, uj
    return bd, blo, bhi, best


@ti.kernel
def closest_pairs(
    pairs: i32_2d,
    vstart: i32_1d,
    vend: i32_1d,
    sorted_pts: f64_2d,
    vertex_order: i64_1d,
    out: i64_2d,
):
    """For each pair of boxes (a, b), the closest pair (u in a, v in b); ties in distance go
    to the smallest (min id, max id).

    The search first finds the smallest distance, with its first pair and how many pairs
    reach it, in a loop without branches on the candidates (no ids looked up: 1.5x faster
    than testing the tie rule wherever a candidate is not farther); only a pair of boxes
    whose smallest distance is met more than once (ties: lattices, duplicates) walks its
    candidates again with the tie rule (:func:`_better`). The result is that full search's.
    (Pruning rows by their gap to the other box's bounding box costs more in branches than
    it saves at a leaf size of 10.)"""
    for t in range(pairs.shape[0]):
        a, b = pairs[t, 0], pairs[t, 1]
        j0, j1 = vstart[b], vend[b]
        i0, i1 = vstart[a], vend[a]
        # two rows of a at a time, each with its own minimum (two independent chains of
        # selects); a missing second row is NaN, which is never closer nor equal
        bd0, bd1 = ti.f64(ti.math.inf), ti.f64(ti.math.inf)
        bi0, bj0, bi1, bj1 = i0, j0, i0, j0
        h0, h1 = 0, 0  # candidates at distance bd0, bd1
        for k in range((i1 - i0 + 1) // 2):
            i = i0 + 2 * k
            x0, y0 = sorted_pts[i, 0], sorted_pts[i, 1]
            x1, y1 = ti.f64(ti.math.nan), ti.f64(ti.math.nan)
            if i + 1 < i1:
                x1, y1 = sorted_pts[i + 1, 0], sorted_pts[i + 1, 1]
            for j in range(j0, j1):
                xj, yj = sorted_pts[j, 0], sorted_pts[j, 1]
                dx0, dy0 = xj - x0, yj - y0
                dx1, dy1 = xj - x1, yj - y1
                d0 = dx0 * dx0 + dy0 * dy0
                d1 = dx1 * dx1 + dy1 * dy1
                c0, c1 = d0 < bd0, d1 < bd1
                h0 = ti.select(c0, 1, h0 + ti.cast(d0 == bd0, ti.i32))
                h1 = ti.select(c1, 1, h1 + ti.cast(d1 == bd1, ti.i32))
                bi0, bj0, bd0 = ti.select(c0, i, bi0), ti.select(c0, j, bj0), ti.select(c0, d0, bd0)
                bi1 = ti.select(c1, i + 1, bi1)
                bj1, bd1 = ti.select(c1, j, bj1), ti.select(c1, d1, bd1)
        # the two rows' minima: the smaller (a lone candidate is the one with a hit)
        first = bd0 < bd1 or (bd0 == bd1 and h0 > 0)
        bd = ti.min(bd0, bd1)
        hits = ti.select(bd0 == bd, h0, 0) + ti.select(bd1 == bd, h1, 0)
        bi, bj = ti.select(first, bi0, bi1), ti.select(first, bj0, bj1)
        blo = ti.min(vertex_order[bi], vertex_order[bj])
        bhi = ti.max(vertex_order[bi], vertex_order[bj])
        if hits != 1:  # ties, or no finite distance: the tie rule over every candidate
            bd = ti.f64(ti.math.inf)
            blo = ti.i64(-1)
            bhi = ti.i64(-1)
            for i in range(i0, i1):
                xi, yi = sorted_pts[i, 0], sorted_pts[i, 1]
                ui = vertex_order[i]
                for j in range(j0, j1):
                    dx = sorted_pts[j, 0] - xi
                    dy = sorted_pts[j, 1] - yi
                    d = dx * dx + dy * dy
                    if d <= bd or blo < 0:
                        uj = vertex_order[j]
                        lo, hi = ti.min(ui, uj), ti.max(ui, uj)
                        if _better(d, lo, hi, bd, blo, bhi):
                            bd, blo, bhi = d, lo, hi
        out[t, 0] = blo
        out[t, 1] = bhi


@ti.kernel
def nearest_vertex(
    query_pos: i32_1d,
    sorted_pts: f64_2d,
    vertex_order: i64_1d,
    centers: f64_2d,
    sides: f64_1d,
    vstart: i32_1d,
    vend: i32_1d,
    is_leaf: i32_1d,
    skip: i32_1d,
    out: i64_1d,
):
    """Nearest other vertex of each queried vertex (given by sorted position).

    A stackless pre-order walk that skips boxes holding no vertex or lying farther than the
    best distance so far; the vertex's Morton neighbours seed the bound.
    """
    nboxes = sides.shape[0]
    nv = sorted_pts.shape[0]
    for t in range(query_pos.shape[0]):
        p = query_pos[t]
        qx, qy = sorted_pts[p, 0], sorted_pts[p, 1]
        uq = vertex_order[p]
        bd = ti.f64(ti.math.inf)
        blo = ti.i64(-1)
        bhi = ti.i64(-1)
        best = ti.i64(-1)
        for off in ti.static((-1, 1)):
            j = p + off
            if 0 <= j < nv:
                bd, blo, bhi, best = _closer(sorted_pts, vertex_order, qx, qy, uq, j, bd, blo,
                                             bhi, best)
        i = 0
        while i < nboxes:
            h = sides[i] * 0.5
            gx = ti.max(ti.abs(qx - centers[i, 0]) - h, 0.0)
            gy = ti.max(ti.abs(qy - centers[i, 1]) - h, 0.0)
            if vend[i] == vstart[i] or gx * gx + gy * gy > bd:
                i = skip[i]
            elif is_leaf[i]:
                for j in range(vstart[i], vend[i]):
                    if j != p:
                        bd, blo, bhi, best = _closer(sorted_pts, vertex_order, qx, qy, uq, j, bd,
                                                     blo, bhi, best)
                i = skip[i]
            else:
                i += 1
        out[t] = best


@ti.kernel
def leaf_rows(
    leaves: i32_1d,
    vstart: i32_1d,
    vend: i32_1d,
    vertex_order: i64_1d,
    ext_ptr: i64_1d,
    cliques: ti.i32,
    ids_sorted: i64_1d,
    rows: i32_2d,
):
    """Pass 1 of the row assembly, one leaf per item: the leaf's vertex ids sorted ascending
    into ``ids_sorted[vstart:vend]`` (insertion sort of the leaf's own range), and for each
    vertex u, ``rows[u] = (length of u's row, start, end of u's leaf mates with larger ids in
    ids_sorted, 0)``: the row holds those mates (when ``cliques``; else the range is empty)
    and u's bucket of other edges. One 16-byte record per vertex keeps pass 2's reads
    sequential."""
    for t in range(leaves.shape[0]):
        b = leaves[t]
        s0, s1 = vstart[b], vend[b]
        for i in range(s0, s1):
            v = vertex_order[i]
            j = i - 1
            while j >= s0 and ids_sorted[j] > v:
                ids_sorted[j + 1] = ids_sorted[j]
                j -= 1
            ids_sorted[j + 1] = v
        for i in range(s0, s1):
            u = ids_sorted[i]
            c = ti.cast(ext_ptr[u + 1] - ext_ptr[u], ti.i32)
            end = i + 1
            if cliques:
                end = s1
            rows[u, 0] = c + end - i - 1
            rows[u, 1] = i + 1
            rows[u, 2] = end
            rows[u, 3] = 0


@ti.kernel
def merge_rows(
    rows: i32_2d,
    ids_sorted: i64_1d,
    ext_ptr: i64_1d,
    ext_second: i64_1d,
    ext_kind: i8_1d,
    out_ptr: i64_1d,
    out: i64_2d,
    out_kind: i8_1d,
):
    """Pass 2 of the row assembly: the sorted neighbour row of every vertex u (neighbours
    v > u) at ``out[out_ptr[u]:]``, merging u's leaf mates with larger ids (clique edges,
    generated here rather than stored: ``ids_sorted[rows[u, 1]:rows[u, 2]]``, already
    ascending) with u's bucket of other edges (``ext_*``, insertion-sorted in place first:
    the bucket is u's alone). The rules give disjoint edge sets, so the merge meets no equal
    ids."""
    n = rows.shape[0]
    for blk in range((n + PREFETCH - 1) // PREFETCH):
        u0 = blk * PREFETCH
        # The leaf mates lie in Morton order, the rows in id order: touch the next PREFETCH
        # vertices' mates first, so their cache misses overlap instead of stalling one by one
        # (the sum is only compared with an impossible value, so the loads are kept).
        touched = ti.i64(0)
        for l in ti.static(range(PREFETCH)):
            u = ti.min(u0 + l, n - 1)
            touched += ids_sorted[rows[u, 1] - 1]
        if touched == -1:
            out_kind[0] = ti.i8(_CLIQUE)
        for l in range(PREFETCH):
            u = u0 + l
            if u >= n:
                break
            e0 = ti.cast(ext_ptr[u], ti.i32)
            e1 = ti.cast(ext_ptr[u + 1], ti.i32)
            for i in range(e0 + 1, e1):
                v = ext_second[i]
                k = ext_kind[i]
                j = i - 1
                while j >= e0 and ext_second[j] > v:
                    ext_second[j + 1] = ext_second[j]
                    ext_kind[j + 1] = ext_kind[j]
                    j -= 1
                ext_second[j + 1] = v
                ext_kind[j + 1] = k
            m0 = rows[u, 1]
            m1 = rows[u, 2]
            pos = out_ptr[u]
            # Merge while both lists have ids (buckets are short), then copy the rest of
            # either in a plain loop: most of a row is the tail of the leaf mates.
            while m0 < m1 and e0 < e1:
                out[pos, 0] = u
                if ids_sorted[m0] < ext_second[e0]:
                    out[pos, 1] = ids_sorted[m0]
                    out_kind[pos] = ti.i8(_CLIQUE)
                    m0 += 1
                else:
                    out[pos, 1] = ext_second[e0]
                    out_kind[pos] = ext_kind[e0]
                    e0 += 1
                pos += 1
            for k in range(m1 - m0):
                out[pos + k, 0] = u
                out[pos + k, 1] = ids_sorted[m0 + k]
                out_kind[pos + k] = ti.i8(_CLIQUE)
            pos += ti.max(m1 - m0, 0)
            for k in range(e1 - e0):
                out[pos + k, 0] = u
                out[pos + k, 1] = ext_second[e0 + k]
                out_kind[pos + k] = ext_kind[e0 + k]


@ti.func
def _find(parent: ti.template(), a: ti.i32) -> ti.i32:
    # path halving: every other node on the way up points to its grandparent
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@ti.kernel
def union_roots(pairs: i32_2d, parent: i32_1d):
    """Union-find over the node pairs, on one thread: afterwards every node's ``parent``
    is the smallest node of its component (a union links the larger root under the smaller
    one, and the last loop points every node at its root). ``parent`` starts as the identity."""
    ti.loop_config(serialize=True)
    for e in range(pairs.shape[0]):
        a = _find(parent, pairs[e, 0])
        b = _find(parent, pairs[e, 1])
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    # nodes in increasing order: a node's parent is smaller, so it is already final
    ti.loop_config(serialize=True)
    for i in range(parent.shape[0]):
        parent[i] = parent[parent[i]]


@ti.kernel
def held_pairs(ptr: i64_1d, idx: i32_1d, nvb: i32_1d, fill: ti.i32, start: i64_1d,
               counts: i64_1d, out: i32_2d):
    """Rows of the leaf adjacency CSR (``ptr``, ``idx``) as pairs (b, c) with b < c, both
    leaves holding vertices (``nvb > 0``), in CSR order: ``fill == 0`` counts each row's
    pairs into ``counts``, ``fill == 1`` writes them at ``out[start[b]:]``."""
    for b in range(ptr.shape[0] - 1):
        k = ti.i64(0)
        if nvb[b] > 0:
            r = ptr[b]
            while r < ptr[b + 1]:  # (an i64 range: a for loop would narrow it to i32)
                c = idx[r]
                if b < c and nvb[c] > 0:
                    if fill:
                        out[start[b] + k, 0] = b
                        out[start[b] + k, 1] = c
                    k += 1
                r += 1
        if not fill:
            counts[b] = k
