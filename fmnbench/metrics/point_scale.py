"""The length scale of a point set, to tell a user when a radius is far from it.

``--r`` is in the point file's own coordinate units, so ``--r 0.14`` on positions in metres
gives an empty graph; :func:`radius_scale_note` says so in one line.
"""

from __future__ import annotations

import numpy as np


def median_nearest_neighbour(points) -> float:
    """The median over the points of the distance to the nearest other point (0 for
    coincident points); NaN for fewer than two points."""
    from scipy.spatial import cKDTree

    p = np.asarray(points, np.float64)
    if len(p) < 2:
        return float("nan")
    dist, _ = cKDTree(p).query(p, k=2)
    return float(np.median(dist[:, 1]))


def diameter(points) -> float:
    """The largest distance between two of the points (exact: over the convex hull's vertices,
    or the two extreme points when they are collinear); 0 for fewer than two points."""
    from scipy.spatial import ConvexHull, QhullError

    p = np.asarray(points, np.float64)
    if len(p) < 2:
        return 0.0
    try:
        ext = p[ConvexHull(p).vertices]
    except (QhullError, ValueError):  # collinear or too few: the ends of the segment
        order = np.lexsort((p[:, 1], p[:, 0]))
        ext = p[[order[0], order[-1]]]
    d = ext[:, None, :] - ext[None, :, :]
    return float(np.sqrt((d ** 2).sum(-1).max()))


def radius_scale_note(points, r: float, n_edges: int) -> str | None:
    """A one-line note when the radius ``r`` lies below the median nearest-neighbour distance
    of ``points`` (most points get no link) or above their diameter (r limits nothing); None
    when it lies between."""
    if r is None or len(points) < 2:
        return None
    nn = median_nearest_neighbour(points)
    if r < nn:
        return (f"r = {r:.4g} is below the median nearest-neighbour distance {nn:.4g} of these "
                f"points (r is in their coordinate units): most points have no link within r; "
                f"the graph has {n_edges} edge(s)")
    diam = diameter(points)
    if r > diam:
        return (f"r = {r:.4g} is above the diameter {diam:.4g} of these points (r is in their "
                f"coordinate units): every pair lies within r, so r limits nothing; the graph "
                f"has {n_edges} edge(s)")
    return None
