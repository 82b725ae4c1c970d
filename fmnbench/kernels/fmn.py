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

from ..graph import Kind
from .types import f64_1d, f64_2d, i8_1d, i32_1d, i32_2d, i64_1d, i64_2d

#: Kind code of the leaf-clique edges, a compile-time constant of :func:`assemble_rows`.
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
    """For each pair of boxes (a, b), the closest pair (u in a, v in b)."""
    for t in range(pairs.shape[0]):
        a, b = pairs[t, 0], pairs[t, 1]
        bd = ti.f64(ti.math.inf)
        blo = ti.i64(-1)
        bhi = ti.i64(-1)
        other = ti.i64(-1)
        for i in range(vstart[a], vend[a]):
            xi, yi = sorted_pts[i, 0], sorted_pts[i, 1]
            ui = vertex_order[i]
            for j in range(vstart[b], vend[b]):
                bd, blo, bhi, other = _closer(sorted_pts, vertex_order, xi, yi, ui, j, bd, blo,
                                              bhi, other)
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
def assemble_rows(
    leaf_of: i32_1d,
    vstart: i32_1d,
    vend: i32_1d,
    vertex_order: i64_1d,
    ext_ptr: i64_1d,
    ext_second: i64_1d,
    ext_kind: i8_1d,
    fill: ti.i32,
    out_ptr: i64_1d,
    counts: i64_1d,
    out: i64_2d,
    out_kind: i8_1d,
):
    """The sorted neighbour row of every vertex u (neighbours v > u), written in place.

    A row holds u's leaf mates with larger ids (clique edges, generated here rather than
    stored) and the other rules' edges scattered to their smaller endpoint (``ext_*``). The
    rules give disjoint edge sets, so rows need sorting but no de-duplication. Pass 1
    (``fill == 0``) counts; pass 2 writes at ``out_ptr[u]`` and insertion-sorts the row.
    """
    for u in range(leaf_of.shape[0]):
        b = leaf_of[u]
        c = ti.i64(0)
        base = out_ptr[u]
        for a in range(vstart[b], vend[b]):
            v = vertex_order[a]
            if v > u:
                if fill:
                    out[base + c, 0] = u
                    out[base + c, 1] = v
                    out_kind[base + c] = ti.i8(_CLIQUE)
                c += 1
        for a in range(ti.cast(ext_ptr[u], ti.i32), ti.cast(ext_ptr[u + 1], ti.i32)):
            if fill:
                out[base + c, 0] = u
                out[base + c, 1] = ext_second[a]
                out_kind[base + c] = ext_kind[a]
            c += 1
        counts[u] = c
        if fill:
            for i in range(1, ti.cast(c, ti.i32)):
                v = out[base + i, 1]
                k = out_kind[base + i]
                j = i - 1
                while j >= 0 and out[base + j, 1] > v:
                    out[base + j + 1, 1] = out[base + j, 1]
                    out_kind[base + j + 1] = out_kind[base + j]
                    j -= 1
                out[base + j + 1, 1] = v
                out_kind[base + j + 1] = k
