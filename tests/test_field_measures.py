"""Physical degree, interference, power cost and crossings against brute force (random points,
integer lattices with ties, coincident and isolated nodes) and their properties."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Graph

from .oracles import field_oracle as oracle


def _lattice(k=6):
    x, y = np.meshgrid(np.arange(k), np.arange(k))
    return np.stack([x.ravel(), y.ravel()], axis=1).astype(np.float64)


def _random_graph(seed, n=60, m=90):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (n, 2))
    edges = rng.integers(0, n, (m, 2))
    return Graph.from_edges(pts, edges)


def _cases():
    rng = np.random.default_rng(7)
    p = rng.uniform(-1, 1, (90, 2))
    lat = _lattice()
    with_copies = np.concatenate([lat, lat[:5], [[10.0, 10.0]]])  # copies and an isolated node
    return {
        "rgg": fb.rgg(p, 0.3),
        "gabriel": fb.gabriel(p),
        "random_edges": _random_graph(3),
        "lattice_rgg1": fb.rgg(lat, 1.0),
        "lattice_rgg_diag": fb.rgg(lat, math.sqrt(2)),
        "lattice_delaunay": fb.delaunay(lat),
        "copies": fb.rgg(with_copies, 1.0),
        "fmn": fb.fmn(p),
    }


CASES = _cases()


@pytest.mark.parametrize("name", sorted(CASES))
def test_measures_match_brute_force(name):
    g = CASES[name]
    assert np.array_equal(fb.physical_degree(g), oracle.physical_degree(g.points, g.edges))
    assert np.array_equal(fb.interference(g, "receiver"), oracle.receiver(g.points, g.edges))
    assert np.array_equal(fb.interference(g, "sender"), oracle.sender(g.points, g.edges))
    assert fb.interference(g).dtype == np.int64
    assert fb.crossings(g) == oracle.crossings(g.points, g.edges)


def test_lattice_ties_counted_on_the_circle():
    # the 4-neighbour lattice: an inner node reaches exactly its 4 neighbours at r_u = 1, and a
    # link's coverage is both endpoints' closed unit discs (5 + 5 - 2 shared = 8 nodes)
    g = fb.rgg(_lattice(5), 1.0)
    centre = 12
    assert fb.physical_degree(g)[centre] == 4
    assert fb.interference(g, "receiver")[centre] == 4
    cov = dict(zip(map(tuple, g.edges.tolist()), fb.interference(g, "sender").tolist()))
    assert cov[(12, 13)] == 8
    # the diagonals of a unit square cross properly, once per cell
    assert fb.crossings(fb.rgg(_lattice(4), math.sqrt(2))) == 9


def test_isolated_and_coincident_nodes():
    pts = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [5.0, 5.0], [5.0, 5.0]])
    g = Graph.from_edges(pts, [[0, 2], [3, 4]])  # node 1 sits on node 0 but has no link
    assert fb.physical_degree(g).tolist() == [2, 0, 2, 1, 1]
    assert fb.interference(g, "receiver").tolist() == [1, 2, 1, 1, 1]
    assert fb.transmission_radii(g).tolist() == [1.0, 0.0, 1.0, 0.0, 0.0]
    assert fb.interference(g, "sender").tolist() == [3, 2]


def test_degenerate_crossings():
    pts = np.array([[0, 0], [2, 0], [1, 0], [3, 0], [1, -1], [1, 1], [0, 1], [2, 2]], float)
    cases = {
        ((0, 1), (2, 3)): 0,  # collinear overlap
        ((0, 1), (2, 5)): 0,  # T-junction: an endpoint on the other link
        ((0, 1), (4, 5)): 1,  # proper crossing
        ((0, 1), (0, 5)): 0,  # shared endpoint
        ((0, 7), (6, 1)): 1,
        ((0, 0), (4, 5)): 0,  # zero-length link
    }
    for edges, want in cases.items():
        g = Graph.from_edges(pts, list(edges))
        assert fb.crossings(g) == want == oracle.crossings(pts, g.edges), edges


def test_near_degenerate_crossing_decided_exactly():
    # c lies 1 ulp off the line ab: the f64 filter cannot tell, the exact path must
    a, b = np.array([0.1, 0.1]), np.array([0.7, 0.7])
    c = np.array([0.3, np.nextafter(0.3, 1.0)])
    d = np.array([0.3, -1.0])
    for cy in (c[1], 0.3, np.nextafter(0.3, 0.0)):
        pts = np.array([a, b, [0.3, cy], d])
        g = Graph.from_edges(pts, [[0, 1], [2, 3]])
        assert fb.crossings(g) == oracle.crossings(pts, g.edges)


def test_power_cost_is_the_omnidirectional_energy():
    for g in CASES.values():
        assert fb.power_cost(g) == pytest.approx(fb.energy_omni(g), rel=1e-12)
    g = CASES["rgg"]
    r = fb.transmission_radii(g)
    assert fb.power_cost(g, alpha=3.5) == pytest.approx(math.fsum(r ** 3.5), rel=1e-12)
    assert fb.power_cost(Graph.from_edges(np.zeros((3, 2)), np.zeros((0, 2)))) == 0.0


def test_scale_invariance_and_extreme_frames():
    g = CASES["lattice_delaunay"]
    base = [fb.physical_degree(g), fb.interference(g, "receiver"), fb.interference(g, "sender"),
            fb.crossings(g)]
    for k in (-600, 530):  # 2**-600: squared lengths would underflow; 2**530 would overflow
        p = np.ldexp(g.points, k) + (2.0**560 if k > 0 else 0.0)  # an exact shift
        h = Graph(p, g.edges)
        got = [fb.physical_degree(h), fb.interference(h, "receiver"),
               fb.interference(h, "sender"), fb.crossings(h)]
        for x, y in zip(base, got):
            assert np.array_equal(x, y)
    h = Graph(g.points * 2.0**530, g.edges)
    assert fb.power_cost(h) == math.inf  # the cost itself exceeds float64 ...
    m, k = fb.metrics.field_measures.power_sum_log2(h)
    # ... but m * 2**k does not
    assert m * 2.0 ** (k - 1060) == pytest.approx(fb.power_cost(g), rel=1e-12)


def test_bad_inputs():
    g = CASES["rgg"]
    with pytest.raises(ValueError, match="kind must be one of"):
        fb.interference(g, "both")
    with pytest.raises(ValueError, match="alpha"):
        fb.power_cost(g, alpha=0)
    with pytest.raises(ValueError, match="fmnbench.Graph"):
        fb.physical_degree(np.zeros((3, 2)))
    empty = Graph.from_edges(np.zeros((0, 2)), np.zeros((0, 2)))
    assert fb.physical_degree(empty).shape == (0,)
    assert fb.interference_summary(empty) == {"kind": "sender", "max": 0, "mean": 0.0}
    assert fb.crossings(empty) == 0


points_st = st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=3, max_size=30)


@given(points_st, st.data())
def test_random_graphs_on_a_small_grid(pts, data):
    """Lattice coordinates: many ties, collinear and coincident points."""
    pts = np.array(pts, dtype=np.float64)
    n = len(pts)
    edges = data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)),
                               max_size=40))
    g = Graph.from_edges(pts, np.array(edges, dtype=np.int64).reshape(-1, 2))
    pd = fb.physical_degree(g)
    assert np.array_equal(pd, oracle.physical_degree(g.points, g.edges))
    assert np.array_equal(fb.interference(g, "sender"), oracle.sender(g.points, g.edges))
    recv = fb.interference(g, "receiver")
    assert recv.sum() == pd.sum()  # each (transmitter, reached node) pair counted once
    assert np.all(pd >= g.degrees())  # every neighbour lies within the radius
    assert fb.crossings(g) == oracle.crossings(g.points, g.edges)


@given(st.integers(0, 2**32 - 1), st.floats(0.05, 0.6))
def test_receiver_interference_monotone_in_subgraphs(seed, r):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 1, (40, 2))
    big = fb.rgg(pts, r)
    keep = rng.random(big.n_edges) < 0.5
    small = Graph(big.points, big.edges[keep])
    assert np.all(fb.interference(small, "receiver") <= fb.interference(big, "receiver"))
    assert np.all(fb.physical_degree(small) <= fb.physical_degree(big))


@given(st.integers(0, 2**32 - 1), st.integers(3, 60), st.booleans())
def test_delaunay_and_gabriel_are_plane(seed, n, grid):
    rng = np.random.default_rng(seed)
    pts = rng.integers(0, 8, (n, 2)).astype(float) if grid else rng.uniform(0, 1, (n, 2))
    assert fb.crossings(fb.delaunay(pts)) == 0
    assert fb.crossings(fb.gabriel(pts)) == 0
