"""Taichi kernels of a motion run's per-step network metrics: the graph's CSR adjacency in a
given vertex order, one breadth-first search per sampled source (hop sums), the number of
connected components, and the edges two sorted key sets share.

Per-source BFS rather than the bit-parallel BFS of :mod:`fmnbench.kernels.paths`: a batch of
bit-parallel sources costs one pass over the still-active vertices per level, so ``n * D``
vertex visits for a hop diameter ``D``, and the FMN's ``D`` grows like ``sqrt(n)`` (about 400
levels at 1e5 robots), while ``m`` queue searches cost ``m * (n + 2|E|)`` and run in parallel
over the sources. A search adds ``1 / d`` once per vertex it discovers, in discovery (level)
order, exactly the additions of :func:`fmnbench.kernels.paths.msbfs_inverse_sums`, so the sums
are the same bits.

Parallelism as in :mod:`fmnbench.kernels.paths` (``n_slots`` scratch rows, an outer loop of
``n_slots * STRIDE`` iterations of which every ``STRIDE``-th works). Nothing here calls
``ti.init``.
"""

import taichi as ti

from .paths import STRIDE
from .types import f64_1d, f64_2d, i32_1d, i64_1d, i64_2d, u64_1d


@ti.kernel
def csr_count(edges: i64_2d, labels: i32_1d, indptr: i32_1d):
    """Degrees of the relabelled graph into ``indptr[1:]`` (``indptr`` zeroed by the caller;
    vertex ``v`` is named ``labels[v]``)."""
    for e in range(edges.shape[0]):
        ti.atomic_add(indptr[labels[ti.cast(edges[e, 0], ti.i32)] + 1], 1)
        ti.atomic_add(indptr[labels[ti.cast(edges[e, 1], ti.i32)] + 1], 1)


@ti.kernel
def csr_fill(edges: i64_2d, labels: i32_1d, cursor: i32_1d, indices: i32_1d):
    """Rows of the relabelled graph: ``cursor`` holds each row's start (a copy of ``indptr``)
    and ends at its end. The order within a row depends on the threads; nothing computed from
    these rows here depends on it."""
    for e in range(edges.shape[0]):
        a = labels[ti.cast(edges[e, 0], ti.i32)]
        b = labels[ti.cast(edges[e, 1], ti.i32)]
        indices[ti.atomic_add(cursor[a], 1)] = b
        indices[ti.atomic_add(cursor[b], 1)] = a


@ti.kernel
def bfs_inverse_sums(indptr: i32_1d, indices: i32_1d, sources: i32_1d, n_slots: ti.i32,
                     seen: u64_1d, queue: i32_1d, out: f64_1d):
    """``out[i] = sum over vertices v != sources[i] reachable from it of 1 / hops``: one queue
    BFS per source, slot ``t`` searching sources ``t, t + n_slots, ...``, level by level (a
    level is a run of the queue), the vertices seen in a bitmap (``n / 8`` bytes: it stays in
    cache). ``seen``: ``n_slots`` rows of ``ceil(n / 64)`` words, flat, 0 on entry and left
    so (cleared word by word after a search that reached more vertices than the row has
    words, else vertex by vertex from the queue); ``queue``: i32 scratch of ``n_slots`` rows
    of ``n``, flat (flat rows: no second index to scale per access)."""
    n_src = sources.shape[0]
    words = seen.shape[0] // n_slots
    n = queue.shape[0] // n_slots
    one = ti.u64(1)
    for it in range(n_slots * STRIDE):
        if it % STRIDE == 0:
            t = it // STRIDE
            sb = t * words  # this slot's bitmap and queue
            qb = t * n
            i = t
            while i < n_src:
                s = sources[i]
                seen[sb + (s >> 6)] |= one << ti.cast(s & 63, ti.u64)
                queue[qb] = s
                head = qb
                tail = qb + 1
                total = 0.0
                d = 0
                while head < tail:
                    d += 1
                    inv = 1.0 / d
                    end = tail  # the vertices at d - 1 hops
                    while head < end:
                        u = queue[head]
                        head += 1
                        for k in range(indptr[u], indptr[u + 1]):
                            x = indices[k]
                            bit = one << ti.cast(x & 63, ti.u64)
                            w = seen[sb + (x >> 6)]
                            if w & bit == ti.u64(0):
                                seen[sb + (x >> 6)] = w | bit
                                queue[tail] = x
                                tail += 1
                                total += inv
                out[i] = total
                if tail - qb > words:
                    for q in range(sb, sb + words):
                        seen[q] = ti.u64(0)
                else:
                    for q in range(qb, tail):
                        seen[sb + (queue[q] >> 6)] = ti.u64(0)
                i += n_slots


@ti.kernel
def component_count(indptr: i32_1d, indices: i32_1d, seen: i32_1d, queue: i32_1d) -> ti.i32:
    """Number of connected components (isolated vertices count), by serial BFS. ``seen`` must
    be 0 everywhere on entry; ``queue``: scratch of length n."""
    n = seen.shape[0]
    count = 0
    ti.loop_config(serialize=True)
    for r in range(n):
        if seen[r] == 0:
            count += 1
            seen[r] = 1
            queue[0] = r
            head = 0
            tail = 1
            while head < tail:
                u = queue[head]
                head += 1
                for k in range(indptr[u], indptr[u + 1]):
                    x = indices[k]
                    if seen[x] == 0:
                        seen[x] = 1
                        queue[tail] = x
                        tail += 1
    return count


@ti.func
def _first_at_least(keys: ti.template(), target: ti.i64) -> ti.i32:
    """The first index of the sorted ``keys`` holding a key >= ``target``."""
    lo = 0
    hi = keys.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if keys[mid] < target:
            lo = mid + 1
        else:
            hi = mid
    return lo


#: Keys of ``b`` per chunk of :func:`shared_keys` (each chunk merges against ``a`` serially).
MERGE_CHUNK = 4096


@ti.kernel
def shared_keys(a: i64_1d, b: i64_1d) -> ti.i64:
    """How many keys of ``b`` are in ``a`` (both sorted ascending, unique): chunks of
    ``MERGE_CHUNK`` keys of ``b`` in parallel, each finding its start in ``a`` by binary
    search and then merging (sequential reads)."""
    na = a.shape[0]
    nb = b.shape[0]
    found = ti.i64(0)
    for c in range((nb + MERGE_CHUNK - 1) // MERGE_CHUNK):
        i = c * MERGE_CHUNK
        stop = ti.min(i + MERGE_CHUNK, nb)
        j = _first_at_least(a, b[i])
        here = ti.i64(0)
        while i < stop and j < na:
            x = a[j]
            y = b[i]
            if x == y:
                here += 1
            i += ti.cast(x >= y, ti.i32)
            j += ti.cast(x <= y, ti.i32)
        found += here
    return found


@ti.kernel
def edge_lengths(points: f64_2d, edges: i64_2d, out: f64_1d):
    """``out[e] = sqrt(dx^2 + dy^2)`` of edge ``e``."""
    for e in range(edges.shape[0]):
        i = edges[e, 0]
        j = edges[e, 1]
        dx = points[i, 0] - points[j, 0]
        dy = points[i, 1] - points[j, 1]
        out[e] = ti.sqrt(dx * dx + dy * dy)


@ti.func
def _first_edge_at_least(edges: ti.template(), rows: ti.i32, n: ti.i64,
                         target: ti.i64) -> ti.i32:
    """The first of the first ``rows`` rows of the canonical (sorted) ``edges`` whose key
    ``i * n + j`` is at least ``target``."""
    lo = 0
    hi = rows
    while lo < hi:
        mid = (lo + hi) // 2
        if edges[mid, 0] * n + edges[mid, 1] < target:
            lo = mid + 1
        else:
            hi = mid
    return lo


#: Edges per chunk of :func:`edge_lengths_shared` (a chunk per loop iteration, handed out
#: one at a time: ``block_dim=1``).
EDGE_CHUNK = 2048


@ti.kernel
def edge_lengths_shared(points: f64_2d, edges: i64_2d, prev: i64_2d, n_prev: ti.i32,
                        n: ti.i64, out: f64_1d, bounds: f64_2d) -> ti.i64:
    """One pass over the canonical ``edges`` in chunks of ``EDGE_CHUNK``: ``out[e]`` the
    length of edge ``e`` (the expression of :func:`edge_lengths`, so the same bits),
    ``bounds[c]`` the (min, max, sum) of chunk ``c``'s lengths (the sum only flags a NaN or
    an infinite length: fast math drops ``d != d``, and ``ti.min`` skips NaN), and the number
    of edges also in the first ``n_prev`` rows of the canonical ``prev`` (returned): each
    chunk finds its start in ``prev`` by binary search, then merges, with keys ``i * n + j``
    formed on the fly."""
    ne = edges.shape[0]
    npv = n_prev
    found = ti.i64(0)
    ti.loop_config(block_dim=1)
    for c in range((ne + EDGE_CHUNK - 1) // EDGE_CHUNK):
        start = c * EDGE_CHUNK
        stop = ti.min(start + EDGE_CHUNK, ne)
        lo = ti.f64(ti.math.inf)
        hi = ti.f64(-ti.math.inf)
        total = 0.0
        for e in range(start, stop):  # branch-free: the random reads of the points overlap
            i = edges[e, 0]
            j = edges[e, 1]
            dx = points[i, 0] - points[j, 0]
            dy = points[i, 1] - points[j, 1]
            d = ti.sqrt(dx * dx + dy * dy)
            out[e] = d
            lo = ti.min(lo, d)
            hi = ti.max(hi, d)
            total += d
        bounds[c, 0] = lo
        bounds[c, 1] = hi
        bounds[c, 2] = total
        here = ti.i64(0)
        if npv > 0:  # the merge, over the chunk's edges again (in cache) and prev's run
            e = start
            k = _first_edge_at_least(prev, npv, n, edges[start, 0] * n + edges[start, 1])
            while e < stop and k < npv:
                y = edges[e, 0] * n + edges[e, 1]
                x = prev[k, 0] * n + prev[k, 1]
                if x == y:
                    here += 1
                e += ti.cast(x >= y, ti.i32)
                k += ti.cast(x <= y, ti.i32)
        found += here
    return found


@ti.kernel
def grid_count(points: f64_2d, lo_x: ti.f64, lo_y: ti.f64, inv_c: ti.f64, nx: ti.i32,
               ny: ti.i32, cell: i32_1d, ptr: i32_1d):
    """Cell ``cell[p]`` of each point on the ``nx * ny`` grid of side ``1 / inv_c`` from
    ``(lo_x, lo_y)``, and the cells' counts into ``ptr[1:]`` (zeroed by the caller)."""
    for p in range(points.shape[0]):
        cx = ti.min(ti.cast((points[p, 0] - lo_x) * inv_c, ti.i32), nx - 1)
        cy = ti.min(ti.cast((points[p, 1] - lo_y) * inv_c, ti.i32), ny - 1)
        c = cx * ny + cy
        cell[p] = c
        ti.atomic_add(ptr[c + 1], 1)


@ti.kernel
def grid_fill(points: f64_2d, cell: i32_1d, cursor: i32_1d, sorted_xy: f64_2d,
              sorted_cell: i32_1d):
    """The points grouped by cell: cell ``c``'s points at ``cursor[c] ..`` (a copy of the
    cells' starts) of ``sorted_xy``, with their cell in ``sorted_cell``."""
    for p in range(cell.shape[0]):
        c = cell[p]
        k = ti.atomic_add(cursor[c], 1)
        sorted_xy[k, 0] = points[p, 0]
        sorted_xy[k, 1] = points[p, 1]
        sorted_cell[k] = c


@ti.func
def _nearer_sq(best: ti.f64, px: ti.f64, py: ti.f64, pts: ti.template(), q) -> ti.f64:
    """``best`` or the squared distance from ``(px, py)`` to point ``q`` of ``pts``, whichever
    is smaller (one expression for every closest-pair search here: the same bits)."""
    dx = px - pts[q, 0]
    dy = py - pts[q, 1]
    return ti.min(best, dx * dx + dy * dy)


@ti.kernel
def grid_nearest_sq(sorted_xy: f64_2d, sorted_cell: i32_1d, ptr: i32_1d, nx: ti.i32,
                    ny: ti.i32, out: f64_1d):
    """``out[k]``: the smallest squared distance from the ``k``-th point of ``sorted_xy`` (as
    :func:`grid_fill` leaves it) to another point in its own or one of the 8 surrounding cells
    (inf when there is none). Cell by cell, so neighbouring points are read together."""
    for k in range(sorted_xy.shape[0]):
        c = sorted_cell[k]
        cx = c // ny
        cy = c % ny
        px = sorted_xy[k, 0]
        py = sorted_xy[k, 1]
        best = ti.math.inf
        for a in range(ti.max(cx - 1, 0), ti.min(cx + 2, nx)):
            lo = ptr[a * ny + ti.max(cy - 1, 0)]
            hi = ptr[a * ny + ti.min(cy + 2, ny)]  # the column's 3 cells are one run
            for q in range(lo, hi):
                if q != k:
                    best = _nearer_sq(best, px, py, sorted_xy, q)
        out[k] = best


@ti.kernel
def bounding_box(points: f64_2d, box: f64_1d):
    """``box = (min x, min y, max x, max y)`` (``box`` set to (inf, inf, -inf, -inf) by the
    caller; min and max are exact, so the result does not depend on the threads)."""
    for p in range(points.shape[0]):
        ti.atomic_min(box[0], points[p, 0])
        ti.atomic_min(box[1], points[p, 1])
        ti.atomic_max(box[2], points[p, 0])
        ti.atomic_max(box[3], points[p, 1])


@ti.kernel
def hashed_nearest_sq(sorted_xy: f64_2d, sorted_keys: i64_1d, column: ti.i64, out: f64_1d):
    """As :func:`grid_nearest_sq` on a grid too fine to allocate: cell ``(cx, cy)`` is the key
    ``cx * column + cy`` (``cy`` offset so that its neighbours' keys stay in the column), the
    points sorted by key, a column's 3 cells found by two binary searches."""
    for k in range(sorted_xy.shape[0]):
        key = sorted_keys[k]
        px = sorted_xy[k, 0]
        py = sorted_xy[k, 1]
        best = ti.math.inf
        for dx in range(-1, 2):
            base = key + dx * column
            lo = _first_at_least(sorted_keys, base - 1)
            hi = _first_at_least(sorted_keys, base + 2)
            for q in range(lo, hi):
                if q != k:
                    best = _nearer_sq(best, px, py, sorted_xy, q)
        out[k] = best



@ti.kernel
def leaf_pair_gaps(points: f64_2d, work: f64_2d, order: i64_1d, leaves: i32_1d,
                   start: i32_1d, end: i32_1d, level: i32_1d, ix: i64_1d, iy: i64_1d,
                   lo_x: ti.f64, lo_y: ti.f64, root_side: ti.f64, pair_sq: f64_1d,
                   gap: f64_1d):
    """Per leaf ``leaves[l]`` of a quad-tree (its vertices ``order[start .. end - 1]``, its box
    from ``level``, ``ix``, ``iy`` and the root's corner and side in the working frame):
    ``pair_sq[l]`` the smallest squared distance between two of its ``points`` (inf for fewer
    than two) and ``gap[k]`` the distance of the ``k``-th vertex in ``order`` to its box's
    boundary, in the working frame (``work``). Two vertices in different leaves are at least
    as far apart as either one's gap."""
    for lf in range(leaves.shape[0]):
        b = leaves[lf]
        side = root_side / ti.pow(2.0, ti.f64(level[b]))
        x0 = lo_x + ti.f64(ix[b]) * side
        y0 = lo_y + ti.f64(iy[b]) * side
        best = ti.math.inf
        for k in range(start[b], end[b]):
            v = order[k]
            wx = work[v, 0] - x0
            wy = work[v, 1] - y0
            gap[k] = ti.min(ti.min(wx, side - wx), ti.min(wy, side - wy))
            px = points[v, 0]
            py = points[v, 1]
            for q in range(k + 1, end[b]):
                best = _nearer_sq(best, px, py, points, order[q])
        pair_sq[lf] = best


@ti.kernel
def all_pairs_min_sq(points: f64_2d, out: f64_1d):
    """``out[k]``: the smallest squared distance from point ``k`` to a later point (inf for the
    last): every pair once, for a few points."""
    for k in range(points.shape[0]):
        best = ti.math.inf
        for q in range(k + 1, points.shape[0]):
            best = _nearer_sq(best, points[k, 0], points[k, 1], points, q)
        out[k] = best
