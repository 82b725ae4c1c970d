"""Range queries on a bounding-box tree: disc counts and scatters, segment crossings.

The tree (built in numpy by :mod:`fmnbench.metrics.box_tree`) is an implicit complete binary
tree in heap order: node ``k`` has children ``2k`` and ``2k + 1``, leaf ``i`` is node
``n_leaves + i`` and holds the sorted items ``[i * leaf, (i + 1) * leaf)``; ``nodes[k]`` is the
box ``(x_lo, y_lo, x_hi, y_hi)`` of everything below ``k`` (empty: ``(inf, inf, -inf, -inf)``,
which no query reaches). Traversal is stackless: descend left on a hit, else climb while at a
right child and step to the right sibling.

Pruning is exact: for a point ``p`` in a box, the rounded squared distance from ``q`` to ``p``
is never below the rounded squared distance from ``q`` to the box (rounding is monotone), so a
box with a larger distance than ``r2`` holds no point with ``d2 <= r2``. Every count compares
squared distances ``dx * dx + dy * dy`` in f64, as the callers' definitions do.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import f64_1d, f64_2d, i64_1d, i64_2d

#: Shewchuk's bound on the error of the f64 orientation determinant, (3 + 16 eps) eps.
_CCW_BOUND = 3.3306690738754716e-16


@ti.func
def _box_d2(x: ti.f64, y: ti.f64, nodes: ti.template(), k: ti.i32) -> ti.f64:
    dx = ti.max(nodes[k, 0] - x, x - nodes[k, 2], 0.0)
    dy = ti.max(nodes[k, 1] - y, y - nodes[k, 3], 0.0)
    return dx * dx + dy * dy


@ti.func
def _advance(k: ti.i32, hit: ti.i32, n_leaves: ti.i32) -> ti.i32:
    """The next node of the walk: ``k``'s left child on a hit above the leaves, else the node
    after ``k``'s subtree (climb while at a right child, then the right sibling; 0: done)."""
    nxt = 2 * k
    if not (hit and k < n_leaves):
        while k > 1 and k % 2 == 1:
            k //= 2
        nxt = 0
        if k > 1:
            nxt = k + 1
    return nxt


@ti.func
def _leaf_span(k: ti.i32, hit: ti.i32, n_leaves: ti.i32, leaf: ti.i32, n: ti.i32):
    """The sorted items ``[lo, hi)`` to test at node ``k`` (empty unless a leaf is hit)."""
    lo, hi = 0, 0
    if hit and k >= n_leaves:
        lo = (k - n_leaves) * leaf
        hi = ti.min(lo + leaf, n)
    return lo, hi


@ti.kernel
def disc_union_counts(nodes: f64_2d, n_leaves: ti.i32, leaf: ti.i32, px: f64_1d, py: f64_1d,
                      ids: i64_1d, centres: f64_2d, r2: f64_1d, skip: i64_1d, scatter: ti.i32,
                      out: i64_1d):
    """For each query ``q``, the items ``p`` (other than ``skip[q]``, an item id or -1) with
    ``d2(p, a) <= r2[q]`` or ``d2(p, b) <= r2[q]``, ``a = centres[q, 0:2]``,
    ``b = centres[q, 2:4]``: ``scatter == 0`` counts them in ``out[q]``; ``scatter == 1`` adds
    1 to ``out[p]`` for each (integer atomics: deterministic)."""
    n = px.shape[0]
    for q in range(centres.shape[0]):
        ax, ay, bx, by = centres[q, 0], centres[q, 1], centres[q, 2], centres[q, 3]
        rr = r2[q]
        cnt = ti.i64(0)
        k = 1
        while k > 0:
            hit = _box_d2(ax, ay, nodes, k) <= rr or _box_d2(bx, by, nodes, k) <= rr
            lo, hi = _leaf_span(k, hit, n_leaves, leaf, n)
            for i in range(lo, hi):
                dax, day = px[i] - ax, py[i] - ay
                dbx, dby = px[i] - bx, py[i] - by
                inside = dax * dax + day * day <= rr or dbx * dbx + dby * dby <= rr
                if inside and ids[i] != skip[q]:
                    if scatter == 1:
                        ti.atomic_add(out[ids[i]], ti.i64(1))
                    else:
                        cnt += 1
            k = _advance(k, hit, n_leaves)
        if scatter == 0:
            out[q] = cnt


@ti.func
def _orient_sign(ax: ti.f64, ay: ti.f64, bx: ti.f64, by: ti.f64, cx: ti.f64,
                 cy: ti.f64) -> ti.i32:
    """Sign of the orientation of (a, b, c): -1, 0 or 1 when certain, 2 when f64 cannot tell."""
    d1, d2 = bx - ax, cy - ay
    d3, d4 = by - ay, cx - ax
    left, right = d1 * d2, d3 * d4
    det = left - right
    s = 2
    if (d1 == 0.0 or d2 == 0.0) and (d3 == 0.0 or d4 == 0.0):
        s = 0  # both products are exactly zero
    elif ti.abs(det) > _CCW_BOUND * (ti.abs(left) + ti.abs(right)):
        s = 1 if det > 0.0 else -1
    return s


@ti.func
def _opposite(s: ti.i32, t: ti.i32) -> ti.i32:
    """1 if the signs are certainly opposite (-1 and 1), 0 if certainly not, 2 if unknown."""
    r = 2
    if s == 0 or t == 0:
        r = 0
    elif s != 2 and t != 2:
        r = 1 if s != t else 0
    return r


@ti.kernel
def crossing_pairs(nodes: f64_2d, n_leaves: ti.i32, leaf: ti.i32, ids: i64_1d,
                   seg: f64_2d, ends: i64_2d, fill: ti.i32, sure: i64_1d, unsure: i64_1d,
                   offs: i64_1d, pairs: i64_2d):
    """Proper crossings of segment ``e`` (``seg[e] = (ax, ay, bx, by)``, vertex ids
    ``ends[e]``) with the segments ``f > e`` sharing no vertex id: ``sure[e]`` counts those
    f64 decides, ``unsure[e]`` those it cannot (``fill == 1``: instead write them to
    ``pairs[offs[e] + j]``, j = 0, 1, ...). Items of the tree are the segments' boxes."""
    n = ids.shape[0]
    for e in range(seg.shape[0]):
        ax, ay, bx, by = seg[e, 0], seg[e, 1], seg[e, 2], seg[e, 3]
        xlo, xhi = ti.min(ax, bx), ti.max(ax, bx)
        ylo, yhi = ti.min(ay, by), ti.max(ay, by)
        u, v = ends[e, 0], ends[e, 1]
        n_sure = ti.i64(0)
        n_unsure = ti.i64(0)
        k = 1
        while k > 0:
            hit = (nodes[k, 0] <= xhi and nodes[k, 2] >= xlo and nodes[k, 1] <= yhi
                   and nodes[k, 3] >= ylo)
            lo, hi = _leaf_span(k, hit, n_leaves, leaf, n)
            for i in range(lo, hi):
                f = ids[i]
                c, d = ends[f, 0], ends[f, 1]
                if f > e and c != u and c != v and d != u and d != v:
                    cx, cy, dx, dy = seg[f, 0], seg[f, 1], seg[f, 2], seg[f, 3]
                    p = _opposite(_orient_sign(ax, ay, bx, by, cx, cy),
                                  _orient_sign(ax, ay, bx, by, dx, dy))
                    r = 0
                    if p != 0:
                        r = _opposite(_orient_sign(cx, cy, dx, dy, ax, ay),
                                      _orient_sign(cx, cy, dx, dy, bx, by))
                        if p == 2 and r == 1:
                            r = 2
                    if r == 1:
                        n_sure += 1
                    elif r == 2:
                        if fill == 1:
                            pairs[offs[e] + n_unsure, 0] = e
                            pairs[offs[e] + n_unsure, 1] = f
                        n_unsure += 1
            k = _advance(k, hit, n_leaves)
        if fill == 0:
            sure[e] = n_sure
            unsure[e] = n_unsure


__all__ = ["disc_union_counts", "crossing_pairs"]
