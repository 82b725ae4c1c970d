"""Delaunay graphs of inputs Qhull refuses: points spanning many scales get the exact
triangulation (checked against exact rational empty-circle and hull-count oracles), points
rounded onto a line still get the path."""

import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.validate import PrecisionWarning
from fmnbench.graphs import exact_delaunay
from fmnbench.graphs.proximity import _triangulate, _work_unique


def _exact(p):
    return [(Fraction(x), Fraction(y)) for x, y in np.asarray(p, dtype=float).tolist()]


def _orient(a, b, c):
    d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (d > 0) - (d < 0)


def _in_circle(a, b, c, d):
    rows = [(x[0] - d[0], x[1] - d[1]) for x in (a, b, c)]
    (ax, ay), (bx, by), (cx, cy) = rows
    e = ((ax * ax + ay * ay) * (bx * cy - cx * by) + (bx * bx + by * by) * (cx * ay - ax * cy)
         + (cx * cx + cy * cy) * (ax * by - bx * ay))
    return (e > 0) - (e < 0)


def _hull_size(q):
    """Points on the convex hull's boundary (Andrew's monotone chain, exact, collinear
    boundary points kept)."""
    pts = sorted(set(q))

    def chain(seq):
        out = []
        for x in seq:
            while len(out) >= 2 and _orient(out[-2], out[-1], x) < 0:
                out.pop()
            out.append(x)
        return out

    return len(chain(pts)) + len(chain(pts[::-1])) - 2


def _check_delaunay(upts, tris):
    """Every triangle is ccw and non-degenerate, no point lies strictly inside its circumcircle,
    and the triangles tile the hull (T = 2n - 2 - h)."""
    q = _exact(upts)
    for a, b, c in tris.tolist():
        assert _orient(q[a], q[b], q[c]) > 0
        for k in range(len(q)):
            if k not in (a, b, c):
                assert _in_circle(q[a], q[b], q[c], q[k]) <= 0
    assert len(tris) == 2 * len(q) - 2 - _hull_size(q)


def _cluster_and_far(seed, n_cluster, side, far):
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(0, side, (n_cluster, 2)), np.asarray(far, float)])


def test_the_issue_input_is_triangulated_exactly():
    # issue 20: 200 points in [0, 1e-9]^2 and one at (1e9, 1e9) gave a path of 200 edges
    p = _cluster_and_far(0, 200, 1e-9, [[1e9, 1e9]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        g = fb.delaunay(p)
    cluster = fb.delaunay(p[:200])
    assert g.n_edges > 2 * len(p)  # a triangulation, not the path
    far_edges = g.edges[g.edges[:, 1] == 200]
    assert cluster.edge_set() >= g.edge_set() - set(map(tuple, far_edges.tolist()))
    assert fb.crossings(g) == 0 and fb.crossings(fb.gabriel(p)) == 0
    assert fb.gabriel(p).edge_set() <= g.edge_set()


@pytest.mark.parametrize("far", [[[1e9, 1e9]], [[1e9, 0.0], [-1e9, 3e8]], [[5e-10, 1e8]]])
def test_many_scales_against_exact_oracle(far):
    p = _cluster_and_far(1, 40, 1e-9, far)
    upts, _, _ = _work_unique(p)
    tri = _triangulate(upts)
    _check_delaunay(_unit(upts), np.asarray(tri.simplices))


def _unit(upts):
    return exact_delaunay.unit_scaled(upts)


@settings(max_examples=15)
@given(st.integers(0, 2**32 - 1), st.integers(5, 25), st.integers(3, 12), st.integers(1, 3))
def test_exact_insertion_is_delaunay(seed, n, scale_exp, n_far):
    """Clusters of side 10**-scale_exp and 1-3 far points, including lattice clusters (ties)."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        cluster = rng.integers(0, 4, (n, 2)) * 10.0**-scale_exp
    else:
        cluster = rng.uniform(0, 10.0**-scale_exp, (n, 2))
    far = rng.uniform(-1, 1, (n_far, 2)) * 10.0**scale_exp
    upts, _, _ = _work_unique(np.concatenate([cluster, far]))
    if len(upts) < 3:
        return
    q = _unit(upts)
    # insert every point but the first three exactly (the core path is bypassed)
    tris = exact_delaunay.exact_triangles(q, lambda pts: None)
    _check_delaunay(q, tris)


def test_rounded_line_still_gives_the_path():
    t = np.random.default_rng(2).uniform(-1, 1, 60)
    p = np.stack([t, 0.1 * t + 1e-3], axis=1)  # rounded onto a line: Qhull refuses it
    with pytest.warns(PrecisionWarning, match="collinear to within float64"):
        g = fb.delaunay(p)
    order = np.argsort(t)
    assert g.edge_set() == {tuple(sorted(e)) for e in zip(order[:-1].tolist(),
                                                          order[1:].tolist())}


def test_too_many_exact_insertions_refused(monkeypatch):
    monkeypatch.setattr(exact_delaunay, "EXACT_MAX", 0)
    p = _cluster_and_far(3, 30, 1e-9, [[1e9, 1e9]])
    with pytest.raises(ValueError, match="span too many scales"):
        fb.delaunay(p)
