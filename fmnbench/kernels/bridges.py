"""Taichi kernels of the FMN's bridges by Borůvka rounds on the quad-tree
(:func:`fmnbench.graphs.fmn_parts.bridge_edges`, route ``"tree"``): for each queried
component, the shortest squared distance from its vertices to a vertex of another component,
then every pair within a bound of it (count, then fill): one kernel, three modes.

Vertices are addressed by their position in the Morton-sorted order (``sorted_pts``, with the
component ``label`` per position). A component's vertices are searched one after the other on
one thread, sharing the best distance so far, so most walks end after a few boxes: a box is
skipped when it holds no vertex, lies beyond the bound, or holds only vertices of the
component searched from (``box_label``: the one label of its vertices, -1 when mixed).
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import f64_1d, f64_2d, i32_1d, i64_1d, i64_2d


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


#: :func:`foreign_pairs` modes.
BEST, COUNT, FILL = 0, 1, 2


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
    mode: ti.i32,
    bound: f64_1d,
    start: i64_1d,
    counts: i64_1d,
    out: i64_2d,
):
    """Walks from the vertices of the t-th queried component (sorted positions
    ``members[qptr[t]:qptr[t + 1]]``) to the vertices of other components. ``mode`` BEST
    writes the least squared distance into ``bound[t]`` (the Morton neighbours seed it);
    COUNT counts the pairs at squared distance <= ``bound[t]`` into ``counts[t]``; FILL
    writes them (sorted position in the component, sorted position outside) at
    ``out[start[t]:]``, members in order, each member's mates in box order."""
    nboxes = sides.shape[0]
    nv = sorted_pts.shape[0]
    for t in range(qptr.shape[0] - 1):
        own = label[members[qptr[t]]]
        bd = ti.f64(ti.math.inf)
        if mode != BEST:
            bd = bound[t]
        k = ti.i64(0)
        r = qptr[t]
        while r < qptr[t + 1]:  # (an i64 range: a for loop would narrow it to i32)
            p = members[r]
            qx, qy = sorted_pts[p, 0], sorted_pts[p, 1]
            if mode == BEST:
                for off in ti.static((-1, 1)):
                    j = p + off
                    if 0 <= j < nv and label[j] != own:
                        dx = sorted_pts[j, 0] - qx
                        dy = sorted_pts[j, 1] - qy
                        bd = ti.min(bd, dx * dx + dy * dy)
            i = 0
            while i < nboxes:
                if _skipped(qx, qy, i, own, bd, centers, sides, vstart, vend, box_label):
                    i = skip[i]
                elif is_leaf[i]:
                    for j in range(vstart[i], vend[i]):
                        if label[j] != own:
                            dx = sorted_pts[j, 0] - qx
                            dy = sorted_pts[j, 1] - qy
                            d = dx * dx + dy * dy
                            if mode == BEST:
                                bd = ti.min(bd, d)
                            elif d <= bd:
                                if mode == FILL:
                                    out[start[t] + k, 0] = p
                                    out[start[t] + k, 1] = j
                                k += 1
                    i = skip[i]
                else:
                    i += 1
            r += 1
        if mode == BEST:
            bound[t] = bd
        elif mode == COUNT:
            counts[t] = k
