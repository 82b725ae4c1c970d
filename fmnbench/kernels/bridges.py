"""Taichi kernels of the FMN's bridges by Borůvka rounds on the quad-tree
(:func:`fmnbench.graphs.fmn_bridges.bridge_edges`, route ``"tree"``): for each queried
component, the shortest squared distance from its vertices to a vertex of another component,
and a pair at it; where another pair comes within a rounding margin of it, every pair within the
margin (count, then fill).

Vertices are addressed by their position in the Morton-sorted order (``sorted_pts``, with the
component ``label`` per position). A component's vertices are searched one after the other on
one thread, sharing the best distance so far, so most walks end after a few boxes: a box is
skipped when it holds no vertex, lies beyond the bound, or holds only vertices of the
component searched from (``box_label``: the one label of its vertices, -1 when mixed).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import numpy as np
import taichi as ti

from .types import f64_1d, f64_2d, i32_1d, i32_2d, i64_1d, i64_2d


@ti.func
def _skipped(qx: ti.f64, qy: ti.f64, i: ti.i32, own: ti.i32, bound: ti.f64, centers: ti.template(),
             sides: ti.template(), vstart: ti.template(), vend: ti.template(),
             box_label: ti.template()) -> ti.i32:
    h = sides[i] * 0.5
    gx = ti.max(ti.abs(qx - centers[i, 0]) - h, 0.0)
    gy = ti.max(ti.abs(qy - centers[i, 1]) - h, 0.0)
    # the gap is shrunk by 1e-12 against its rounding: a box is pruned only when clearly out
    return int(vend[i] == vstart[i] or box_label[i] == own
               or (gx * gx + gy * gy) * (1.0 - 1e-12) > bound)


#: Squared distances within this relative (and, below the normal range, absolute) margin of
#: each other may order pairs differently from their hypot lengths.
REL, ABS = 1e-12, 1e-300


@ti.func
def _margin(d: ti.f64) -> ti.f64:
    return d * (1 + REL) + ABS


@ti.kernel
def nearest_foreign(
    cptr: i64_1d,
    parts: i64_1d,
    pstart: i64_1d,
    grouped: i32_1d,
    own_of: i32_1d,
    lab0: i32_1d,
    root: i32_1d,
    box_label: i32_1d,
    sorted_pts: f64_2d,
    centers: f64_2d,
    sides: f64_1d,
    vstart: i32_1d,
    vend: i32_1d,
    is_leaf: i32_1d,
    skip: i32_1d,
    leaf_at: i32_1d,
    parent: i32_1d,
    lb: f64_1d,
    best: f64_1d,
    pair: i64_2d,
    clear: i32_1d,
):
    """For the t-th queried component (current label ``own_of[t]``; its vertices: the
    original components ``parts[cptr[t]:cptr[t + 1]]``, original component c at the sorted
    positions ``grouped[pstart[c]:pstart[c + 1]]``; the current label of position j is
    ``root[lab0[j]]``): ``best[t]``, the least squared distance to a vertex of another
    component, ``pair[t]`` (sorted positions inside, outside) of a pair at it, and
    ``clear[t]`` = 1 when every other pair lies beyond :func:`_margin` of it (then that pair
    is the shortest under any order that agrees with the squared distances up to the
    margin), else 0.

    The Morton neighbours of all members bound ``best`` first (``cap``); each member walks
    only the subtree of the smallest box about it that holds the ball of the current bound
    (found from its leaf, ``leaf_at`` per sorted position, up by ``parent``): a vertex
    outside that box lies beyond the bound, where the whole walk would prune it too, and a
    box of the member's own component is passed over at once, so interior members of large
    components cost a few box tests. ``lb`` (per sorted position, kept across Borůvka
    rounds) is a lower bound on the squared distance from the vertex to any vertex of
    another component: the distance to the sides of the largest box about it that holds only
    its component's vertices (``box_label``), or what its walk left there (the least
    distance it met or, if less, the bound beyond which it pruned); components only merge,
    so it stays a lower bound, and a member whose ``lb`` exceeds the bound is passed over
    without a walk. The bound only prunes
    pairs beyond ``min(b2, margin(best))``, so ``best`` and ``clear`` are the exhaustive
    search's."""
    nboxes = sides.shape[0]
    nv = sorted_pts.shape[0]
    for t in range(cptr.shape[0] - 1):
        own = own_of[t]
        b1 = ti.f64(ti.math.inf)  # the two least squared distances over distinct pairs
        b2 = ti.f64(ti.math.inf)
        cap = ti.f64(ti.math.inf)  # a bound on b1 from the Morton neighbours
        p1 = ti.i64(-1)
        j1 = ti.i64(-1)
        k = cptr[t]
        while k < cptr[t + 1]:  # (i64 ranges: a for loop would narrow them to i32)
            c = parts[k]
            r = pstart[c]
            while r < pstart[c + 1]:
                p = grouped[r]
                qx, qy = sorted_pts[p, 0], sorted_pts[p, 1]
                for off in ti.static((-1, 1)):
                    j = p + off
                    if 0 <= j < nv:
                        if root[lab0[j]] != own:
                            dx = sorted_pts[j, 0] - qx
                            dy = sorted_pts[j, 1] - qy
                            cap = ti.min(cap, dx * dx + dy * dy)
                r += 1
            k += 1
        k = cptr[t]
        while k < cptr[t + 1]:
            c = parts[k]
            r = pstart[c]
            while r < pstart[c + 1]:
                p = grouped[r]
                bound = ti.min(b2, _margin(ti.min(b1, cap)))
                qx, qy = sorted_pts[p, 0], sorted_pts[p, 1]
                if lb[p] <= bound:
                    # the largest box about p of p's component alone: every vertex of
                    # another one lies beyond its sides
                    b = leaf_at[p]
                    top = -1
                    while b >= 0 and box_label[b] == own:
                        top = b
                        b = parent[b]
                    if top >= 0:
                        inner = (sides[top] * 0.5 - ti.max(ti.abs(qx - centers[top, 0]),
                                                           ti.abs(qy - centers[top, 1]))
                                 - 1e-9 * sides[top])
                        if inner > 0:
                            lb[p] = ti.max(lb[p], inner * inner * (1.0 - 1e-12))
                if lb[p] <= bound:
                    # the smallest box about p that holds the ball of the bound: every
                    # vertex outside it lies beyond the bound, so only its subtree is walked
                    i = 0
                    end = nboxes
                    b = leaf_at[p]
                    while b >= 0:
                        inner = (sides[b] * 0.5 - ti.max(ti.abs(qx - centers[b, 0]),
                                                         ti.abs(qy - centers[b, 1]))
                                 - 1e-9 * sides[b])  # to its sides, less a rounding slack
                        if inner > 0 and inner * inner > bound:
                            i = b
                            end = skip[b]
                            b = -1
                        else:
                            b = parent[b]
                    met = ti.f64(ti.math.inf)  # the least distance this walk meets
                    while i < end:
                        bound = ti.min(b2, _margin(ti.min(b1, cap)))
                        if _skipped(qx, qy, i, own, bound, centers, sides, vstart, vend,
                                    box_label):
                            i = skip[i]
                        elif is_leaf[i]:
                            for j in range(vstart[i], vend[i]):
                                if root[lab0[j]] != own:
                                    dx = sorted_pts[j, 0] - qx
                                    dy = sorted_pts[j, 1] - qy
                                    d = dx * dx + dy * dy
                                    met = ti.min(met, d)
                                    if d < b1:
                                        b2 = b1
                                        b1 = d
                                        p1 = p
                                        j1 = j
                                    elif d < b2:
                                        b2 = d
                            i = skip[i]
                        else:
                            i += 1
                    # every vertex of another component not met lies beyond the last bound
                    # (bounds only shrink, and the last is at least this one)
                    bound = ti.min(b2, _margin(ti.min(b1, cap)))
                    lb[p] = ti.max(lb[p], ti.min(met, bound))
                r += 1
            k += 1
        best[t] = b1
        pair[t, 0] = p1
        pair[t, 1] = j1
        clear[t] = int(b2 > _margin(b1))


@ti.kernel
def foreign_pairs(
    qptr: i64_1d,
    members: i32_1d,
    label: i32_1d,
    box_label: i32_1d,
    sorted_pts: f64_2d,
    centers: f64_2d,
    sides: f64_1d,
    vstart: i32_1d,
    vend: i32_1d,
    is_leaf: i32_1d,
    skip: i32_1d,
    bound: f64_1d,
    fill: ti.i32,
    start: i64_1d,
    counts: i64_1d,
    out: i64_2d,
):
    """The pairs (sorted position in the t-th queried component, sorted position outside)
    at squared distance <= ``bound[t]``, for the components :func:`nearest_foreign` leaves
    unclear: ``fill == 0`` counts them into ``counts[t]``, ``fill == 1`` writes them at
    ``out[start[t]:]`` (members in order, each member's mates in box order)."""
    nboxes = sides.shape[0]
    for t in range(qptr.shape[0] - 1):
        own = label[members[qptr[t]]]
        bd = bound[t]
        k = ti.i64(0)
        r = qptr[t]
        while r < qptr[t + 1]:
            p = members[r]
            qx, qy = sorted_pts[p, 0], sorted_pts[p, 1]
            i = 0
            while i < nboxes:
                if _skipped(qx, qy, i, own, bd, centers, sides, vstart, vend, box_label):
                    i = skip[i]
                elif is_leaf[i]:
                    for j in range(vstart[i], vend[i]):
                        if label[j] != own:
                            dx = sorted_pts[j, 0] - qx
                            dy = sorted_pts[j, 1] - qy
                            if dx * dx + dy * dy <= bd:
                                if fill:
                                    out[start[t] + k, 0] = p
                                    out[start[t] + k, 1] = j
                                k += 1
                    i = skip[i]
                else:
                    i += 1
            r += 1
        if not fill:
            counts[t] = k


@ti.func
def _children_label(i: ti.i32, vstart: ti.template(), vend: ti.template(),
                    children: ti.template(), out: ti.template()) -> ti.i32:
    """The one label of box i's non-empty children (``out``), or -1 when they differ."""
    res = -2  # no non-empty child seen yet
    for q in range(4):
        c = children[i, q]
        if c >= 0 and vend[c] > vstart[c] and res != -1:
            if res == -2:
                res = out[c]
            elif out[c] != res:
                res = -1
    if res == -2:
        res = -1
    return res


def box_labels(label, vstart, vend, children, is_leaf, out) -> None:
    """Per box, the one component ``label`` of all its vertices (sorted positions
    ``vstart:vend``), or -1 when they are mixed or there are none, into ``out``: leaves scan
    their vertices, the other boxes combine their children's (whose ranges make up theirs);
    :func:`box_labels_mapped` with no base and the identity map."""
    label = np.ascontiguousarray(label, np.int32)
    top = int(label.max()) + 1 if len(label) else 1
    box_labels_mapped(label, np.arange(top, dtype=np.int32), np.full(len(out), -1, np.int32),
                      vstart, vend, children, is_leaf, out)


@ti.kernel
def box_labels_mapped(lab0: i32_1d, root: i32_1d, base: i32_1d, vstart: i32_1d,
                      vend: i32_1d, children: i32_2d, is_leaf: i32_1d, out: i32_1d):
    """Per box, the one label (``root[lab0[j]]`` at sorted position j) of all its vertices
    (sorted positions ``vstart:vend``), or -1 when they are mixed or there are none: a leaf
    with a label in ``base`` (the box labels of ``lab0``, or -1) takes its image, the other
    leaves scan their vertices, the other boxes combine their children's (whose ranges make
    up theirs). One thread, in reverse pre-order (children before their parent)."""
    ti.loop_config(serialize=True)
    for k in range(out.shape[0]):
        i = out.shape[0] - 1 - k
        res = -1
        if vend[i] > vstart[i]:
            if is_leaf[i]:
                if base[i] >= 0:
                    res = root[base[i]]
                else:
                    res = root[lab0[vstart[i]]]
                    for j in range(vstart[i] + 1, vend[i]):
                        if root[lab0[j]] != res:
                            res = -1
            else:
                res = _children_label(i, vstart, vend, children, out)
        out[i] = res
