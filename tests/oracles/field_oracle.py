"""Brute-force definitions of the topology-control measures (dense N x N distance matrices,
all pairs of links with exact rational orientation signs where f64 is close to a tie),
independent of the box tree and the range kernels."""

from __future__ import annotations

from fractions import Fraction

import numpy as np


def sq_dists(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    dx = p[:, None, 0] - p[None, :, 0]
    dy = p[:, None, 1] - p[None, :, 1]
    return dx * dx + dy * dy


def radii2(points, edges):
    """Per node: squared longest link, and whether it has a link."""
    n = len(points)
    d2 = sq_dists(points)
    r2 = np.zeros(n)
    linked = np.zeros(n, dtype=bool)
    for i, j in np.asarray(edges).tolist():
        r2[i] = max(r2[i], d2[i, j])
        r2[j] = max(r2[j], d2[i, j])
        linked[i] = linked[j] = True
    return r2, linked


def _reach(points, edges) -> np.ndarray:
    """reach[u, w]: u transmits and w != u lies within r_u."""
    d2 = sq_dists(points)
    r2, linked = radii2(points, edges)
    reach = (d2 <= r2[:, None]) & linked[:, None]
    np.fill_diagonal(reach, False)
    return reach


def physical_degree(points, edges) -> np.ndarray:
    return _reach(points, edges).sum(axis=1).astype(np.int64)


def receiver(points, edges) -> np.ndarray:
    return _reach(points, edges).sum(axis=0).astype(np.int64)


def sender(points, edges) -> np.ndarray:
    d2 = sq_dists(points)
    out = [int(((d2[u] <= d2[u, v]) | (d2[v] <= d2[u, v])).sum())
           for u, v in np.asarray(edges).tolist()]
    return np.array(out, dtype=np.int64)


def _exact_sign(p, a, b, c) -> int:
    (ax, ay), (bx, by), (cx, cy) = (tuple(map(Fraction, map(float, p[i]))) for i in (a, b, c))
    det = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return (det > 0) - (det < 0)


def _signs(p, a, b, c):
    """Orientation signs of the triples, f64 where clearly away from 0, else exact."""
    det = ((p[b, 0] - p[a, 0]) * (p[c, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[c, 0] - p[a, 0]))
    scale = np.abs(p[b] - p[a]).sum(axis=1) * np.abs(p[c] - p[a]).sum(axis=1)
    s = np.sign(det).astype(np.int64)
    for k in np.flatnonzero(np.abs(det) <= 1e-9 * scale):
        s[k] = _exact_sign(p, a[k], b[k], c[k])
    return s


def crossings(points, edges) -> int:
    p = np.asarray(points, dtype=np.float64)
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    i, j = np.triu_indices(len(e), 1)
    a, b, c, d = e[i, 0], e[i, 1], e[j, 0], e[j, 1]
    distinct = (a != c) & (a != d) & (b != c) & (b != d)
    a, b, c, d = a[distinct], b[distinct], c[distinct], d[distinct]
    proper = ((_signs(p, a, b, c) * _signs(p, a, b, d) < 0)
              & (_signs(p, c, d, a) * _signs(p, c, d, b) < 0))
    return int(proper.sum())
