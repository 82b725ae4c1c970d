"""GPSR (fmnbench.routing.geographic) against brute-force face traversal and on connected RGGs."""

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Graph
from fmnbench.routing.geographic import face_walk, gpsr, planar_subgraph


def _geometric_embedding(graph):
    """networkx's PlanarEmbedding of the straight-line drawing: neighbours in clockwise order
    of angle, found by sorting every neighbour's atan2 (brute force, independent of gpsr)."""
    emb = nx.PlanarEmbedding()
    adj = {v: [] for v in range(graph.n_nodes)}
    for i, j in graph.edges.tolist():
        adj[i].append(j)
        adj[j].append(i)
    data = {}
    for v, nb in adj.items():
        ang = [np.arctan2(*(graph.points[w] - graph.points[v])[::-1]) for w in nb]
        data[v] = [nb[i] for i in np.argsort(ang)[::-1]]
    emb.set_data(data)
    emb.check_structure()
    return emb


def _lattice(k):
    x, y = np.meshgrid(np.arange(k), np.arange(k))
    return np.column_stack([x.ravel(), y.ravel()]).astype(float)


@pytest.mark.parametrize("pts", [np.random.default_rng(0).random((25, 2)), _lattice(4)],
                         ids=["random", "lattice"])
@pytest.mark.parametrize("family", [fb.delaunay, fb.gabriel])
def test_right_hand_rule_walks_the_faces(pts, family):
    g = family(pts)
    emb = _geometric_embedding(g)
    faces = set()
    for i, j in g.edges.tolist():
        for v, w in ((i, j), (j, i)):
            mine = [a for a, _ in face_walk(g, v, w)]
            assert mine == emb.traverse_face(v, w)
            faces.add(frozenset(face_walk(g, v, w)))
    # Euler: V - E + F = 2 for a connected plane graph
    assert g.n_nodes - g.n_edges + len(faces) == 2


def _crosses(p, q, a, b):
    def orient(u, v, w):
        return np.sign((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))

    return (orient(p, q, a) * orient(p, q, b) < 0) and (orient(a, b, p) * orient(a, b, q) < 0)


def _check(path, s, t, graph):
    links = graph.edge_set()
    assert path[0] == s and path[-1] == t
    assert all((min(a, b), max(a, b)) in links for a, b in zip(path[:-1], path[1:]))


@pytest.mark.parametrize("seed", range(3))
def test_delivers_on_connected_plane_graphs(seed):
    pts = np.random.default_rng(seed).random((30, 2))
    for g in (fb.delaunay(pts), fb.gabriel(pts), fb.delaunay(_lattice(5))):
        router = gpsr(g, planar=g)
        for s, t in itertools.permutations(range(g.n_nodes), 2):
            _check(router.route(s, t), s, t, g)


@settings(max_examples=30, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(3, 60), grow=st.floats(1.0, 2.0),
       lattice=st.booleans())
def test_delivers_every_pair_on_connected_range_limited_graphs(seed, n, grow, lattice):
    rng = np.random.default_rng(seed)
    pts = _lattice(int(np.ceil(np.sqrt(n)))) if lattice else rng.random((n, 2))
    r = fb.connectivity_threshold(pts) * grow
    g = fb.rgg(pts, r)
    p = planar_subgraph(g)
    assert nx.is_connected(p.to_networkx())
    e = p.edges.tolist()
    for (a, b), (c, d) in itertools.combinations(e, 2):
        if len({a, b, c, d}) == 4:
            assert not _crosses(pts[a], pts[b], pts[c], pts[d])
    router = gpsr(g)
    for s, t in itertools.permutations(range(len(pts)), 2):
        _check(router.route(s, t), s, t, g)


def test_drops_packets_it_cannot_deliver():
    pts = np.array([[0, 0], [1, 0], [0.5, 1], [5, 5], [6, 5]], float)
    g = Graph.from_edges(pts, [(0, 1), (1, 2), (0, 2), (3, 4)])
    router = gpsr(g)
    assert router.route(0, 4) is None
    assert router.route(3, 1) is None
    _check(router.route(0, 2), 0, 2, g)
    failed = gpsr(g, failed=[(0, 2), (1, 2)])
    assert failed.route(0, 2) is None
    assert (router.entries() == g.degrees()).all()
