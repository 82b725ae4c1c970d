import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core.graph import Kind
from tests.oracles.fmn_oracle import oracle_fmn


def _as_dict(g):
    return {(int(i), int(j)): Kind(k).label for (i, j), k in zip(g.edges.tolist(), g.kinds)}


def _cases():
    rng = np.random.default_rng(np.random.SeedSequence(2024))
    for trial in range(4):
        n = int(rng.integers(2, 300))
        pts = rng.uniform(-1, 1, (n, 2))
        yield f"uniform{trial}", pts, None, int(rng.choice([1, 3, 5, 10]))
    for trial in range(3):
        n = int(rng.integers(20, 250))
        pts = rng.uniform(-1, 1, (n, 2)) * [1, 0.5] + [0, 0.5]
        extra = rng.uniform(-1, 1, (int(rng.integers(10, 200)), 2))
        yield f"extra{trial}", pts, extra, int(rng.choice([3, 5, 8]))
    c = np.concatenate([rng.normal((-0.8, -0.8), 0.02, (40, 2)),
                        rng.normal((0.8, 0.7), 0.03, (40, 2)), rng.uniform(-1, 1, (5, 2))])
    yield "clusters", c, rng.uniform(-1, 1, (60, 2)), 4


CASES = list(_cases())


@pytest.mark.parametrize("connect", ["paper", "bridge"])
@pytest.mark.parametrize("name,pts,extra,leaf", CASES, ids=[c[0] for c in CASES])
def test_fmn_equals_oracle(name, pts, extra, leaf, connect):
    g = fb.fmn(pts, leaf_size=leaf, extra_points=extra, connect=connect)
    ex = [] if extra is None else [tuple(p) for p in extra]
    want, comps, _ = oracle_fmn([tuple(p) for p in pts], ex, leaf, connect=connect)
    assert _as_dict(g) == want
    assert g.meta["components_paper"] == comps
    # canonical: i < j, sorted, unique
    e = g.edges
    assert np.all(e[:, 0] < e[:, 1])
    assert np.all(np.diff(e[:, 0] * len(pts) + e[:, 1]) > 0)


def _reading_cases():
    rng = np.random.default_rng(np.random.SeedSequence(77))
    yield "uniform", rng.uniform(-1, 1, (150, 2)), None, 3
    yield "extra", rng.uniform(-1, 1, (80, 2)) * [1, 0.4], rng.uniform(-1, 1, (120, 2)), 4
    yield "clusters", np.concatenate([rng.normal((-0.7, -0.6), 0.05, (50, 2)),
                                      rng.normal((0.6, 0.7), 0.02, (30, 2)),
                                      rng.uniform(-1, 1, (8, 2))]), None, 3
    t = rng.uniform(-1, 1, 60)
    yield "collinear", np.stack([t, 0.5 * t + 0.1], axis=1), None, 2
    base = rng.uniform(-1, 1, (25, 2))
    yield "duplicates", base[rng.integers(0, 25, 90)], rng.uniform(-1, 1, (30, 2)), 3
    g = np.linspace(-1, 1, 9)
    yield "grid", np.stack(np.meshgrid(g, g), -1).reshape(-1, 2), None, 2


READING_CASES = list(_reading_cases())


@pytest.mark.parametrize("adjacency", ["touching", "edge", "colleague"])
@pytest.mark.parametrize("name,pts,extra,leaf", READING_CASES, ids=[c[0] for c in READING_CASES])
def test_adjacency_readings_equal_oracle(name, pts, extra, leaf, adjacency):
    ex = [] if extra is None else [tuple(p) for p in extra]
    for connect in ("paper", "bridge"):
        g = fb.fmn(pts, leaf_size=leaf, extra_points=extra, connect=connect, adjacency=adjacency)
        want, comps, _ = oracle_fmn([tuple(p) for p in pts], ex, leaf, connect=connect,
                                    adjacency=adjacency)
        assert _as_dict(g) == want
        assert g.meta["components_paper"] == comps


@pytest.mark.parametrize("clique", ["full", "star", "mst", "gabriel"])
@pytest.mark.parametrize("name,pts,extra,leaf", READING_CASES + CASES[:3],
                         ids=[c[0] for c in READING_CASES + CASES[:3]])
def test_clique_variants_equal_oracle(name, pts, extra, leaf, clique):
    ex = [] if extra is None else [tuple(p) for p in extra]
    for leaf_size in (leaf, 12):
        g = fb.fmn(pts, leaf_size=leaf_size, extra_points=extra, clique=clique)
        want, comps, _ = oracle_fmn([tuple(p) for p in pts], ex, leaf_size, clique=clique)
        assert _as_dict(g) == want
        assert g.meta["components_paper"] == comps


def test_clique_variants_nest_and_large_leaves():
    rng = np.random.default_rng(12)
    pts = np.concatenate([rng.uniform(-1, 1, (400, 2)), np.repeat([[0.3, 0.3]], 70, axis=0)])
    full = fb.fmn(pts, leaf_size=80)
    sets = {c: fb.fmn(pts, leaf_size=80, clique=c) for c in ("star", "mst", "gabriel")}
    inner = {c: {e for e, k in _as_dict(g).items() if k == "clique"} for c, g in sets.items()}
    full_inner = {e for e, k in _as_dict(full).items() if k == "clique"}
    assert inner["mst"] <= inner["gabriel"] <= full_inner and inner["star"] <= full_inner
    for g in sets.values():
        assert nx.is_connected(g.to_networkx())
    # a leaf larger than the brute-force Gabriel bound matches the oracle too
    want, _, _ = oracle_fmn([tuple(p) for p in pts], [], 80, clique="gabriel")
    assert _as_dict(sets["gabriel"]) == want
    with pytest.raises(ValueError, match="clique"):
        fb.fmn(pts, clique="ring")


def test_adjacency_readings_nest():
    pts = np.random.default_rng(8).uniform(-1, 1, (3000, 2))
    tree = fb.quadtree(pts, leaf_size=5)
    from fmnbench.graphs.fmn_rules import adjacent_pairs

    sets = {r: {tuple(p) for p in adjacent_pairs(tree, r).tolist()}
            for r in ("touching", "edge", "colleague")}
    assert sets["edge"] < sets["touching"] and sets["colleague"] < sets["touching"]
    assert sets["edge"] - sets["colleague"] and sets["colleague"] - sets["edge"]
    assert np.array_equal(fb.fmn(pts, tree=tree, adjacency="touching").edges,
                          fb.fmn(pts, tree=tree).edges)
    with pytest.raises(ValueError, match="adjacency"):
        fb.fmn(pts, adjacency="near")


def test_isolated_and_bridge_rules_fire():
    # Two far clusters separated by a region holding only extra points.
    rng = np.random.default_rng(5)
    pts = np.concatenate([rng.normal((-0.9, -0.9), 0.01, (30, 2)),
                          rng.normal((0.9, 0.9), 0.01, (30, 2)), [[0.9, -0.9]]])
    extra = rng.uniform(-1, 1, (400, 2))
    paper = fb.fmn(pts, leaf_size=5, extra_points=extra, connect="paper")
    bridged = fb.fmn(pts, leaf_size=5, extra_points=extra, connect="bridge")
    assert paper.meta["components_paper"] > 1
    assert nx.number_connected_components(paper.to_networkx()) > 1
    assert nx.is_connected(bridged.to_networkx())
    counts = bridged.kind_counts()
    assert counts["isolated"] >= 1 and counts["bridge"] == paper.meta["components_paper"] - 1


def test_same_edges_across_runs():
    pts = np.random.default_rng(1).uniform(-1, 1, (5000, 2))
    a = fb.fmn(pts)
    b = fb.fmn(pts)
    assert np.array_equal(a.edges, b.edges) and np.array_equal(a.kinds, b.kinds)


def test_reuses_given_tree():
    pts = np.random.default_rng(3).uniform(-1, 1, (500, 2))
    extra = np.random.default_rng(4).uniform(-1, 1, (100, 2))
    tree = fb.quadtree(pts, extra_points=extra)
    g = fb.fmn(pts, tree=tree)
    assert g.meta["tree"] is tree
    assert np.array_equal(g.edges, fb.fmn(pts, extra_points=extra).edges)
    with pytest.raises(ValueError, match="other vertices"):
        fb.fmn(pts[:-1], tree=tree)


def test_small_and_bad_inputs():
    assert fb.fmn(np.zeros((0, 2))).n_edges == 0
    assert fb.fmn(np.zeros((1, 2))).n_edges == 0
    assert fb.fmn([[0, 0], [1, 1]]).edges.tolist() == [[0, 1]]
    with pytest.raises(ValueError, match="connect"):
        fb.fmn(np.zeros((3, 2)), connect="magic")
    with pytest.raises(ValueError, match="NaN"):
        fb.fmn([[0, 0], [np.nan, 1]])


# ---- hypothesis: connectivity on adversarial inputs ----------------------------------------
coords = st.floats(-1, 1, allow_nan=False, width=32)


@st.composite
def adversarial_points(draw):
    kind = draw(st.sampled_from(["clusters", "duplicates", "collinear", "mixed"]))
    n = draw(st.integers(2, 120))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "clusters":
        k = draw(st.integers(2, 5))
        centres = rng.uniform(-100, 100, (k, 2))
        spread = draw(st.sampled_from([1e-6, 1e-3, 0.1]))
        pts = centres[rng.integers(0, k, n)] + rng.normal(0, spread, (n, 2))
    elif kind == "duplicates":
        base = rng.uniform(-1, 1, (max(1, n // 4), 2))
        pts = base[rng.integers(0, len(base), n)]
    elif kind == "collinear":
        t = rng.uniform(-1, 1, n)
        d = np.array([draw(coords), draw(coords)]) + [1e-3, 0]
        pts = np.outer(t, d) + [draw(coords), draw(coords)]
    else:
        pts = np.concatenate([rng.uniform(-1, 1, (n, 2)), [[5, 5]] * 3, [[-50, 0]]])
    extra = None
    if draw(st.booleans()):
        extra = rng.uniform(pts.min() - 1, pts.max() + 1, (draw(st.integers(1, 80)), 2))
    return pts, extra, draw(st.sampled_from([1, 2, 3, 5, 10]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial_points())
def test_bridge_fmn_always_connected(case):
    pts, extra, leaf = case
    g = fb.fmn(pts, leaf_size=leaf, extra_points=extra)
    assert nx.is_connected(g.to_networkx())
    paper = fb.fmn(pts, leaf_size=leaf, extra_points=extra, connect="paper")
    assert paper.edge_set() <= g.edge_set()
    assert g.kind_counts()["bridge"] == paper.meta["components_paper"] - 1


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial_points(), st.sampled_from(["star", "mst", "gabriel"]),
       st.sampled_from(["touching", "edge", "colleague"]))
def test_clique_variants_always_connected(case, clique, adjacency):
    pts, extra, leaf = case
    g = fb.fmn(pts, leaf_size=leaf, extra_points=extra, clique=clique, adjacency=adjacency)
    assert nx.is_connected(g.to_networkx())
    full = fb.fmn(pts, leaf_size=leaf, extra_points=extra, adjacency=adjacency)
    assert g.edge_set() <= full.edge_set() | {tuple(e) for e in g.edges[g.kinds == Kind.BRIDGE]
                                               .tolist()}
    assert g.meta["components_paper"] == full.meta["components_paper"]


def test_same_edges_across_thread_counts(tmp_path):
    import subprocess
    import sys

    code = (
        "import numpy as np, hashlib, fmnbench as fb;"
        "p=np.random.default_rng(9).uniform(-1,1,(20000,2));"
        "x=np.random.default_rng(8).uniform(-1,1,(3000,2));"
        "g=fb.fmn(p, extra_points=x, leaf_size=5);"
        "print(hashlib.sha1(g.edges.tobytes()+g.kinds.tobytes()).hexdigest())"
    )
    digests = set()
    for threads in ("1", "2"):
        env = dict(__import__("os").environ, FMNBENCH_THREADS=threads)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, check=True, timeout=300)
        digests.add(out.stdout.strip().splitlines()[-1])
    assert len(digests) == 1


# ---- bridging without a global Delaunay ------------------------------------------------------
def _bridge_inputs():
    rng = np.random.default_rng(np.random.SeedSequence(1313))
    for _ in range(25):
        k = int(rng.integers(2, 12))
        n = int(rng.integers(k, 400))
        centres = rng.uniform(-1, 1, (k, 2)) * rng.choice([1, 10, 1000])
        lab = rng.integers(0, k, n)
        pts = centres[lab] + rng.normal(0, rng.choice([1e-3, 0.05, 0.5]), (n, 2))
        yield pts, lab
    g = np.arange(6.0)
    grid = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)  # many equal lengths: ties
    yield grid, (grid[:, 0] // 2 + 3 * (grid[:, 1] // 2)).astype(int)
    yield grid, (grid.sum(axis=1) % 3).astype(int)  # interleaved components
    t = np.linspace(0, 1, 40)
    line = np.stack([t, 2 * t], axis=1)
    yield line, (np.arange(40) // 7) % 3
    dup = np.repeat(rng.uniform(-1, 1, (12, 2)), 3, axis=0)
    yield dup, np.repeat(np.arange(12) % 4, 3)
    ring = np.stack([np.cos(np.arange(24) * np.pi / 12), np.sin(np.arange(24) * np.pi / 12)], 1)
    yield np.concatenate([ring, [[0, 0]]]), np.r_[np.arange(24) % 2, 2]
    # large components with interior vertices (whole boxes of one component, whose members
    # the tree walk may pass over), islands inside them, on a lattice (ties) and jittered
    g = np.arange(24.0)
    big = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    lab = (big[:, 0] >= 11).astype(int) + 2 * (big[:, 1] >= 17)
    lab[[100, 301, 450]] = [4, 5, 6]
    yield big, lab
    yield big + rng.normal(0, 0.05, big.shape), lab


@pytest.mark.parametrize("case", range(len(list(_bridge_inputs()))))
def test_bridge_pairs_route_equals_delaunay_route(case):
    from fmnbench.graphs.fmn_rules import bridge_edges

    pts, lab = list(_bridge_inputs())[case]
    a = bridge_edges(pts, lab, method="delaunay")
    b = bridge_edges(pts, lab, method="pairs")
    assert sorted(map(tuple, a.tolist())) == sorted(map(tuple, b.tolist()))
    assert len(b) == len(np.unique(lab)) - 1


@pytest.mark.parametrize("case", range(len(list(_bridge_inputs()))))
@pytest.mark.parametrize("leaf", [1, 4, 30])
def test_bridge_tree_route_equals_delaunay_route(case, leaf):
    from fmnbench.graphs.fmn_rules import bridge_edges

    pts, lab = list(_bridge_inputs())[case]
    tree = fb.quadtree(pts, leaf_size=leaf)
    work = tree.work_vertices
    a = bridge_edges(work, lab, method="delaunay")
    b = bridge_edges(work, lab, method="tree", tree=tree)
    assert sorted(map(tuple, a.tolist())) == sorted(map(tuple, b.tolist()))
    assert len(b) == len(np.unique(lab)) - 1


def test_bridge_tree_route_needs_its_tree():
    from fmnbench.graphs.fmn_rules import bridge_edges

    pts = np.random.default_rng(3).uniform(-1, 1, (20, 2))
    with pytest.raises(ValueError, match="needs the tree"):
        bridge_edges(pts, np.arange(20) % 2, method="tree")
    with pytest.raises(ValueError, match="the tree has 10 vertices"):
        bridge_edges(pts, np.arange(20) % 2, method="tree", tree=fb.quadtree(pts[:10]))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial_points())
def test_bridge_routes_agree_on_fmn_components(case):
    from scipy.sparse.csgraph import connected_components

    from fmnbench.graphs.fmn_rules import bridge_edges

    pts, extra, leaf = case
    g = fb.fmn(pts, leaf_size=leaf, extra_points=extra, connect="paper")
    tree = g.meta["tree"]
    labels = connected_components(g.to_scipy(), directed=False)[1]
    work = tree.work_vertices
    a = bridge_edges(work, labels, method="delaunay")
    b = bridge_edges(work, labels, method="pairs")
    assert sorted(map(tuple, a.tolist())) == sorted(map(tuple, b.tolist()))
    c = bridge_edges(work, labels, method="tree", tree=tree)
    assert sorted(map(tuple, a.tolist())) == sorted(map(tuple, c.tolist()))


@pytest.mark.parametrize("seed", range(6))
def test_leaf_components_match_scipy_labels(seed):
    # the union-find kernel numbers components like scipy's connected_components
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from fmnbench.graphs.fmn_rules import _leaf_components

    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-1, 1, (300, 2)),
                        0.01 * rng.normal(size=(200, 2)) + rng.uniform(-1, 1, 2)])
    tree = fb.quadtree(x, leaf_size=3)
    leaves = tree.leaves
    leaf_of = tree.leaf_of_vertex().astype(np.int32)
    # a random subset of the touching pairs, so that there are several components
    pairs = tree.adjacent_leaf_pairs()
    pairs = pairs[rng.random(len(pairs)) < 0.3].astype(np.int32)
    isolated = rng.integers(0, len(x), (5, 2))
    n_comp, label = _leaf_components(tree, leaf_of, pairs, isolated, leaves)
    e = np.concatenate([pairs, leaf_of[isolated]])
    b = tree.n_boxes
    _, ref = connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])),
                                             shape=(b, b)), directed=False)
    assert np.array_equal(label, ref[leaf_of])
    assert n_comp == len(np.unique(ref[leaf_of])) > 1


@pytest.mark.parametrize("seed", range(4))
def test_held_touching_pairs_are_adjacent_pairs_of_held_leaves(seed):
    from fmnbench.graphs.fmn_rules import _held_touching_pairs, adjacent_pairs

    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (400, 2)) ** 3  # dense centre, empty-ish corners
    tree = fb.quadtree(x, leaf_size=2, extra_points=rng.uniform(-1, 1, (300, 2)))
    nvb = tree.vertex_end - tree.vertex_start
    ref = adjacent_pairs(tree)
    ref = ref[(nvb[ref[:, 0]] > 0) & (nvb[ref[:, 1]] > 0)]
    got = _held_touching_pairs(tree)
    assert got.dtype == np.int32 and np.array_equal(got, ref)
    assert (nvb[tree.leaves] == 0).any()  # extra points make empty leaves: the filter acts


@pytest.mark.parametrize("case", [0, 3, 25, 27, 30])
def test_box_labels_kernel_is_the_run_test(case):
    """The bridges' per-box component label (kernels.bridges.box_labels, bottom-up) equals
    the direct test: a box's sorted vertices all share one label (-1: mixed or empty)."""
    from fmnbench.core.runtime import ensure_init
    from fmnbench.kernels import bridges as KB

    ensure_init()
    pts, lab = list(_bridge_inputs())[case]
    for leaf in (1, 4):
        tree = fb.quadtree(pts, leaf_size=leaf, extra_points=pts[:3] * 1.5)
        srt = np.asarray(lab, np.int32)[tree.vertex_order]
        out = np.empty(tree.n_boxes, np.int32)
        KB.box_labels(srt, tree.vertex_start, tree.vertex_end,
                      np.ascontiguousarray(tree.children, np.int32),
                      tree.is_leaf.astype(np.int32), out)
        want = [int(srt[s]) if e > s and (srt[s:e] == srt[s]).all() else -1
                for s, e in zip(tree.vertex_start, tree.vertex_end)]
        assert out.tolist() == want
        assert (out >= 0).any() and (out == -1).any()


@pytest.mark.parametrize("kind", ["random", "lattice", "duplicates", "small"])
def test_closest_pairs_kernel_equals_brute_force(kind):
    """The closest pair of each pair of point ranges, ties to the smallest (min id, max id),
    against a brute force over all candidates: the kernel's branch-free minimum (two rows
    at a time) and its tie pass (a lattice: many pairs at the smallest distance;
    duplicates: distance 0; small: ranges of 1-3 points, odd and even rows)."""
    from fmnbench.core.runtime import ensure_init
    from fmnbench.kernels.fmn import closest_pairs

    ensure_init()
    rng = np.random.default_rng({"random": 1, "lattice": 2, "duplicates": 3, "small": 4}[kind])
    if kind in ("random", "small"):
        pts = rng.uniform(-1, 1, (400, 2))
    else:
        g = np.arange(20) * 0.125
        pts = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
        if kind == "duplicates":
            pts[rng.integers(0, len(pts), 80)] = pts[rng.integers(0, len(pts), 80)]
    n = len(pts)
    order = rng.permutation(n).astype(np.int64)  # sorted position -> vertex id
    cuts = np.sort(rng.choice(np.arange(1, n), 60, replace=False))
    if kind == "small":
        cuts = np.cumsum(rng.integers(1, 4, 150))
        cuts = cuts[cuts < n]
    start = np.concatenate([[0], cuts]).astype(np.int32)
    end = np.concatenate([cuts, [n]]).astype(np.int32)
    pairs = rng.integers(0, len(start), (300, 2)).astype(np.int32)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    out = np.empty((len(pairs), 2), np.int64)
    closest_pairs(np.ascontiguousarray(pairs), start, end, np.ascontiguousarray(pts), order, out)
    for (a, b), got in zip(pairs, out):
        ia, ib = np.arange(start[a], end[a]), np.arange(start[b], end[b])
        d = ((pts[ia][:, None] - pts[ib][None]) ** 2).sum(-1)
        u, v = np.meshgrid(order[ia], order[ib], indexing="ij")
        lo, hi = np.minimum(u, v), np.maximum(u, v)
        best = min(zip(d.ravel(), lo.ravel(), hi.ravel()))
        assert tuple(got) == best[1:]
