"""Metrics against networkx / direct-loop oracles."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmnbench.core.graph import Graph
from fmnbench.graphs import proximity as B
from fmnbench.metrics import path_efficiency as M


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


def _adversarial():
    """Graphs that stress the fast paths: coincident points (hop only: zero-length edges),
    collinear points, one vertex, no edges, many components, a star, a complete graph."""
    rng = np.random.default_rng(21)
    line = np.column_stack([np.sort(rng.uniform(0, 5, 60)), np.zeros(60)])
    return [
        ("collinear_rgg", B.rgg(line, 0.4)),
        ("collinear_path", Graph.from_edges(line, [(i, i + 1) for i in range(59)])),
        ("single_vertex", Graph.from_edges(np.zeros((1, 2)), [])),
        ("no_edges", Graph.from_edges(rng.random((7, 2)), [])),
        ("components", B.rgg(rng.uniform(-1, 1, (300, 2)), 0.07)),
        ("star", Graph.from_edges(rng.random((40, 2)), [(0, i) for i in range(1, 40)])),
        ("complete", B.rgg(rng.uniform(-1, 1, (30, 2)), 5.0)),
        ("two_cliques", Graph.from_edges(
            np.vstack([rng.random((20, 2)), rng.random((20, 2)) + 5]),
            [(i, j) for i in range(20) for j in range(i + 1, 20)]
            + [(20 + i, 20 + j) for i in range(20) for j in range(i + 1, 20)],
        )),
        ("big_batches", B.rgg(rng.uniform(-1, 1, (600, 2)), 0.15)),  # 3 BFS batches
        ("lone_last_source", Graph.from_edges(  # 257 vertices: a last batch of one source
            rng.uniform(-1, 1, (257, 2)), [(i, (i * 7 + 3) % 257) for i in range(257)]
        )),
    ]


ADVERSARIAL = _adversarial()
_NX_SUMS = {}  # networkx per-source sums of the graphs above, by name


@pytest.mark.parametrize("name, g", ADVERSARIAL, ids=[a for a, _ in ADVERSARIAL])
def test_hop_total_half_counting(name, g):
    """The all-pairs hop total (each pair counted once, batches stopped early) equals the
    per-source sums and networkx."""
    import math

    n = g.n_nodes
    tot = M.source_inverse_sums(g, "hop", per_source=False)
    assert tot.shape == (n,)
    # exactly rounded oracle (networkx's global_efficiency adds ~1e5 terms in plain floats)
    lengths = nx.all_pairs_shortest_path_length(g.to_networkx())
    ref = math.fsum(1.0 / d for _, row in lengths for d in row.values() if d > 0)
    assert tot.sum() == pytest.approx(ref, rel=1e-13, abs=1e-12)
    assert tot.sum() == pytest.approx(M.source_inverse_sums(g, "hop").sum(), rel=1e-12, abs=0)


def test_hop_total_coincident_points():
    pts = np.zeros((5, 2))
    g = Graph.from_edges(pts, [(0, 1), (1, 2), (3, 4)])
    assert M.efficiency(g, "hop") == pytest.approx(nx.global_efficiency(g.to_networkx()), 1e-12)


@pytest.mark.parametrize("name, g", ADVERSARIAL, ids=[a for a, _ in ADVERSARIAL])
@pytest.mark.parametrize("slots", [1, 4, 7])
@pytest.mark.parametrize("ring_bytes", [1, None])
def test_euclidean_reuse_exact(name, g, slots, ring_bytes, monkeypatch):
    """Searches started from the neighbours' rows give the networkx per-source sums, with one
    or several runs and with a ring of a single row (most neighbours' rows gone)."""
    monkeypatch.setattr(M, "_REUSE_SLOTS", slots)
    if ring_bytes is not None:
        monkeypatch.setattr(M, "_REUSE_ROW_BYTES", ring_bytes)
    if name not in _NX_SUMS:
        _NX_SUMS[name] = _nx_source_sums(g)
    ref = _NX_SUMS[name]
    np.testing.assert_allclose(M.source_inverse_sums(g, "euclidean"), ref, rtol=1e-12, atol=0)
    sub = np.arange(0, g.n_nodes, 3)[::-1].copy()  # a subset, in decreasing order
    np.testing.assert_allclose(
        M.source_inverse_sums(g, "euclidean", sub), ref[sub], rtol=1e-12, atol=0
    )
    if g.n_nodes >= 2:
        dup = np.array([1, 0, 1, 0, g.n_nodes - 1])  # repeated sources
        np.testing.assert_allclose(
            M.source_inverse_sums(g, "euclidean", dup), ref[dup], rtol=1e-12, atol=0
        )


def test_euclidean_reuse_weights_not_lengths():
    """The reuse kernel does not rely on weights being the points' distances: any positive
    weights (here random, with a long detour edge) give scipy's per-source sums."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import shortest_path

    from fmnbench.core import runtime
    from fmnbench.kernels import paths

    runtime.ensure_init()
    g = B.rgg(np.random.default_rng(22).uniform(-1, 1, (120, 2)), 0.25)
    indptr, indices, _ = M._csr32(g, weighted=False)
    rng = np.random.default_rng(23)
    w_und = rng.uniform(0.01, 1.0, g.n_edges)
    lookup = {}
    for (i, j), x in zip(g.edges.tolist(), w_und):
        lookup[(i, j)] = lookup[(j, i)] = x
    rows = np.repeat(np.arange(g.n_nodes), np.diff(indptr))
    w = np.array([lookup[(i, j)] for i, j in zip(rows.tolist(), indices.tolist())])
    d = shortest_path(csr_matrix((w, indices, indptr)), method="D", directed=False)
    with np.errstate(divide="ignore"):
        inv = np.where(np.isfinite(d) & (d > 0), 1.0 / d, 0.0)
    src = np.arange(g.n_nodes, dtype=np.int32)
    out = np.zeros(g.n_nodes)
    M._reuse_sums(paths, indptr, indices, w, src, g.n_nodes, M._dial_buckets(w), out)
    np.testing.assert_allclose(out, inv.sum(axis=1), rtol=1e-12)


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


def _fsum_hop_oracle(g: Graph) -> float:
    """Exactly rounded sum of ``1 / d`` over ordered pairs (scipy BFS distances, integers)."""
    import math

    from scipy.sparse.csgraph import shortest_path

    if g.n_nodes < 2 or g.n_edges == 0:
        return 0.0
    d = shortest_path(g.to_scipy(), unweighted=True, directed=False)
    d = d[np.isfinite(d) & (d > 0)]
    return math.fsum((1.0 / d).tolist())


def _fused_hop_graphs():
    """Graphs for the one-launch hop total (relabelling + CSR + BFS in one kernel): batch
    counts around the batch width, lone last sources, isolated vertices, degenerate points."""
    from fmnbench.kernels import paths

    rng = np.random.default_rng(31)
    hb = paths.HBATCH
    pts2 = np.array([[0.0, 0.0], [1.0, 0.0]])
    nan_pts = rng.uniform(-1, 1, (50, 2))
    nan_pts[7] = [np.nan, 0.0]
    inf_pts = rng.uniform(-1, 1, (50, 2))
    inf_pts[3] = [0.0, np.inf]
    ring = hb + 1
    return [
        ("two_vertices", Graph.from_edges(pts2, [(0, 1)])),
        ("two_apart_one_edge", Graph.from_edges(np.vstack([pts2, [[5.0, 5.0]]]), [(0, 2)])),
        ("path3", Graph.from_edges(rng.random((3, 2)), [(0, 1), (1, 2)])),
        ("isolated_and_pairs", Graph.from_edges(rng.random((11, 2)), [(0, 5), (5, 9), (2, 3)])),
        ("batch_plus_one", Graph.from_edges(  # a last batch of one source
            rng.uniform(-1, 1, (ring, 2)), [(i, (i * 7 + 3) % ring) for i in range(ring)]
        )),
        ("one_batch_exact", B.rgg(rng.uniform(-1, 1, (hb, 2)), 0.12)),
        ("batches_and_isolated", B.rgg(  # 2 full batches + 37, components, isolated vertices
            np.vstack([rng.uniform(-1, 1, (2 * hb + 30, 2)), rng.uniform(5, 9, (7, 2))]), 0.06
        )),
        ("coincident", Graph.from_edges(np.zeros((6, 2)), [(0, 1), (1, 2), (3, 4)])),
        ("collinear_vertical", Graph.from_edges(
            np.column_stack([np.zeros(40), np.arange(40.0)]), [(i, i + 1) for i in range(39)]
        )),
        # Graph() does not check finiteness: the kernel falls back to the identity order
        ("nan_point", Graph(nan_pts, B.rgg(np.nan_to_num(nan_pts), 0.4).edges)),
        ("inf_point", Graph(inf_pts, B.rgg(np.nan_to_num(inf_pts, posinf=0.0), 0.4).edges)),
    ]


FUSED_HOP = _fused_hop_graphs()


@pytest.mark.parametrize("name, g", FUSED_HOP, ids=[a for a, _ in FUSED_HOP])
def test_hop_total_one_launch(name, g):
    """The exact hop efficiency (one kernel: relabelling, adjacency, half-counting BFS) equals
    an exactly rounded oracle, the per-source sums and networkx."""
    n = g.n_nodes
    ref = _fsum_hop_oracle(g)
    eff = M.efficiency(g, "hop")
    assert eff == pytest.approx(ref / (n * (n - 1)), rel=1e-13, abs=1e-15)
    assert eff == pytest.approx(nx.global_efficiency(g.to_networkx()), rel=1e-12)
    tot = M.source_inverse_sums(g, "hop", per_source=False)
    assert tot.shape == (n,)
    assert tot.sum() == pytest.approx(M.source_inverse_sums(g, "hop").sum(), rel=1e-12, abs=0)


@pytest.mark.parametrize("name", ["batches_and_isolated", "nan_point", "coincident", "path3"])
def test_hop_kernel_builds_relabelled_csr(name):
    """What the one-launch kernel builds before its BFS: a permutation of the vertices
    (spatially sorted for finite points, the identity otherwise) and the CSR adjacency of the
    relabelled graph (rows equal to numpy's as sets)."""
    from fmnbench.core import runtime
    from fmnbench.kernels import paths

    g = dict(FUSED_HOP)[name]
    n, m = g.n_nodes, g.n_edges
    runtime.ensure_init()
    data = np.concatenate([np.ascontiguousarray(g.points).view(np.int64).ravel(),
                           g.edges.ravel()])
    slots = 1
    work = np.full(paths.hop_work_size(n, m, slots), -7, dtype=np.int32)
    vis = np.empty((slots, 2 * n, paths.HWORDS), dtype=np.uint64)
    out = np.full(n, np.nan)
    paths.hop_half_totals(data, work, vis, out)
    lab = work[:n].copy()
    assert sorted(lab.tolist()) == list(range(n))
    if not np.all(np.isfinite(g.points)) or np.ptp(g.points) == 0:
        assert lab.tolist() == list(range(n))
    else:
        # Morton order: the same as numpy's 16-bit keys except for points in one 15-bit cell
        assert np.mean(lab == M._spatial_labels(g.points)) > 0.9
    p0 = 4 * n + (1 << paths.RADIX_BITS)
    indptr = work[p0:p0 + n + 1]
    indices = work[p0 + n + 1:p0 + n + 1 + 2 * m]
    ref_ptr, ref_idx, _ = M._csr32(g, weighted=False, labels=lab)
    assert indptr.tolist() == ref_ptr.tolist()
    for v in range(n):
        a, b = indptr[v], indptr[v + 1]
        assert sorted(indices[a:b].tolist()) == sorted(ref_idx[a:b].tolist())
    n_batches = -(-n // paths.HBATCH)
    assert np.isnan(out[n_batches:]).all()  # only the batch totals are written
    assert out[:n_batches].sum() == pytest.approx(_fsum_hop_oracle(g), rel=1e-13, abs=1e-15)


def test_euclidean_sums_do_not_depend_on_the_thread_count(monkeypatch):
    # the reuse search cuts the sources into runs; the runs (hence every bit of the result)
    # must be the same for any thread count, or a Dask sweep (1 thread per worker) differs
    # from a serial run
    from fmnbench.core import runtime

    rng = np.random.default_rng(4)
    g = B.rgg(rng.uniform(-1, 1, (600, 2)), 0.16)
    real = runtime.settings
    out = []
    for threads in (1, 2, 16):
        monkeypatch.setattr(runtime, "settings",
                            lambda t=threads: dict(real(), threads=t))
        out.append(M.source_inverse_sums(g, "euclidean"))
    assert all(np.array_equal(out[0], o) for o in out[1:])


@pytest.mark.parametrize("seed", range(4))
def test_components_by_union_find_match_networkx_and_scipy(seed):
    """Sparse random graphs with many components and isolated vertices, edges in any order
    and direction (the union-find kernel against two independent counts)."""
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    m = int(rng.integers(0, n))
    pairs = rng.integers(0, n, (m, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    g = Graph.from_edges(rng.uniform(-1, 1, (n, 2)), pairs)
    G = g.to_networkx()
    assert M.n_components(g) == nx.number_connected_components(G)
    assert M.n_components(g) == connected_components(g.to_scipy(), directed=False)[0]


def test_components_first_in_a_fresh_process():
    """n_components as the first kernel call of a process (Taichi not started yet)."""
    import subprocess
    import sys

    code = ("import numpy as np, fmnbench as fb; "
            "g = fb.Graph.from_edges(np.zeros((5, 2)), [[0, 1], [3, 4]]); "
            "print(fb.n_components(g))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip().splitlines()[-1] == "3"
