"""Delaunay triangulations from other engines than Qhull, and the Gabriel graph from any of
them through a Taichi kernel (:func:`fmnbench.kernels.triangulation.gabriel_keep`).

Engines: ``"qhull"`` (scipy, the default baseline everywhere), ``"triangle"`` (Shewchuk's
Triangle through PyPI ``triangle``: its C code is free for research only, so it is an
optional peer, ``pip install fmnbench[peers]``, never a requirement), ``"cgal"`` (PyPI
``cgal``'s SWIG bindings: points enter one Python object at a time, so it is slow, kept as a
third check of the triangulation). :func:`available_engines` lists those importable.

Everything runs on the distinct locations in the working frame, as
:mod:`fmnbench.graphs.proximity` does; repeated points are joined to their first copy the same
way, and inputs that module treats specially (fewer than 3 locations, collinear, Qhull's
left-out near-coincident points) go through it, so ``gabriel_edges_by(points, e)`` is the edge
set of :func:`fmnbench.graphs.proximity.gabriel` for every engine.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from ..core import runtime
from ..core.graph import Graph
from ..core.validate import as_points, check_choice
from . import proximity as P

ENGINES = ("qhull", "triangle", "cgal")


def available_engines() -> list[str]:
    """The engines of :data:`ENGINES` whose package imports here (``qhull`` always)."""
    mods = {"qhull": "scipy", "triangle": "triangle", "cgal": "CGAL"}
    return [e for e in ENGINES if importlib.util.find_spec(mods[e]) is not None]


def _require(engine: str):
    check_choice(engine, ENGINES, "engine")
    if engine not in available_engines():
        pkg = {"triangle": "triangle", "cgal": "cgal"}[engine]
        raise ValueError(f"Delaunay engine {engine!r} needs the optional package {pkg!r} "
                         "(pip install 'fmnbench[peers]')")


def _neighbors(tri: np.ndarray) -> np.ndarray:
    """``nbr[t, k]``: the triangle across the edge of ``t`` opposite corner ``k``, -1 on the
    hull (for engines that do not report it)."""
    t_count = len(tri)
    u = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]]).astype(np.int64)
    v = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]]).astype(np.int64)
    key = np.minimum(u, v) * (int(tri.max()) + 1) + np.maximum(u, v)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    same = np.flatnonzero(ks[1:] == ks[:-1])
    nbr = np.full(3 * t_count, -1, dtype=np.int64)
    a, b = order[same], order[same + 1]
    nbr[a] = b % t_count
    nbr[b] = a % t_count
    # slot i*T + t holds corner i of triangle t
    return np.ascontiguousarray(nbr.reshape(3, t_count).T, dtype=np.int32)


def triangulation(upts: np.ndarray, engine: str = "qhull"):
    """``(triangles, neighbours)`` (int32, ``(T, 3)``) of distinct locations, or None where
    :mod:`fmnbench.graphs.proximity` handles the input itself (fewer than 3 locations,
    collinear, or Qhull leaving near-coincident points out)."""
    _require(engine)
    if len(upts) < 3 or P._exactly_collinear(upts):
        return None
    if engine == "qhull":
        tri = P._triangulate(upts)
        if tri is None or len(tri.coplanar):
            return None
        return (np.ascontiguousarray(tri.simplices, dtype=np.int32),
                np.ascontiguousarray(tri.neighbors, dtype=np.int32))
    if engine == "triangle":
        import triangle

        out = triangle.triangulate({"vertices": np.ascontiguousarray(upts)}, "Qn")
        tri = np.ascontiguousarray(out["triangles"], dtype=np.int32)
        if len(np.unique(tri)) != len(upts):  # a location left out: not expected
            return None
        return tri, np.ascontiguousarray(out["neighbors"], dtype=np.int32)
    from CGAL.CGAL_Kernel import Point_2
    from CGAL.CGAL_Triangulation_2 import Delaunay_triangulation_2

    dt = Delaunay_triangulation_2()
    dt.insert([Point_2(float(x), float(y)) for x, y in upts])
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(upts)}
    rows = []
    for f in dt.finite_faces():
        rows.append([index[(f.vertex(i).point().x(), f.vertex(i).point().y())]
                     for i in range(3)])
    tri = np.asarray(rows, dtype=np.int32).reshape(-1, 3)
    return tri, _neighbors(tri)


def _triangle_edges(tri: np.ndarray, nbr: np.ndarray) -> np.ndarray:
    """Each edge of the triangulation once: the one opposite corner ``k`` of triangle ``t``
    when ``t`` is the lower of its triangles or it is on the hull (no sort needed)."""
    t = np.arange(len(tri))[:, None]
    own = (nbr < 0) | (t < nbr)
    tt, k = np.nonzero(own)
    return np.stack([tri[tt, (k + 1) % 3], tri[tt, (k + 2) % 3]], axis=1).astype(np.int64)


def gabriel_from_triangulation(upts: np.ndarray, tri: np.ndarray, nbr: np.ndarray) -> np.ndarray:
    """Gabriel edges (closed disks) of a Delaunay triangulation of ``upts`` (each edge once,
    ``(E, 2)`` int64), by the two-apex test in a Taichi kernel."""
    runtime.ensure_init()
    from ..kernels import triangulation as K

    keep = np.empty(3 * len(tri), dtype=np.int32)
    K.gabriel_keep(np.ascontiguousarray(upts, dtype=np.float64), tri, nbr, keep)
    idx = np.flatnonzero(keep)
    t, k = idx // 3, idx % 3
    return np.stack([tri[t, (k + 1) % 3], tri[t, (k + 2) % 3]], axis=1).astype(np.int64)


def delaunay_edges_by(points, engine: str = "qhull") -> np.ndarray:
    """Delaunay edges from ``engine`` (not canonicalised; original point indices)."""
    upts, rep, inv = P._work_unique(as_points(points))
    tt = triangulation(upts, engine)
    if tt is None:
        return P._lift(P._unique_delaunay_edges(upts), rep, inv)
    return P._lift(_triangle_edges(*tt), rep, inv)


def gabriel_edges_by(points, engine: str = "qhull") -> np.ndarray:
    """Gabriel edges from ``engine``'s triangulation and the kernel (not canonicalised)."""
    upts, rep, inv = P._work_unique(as_points(points))
    tt = triangulation(upts, engine)
    if tt is None:
        return P._lift(P._unique_gabriel_edges(upts), rep, inv)
    return P._lift(gabriel_from_triangulation(upts, *tt), rep, inv)


def gabriel_by(points, engine: str = "qhull") -> Graph:
    """The Gabriel graph (name ``"G"``) through ``engine`` and the kernel: the edges of
    :func:`fmnbench.graphs.proximity.gabriel`."""
    pts = as_points(points)
    return Graph.from_edges(pts, gabriel_edges_by(pts, engine), name="G")


def delaunay_by(points, engine: str = "qhull") -> Graph:
    """The Delaunay graph (name ``"D"``) from ``engine``."""
    pts = as_points(points)
    return Graph.from_edges(pts, delaunay_edges_by(pts, engine), name="D")
