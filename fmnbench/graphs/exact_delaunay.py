"""An exact Delaunay triangulation for the inputs Qhull refuses although they are not collinear:
points spanning many scales, e.g. a cluster of side 1e-9 and a point at 1e9 (Qhull's tolerance
is relative to the largest coordinate, so it sees the cluster as one point on a line).

The points nearest the median (a "core" Qhull triangulates, in its own unit box) are
triangulated by Qhull; the others are inserted one at a time, nearest first, by Bowyer-Watson:
the triangles whose circumcircle holds the new point strictly, and the hull edges it sees
strictly from outside, are replaced by the fan from the point to the cavity's boundary. The
predicates (orientation, in-circle) are exact: an f64 evaluation with Shewchuk's error bounds,
and rational arithmetic (:class:`fractions.Fraction`) where the bound cannot decide.

Exact insertion costs O(triangles) per point, so at most :data:`EXACT_MAX` points are inserted
exactly; beyond that the input is refused with a clear error.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

__all__ = ["EXACT_MAX", "exact_triangles", "unit_scaled"]

#: Most points inserted exactly (O(N^2) in all).
EXACT_MAX = 3000
_CCW = 3.3306690738754716e-16  # (3 + 16 eps) eps
_ICC = 1.1102230246251577e-15  # (10 + 96 eps) eps


def unit_scaled(p: np.ndarray) -> np.ndarray:
    """``p`` scaled by a power of two to coordinates of magnitude below 1: exact (no shift,
    unlike Qhull's unit box, which would round a cluster far from the box corner), and the
    f64 filters below cannot overflow."""
    top = float(np.abs(p).max()) if len(p) else 0.0
    return np.ldexp(p, -np.frexp(top)[1]) if top > 0 else p


def _orient(p: np.ndarray, a, b, c) -> np.ndarray:
    """Exact signs of orient(a, b, c) for index arrays (1 = counter-clockwise)."""
    a, b, c = (np.atleast_1d(np.asarray(x, dtype=np.int64)) for x in (a, b, c))
    l = (p[b, 0] - p[a, 0]) * (p[c, 1] - p[a, 1])
    r = (p[b, 1] - p[a, 1]) * (p[c, 0] - p[a, 0])
    det = l - r
    s = np.sign(det).astype(np.int64)
    for k in np.flatnonzero(np.abs(det) <= _CCW * (np.abs(l) + np.abs(r))):
        (ax, ay), (bx, by), (cx, cy) = (map(Fraction, p[i].tolist()) for i in (a[k], b[k], c[k]))
        d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        s[k] = (d > 0) - (d < 0)
    return s


def _incircle(p: np.ndarray, tris: np.ndarray, f: int) -> np.ndarray:
    """Exact signs of incircle(a, b, c, f) for counter-clockwise triangles (1 = strictly
    inside the circumcircle)."""
    d = p[f]
    ad, bd, cd = (p[tris[:, k]] - d for k in range(3))
    al, bl, cl = ((x ** 2).sum(axis=1) for x in (ad, bd, cd))
    m_a = bd[:, 0] * cd[:, 1] - cd[:, 0] * bd[:, 1]
    m_b = cd[:, 0] * ad[:, 1] - ad[:, 0] * cd[:, 1]
    m_c = ad[:, 0] * bd[:, 1] - bd[:, 0] * ad[:, 1]
    det = al * m_a + bl * m_b + cl * m_c
    perm = (al * (np.abs(bd[:, 0] * cd[:, 1]) + np.abs(cd[:, 0] * bd[:, 1]))
            + bl * (np.abs(cd[:, 0] * ad[:, 1]) + np.abs(ad[:, 0] * cd[:, 1]))
            + cl * (np.abs(ad[:, 0] * bd[:, 1]) + np.abs(bd[:, 0] * ad[:, 1])))
    s = np.sign(det).astype(np.int64)
    dx, dy = map(Fraction, d.tolist())
    for k in np.flatnonzero(np.abs(det) <= _ICC * perm):
        rows = [[Fraction(x) - dx, Fraction(y) - dy] for x, y in p[tris[k]].tolist()]
        (ax, ay), (bx, by), (cx, cy) = rows
        e = ((ax * ax + ay * ay) * (bx * cy - cx * by) + (bx * bx + by * by) * (cx * ay - ax * cy)
             + (cx * cx + cy * cy) * (ax * by - bx * ay))
        s[k] = (e > 0) - (e < 0)
    return s


def _insert(p: np.ndarray, tris: np.ndarray, f: int) -> np.ndarray:
    """Bowyer-Watson insertion of point ``f`` into the Delaunay triangles ``tris`` (ccw)."""
    n = len(p)
    conflict = _incircle(p, tris, f) > 0
    src = tris.reshape(-1)
    dst = tris[:, [1, 2, 0]].reshape(-1)
    owner = np.repeat(np.arange(len(tris)), 3)
    key = src * n + dst
    order = np.argsort(key)
    twin_key = dst * n + src
    pos = np.searchsorted(key[order], twin_key)
    pos = np.minimum(pos, len(key) - 1)
    has_twin = key[order][pos] == twin_key
    twin_owner = np.where(has_twin, owner[order][pos], -1)
    hull = ~has_twin
    sees = np.zeros(len(src), dtype=bool)
    if hull.any():
        sees[hull] = _orient(p, src[hull], dst[hull], np.full(int(hull.sum()), f)) < 0
    mine = conflict[owner]
    other = np.zeros(len(src), dtype=bool)
    other[has_twin] = conflict[twin_owner[has_twin]]
    # boundary edges of the cavity: conflict triangle on one side only (a visible hull edge
    # counts as a conflict on its outer side)
    inner = mine & ~other & ~(hull & sees)
    outer = hull & sees & ~mine
    new = [np.stack([src[inner], dst[inner], np.full(int(inner.sum()), f)], axis=1),
           np.stack([dst[outer], src[outer], np.full(int(outer.sum()), f)], axis=1)]
    new = np.concatenate(new)
    if len(new):
        new = new[_orient(p, new[:, 0], new[:, 1], new[:, 2]) != 0]  # f on a hull segment
    return np.concatenate([tris[~conflict], new])


def _ccw(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3).copy()
    flip = _orient(p, tris[:, 0], tris[:, 1], tris[:, 2]) < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return tris


def _core(p: np.ndarray, order: np.ndarray, qhull):
    """Triangles (global indices) of the largest prefix of ``order`` Qhull triangulates with
    every point used, and that prefix's length; ``(None, 0)`` when none does."""
    n = len(order)
    k = 1
    while n - k >= 3:
        idx = order[: n - k]
        tri = qhull(p[idx])
        if tri is not None and len(tri.simplices) and len(tri.coplanar) == 0:
            return idx[np.asarray(tri.simplices, dtype=np.int64)], n - k
        k *= 2
    return None, 0


def _seed_triangle(p: np.ndarray, order: np.ndarray):
    """The first three points along ``order`` that are not collinear (as a ccw triangle)."""
    a, b = int(order[0]), int(order[1])
    rest = order[2:]
    s = _orient(p, np.full(len(rest), a), np.full(len(rest), b), rest)
    nz = np.flatnonzero(s != 0)
    if len(nz) == 0:
        return None, order
    c = int(rest[nz[0]])
    tri = _ccw(p, np.array([[a, b, c]]))
    return tri, np.concatenate([order[:2], [c], np.delete(rest, nz[0])])


def exact_triangles(p: np.ndarray, qhull, first=None):
    """Delaunay triangles (ccw, (T, 3) int64) of distinct, not exactly collinear points ``p``
    (working coordinates, scaled by :func:`unit_scaled`), ``qhull(points)`` giving a scipy
    triangulation or None.
    ``first``: Qhull's triangulation of all of ``p`` that left some points out ("coplanar"):
    its triangles are the core and the points left out are inserted. Raises ValueError when
    more than :data:`EXACT_MAX` points would be inserted exactly."""
    n = len(p)
    centre = np.median(p, axis=0)
    dist = np.abs(p - centre).max(axis=1)
    order = np.lexsort((np.arange(n), dist)).astype(np.int64)
    if first is not None:
        tris = np.asarray(first.simplices, dtype=np.int64)
        left_out = np.zeros(n, dtype=bool)
        left_out[np.asarray(first.coplanar, dtype=np.int64).reshape(-1, 3)[:, 0]] = True
        order = np.concatenate([order[~left_out[order]], order[left_out[order]]])
        m = n - int(left_out.sum())
    else:
        tris, m = _core(p, order, qhull)
    if tris is None:
        tris, order = _seed_triangle(p, order)
        m = 3
    if tris is None:
        raise ValueError("exact Delaunay triangulation: the points are collinear")
    if n - m > EXACT_MAX:
        raise ValueError(
            f"these {n} points span too many scales for Qhull (e.g. a tight cluster and far "
            f"points), and {n - m} of them would need exact insertion (at most {EXACT_MAX}): "
            "triangulate the clusters separately or rescale the input")
    tris = _ccw(p, tris)
    for f in order[m:].tolist():
        tris = _insert(p, tris, f)
    return tris
