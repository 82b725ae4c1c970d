"""Baselines (RGG, Delaunay, Gabriel, restrictions, EMST) against brute-force oracles."""

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmnbench.core.graph import Graph
from fmnbench.graphs import proximity as B


def brute_rgg(p, r):
    n = len(p)
    return {(i, j) for i in range(n) for j in range(i + 1, n) if np.hypot(*(p[i] - p[j])) <= r}


def brute_gabriel(p):
    """O(N^3) closed-disk Gabriel test on distinct locations: (i, j) kept iff no other location
    k satisfies (p_i - p_k) . (p_j - p_k) <= 0."""
    n = len(p)
    out = set()
    for i, j in itertools.combinations(range(n), 2):
        ok = True
        for k in range(n):
            if k in (i, j):
                continue
            if np.dot(p[i] - p[k], p[j] - p[k]) <= 0:
                ok = False
                break
        if ok:
            out.add((i, j))
    return out


def grid(m, spacing=0.5):
    return np.array([[i * spacing, j * spacing] for i in range(m) for j in range(m)], float)


# ------------------------------------------------------------------------------ RGG


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("r", [0.0, 0.1, 0.3, 3.0])
def test_rgg_brute_force(seed, r):
    p = np.random.default_rng(seed).uniform(-1, 1, (80, 2))
    g = B.rgg(p, r)
    assert g.edge_set() == brute_rgg(p, r)
    assert g.name == f"RGG({r:g})"


def test_rgg_boundary_inclusive():
    p = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.25]])
    assert B.rgg(p, 0.5).edge_set() == {(0, 1), (0, 2)}
    assert B.rgg(p, 0.25).edge_set() == {(0, 2)}


def test_rgg_small():
    assert B.rgg(np.zeros((0, 2)), 1.0).n_edges == 0
    assert B.rgg([[0, 0]], 1.0).n_edges == 0


# ------------------------------------------------------------------------------ Delaunay


def test_delaunay_random_matches_scipy():
    from scipy.spatial import Delaunay

    p = np.random.default_rng(3).uniform(-1, 1, (200, 2))
    tri = Delaunay(p)
    ref = set()
    for s in tri.simplices:
        for a, b in itertools.combinations(sorted(s.tolist()), 2):
            ref.add((a, b))
    g = B.delaunay(p)
    assert g.edge_set() == ref
    assert g.name == "D"
    assert g.n_edges <= 3 * len(p) - 6


@pytest.mark.parametrize("n", [0, 1])
def test_delaunay_tiny_no_edges(n):
    assert B.delaunay(np.zeros((n, 2))).n_edges == 0


def test_delaunay_two_points():
    assert B.delaunay([[0, 0], [1, 2]]).edge_set() == {(0, 1)}


def test_delaunay_three_points():
    assert B.delaunay([[0, 0], [1, 0], [0, 1]]).edge_set() == {(0, 1), (0, 2), (1, 2)}


@pytest.mark.parametrize(
    "p",
    [
        np.c_[np.linspace(0, 1, 7), np.zeros(7)],  # horizontal
        np.c_[np.zeros(5), np.linspace(3, -1, 5)],  # vertical, decreasing
        np.c_[np.arange(6.0), 2 * np.arange(6.0) + 1],  # slanted, exact
    ],
)
def test_delaunay_collinear_is_path(p):
    rng = np.random.default_rng(0)
    perm = rng.permutation(len(p))
    q = p[perm]
    g = B.delaunay(q)
    # path along the line: consecutive points in sorted order
    order = np.lexsort((q[:, 1], q[:, 0]))
    ref = {tuple(sorted((int(a), int(b)))) for a, b in zip(order[:-1], order[1:], strict=True)}
    assert g.edge_set() == ref
    assert B.gabriel(q).edge_set() == ref
    assert nx.is_connected(g.to_networkx())


def test_delaunay_duplicates_connect_every_copy():
    p = np.array([[0, 0], [1, 0], [0, 1], [0, 0], [1, 0], [0, 0]], float)
    g = B.delaunay(p)
    # triangle on representatives 0, 1, 2 plus copies 3->0, 4->1, 5->0
    assert g.edge_set() == {(0, 1), (0, 2), (1, 2), (0, 3), (1, 4), (0, 5)}
    assert nx.is_connected(g.to_networkx())


def test_delaunay_all_same_point():
    g = B.delaunay(np.ones((4, 2)))
    assert g.edge_set() == {(0, 1), (0, 2), (0, 3)}
    assert np.all(g.lengths() == 0)


def test_delaunay_collinear_with_duplicates():
    p = np.array([[0, 0], [2, 0], [1, 0], [2, 0]], float)
    assert B.delaunay(p).edge_set() == {(0, 2), (1, 2), (1, 3)}


# ------------------------------------------------------------------------------ Gabriel


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_gabriel_brute_force_random(seed):
    p = np.random.default_rng(seed).uniform(-1, 1, (60, 2))
    g = B.gabriel(p)
    assert g.edge_set() == brute_gabriel(p)
    assert g.name == "G"
    assert g.edge_set() <= B.delaunay(p).edge_set()


@pytest.mark.parametrize("m", [2, 3, 5])
def test_gabriel_grid_closed_disk(m):
    p = grid(m)
    g = B.gabriel(p)
    ref = brute_gabriel(p)
    assert g.edge_set() == ref
    # closed disk: only the axis-parallel unit edges survive (diagonals have cocircular apexes)
    assert g.n_edges == 2 * m * (m - 1)
    assert np.allclose(g.lengths(), 0.5)


def test_gabriel_grid_differs_from_open_disk():
    p = grid(3)

    def open_disk(i, j):
        return all(np.dot(p[i] - p[k], p[j] - p[k]) >= 0 for k in range(len(p)) if k not in (i, j))

    d = B.delaunay(p).edge_set()
    open_set = {e for e in d if open_disk(*e)}
    assert open_set != B.gabriel(p).edge_set()  # the diagonals pass the open test only
    assert B.gabriel(p).edge_set() < open_set


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_gabriel_tiny(n):
    p = np.array([[0, 0], [1, 0], [0.5, 0.2]], float)[:n]
    g = B.gabriel(p)
    assert g.edge_set() == brute_gabriel(p)


def test_gabriel_right_angle_apex_removed():
    # apex exactly on the circle with diameter (0, 1)
    p = np.array([[-1, 0], [1, 0], [0, 1]], float)
    assert B.gabriel(p).edge_set() == {(0, 2), (1, 2)}


def test_gabriel_duplicates():
    p = np.array([[0, 0], [1, 0], [0.5, 0.8], [1, 0]], float)
    g = B.gabriel(p)
    assert g.edge_set() == brute_gabriel(p[:3]) | {(1, 3)}


# ------------------------------------------------------------------------------ restrict


def test_restrict():
    p = np.random.default_rng(5).uniform(-1, 1, (100, 2))
    d = B.delaunay(p)
    rd = B.restrict(d, 0.2)
    assert rd.name == "RD(0.2)"
    ref = {tuple(e) for e, l in zip(d.edges.tolist(), d.lengths(), strict=True) if l <= 0.2}
    assert rd.edge_set() == ref
    assert rd.edge_set() == d.edge_set() & B.rgg(p, 0.2).edge_set()


def test_restrict_keeps_kinds():
    p = np.array([[0, 0], [1, 0], [0, 0.1]], float)
    g = Graph.from_edges(p, [[0, 1], [0, 2]], kinds=[1, 0], name="FMN")
    r = B.restrict(g, 0.5)
    assert r.name == "RFMN(0.5)"
    assert r.edge_set() == {(0, 2)}
    assert r.kinds.tolist() == [0]


# ------------------------------------------------------------------------------ EMST


def brute_threshold(p):
    """Smallest pairwise distance r with RGG(r) connected, by scanning sorted distances."""
    n = len(p)
    if n < 2:
        return 0.0
    dists = sorted({float(np.hypot(*(p[i] - p[j]))) for i in range(n) for j in range(i + 1, n)})
    for r in dists:
        g = nx.Graph()
        g.add_nodes_from(range(n))
        g.add_edges_from(brute_rgg(p, r))
        if nx.is_connected(g):
            return r
    raise AssertionError


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_connectivity_threshold_brute_force(seed):
    p = np.random.default_rng(seed).uniform(-1, 1, (40, 2))
    assert B.connectivity_threshold(p) == pytest.approx(brute_threshold(p), rel=0, abs=0)
    assert nx.is_connected(B.rgg(p, B.connectivity_threshold(p)).to_networkx())


def test_emst_matches_networkx():
    p = np.random.default_rng(9).uniform(-1, 1, (120, 2))
    e = B.emst_edges(p)
    assert e.shape == (119, 2)
    g = nx.Graph()
    for i, j in itertools.combinations(range(len(p)), 2):
        g.add_edge(i, j, weight=float(np.hypot(*(p[i] - p[j]))))
    t = nx.minimum_spanning_tree(g)
    total = sum(d["weight"] for _, _, d in t.edges(data=True))
    ours = Graph.from_edges(p, e).lengths().sum()
    assert ours == pytest.approx(total, rel=1e-12)


def test_emst_degenerate():
    assert B.connectivity_threshold(np.zeros((0, 2))) == 0.0
    assert B.connectivity_threshold([[1, 2]]) == 0.0
    assert B.connectivity_threshold(np.zeros((5, 2))) == 0.0
    assert B.emst_edges(np.zeros((5, 2))).shape == (4, 2)
    p = np.array([[0, 0], [0, 0], [3, 0], [1, 0]], float)
    assert B.connectivity_threshold(p) == 2.0
    assert len(B.emst_edges(p)) == 3
    assert B.connectivity_threshold(np.c_[np.arange(5.0), np.zeros(5)]) == 1.0


# ------------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    "bad, word",
    [
        ([[0, 0], [np.nan, 1]], "NaN"),
        ([[0, 0], [np.inf, 1]], "infinite"),
        (np.zeros((3, 3)), "shape"),
        (np.zeros(5), "shape"),
        ([["a", "b"]], "numeric"),
    ],
)
@pytest.mark.parametrize(
    "fn", [B.delaunay, B.gabriel, B.connectivity_threshold, B.emst_edges, lambda p: B.rgg(p, 0.1)]
)
def test_bad_points(fn, bad, word):
    with pytest.raises(ValueError, match=word):
        fn(bad)


@pytest.mark.parametrize("r", [-0.1, float("nan"), float("inf"), "x", True])
def test_bad_radius(r):
    p = np.zeros((3, 2))
    with pytest.raises(ValueError, match="r must"):
        B.rgg(p, r)
    with pytest.raises(ValueError, match="r must"):
        B.restrict(B.delaunay(p), r)


# ------------------------------------------------------------------------------ properties

coords = st.floats(-1, 1, allow_nan=False, width=32)
point_sets = st.lists(st.tuples(coords, coords), min_size=0, max_size=25).map(
    lambda xs: np.array(xs, dtype=np.float64).reshape(-1, 2)
)


@settings(max_examples=60, deadline=None)
@given(point_sets, st.floats(0, 1.5))
def test_property_inclusions(p, r):
    d = B.delaunay(p)
    g = B.gabriel(p)
    rgg = B.rgg(p, r)
    assert g.edge_set() <= d.edge_set()
    rg, rd = B.restrict(g, r), B.restrict(d, r)
    assert rg.edge_set() <= rd.edge_set() <= rgg.edge_set()
    # every copy of a repeated point is connected; D and G are connected
    if len(p):
        assert nx.is_connected(d.to_networkx())
        assert nx.is_connected(g.to_networkx())
    t = B.connectivity_threshold(p)
    assert nx.is_connected(B.rgg(p, t).to_networkx()) if len(p) else t == 0.0


@settings(max_examples=40, deadline=None)
@given(point_sets)
def test_property_gabriel_brute_on_unique(p):
    u = np.unique(p, axis=0)
    assert B.gabriel(u).edge_set() == brute_gabriel(u)
