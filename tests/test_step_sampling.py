"""The motion run's per-step metric kernels (fmnbench.metrics.step_sampling) against
independent oracles: the bit-parallel BFS (same bits), networkx, scipy, brute force."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from fmnbench.core.graph import Graph
from fmnbench.graphs.fmn_rules import fmn
from fmnbench.graphs.proximity import rgg
from fmnbench.metrics import path_efficiency as M
from fmnbench.metrics.step_sampling import (
    HopSampler,
    edge_length_array,
    edge_lengths_shared,
    min_pair_distance,
    shared_edge_count,
)


def _graphs():
    rng = np.random.default_rng(5)
    x = rng.random((700, 2))
    clusters = np.concatenate([c + 0.02 * rng.standard_normal((150, 2))
                               for c in ([0.1, 0.1], [0.9, 0.8], [0.2, 0.9])])
    lattice = np.array(list(itertools.product(range(20), range(15))), dtype=float)
    return {
        "fmn": fmn(x),
        "fmn-clusters-paper": fmn(clusters, connect="paper"),  # several components
        "rgg-sparse": rgg(x, 0.03),  # many components and isolated vertices
        "lattice-rgg": rgg(lattice, 1.0),
    }


@pytest.mark.parametrize("name", list(_graphs()))
def test_source_sums_are_the_bit_parallel_bfs_bits(name):
    g = _graphs()[name]
    src = np.random.default_rng(1).choice(g.n_nodes, size=70, replace=False)
    h = HopSampler(g)
    got = h.source_sums(src)
    want = M.source_inverse_sums(g, "hop", src)
    assert np.array_equal(got, want)
    assert h.efficiency(src) == M.efficiency(g, "hop", sources=src)
    assert h.n_components() == M.n_components(g)


def test_source_sums_match_networkx_on_a_small_graph():
    rng = np.random.default_rng(2)
    g = rgg(rng.random((60, 2)), 0.2)
    G = g.to_networkx()
    src = np.arange(0, 60, 7)
    got = HopSampler(g).source_sums(src)
    for s, v in zip(src, got):
        d = nx.single_source_shortest_path_length(G, int(s))
        assert v == pytest.approx(sum(1.0 / k for k in d.values() if k > 0), rel=1e-14)
    assert HopSampler(g).n_components() == nx.number_connected_components(G)


def test_sampled_estimate_is_within_its_error_of_the_exact_efficiency():
    g = fmn(np.random.default_rng(3).random((2000, 2)))
    exact = M.efficiency(g, "hop")
    src = np.random.default_rng(4).choice(2000, size=64, replace=False)
    est, se = HopSampler(g).efficiency(src)
    assert 0 < se < 0.05 * exact
    assert abs(est - exact) < 4 * se
    assert HopSampler(g).efficiency(np.arange(2000)) == pytest.approx((exact, 0.0), rel=1e-12)


def test_edgeless_and_bad_sources():
    g = Graph.from_edges(np.random.default_rng(0).random((5, 2)), np.zeros((0, 2), np.int64))
    h = HopSampler(g)
    assert np.array_equal(h.source_sums([0, 3]), [0.0, 0.0])
    assert h.n_components() == 5
    with pytest.raises(ValueError, match="sources must lie in"):
        h.source_sums([5])
    with pytest.raises(ValueError, match="1-D array"):
        h.source_sums([[0]])


@given(st.lists(st.integers(0, 300), max_size=120), st.lists(st.integers(0, 300), max_size=120),
       st.integers(0, 5000))
def test_shared_edge_count_is_the_intersection(a, b, shift):
    a = np.unique(np.asarray(a, dtype=np.int64) * 7 + shift)
    b = np.unique(np.asarray(b, dtype=np.int64) * 7 + shift)
    assert shared_edge_count(a, b) == len(np.intersect1d(a, b))


def test_shared_edge_count_over_many_chunks():
    rng = np.random.default_rng(0)
    a = np.unique(rng.integers(0, 10**6, 200_000))
    b = np.unique(np.concatenate([a[::3], rng.integers(0, 10**6, 50_000)]))
    assert shared_edge_count(a, b) == len(np.intersect1d(a, b, assume_unique=True))


def test_edge_lengths_agree_with_numpy():
    g = _graphs()["fmn"]
    assert np.allclose(edge_length_array(g), g.lengths(), rtol=1e-15, atol=0)


def _brute_min(p):
    d = np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1))
    d[np.arange(len(p)), np.arange(len(p))] = np.inf
    return float(d.min())


@pytest.mark.parametrize("kind", ["uniform", "clusters", "lattice", "duplicates", "line"])
def test_min_pair_distance_is_exact(kind):
    rng = np.random.default_rng(9)
    p = {
        "uniform": rng.random((900, 2)),
        "clusters": np.concatenate([c + 1e-4 * rng.standard_normal((200, 2))
                                    for c in ([0.0, 0.0], [5.0, 1.0])]),
        "lattice": 0.1 * np.array(list(itertools.product(range(30), range(25))), dtype=float),
        "duplicates": np.vstack([rng.random((300, 2)), [[0.5, 0.5], [0.5, 0.5]]]),
        "line": np.column_stack([np.sort(rng.random(500)), np.zeros(500)]),
    }[kind]
    want = _brute_min(p)
    g = fmn(p)
    upper = float(g.lengths().min())
    assert min_pair_distance(p, upper) == pytest.approx(want, rel=1e-15, abs=0)
    # any pair's distance is a valid bound, however loose
    loose = float(np.hypot(*(p[0] - p[-1])))
    assert min_pair_distance(p, loose) == pytest.approx(want, rel=1e-15, abs=0)
    assert min_pair_distance(p) == pytest.approx(want, rel=1e-15, abs=0)


@given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=2, max_size=60),
       st.floats(0.01, 3.0))
def test_min_pair_distance_on_adversarial_grids(cells, scale):
    p = np.asarray(cells, dtype=float) * scale
    want = _brute_min(p)
    i, j = 0, len(p) - 1
    upper = float(np.hypot(*(p[i] - p[j])))
    got = min_pair_distance(p, upper)
    assert got == pytest.approx(want, rel=1e-12, abs=0) or (want == 0 and got == 0)


def test_min_pair_distance_small_inputs():
    assert min_pair_distance(np.zeros((1, 2)), 1.0) == math.inf
    assert min_pair_distance(np.zeros((0, 2))) == math.inf
    assert min_pair_distance(np.array([[0.0, 0.0], [3.0, 4.0]]), 5.0) == 5.0


@pytest.mark.parametrize("connect", ["bridge", "paper"])
@pytest.mark.parametrize("hysteresis", [None, 0.25])
def test_fmn_component_count_is_the_bfs_count(connect, hysteresis):
    from fmnbench.metrics.step_sampling import component_count

    rng = np.random.default_rng(11)
    x = np.concatenate([c + 0.01 * rng.standard_normal((80, 2))
                        for c in ([0.0, 0.0], [1.0, 0.3], [0.4, 1.0], [0.9, 0.9])])
    g = fmn(x, connect=connect)
    if hysteresis is not None:
        g = fmn(x + 0.002 * rng.standard_normal(x.shape), connect=connect, previous=g,
                hysteresis=hysteresis)
    bfs = HopSampler(g).n_components()
    assert component_count(g) == bfs == M.n_components(g)
    assert (bfs == 1) == (connect == "bridge")
    bare = Graph.from_edges(g.points, g.edges)  # no FMN meta: the BFS
    assert component_count(bare) == bfs


def test_min_pair_distance_on_crowded_rings():
    """Robots stopped on goal circles: the hashed fine grid (crowded mean-spacing cells)."""
    rng = np.random.default_rng(12)
    ang = rng.random(3000) * 2 * np.pi
    ring = 0.03 * np.column_stack([np.cos(ang), np.sin(ang)])
    p = np.vstack([rng.uniform(-1, 1, (1000, 2)), ring + [0.5, 0.5], ring[:1500] - [0.4, 0.2]])
    want = float(cKDTree(p).query(p, k=2)[0][:, 1].min())
    upper = float(fmn(p).lengths().min())
    assert min_pair_distance(p, upper) == pytest.approx(want, rel=1e-15, abs=0)
    assert min_pair_distance(p, 4 * upper) == pytest.approx(want, rel=1e-15, abs=0)


def _tree_cases():
    rng = np.random.default_rng(21)
    ang = rng.random(1500) * 2 * np.pi
    ring = 0.03 * np.column_stack([np.cos(ang), np.sin(ang)])
    lattice = 0.125 * np.array(list(itertools.product(range(32), range(24))), dtype=float)
    return {
        "uniform": rng.random((3000, 2)),
        "lattice": lattice,  # ties, and points on the leaves' split lines
        "rings": np.vstack([rng.uniform(-1, 1, (800, 2)), ring + [0.5, 0.5], ring - [0.4, 0.2]]),
        "duplicates": np.vstack([rng.random((400, 2)), [[0.25, 0.75], [0.25, 0.75]]]),
        "far": 1e6 + 1e-3 * rng.random((1500, 2)),  # the tree's working frame shifted
        "line": np.column_stack([np.sort(rng.random(600)), np.full(600, 0.5)]),
    }


@pytest.mark.parametrize("kind", list(_tree_cases()))
@pytest.mark.parametrize("leaf_size", [None, 3, 40])
def test_min_pair_distance_through_the_tree_is_the_grid_value(kind, leaf_size):
    """The leaf search gives the same value, bit for bit, as the grid without the tree, and
    the brute-force closest pair."""
    from fmnbench.tree.build import quadtree

    p = _tree_cases()[kind]
    want = _brute_min(p)
    tree = quadtree(p, leaf_size=leaf_size) if leaf_size else fmn(p).meta["tree"]
    upper = float(fmn(p).lengths().min())
    for bound in (upper, 3 * upper, float(np.hypot(*(p[0] - p[-1])))):
        got = min_pair_distance(p, bound, tree=tree)
        assert got == min_pair_distance(p, bound)
        assert got == pytest.approx(want, rel=1e-12, abs=0) or want == got == 0


def test_min_pair_distance_tree_paths(monkeypatch):
    """Many points near leaf boundaries (all-pairs cut short: the grid on them), a stable
    FMN's tree, and a tree on other points (ignored)."""
    from fmnbench.metrics import step_sampling as S

    p = _tree_cases()["uniform"]
    g = fmn(p)
    want = _brute_min(p)
    upper = float(g.lengths().min())
    monkeypatch.setattr(S, "_ALL_PAIRS_MAX", 1)
    assert min_pair_distance(p, upper, tree=g.meta["tree"]) == min_pair_distance(p, upper)
    monkeypatch.setattr(S, "_LEAF_GAP_FRACTION", 0.0)  # hand over to the grid at once
    assert min_pair_distance(p, upper, tree=g.meta["tree"]) == min_pair_distance(p, upper)
    monkeypatch.undo()
    moved = p + 1e-4 * np.random.default_rng(2).standard_normal(p.shape)
    gs = fmn(moved, previous=g, hysteresis=0.25)
    up2 = float(gs.lengths().min())
    assert min_pair_distance(moved, up2, tree=gs.meta["tree"]) == pytest.approx(
        _brute_min(moved), rel=1e-12, abs=0)
    assert min_pair_distance(moved, up2, tree=g.meta["tree"]) == min_pair_distance(moved, up2)
    assert want == pytest.approx(min_pair_distance(p, upper), rel=1e-15, abs=0)


@given(st.lists(st.tuples(st.integers(-12, 12), st.integers(-12, 12)), min_size=2, max_size=50),
       st.floats(0.01, 3.0), st.integers(1, 6))
def test_min_pair_distance_through_the_tree_on_adversarial_grids(cells, scale, leaf_size):
    from fmnbench.tree.build import quadtree

    p = np.asarray(cells, dtype=float) * scale
    want = _brute_min(p)
    upper = float(np.hypot(*(p[0] - p[-1])))
    got = min_pair_distance(p, upper, tree=quadtree(p, leaf_size=leaf_size))
    assert got == pytest.approx(want, rel=1e-12, abs=0) or (want == 0 and got == 0)


def _edge_pairs(edges):
    return {(int(i), int(j)) for i, j in np.asarray(edges).reshape(-1, 2)}


@pytest.mark.parametrize("name", list(_graphs()))
def test_edge_lengths_shared_is_lengths_bounds_and_the_shared_edges(name):
    """One pass gives the old kernel's lengths (same bits), numpy's min / max, and the shared
    edges of a set-intersection oracle, against a previous graph that shares some edges."""
    g = _graphs()[name]
    rng = np.random.default_rng(len(name))
    keep = g.edges[rng.random(g.n_edges) < 0.6]
    extra = rng.integers(0, g.n_nodes, size=(200, 2))
    prev = Graph.from_edges(g.points, np.concatenate([keep, extra[extra[:, 0] != extra[:, 1]]]))
    lengths, lo, hi, shared = edge_lengths_shared(g, prev.edges)
    old = edge_length_array(g)
    assert lengths.tobytes() == old.tobytes()
    assert lo == old.min() and hi == old.max()
    assert shared == len(_edge_pairs(g.edges) & _edge_pairs(prev.edges))
    assert edge_lengths_shared(g, None)[3] is None
    assert edge_lengths_shared(g, g.edges)[3] == g.n_edges
    assert edge_lengths_shared(g, np.zeros((0, 2), np.int64))[3] == 0


@given(st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40)), max_size=150),
       st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40)), max_size=150))
def test_edge_lengths_shared_counts_any_two_edge_sets(a, b):
    pts = np.random.default_rng(1).random((41, 2))
    ga = Graph.from_edges(pts, np.array([e for e in a if e[0] != e[1]], np.int64).reshape(-1, 2))
    gb = Graph.from_edges(pts, np.array([e for e in b if e[0] != e[1]], np.int64).reshape(-1, 2))
    lengths, lo, hi, shared = edge_lengths_shared(ga, gb.edges)
    assert shared == len(_edge_pairs(ga.edges) & _edge_pairs(gb.edges))
    if ga.n_edges:
        assert lo == lengths.min() and hi == lengths.max()
    else:
        assert math.isnan(lo) and math.isnan(hi)


def test_edge_lengths_shared_over_many_chunks_and_nan():
    rng = np.random.default_rng(3)
    pts = rng.random((30_000, 2))
    g = rgg(pts, 0.012)  # about 200 000 edges: many chunks of the merge
    prev = Graph.from_edges(pts, g.edges[rng.random(g.n_edges) < 0.5])
    lengths, lo, hi, shared = edge_lengths_shared(g, prev.edges)
    assert g.n_edges > 5 * 4096
    assert shared == prev.n_edges
    assert lo == lengths.min() and hi == lengths.max()
    bad = pts.copy()
    bad[g.edges[7, 0]] = np.nan  # numpy's NaN-propagating bounds
    gbad = Graph(bad, g.edges)
    _, lo, hi, _ = edge_lengths_shared(gbad, None)
    assert math.isnan(lo) and math.isnan(hi)
