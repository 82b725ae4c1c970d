"""Metrics against networkx / direct-loop oracles."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmnbench import baselines as B
from fmnbench import metrics as M
from fmnbench.graph import Graph


def random_graph(seed, n, p_edge):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (n, 2))
    iu = np.array([(i, j) for i in range(n) for j in range(i + 1, n)]).reshape(-1, 2)
    keep = rng.random(len(iu)) < p_edge
    return Graph.from_edges(pts, iu[keep])


def nx_euclidean_efficiency(g: Graph) -> float:
    n = g.n_nodes
    if n < 2:
        return 0.0
    G = g.to_networkx()
    total = 0.0
    for s, lengths in nx.all_pairs_dijkstra_path_length(G, weight="length"):
        total += sum(1.0 / d for t, d in lengths.items() if t != s)
    return total / (n * (n - 1))


GRAPHS = [
    ("rgg_connected", lambda: B.rgg(np.random.default_rng(0).uniform(-1, 1, (200, 2)), 0.3)),
    ("rgg_disconnected", lambda: B.rgg(np.random.default_rng(1).uniform(-1, 1, (150, 2)), 0.12)),
    ("sparse_random", lambda: random_graph(2, 90, 0.02)),  # isolated vertices, many parts
    ("dense_random", lambda: random_graph(3, 70, 0.3)),
    ("gabriel", lambda: B.gabriel(np.random.default_rng(4).uniform(-1, 1, (300, 2)))),
    ("big_rgg", lambda: B.rgg(np.random.default_rng(5).uniform(-1, 1, (700, 2)), 0.1)),
    ("no_edges", lambda: Graph.from_edges(np.random.default_rng(6).random((5, 2)), [])),
    ("one_edge", lambda: Graph.from_edges(np.array([[0, 0], [3, 4.0], [1, 1]]), [[0, 1]])),
]


@pytest.mark.parametrize("name, make", GRAPHS)
def test_hop_efficiency_matches_networkx(name, make):
    g = make()
    assert M.efficiency(g, "hop") == pytest.approx(nx.global_efficiency(g.to_networkx()), 1e-12)


@pytest.mark.parametrize("name, make", GRAPHS)
def test_euclidean_efficiency_matches_networkx(name, make):
    g = make()
    assert M.efficiency(g, "euclidean") == pytest.approx(nx_euclidean_efficiency(g), 1e-12)


@pytest.mark.parametrize("name, make", GRAPHS[:4])
@pytest.mark.parametrize("metric", ["hop", "euclidean"])
def test_per_source_sums(name, make, metric):
    g = make()
    G = g.to_networkx()
    w = None if metric == "hop" else "length"
    ref = []
    for s in range(g.n_nodes):
        d = (
            nx.single_source_dijkstra_path_length(G, s, weight=w)
            if w
            else (nx.single_source_shortest_path_length(G, s))
        )
        ref.append(sum(1.0 / x for t, x in d.items() if t != s))
    got = M.source_inverse_sums(g, metric)
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    sub = np.array([3, 0, 7], dtype=np.int64)
    np.testing.assert_allclose(M.source_inverse_sums(g, metric, sub), np.array(ref)[sub], 1e-12)


def test_small_graphs():
    for n in (0, 1):
        g = Graph.from_edges(np.zeros((n, 2)), [])
        assert M.efficiency(g, "hop") == 0.0
        assert M.efficiency(g, "euclidean") == 0.0
        assert M.efficiency_per_edge(g) == 0.0
        assert M.n_components(g) == n
    g = Graph.from_edges(np.array([[0, 0], [3, 4.0]]), [[0, 1]])
    assert M.efficiency(g, "hop") == 1.0
    assert M.efficiency(g, "euclidean") == pytest.approx(0.2)
    assert M.efficiency_per_edge(g, "euclidean") == pytest.approx(0.2)


def test_sampled_efficiency():
    g = B.rgg(np.random.default_rng(7).uniform(-1, 1, (400, 2)), 0.2)
    exact = M.efficiency(g, "hop")
    full, se0 = M.efficiency(g, "hop", sources=np.arange(400))
    assert full == pytest.approx(exact, 1e-12) and se0 == 0.0
    est, se = M.efficiency(g, "hop", sources=100, seed=1)
    assert se > 0 and abs(est - exact) < 5 * se
    est2, _ = M.efficiency(g, "euclidean", sources=100, seed=1)
    assert est2 == pytest.approx(M.efficiency(g, "euclidean"), rel=0.1)
    with pytest.raises(ValueError, match="distinct"):
        M.efficiency(g, sources=[1, 1])
    with pytest.raises(ValueError, match="sources"):
        M.efficiency(g, sources=[400])


def test_energies_direct_loop():
    g = B.delaunay(np.random.default_rng(8).uniform(-1, 1, (120, 2)))
    g = Graph.from_edges(np.vstack([g.points, [[5.0, 5.0]]]), g.edges)  # + an isolated vertex
    uni = 0.0
    longest = [0.0] * g.n_nodes
    for i, j in g.edges.tolist():
        d2 = float(np.sum((g.points[i] - g.points[j]) ** 2))
        uni += d2
        longest[i] = max(longest[i], d2)
        longest[j] = max(longest[j], d2)
    assert M.energy_uni(g) == pytest.approx(uni, 1e-12)
    assert M.energy_omni(g) == pytest.approx(sum(longest), 1e-12)
    eff = M.efficiency(g, "euclidean")
    assert M.efficiency_per_energy(g, "euclidean", "uni") == pytest.approx(eff / uni)
    assert M.efficiency_per_energy(g, "euclidean", "omni") == pytest.approx(eff / sum(longest))
    empty = Graph.from_edges(np.zeros((3, 2)), [])
    assert M.energy_uni(empty) == M.energy_omni(empty) == 0.0
    assert M.efficiency_per_energy(empty) == 0.0


def test_degree_betweenness_components():
    g = random_graph(9, 60, 0.05)
    G = g.to_networkx()
    hist = nx.degree_histogram(G)
    assert M.degree_distribution(g).tolist() == hist
    bc = nx.betweenness_centrality(G, normalized=True)
    np.testing.assert_allclose(M.betweenness(g), [bc[i] for i in range(60)])
    assert M.n_components(g) == nx.number_connected_components(G)


def test_summary_json_ready():
    import json

    g = Graph.from_edges(np.array([[0, 0], [1, 0], [0, 1.0]]), [[0, 1], [1, 2]], kinds=[0, 3])
    s = M.summary(g)
    json.dumps(s)
    assert s["nodes"] == 3 and s["edges"] == 2 and s["components"] == 1
    assert s["efficiency_hop"] == pytest.approx((1 + 1 + 0.5) / 3)
    assert s["kind_counts"] == {"clique": 1, "adjacent": 0, "isolated": 0, "bridge": 1}
    assert s["mean_degree"] == pytest.approx(4 / 3)


def test_bad_input():
    g = Graph.from_edges(np.array([[0, 0], [1, 0.0]]), [[0, 1]])
    with pytest.raises(ValueError, match="metric"):
        M.efficiency(g, "manhattan")
    with pytest.raises(ValueError, match="energy"):
        M.efficiency_per_energy(g, "hop", "bi")
    with pytest.raises(ValueError, match="Graph"):
        M.efficiency(np.zeros((2, 2)))
    dup = Graph.from_edges(np.zeros((2, 2)), [[0, 1]])
    with pytest.raises(ValueError, match="zero-length"):
        M.efficiency(dup, "euclidean")
    assert M.efficiency(dup, "hop") == 1.0
    assert M.summary(dup)["efficiency_euclidean"] is None


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 40), st.floats(0.0, 0.8), st.integers(0, 2**31 - 1))
def test_property_efficiency_bounds(n, r, seed):
    pts = np.random.default_rng(seed).uniform(-1, 1, (n, 2))
    g = B.rgg(pts, r)
    hop = M.efficiency(g, "hop")
    assert 0.0 <= hop <= 1.0 + 1e-12
    # RGG hop efficiency is 1 exactly when complete
    if n >= 2 and g.n_edges == n * (n - 1) // 2:
        assert hop == pytest.approx(1.0)
    # adding edges never lowers efficiency
    assert M.efficiency(B.rgg(pts, r + 0.3), "hop") >= hop - 1e-12
    assert M.efficiency(g, "euclidean") == pytest.approx(nx_euclidean_efficiency(g), 1e-12)


def _nx_source_sums(g: Graph):
    G = g.to_networkx()
    out = []
    for s in range(g.n_nodes):
        d = nx.single_source_dijkstra_path_length(G, s, weight="length")
        out.append(sum(1.0 / x for t, x in d.items() if t != s))
    return np.array(out)


def _lattice(k, spacing=1.0):
    """k x k grid with unit (or ``spacing``) edges: many equal path lengths, keys exactly at
    multiples of the shortest edge."""
    pts = np.array([(i * spacing, j * spacing) for i in range(k) for j in range(k)], float)
    e = [(i * k + j, i * k + j + 1) for i in range(k) for j in range(k - 1)]
    e += [(i * k + j, (i + 1) * k + j) for i in range(k - 1) for j in range(k)]
    return Graph.from_edges(pts, e)


def _ratio_path(n, ratio):
    """A path whose edge lengths alternate 1 and 1/ratio (points on a line): distances up to
    about n / 2, i.e. many times around the Dial bucket ring."""
    x = np.cumsum([0.0] + [1.0 if i % 2 else 1.0 / ratio for i in range(n - 1)])
    pts = np.column_stack([x, np.zeros(n)])
    return Graph.from_edges(pts, [(i, i + 1) for i in range(n - 1)])


WEIGHTED_EXTRA = [
    ("lattice", lambda: _lattice(12)),
    ("lattice_fine", lambda: _lattice(9, spacing=0.1)),
    ("path_ratio_1000", lambda: _ratio_path(120, 1000.0)),
    ("path_ratio_near_cap", lambda: _ratio_path(60, 4000.0)),
    ("path_ratio_huge", lambda: _ratio_path(40, 1e9)),  # beyond the ring cap: heap kernel
]


@pytest.mark.parametrize("name, make", GRAPHS[:6] + WEIGHTED_EXTRA)
def test_euclidean_kernels_agree_with_networkx(name, make, monkeypatch):
    """The Dial kernel (default) and the heap kernel (forced, and the fallback for a huge
    longest / shortest edge ratio) give the networkx per-source sums."""
    g = make()
    ref = _nx_source_sums(g)
    dial = M.source_inverse_sums(g, "euclidean")
    np.testing.assert_allclose(dial, ref, rtol=1e-12)
    monkeypatch.setattr(M, "_DIAL_MAX_BUCKETS", 0)
    heap = M.source_inverse_sums(g, "euclidean")
    np.testing.assert_allclose(heap, ref, rtol=1e-12)


@pytest.mark.parametrize("name, make", GRAPHS[:6] + WEIGHTED_EXTRA[:4])
@pytest.mark.parametrize("quantile", [0.0, 0.5, 1.0])
def test_dial_any_bucket_width_is_exact(name, make, quantile, monkeypatch):
    """Bucket width = the shortest edge (nothing is queued twice), the median or the longest
    edge (most edges shorter than a bucket: many vertices are corrected after processing)."""
    g = make()
    monkeypatch.setattr(M, "_DIAL_WIDTH_QUANTILE", quantile)
    np.testing.assert_allclose(
        M.source_inverse_sums(g, "euclidean"), _nx_source_sums(g), rtol=1e-12
    )
    assert M.efficiency(g, "euclidean") == pytest.approx(nx_euclidean_efficiency(g), rel=1e-12)


def test_dial_bucket_ring(monkeypatch):
    # ring size: a power of two covering longest / bucket width + 3, at least 64; width: the
    # shortest edge for these short arrays (quantile index 0)
    nb, inv = M._dial_buckets(np.array([0.5, 1.0, 2.0]))
    assert nb == 64 and inv == pytest.approx(2.0)
    nb, _ = M._dial_buckets(np.array([1.0, 100.0]))
    assert nb == 128
    nb, _ = M._dial_buckets(np.array([1.0, 4000.0]))
    assert nb == 4096
    assert M._dial_buckets(np.array([1.0, 5000.0])) is None
    assert M._dial_buckets(np.array([1e-300, 1.0])) is None
    assert M._dial_buckets(_ratio_path(40, 1e9).lengths()) is None
    monkeypatch.setattr(M, "_DIAL_WIDTH_QUANTILE", 0.5)  # width 3: 5000 / 3 + 3 buckets
    nb, inv = M._dial_buckets(np.array([1.0, 2.0, 3.0, 4.0, 5000.0]))
    assert nb == 2048 and inv == pytest.approx(1 / 3.0)


@pytest.mark.parametrize("name, make", GRAPHS[:6] + WEIGHTED_EXTRA[:3])
@pytest.mark.parametrize("skip_max", [0, 3, None])
def test_euclidean_total_with_skipped_sources(name, make, skip_max, monkeypatch):
    """The exact total skips the Dijkstras of an independent set (all of it, at most 3
    vertices, or none) and still gives the networkx value."""
    g = make()
    if skip_max is not None:
        monkeypatch.setattr(M, "_SKIP_MAX", skip_max)
    ref = nx_euclidean_efficiency(g)
    assert M.efficiency(g, "euclidean") == pytest.approx(ref, rel=1e-12)
    n = g.n_nodes
    total = M.source_inverse_sums(g, "euclidean", per_source=False).sum()
    assert total / (n * (n - 1)) == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("name, make", GRAPHS)
def test_skip_set_is_independent(name, make):
    from fmnbench import runtime
    from fmnbench.kernels import paths

    g = make()
    runtime.ensure_init()
    indptr, indices, _ = M._csr32(g, weighted=False)
    d = M._skip_set(paths, indptr, indices, g.n_nodes)
    assert len(np.unique(d)) == len(d) <= M._SKIP_MAX
    assert np.all(g.degrees()[d] > 0)
    chosen = np.zeros(g.n_nodes, bool)
    chosen[d] = True
    assert not np.any(chosen[g.edges[:, 0]] & chosen[g.edges[:, 1]])
    if g.n_edges:  # greedy: every other non-isolated vertex has a chosen neighbour
        hit = np.zeros(g.n_nodes, bool)
        hit[g.edges[chosen[g.edges[:, 0]], 1]] = True
        hit[g.edges[chosen[g.edges[:, 1]], 0]] = True
        assert np.all(chosen | hit | (g.degrees() == 0))


def test_spatial_labels():
    pts = np.random.default_rng(11).uniform(-1, 1, (300, 2))
    lab = M._spatial_labels(pts)
    assert lab.dtype == np.int32 and sorted(lab.tolist()) == list(range(300))
    # Z-order on a 2 x 2 block of cells: (0,0), (1,0), (0,1), (1,1)
    sq = np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    assert M._spatial_labels(sq).tolist() == [3, 2, 1, 0]
    assert M._spatial_labels(np.zeros((4, 2))).tolist() == [0, 1, 2, 3]  # coincident: stable
    bad = pts[:5].copy()
    bad[2, 0] = np.nan
    assert M._spatial_labels(bad).tolist() == [0, 1, 2, 3, 4]
    assert len(M._spatial_labels(np.zeros((0, 2)))) == 0


@pytest.mark.parametrize("metric", ["hop", "euclidean"])
def test_relabelled_graph_same_sums(metric):
    """Sums are label-independent: a randomly relabelled graph gives the permuted per-source
    sums (the kernels see the same spatially ordered graph either way)."""
    g = B.rgg(np.random.default_rng(12).uniform(-1, 1, (250, 2)), 0.2)
    perm = np.random.default_rng(13).permutation(g.n_nodes)  # new vertex i = old perm[i]
    inv = np.empty_like(perm)
    inv[perm] = np.arange(g.n_nodes)
    h = Graph.from_edges(g.points[perm], inv[g.edges])
    a = M.source_inverse_sums(g, metric)
    b = M.source_inverse_sums(h, metric)
    np.testing.assert_allclose(b, a[perm], rtol=1e-12)
    sub = np.array([17, 3, 200, 0])
    np.testing.assert_allclose(M.source_inverse_sums(h, metric, sub), a[perm[sub]], rtol=1e-12)


@pytest.mark.parametrize("metric", ["hop", "euclidean"])
def test_totals_only_shape(metric):
    g = B.rgg(np.random.default_rng(14).uniform(-1, 1, (150, 2)), 0.25)
    tot = M.source_inverse_sums(g, metric, per_source=False)
    assert tot.shape == (150,)
    assert tot.sum() == pytest.approx(M.source_inverse_sums(g, metric).sum(), rel=1e-12)


@pytest.mark.parametrize("name, make", GRAPHS[:6] + WEIGHTED_EXTRA[:3])
@pytest.mark.parametrize("quantile", [0.0, 0.5, 1.0])
def test_euclidean_total_half_rows(name, make, quantile, monkeypatch):
    """The half-row total (each pair once, searches stopped early; forced on every graph, and
    with wide buckets so that processed vertices are queued again) gives the networkx value."""
    g = make()
    monkeypatch.setattr(M, "_HALF_MIN_DEGREE", 0)
    monkeypatch.setattr(M, "_DIAL_WIDTH_QUANTILE", quantile)
    assert M.efficiency(g, "euclidean") == pytest.approx(nx_euclidean_efficiency(g), rel=1e-12)


def test_half_ranks_need_counts():
    """``need[v]``: vertices of lower rank in v's component (two components, one isolated)."""
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 3.0], [0.0, -3.0]])
    g = Graph.from_edges(pts, [(0, 1), (1, 2), (3, 4)])
    indptr, indices, _ = M._csr32(g, weighted=False)
    rank, need = M._half_ranks(indptr, indices, pts, g.n_nodes)
    assert rank.tolist() == [0, 1, 2, 3, 4]
    assert need.tolist() == [0, 1, 2, 0, 1]
