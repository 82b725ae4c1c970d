"""Taichi kernels of the topology-control families: one node per thread, its neighbour row
(sorted by the link order ``(|uv|², v)``) walked serially.

* :func:`local_mst_keep` -- LMST: Prim's algorithm from ``u`` on ``UDG(r)`` induced on ``u`` and
  its row; flags the row entries that are ``u``'s own MST links.
* :func:`cbtc_count` -- CBTC: the shortest prefix of the row (whole groups of equal distance)
  whose directions leave no angular gap above ``alpha``; with shrink-back, boundary nodes then
  drop their farthest groups while that leaves their α-coverage unchanged.
* :func:`sort_rows` -- sorts each CSR row by ``(d2, id)``.

Rows are indexed with 32-bit offsets: the CSR arrays hold fewer than 2**31 entries (16 GiB of
indices and distances, beyond this machine's memory anyway).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import math

import taichi as ti

from .types import f64_1d, f64_2d, i8_1d, i64_1d, i64_2d

_TAU = 2.0 * math.pi


@ti.func
def _before(d2a: ti.f64, ha: ti.i64, la: ti.i64, d2b: ti.f64, hb: ti.i64, lb: ti.i64) -> ti.i32:
    out = 0
    if d2a < d2b:
        out = 1
    elif d2a == d2b:
        if ha < hb or (ha == hb and la < lb):
            out = 1
    return out


@ti.kernel
def local_mst_keep(work: f64_2d, indptr: i64_1d, nbr: i64_1d, rw: ti.f64, key: f64_1d,
                   khi: i64_1d, klo: i64_1d, done: i8_1d, keep: i8_1d):
    for u in range(indptr.shape[0] - 1):
        a, b = ti.i32(indptr[u]), ti.i32(indptr[u + 1])  # offsets < 2**31 (see the module)
        for j in range(a, b):
            w = nbr[j]
            dx, dy = work[u, 0] - work[w, 0], work[u, 1] - work[w, 1]
            key[j] = dx * dx + dy * dy
            khi[j] = ti.max(u, w)
            klo[j] = ti.min(u, w)
            done[j] = ti.i8(0)
            keep[j] = ti.i8(1)
        for _ in range(a, b):
            best = -1
            for j in range(a, b):
                if done[j] == 0:
                    if best < 0:
                        best = j
                    elif _before(key[j], khi[j], klo[j], key[best], khi[best], klo[best]):
                        best = j
            done[best] = ti.i8(1)
            x = nbr[best]
            for j in range(a, b):
                if done[j] == 0:
                    y = nbr[j]
                    dx, dy = work[x, 0] - work[y, 0], work[x, 1] - work[y, 1]
                    d2 = dx * dx + dy * dy
                    if ti.sqrt(d2) <= rw:
                        hi, lo = ti.max(x, y), ti.min(x, y)
                        if _before(d2, hi, lo, key[j], khi[j], klo[j]):
                            key[j] = d2
                            khi[j] = hi
                            klo[j] = lo
                            keep[j] = ti.i8(0)


@ti.kernel
def cbtc_count(work: f64_2d, indptr: i64_1d, nbr: i64_1d, d2: f64_1d, alpha: ti.f64,
               shrink: ti.i32, ang: f64_1d, slot: i64_1d, gone: i8_1d, count: i64_1d):
    for u in range(indptr.shape[0] - 1):
        a, b = ti.i32(indptr[u]), ti.i32(indptr[u + 1])  # offsets < 2**31 (see the module)
        m = 0
        j = a
        covered = 0
        while j < b and covered == 0:
            dj = d2[j]
            while j < b and d2[j] == dj:
                w = nbr[j]
                t = ti.atan2(work[w, 1] - work[u, 1], work[w, 0] - work[u, 0])
                if t < 0:
                    t += _TAU
                pos = a + m
                while pos > a and ang[pos - 1] > t:
                    ang[pos] = ang[pos - 1]
                    slot[pos] = slot[pos - 1]
                    pos -= 1
                ang[pos] = t
                slot[pos] = j
                m += 1
                j += 1
            gap = ang[a] + _TAU - ang[a + m - 1]
            for q in range(a + 1, a + m):
                gap = ti.max(gap, ang[q] - ang[q - 1])
            if gap <= alpha:
                covered = 1
        c = j - a
        if shrink and covered == 0 and c > 0:
            for q in range(a, a + m):
                gone[q] = ti.i8(0)
            stop = 0
            while stop == 0 and c > 0:
                # the farthest group still kept: row entries [g0, a + c)
                g0 = a + c - 1
                while g0 > a and d2[g0 - 1] == d2[a + c - 1]:
                    g0 -= 1
                ok = 1
                for e in range(g0, a + c):
                    q = a
                    while slot[q] != e:
                        q += 1
                    # the nearest kept directions on either side, cyclically
                    alive = 0
                    for s in range(a, a + m):
                        if gone[s] == 0 and s != q:
                            alive += 1
                    if alive == 0:
                        ok = 0
                    else:
                        p = q
                        p = a + m - 1 if p == a else p - 1
                        while gone[p] == 1 or p == q:
                            p = a + m - 1 if p == a else p - 1
                        nx = q
                        nx = a if nx == a + m - 1 else nx + 1
                        while gone[nx] == 1 or nx == q:
                            nx = a if nx == a + m - 1 else nx + 1
                        # cyclic gaps to them (0: a kept neighbour in the same direction)
                        g1 = ang[q] - ang[p]
                        if p > q:
                            g1 += _TAU
                        g2 = ang[nx] - ang[q]
                        if nx < q:
                            g2 += _TAU
                        if g1 != 0 and g2 != 0 and g1 + g2 > alpha:
                            ok = 0
                    if ok == 1:
                        gone[q] = ti.i8(1)
                if ok == 1:
                    c = g0 - a
                else:
                    for s in range(a, a + m):
                        if slot[s] >= g0 and slot[s] < a + c:
                            gone[s] = ti.i8(0)
                    stop = 1
        count[u] = c


@ti.kernel
def sort_rows(indptr: i64_1d, nbr: i64_1d, d2: f64_1d):
    """Sort each CSR row by ``(d2, nbr)`` in place (insertion sort: rows are short, and the
    k-d tree's rows are already nearly sorted)."""
    for u in range(indptr.shape[0] - 1):
        a, b = ti.i32(indptr[u]), ti.i32(indptr[u + 1])  # offsets < 2**31 (see the module)
        for t in range(b - a - 1):
            j = a + 1 + t
            dj, wj = d2[j], nbr[j]
            q = j
            while q > a and (d2[q - 1] > dj or (d2[q - 1] == dj and nbr[q - 1] > wj)):
                d2[q] = d2[q - 1]
                nbr[q] = nbr[q - 1]
                q -= 1
            d2[q] = dj
            nbr[q] = wj


@ti.func
def _in_lune(mode: ti.i32, beta: ti.f64, ux: ti.f64, uy: ti.f64, vx: ti.f64, vy: ti.f64,
             wx: ti.f64, wy: ti.f64, u: ti.i64, v: ti.i64, w: ti.i64, d2uv: ti.f64) -> ti.i32:
    """Does ``w`` remove link ``uv``? mode 0: RNG (``max(|uw|, |vw|) < |uv|``); 1: XTC (``uw``
    and ``vw`` both before ``uv`` in the link order); 2: β-skeleton's open lune."""
    d2uw = (wx - ux) * (wx - ux) + (wy - uy) * (wy - uy)
    d2vw = (wx - vx) * (wx - vx) + (wy - vy) * (wy - vy)
    hit = 0
    if mode == 0:
        if d2uw < d2uv and d2vw < d2uv:
            hit = 1
    elif mode == 1:
        huv, luv = ti.max(u, v), ti.min(u, v)
        if _before(d2uw, ti.max(u, w), ti.min(u, w), d2uv, huv, luv) and _before(
                d2vw, ti.max(v, w), ti.min(v, w), d2uv, huv, luv):
            hit = 1
    else:
        in1 = d2uw < beta * ((wx - ux) * (vx - ux) + (wy - uy) * (vy - uy))
        in2 = d2vw < beta * ((wx - vx) * (ux - vx) + (wy - vy) * (uy - vy))
        if in1 and in2:
            hit = 1
    return hit


@ti.kernel
def lune_killed(work: f64_2d, edges: i64_2d, cell_start: i64_1d, cell_pts: i64_1d, x0: ti.f64,
                y0: ti.f64, h: ti.f64, nx: ti.i32, ny: ti.i32, mode: ti.i32, beta: ti.f64,
                killed: i8_1d):
    """Per link ``uv``: 1 if some point of the grid removes it (:func:`_in_lune`). Every such
    point lies within ``|uv|`` of both ends, so only the cells meeting that box are scanned; the
    scan stops at the first witness."""
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        ux, uy, vx, vy = work[u, 0], work[u, 1], work[v, 0], work[v, 1]
        d2uv = (ux - vx) * (ux - vx) + (uy - vy) * (uy - vy)
        reach = ti.sqrt(d2uv) * (1.0 + 1e-9)
        bx0 = (ti.max(ux, vx) - reach - x0) / h
        bx1 = (ti.min(ux, vx) + reach - x0) / h
        by0 = (ti.max(uy, vy) - reach - y0) / h
        by1 = (ti.min(uy, vy) + reach - y0) / h
        ix0 = ti.max(0, ti.i32(ti.floor(bx0)) - 1)
        ix1 = ti.min(nx - 1, ti.i32(ti.floor(bx1)) + 1)
        iy0 = ti.max(0, ti.i32(ti.floor(by0)) - 1)
        iy1 = ti.min(ny - 1, ti.i32(ti.floor(by1)) + 1)
        hit = 0
        ix = ix0
        while ix <= ix1 and hit == 0:
            iy = iy0
            while iy <= iy1 and hit == 0:
                c = ti.i64(ix) * ny + iy
                q = cell_start[c]
                while q < cell_start[c + 1] and hit == 0:
                    w = cell_pts[q]
                    if w != u and w != v:
                        hit = _in_lune(mode, beta, ux, uy, vx, vy, work[w, 0], work[w, 1], u,
                                       v, w, d2uv)
                    q += 1
                iy += 1
            ix += 1
        killed[e] = ti.i8(hit)


@ti.func
def _cone(dx: ti.f64, dy: ti.f64, k: ti.i32, per_rad: ti.f64) -> ti.i32:
    """Cone of a direction as ``graphs.topology_links.cone_of`` computes it (exact octants)."""
    t = ti.atan2(dy, dx)
    if t < 0:
        t += _TAU
    c = ti.min(ti.i32(ti.floor(t * per_rad)), k - 1)
    m = -1
    if dy == 0 and dx > 0:
        m = 0
    elif dx == dy and dx > 0:
        m = 1
    elif dx == 0 and dy > 0:
        m = 2
    elif dx == -dy and dy > 0:
        m = 3
    elif dy == 0 and dx < 0:
        m = 4
    elif dx == dy and dx < 0:
        m = 5
    elif dx == 0 and dy < 0:
        m = 6
    elif dx == -dy and dy < 0:
        m = 7
    if m >= 0:
        c = (m * k) // 8
    return c


@ti.func
def _ray_exit(ux: ti.f64, uy: ti.f64, a: ti.f64, x0: ti.f64, y0: ti.f64, x1: ti.f64,
              y1: ti.f64) -> ti.f64:
    """Distance from ``u`` (inside the box) along direction ``a`` to the box's boundary."""
    cx, cy = ti.cos(a), ti.sin(a)
    tx = ti.math.inf
    ty = ti.math.inf
    if cx > 0:
        tx = (x1 - ux) / cx
    elif cx < 0:
        tx = (x0 - ux) / cx
    if cy > 0:
        ty = (y1 - uy) / cy
    elif cy < 0:
        ty = (y0 - uy) / cy
    return ti.min(tx, ty)


@ti.func
def _cone_reach(ux: ti.f64, uy: ti.f64, c: ti.i32, k: ti.i32, x0: ti.f64, y0: ti.f64,
                x1: ti.f64, y1: ti.f64) -> ti.f64:
    """An upper bound on the distance from ``u`` to the part of the box inside cone ``c``
    (slightly widened): the farthest of its vertices (box corners in the cone, the two rays'
    exits), with a relative margin."""
    width = _TAU / k
    a0 = c * width
    pad = 1e-9
    reach = ti.max(_ray_exit(ux, uy, a0 - pad, x0, y0, x1, y1),
                   _ray_exit(ux, uy, a0 + width + pad, x0, y0, x1, y1))
    for q in range(4):
        px = x0 if q % 2 == 0 else x1
        py = y0 if q < 2 else y1
        dx, dy = px - ux, py - uy
        t = ti.atan2(dy, dx)
        if t < 0:
            t += _TAU
        rel = ti.math.mod(t - a0 + pad, _TAU)
        if rel <= width + 2 * pad or (dx == 0 and dy == 0):
            reach = ti.max(reach, ti.sqrt(dx * dx + dy * dy))
    return reach * (1.0 + 1e-6)


@ti.kernel
def cone_choice(work: f64_2d, cell_start: i64_1d, cell_pts: i64_1d, x0: ti.f64, y0: ti.f64,
                x1: ti.f64, y1: ti.f64, h: ti.f64, nx: ti.i32, ny: ti.i32, k: ti.i32,
                per_rad: ti.f64, bisector: ti.i32, cos_b: f64_1d, sin_b: f64_1d, reach: f64_2d,
                best_s: f64_2d, best_d2: f64_2d, best_w: i64_2d):
    """Per node and cone, the Yao choice (first by ``(|uw|², w)``) or, with ``bisector``, the Θ
    choice (smallest projection on the bisector, then that order), over every point: rings of
    grid cells around the node's cell, until each cone's choice is nearer than the unscanned
    rings can reach (projections are at least ``cos(π/k)`` times the distance) or the scanned
    disc covers the cone's part of the box (``x0, y0, x1, y1``). ``best_*`` come in as
    inf / -1; ``reach`` is scratch."""
    for u in range(work.shape[0]):
        ux, uy = work[u, 0], work[u, 1]
        for cone in range(k):
            reach[u, cone] = _cone_reach(ux, uy, cone, k, x0, y0, x1, y1)
        cx = ti.min(ti.max(ti.i32(ti.floor((ux - x0) / h)), 0), nx - 1)
        cy = ti.min(ti.max(ti.i32(ti.floor((uy - y0) / h)), 0), ny - 1)
        slack = ti.cos(math.pi / k) * (1.0 - 1e-9)
        R = 0
        done = 0
        while done == 0:
            for a in range(2 * R + 1):
                ix = cx - R + a
                if ix >= 0 and ix < nx:
                    step = 1
                    if ix != cx - R and ix != cx + R:
                        step = 2 * R
                    iy = cy - R
                    while iy <= cy + R:
                        if iy >= 0 and iy < ny:
                            c = ti.i64(ix) * ny + iy
                            for q in range(ti.i32(cell_start[c]), ti.i32(cell_start[c + 1])):
                                w = cell_pts[q]
                                if w != u:
                                    dx, dy = work[w, 0] - ux, work[w, 1] - uy
                                    d2 = dx * dx + dy * dy
                                    cone = _cone(dx, dy, k, per_rad)
                                    s = d2
                                    if bisector:
                                        s = dx * cos_b[cone] + dy * sin_b[cone]
                                    bs, bd, bw = best_s[u, cone], best_d2[u, cone], best_w[u, cone]
                                    if bw < 0 or s < bs or (s == bs and (
                                            d2 < bd or (d2 == bd and w < bw))):
                                        best_s[u, cone] = s
                                        best_d2[u, cone] = d2
                                        best_w[u, cone] = w
                        iy += step
            # points in the rings beyond R lie at least R h away
            lim = R * h
            settled = 1
            for cone in range(k):
                if reach[u, cone] < lim:
                    pass  # the cone's part of the box is scanned
                elif best_w[u, cone] < 0:
                    settled = 0
                elif bisector:
                    if best_s[u, cone] >= lim * slack:
                        settled = 0
                elif best_d2[u, cone] >= lim * lim * (1.0 - 1e-9):
                    settled = 0
            if settled == 1 or (R >= cx and R >= cy and R >= nx - 1 - cx and R >= ny - 1 - cy):
                done = 1
            R += 1
