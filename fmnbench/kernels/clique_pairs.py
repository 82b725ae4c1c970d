"""Taichi kernels of the following stable FMN's adjacent cliques
(:mod:`fmnbench.graphs.fmn_follow`, rule 3): the pairs of clique boxes that touch (those that
touch once grown by ``h`` and were joined by a previous ``adjacent`` edge are tested pair by
pair in NumPy), the row of a pair among sorted pairs (sticky adjacency), and the members of
each clique in vertex order.

Boxes (centre x, y, side) are binned by the octave of their side and, within a bin, on a
uniform grid of cells (column-major, ``cell_ptr``: CSR offsets of the boxes sorted by bin and
cell, ``idx``), so a column's rows are one run of ``idx``. Each box searches, in every bin,
the cells its reach to that bin's largest side covers (or, when those outnumber the bin's
boxes, the whole bin), and tests the boxes after it in numbering with the same arithmetic as
NumPy (``(side_a + side_b) * 0.5`` against ``|centre_a - centre_b|``).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import f64_1d, f64_2d, i8_1d, i32_1d, i32_2d, i64_1d, i64_2d


@ti.func
def _in_row(ptr: ti.template(), second: ti.template(), a: ti.i64, b: ti.i64) -> ti.i64:
    """The index r in row a, ``ptr[a]:ptr[a + 1]``, with ``second[r] == b`` (each row's
    ``second`` increasing), or -1: a binary search within the row."""
    lo = ti.i64(ptr[a])
    hi = ti.i64(ptr[a + 1])
    end = hi
    while lo < hi:
        mid = (lo + hi) // 2
        if second[mid] < b:
            lo = mid + 1
        else:
            hi = mid
    found = ti.i64(-1)
    if lo < end and second[lo] == b:
        found = lo
    return found


@ti.kernel
def pair_slots(ptr: i64_1d, second: i64_1d, lo: i64_1d, hi: i64_1d, out: i64_1d):
    """For each t, the index r of the pair (lo[t], hi[t]) among pairs sorted by (first,
    second) (``ptr``: CSR offsets of their rows by first element; ``second``: their second
    elements), or -1 when absent or when ``lo[t] == hi[t]``."""
    for t in range(lo.shape[0]):
        r = ti.i64(-1)
        if lo[t] != hi[t]:
            r = _in_row(ptr, second, lo[t], hi[t])
        out[t] = r


@ti.kernel
def touching_pairs(
    box: f64_2d,
    cell_ptr: i64_1d,
    idx: i32_1d,
    bin_top: f64_1d,
    bin_cell: f64_1d,
    bin_cols: i64_1d,
    bin_rows: i64_1d,
    bin_first: i64_1d,
    bin_size: i64_1d,
    x0: ti.f64,
    y0: ti.f64,
    which: i64_1d,
    cap: ti.i64,
    start: i64_1d,
    counts: i64_1d,
    out: i32_2d,
):
    """For each box a = ``which[t]``, the boxes b > a whose closed square touches a's
    (``|centre_a - centre_b| <= (side_a + side_b) * 0.5`` on both axes), in increasing b:
    ``counts[t]`` their number; the pairs (a, b) go to ``out[t * cap:]``, at most ``cap``
    of them, or, for ``cap == 0``, all of them to ``out[start[t]:]``. Bin j's cells are
    ``cell_ptr[bin_first[j]:]``, ``bin_cols[j]`` columns of ``bin_rows[j]`` rows, of side
    ``bin_cell[j]``."""
    for t in range(which.shape[0]):
        a = which[t]
        ax, ay, sa = box[a, 0], box[a, 1], box[a, 2]
        base = t * cap
        if cap == 0:
            base = start[t]
        k = ti.i64(0)
        for j in range(bin_top.shape[0]):
            w = (sa + bin_top[j]) * 0.5 * (1 + 1e-9)
            c = bin_cell[j]
            rows = bin_rows[j]
            cx0 = ti.max(ti.i64(ti.floor((ax - w - x0) / c)), 0)
            cx1 = ti.min(ti.i64(ti.floor((ax + w - x0) / c)), bin_cols[j] - 1)
            cy0 = ti.max(ti.i64(ti.floor((ay - w - y0) / c)), 0)
            cy1 = ti.min(ti.i64(ti.floor((ay + w - y0) / c)), rows - 1)
            if cx0 > cx1 or cy0 > cy1:  # the reach misses the bin's cells
                cx0, cx1 = ti.i64(1), ti.i64(0)
            elif (cx1 - cx0 + 1) * (cy1 - cy0 + 1) > bin_size[j]:  # scan the whole bin
                cx0, cx1, cy0, cy1 = ti.i64(0), ti.i64(0), ti.i64(0), bin_cols[j] * rows - 1
            cx = cx0
            while cx <= cx1:
                r = cell_ptr[bin_first[j] + cx * rows + cy0]
                last = cell_ptr[bin_first[j] + cx * rows + cy1 + 1]
                while r < last:
                    b = idx[r]
                    if b > a:
                        reach = (sa + box[b, 2]) * 0.5
                        if ti.abs(ax - box[b, 0]) <= reach and ti.abs(ay - box[b, 1]) <= reach:
                            if cap == 0 or k < cap:
                                out[base + k, 0] = a
                                out[base + k, 1] = b
                            k += 1
                    r += 1
                cx += 1
        counts[t] = k
        if cap == 0 or k <= cap:  # insertion sort of the row by b (rows are short)
            i = base + 1
            while i < base + k:
                v = out[i, 1]
                m = i - 1
                while m >= base and out[m, 1] > v:
                    out[m + 1, 1] = out[m, 1]
                    m -= 1
                out[m + 1, 1] = v
                i += 1


@ti.kernel
def joined_grown(box: f64_2d, keys: i64_1d, g: ti.i64, half_h: ti.f64, out: i32_1d):
    """For each pair key ``a * g + b``: 1 when squares a and b touch once grown by h
    (``half_h = 0.5 + h``) but not closed, else 0; NumPy's arithmetic
    (``(side_a + side_b) * factor`` against ``|centre_a - centre_b|`` per axis)."""
    for t in range(keys.shape[0]):
        a = keys[t] // g
        b = keys[t] % g
        s = box[a, 2] + box[b, 2]
        dx = ti.abs(box[a, 0] - box[b, 0])
        dy = ti.abs(box[a, 1] - box[b, 1])
        closed = dx <= s * 0.5 and dy <= s * 0.5
        grown = dx <= s * half_h and dy <= s * half_h
        out[t] = int(grown and not closed)


@ti.kernel
def group_order(group: i64_1d, cursor: i64_1d, order: i64_1d):
    """A stable counting sort: the vertices i (in increasing i) of each group g go to
    ``order[cursor[g]:]`` (``cursor``: each group's start, advanced in place). One serial
    loop (the writes of a group depend on the order of its members)."""
    ti.loop_config(serialize=True)
    for i in range(group.shape[0]):
        g = group[i]
        order[cursor[g]] = i
        cursor[g] += 1


@ti.kernel
def sticky_candidates(ptr: i64_1d, second: i64_1d, a: i64_1d, b: i64_1d, old: i64_2d,
                      closest: i64_2d, work: f64_2d, bound: ti.f64, sure_bound: ti.f64,
                      out: i64_1d, sure: i8_1d):
    """Sticky adjacency's candidates: for each previous edge t (ends ``old[t]``, in the
    cliques ``a[t]``, ``b[t]``), the index r of its pair of cliques among the sorted pairs
    (as :func:`pair_slots`), or -1 when absent, when ``a[t] == b[t]``, or when its squared
    length exceeds ``bound`` times that of the pair's closest pair ``closest[r]`` (``bound``
    a little over ``(1 + h) ** 2``, so an edge cut here is longer than ``(1 + h)`` times the
    closest pair whatever the rounding; squares outside ``[1e-290, 1e290]`` are never cut,
    where their rounding is not relative). ``sure[t]``: 1 when the squared length is within
    ``sure_bound`` (a little under ``(1 + h) ** 2``) times the closest pair's, so the edge
    passes the exact test whatever the rounding, else 0."""
    for t in range(a.shape[0]):
        lo = ti.min(a[t], b[t])
        hi = ti.max(a[t], b[t])
        r = ti.i64(-1)
        k = ti.i8(0)
        if lo != hi:
            r = _in_row(ptr, second, lo, hi)
        if r >= 0:
            p, q = old[t, 0], old[t, 1]
            dx = work[p, 0] - work[q, 0]
            dy = work[p, 1] - work[q, 1]
            u, v = closest[r, 0], closest[r, 1]
            ex = work[u, 0] - work[v, 0]
            ey = work[u, 1] - work[v, 1]
            s_old = dx * dx + dy * dy
            s_new = ex * ex + ey * ey
            normal = s_new >= 1e-290 and s_old <= 1e290
            if normal and s_old > bound * s_new:
                r = -1
            elif normal and s_old <= sure_bound * s_new:
                k = ti.i8(1)
        out[t] = r
        sure[t] = k
