"""Taichi kernel of the Gabriel test over a triangulation (triangles and their neighbours).

A Delaunay edge ``uv`` is Gabriel (no other point in its CLOSED diametral disk, the project's
reading: :func:`fmnbench.graphs.proximity.gabriel`) iff each apex ``w`` of its one or two
triangles has ``(u - w)·(v - w) > 0``: a point of the closed disk on the side of a triangle
whose apex sees ``uv`` under less than 90 degrees lies strictly inside that triangle's
circumcircle, which a Delaunay triangle's does not hold. So two dot products per edge decide
it, whichever Delaunay triangulation (Qhull, Triangle, CGAL) is given.
"""

import taichi as ti

from .types import f64_2d, i32_1d, i32_2d


@ti.func
def _sees_obtuse(points: ti.template(), w: ti.i32, u: ti.i32, v: ti.i32) -> ti.i32:
    """1 when the apex ``w`` lies in the closed diametral disk of ``uv`` (angle >= 90°)."""
    ax = points[u, 0] - points[w, 0]
    ay = points[u, 1] - points[w, 1]
    bx = points[v, 0] - points[w, 0]
    by = points[v, 1] - points[w, 1]
    return ti.cast(ax * bx + ay * by <= 0.0, ti.i32)


@ti.kernel
def gabriel_keep(points: f64_2d, tri: i32_2d, nbr: i32_2d, keep: i32_1d):
    """``keep[3 t + k] = 1`` when the edge of triangle ``t`` opposite its corner ``k`` is
    Gabriel and ``t`` owns it (``t`` is the lower of its two triangles, or it is on the hull:
    ``nbr[t, k] = -1``; ``nbr[t, k]`` is the triangle across that edge), else 0."""
    for t in range(tri.shape[0]):
        for k in ti.static(range(3)):
            w = tri[t, k]
            u = tri[t, (k + 1) % 3]
            v = tri[t, (k + 2) % 3]
            o = nbr[t, k]
            alive = 0
            if o < 0 or t < o:
                alive = 1 - _sees_obtuse(points, w, u, v)
                if o >= 0 and alive == 1:
                    a = tri[o, 0]
                    if a == u or a == v:
                        a = tri[o, 1]
                        if a == u or a == v:
                            a = tri[o, 2]
                    alive = 1 - _sees_obtuse(points, a, u, v)
            keep[3 * t + k] = alive
