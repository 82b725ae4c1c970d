import numpy as np
import pytest

import fmnbench as fb
from fmnbench.tree.build import LEAF_SIZE_TABLE, MAX_LEVEL, leaf_size_for_eps
from tests.oracles.fmn_oracle import oracle_tree, touching


def _inputs():
    rng = np.random.default_rng(np.random.SeedSequence(11))
    yield "uniform", rng.uniform(-1, 1, (300, 2)), None
    yield "with_extra", rng.uniform(-1, 1, (200, 2)), rng.uniform(-1, 1, (150, 2))
    clusters = np.concatenate([rng.normal(c, 0.01, (60, 2)) for c in ((0, 0), (0.5, 0.7))])
    yield "clusters", clusters, rng.uniform(-1, 1, (40, 2))
    yield "skewed_extra", rng.uniform(0, 0.1, (100, 2)), rng.uniform(-3, 3, (80, 2))


@pytest.mark.parametrize("name,pts,extra", list(_inputs()), ids=[x[0] for x in _inputs()])
@pytest.mark.parametrize("leaf_size", [1, 3, 10])
def test_tree_matches_oracle(name, pts, extra, leaf_size):
    tree = fb.quadtree(pts, leaf_size=leaf_size, extra_points=extra)
    ex = [] if extra is None else [tuple(p) for p in extra]
    want = oracle_tree([tuple(p) for p in pts], ex, leaf_size)
    got = []
    for b in tree.leaves:
        c = tree.center[b]
        got.append((int(tree.level[b]), sorted(tree.box_vertices(b).tolist()),
                    sorted(tree.box_extra_points(b).tolist()), round(c[0], 9), round(c[1], 9)))
    want = [(w["level"], w["vertices"], w["extra"], round(w["cx"], 9), round(w["cy"], 9))
            for w in want]
    assert sorted(got) == sorted(want)


@pytest.mark.parametrize("name,pts,extra", list(_inputs()), ids=[x[0] for x in _inputs()])
def test_tree_invariants(name, pts, extra):
    leaf_size = 4
    tree = fb.quadtree(pts, leaf_size=leaf_size, extra_points=extra)
    leaves = tree.leaves
    # every point in exactly one leaf
    vs = np.concatenate([tree.box_vertices(b) for b in leaves])
    assert np.array_equal(np.sort(vs), np.arange(len(pts)))
    if extra is not None:
        es = np.concatenate([tree.box_extra_points(b) for b in leaves])
        assert np.array_equal(np.sort(es), np.arange(len(extra)))
    # leaves over leaf_size only at the depth cap; no empty box
    over = (tree.n_vertices_in[leaves] > leaf_size) | (tree.n_extra_in[leaves] > leaf_size)
    assert np.all(tree.level[leaves][over] == MAX_LEVEL)
    assert np.all(tree.n_vertices_in + tree.n_extra_in > 0)
    # children inside parents, a quarter of the side, and holding their points
    centers, sides = tree.center, tree.side
    for b in range(1, tree.n_boxes):
        p = tree.parent[b]
        assert tree.level[b] == tree.level[p] + 1
        assert np.isclose(sides[b], sides[p] / 2)
        assert np.all(np.abs(centers[b] - centers[p]) <= sides[p] / 2 + 1e-12)
    for b in range(tree.n_boxes):
        for who, pts_b in ((tree.box_vertices(b), pts), ):
            if len(who):
                assert np.all(np.abs(pts_b[who] - centers[b]) <= sides[b] / 2 * (1 + 1e-9))
    # pre-order with skip pointers
    for b in range(tree.n_boxes):
        sub = np.arange(b + 1, tree.skip[b])
        anc = sub.copy()
        for _ in range(MAX_LEVEL + 1):
            anc = np.where(tree.level[anc] > tree.level[b], tree.parent[anc], anc)
        assert np.all(anc == b)


@pytest.mark.parametrize("slots", [None, 1, 3])
@pytest.mark.parametrize("name,pts,extra", list(_inputs()), ids=[x[0] for x in _inputs()])
def test_adjacency_symmetric_and_brute_force(name, pts, extra, slots, monkeypatch):
    """Against brute force; ``slots`` shrinks the one-pass adjacency's fixed rows so that
    most leaves (1) or some (3) overflow them and take the second walk."""
    if slots is not None:
        import fmnbench.tree.build as tree_build

        monkeypatch.setattr(tree_build, "ADJ_SLOTS", slots)
    tree = fb.quadtree(pts, leaf_size=3, extra_points=extra)
    for b in tree.leaves:  # each row in ascending box order
        assert np.all(np.diff(tree.adjacent(b)) > 0)
    leaves = tree.leaves.tolist()
    info = {b: dict(cx=tree.center[b][0], cy=tree.center[b][1], side=tree.side[b]) for b in leaves}
    want = {(a, b) for a in leaves for b in leaves if a < b and touching(info[a], info[b])}
    got = {tuple(p) for p in tree.adjacent_leaf_pairs().tolist()}
    assert got == want
    for b in range(tree.n_boxes):
        for c in tree.adjacent(b):
            assert b in tree.adjacent(c)
    assert tree.adjacent(0).size == 0 or tree.n_boxes > 1


def test_coincident_points_terminate_at_depth_cap():
    pts = np.array([[0.25, 0.25]] * 20 + [[0.5, 0.5]])
    tree = fb.quadtree(pts, leaf_size=3)
    assert tree.depth == MAX_LEVEL
    big = [b for b in tree.leaves if tree.n_vertices_in[b] == 20]
    assert len(big) == 1 and tree.level[big[0]] == MAX_LEVEL


def test_point_on_split_line_goes_lower_left():
    pts = np.array([[-1.0, -1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.5]])
    tree = fb.quadtree(pts, leaf_size=1)
    leaf_of = tree.leaf_of_vertex()
    c = tree.center[leaf_of[2]]
    assert c[0] < 0 and c[1] < 0  # (0, 0) lies on both split lines of the root
    c3 = tree.center[leaf_of[3]]
    assert c3[0] < 0 and c3[1] > 0


def test_leaf_size_table():
    for eps, size in LEAF_SIZE_TABLE:
        assert leaf_size_for_eps(eps) == size
    assert leaf_size_for_eps(0.4e-3) == 15
    assert leaf_size_for_eps(0.5e-15) == 45  # the strictest eps accepted (validate.EPS_MIN)
    with pytest.raises(ValueError, match=r"eps must be in \[5e-16, 1\)"):
        leaf_size_for_eps(1e-20)
    assert fb.quadtree(np.zeros((1, 2)), eps=0.5e-6).leaf_size == 15


def test_small_inputs():
    for n in (0, 1, 2):
        tree = fb.quadtree(np.random.default_rng(0).uniform(size=(n, 2)))
        assert tree.n_boxes == 1 and tree.leaves.tolist() == [0]
    only_extra = fb.quadtree(np.zeros((0, 2)), leaf_size=1, extra_points=[[0, 0], [1, 1]])
    assert only_extra.n_boxes == 3


@pytest.mark.parametrize("bad,match", [
    (np.array([[0.0, np.nan]]), "NaN"),
    (np.array([[0.0, np.inf]]), "infinite"),
    (np.zeros((3, 3)), "shape"),
    (np.zeros(5), "shape"),
    ([["a", "b"]], "numeric"),
])
def test_bad_points(bad, match):
    with pytest.raises(ValueError, match=match):
        fb.quadtree(bad)


@pytest.mark.parametrize("leaf_size", [0, -1, 2.5, "3"])
def test_bad_leaf_size(leaf_size):
    with pytest.raises(ValueError, match="leaf_size"):
        fb.quadtree(np.zeros((2, 2)), leaf_size=leaf_size)


@pytest.mark.parametrize("eps", [0, 1, -0.1, float("nan")])
def test_bad_eps(eps):
    with pytest.raises(ValueError, match="eps"):
        fb.quadtree(np.zeros((2, 2)), eps=eps)


def test_morton_argsort_equals_stable_argsort():
    from fmnbench.tree.build import morton_argsort

    rng = np.random.default_rng(0)
    keys = rng.integers(0, 2**60, 20000, dtype=np.uint64)
    keys[::7] = keys[0]  # many exact ties
    keys[1::5] = keys[1] + np.arange(len(keys[1::5]), dtype=np.uint64)  # equal top bits
    assert np.array_equal(morton_argsort(keys), np.argsort(keys, kind="stable"))


@pytest.mark.parametrize("kind", ["uniform", "clusters", "duplicates"])
@pytest.mark.parametrize("limits", [(0, 8192), (1, 5), (4, 21), (1024, 8192), (64, 300)])
def test_serial_top_split_equals_the_level_loop(monkeypatch, kind, limits):
    # the top levels split in one serial launch must give the level loop's tree exactly,
    # whichever limit (boxes per level, rows) stops it
    import fmnbench.tree.build as T

    rng = np.random.default_rng(len(kind))
    if kind == "uniform":
        x = rng.uniform(-1, 1, (30_000, 2))
    elif kind == "clusters":
        centres = rng.uniform(-1, 1, (5, 2))
        x = np.concatenate([c + 1e-6 * rng.normal(size=(800, 2)) for c in centres])
    else:
        x = np.repeat(rng.uniform(-1, 1, (40, 2)), 30, axis=0)
    extra = rng.uniform(-1.2, 1.2, (50, 2))
    monkeypatch.setattr(T, "TOP_SPLIT_BOXES", 0)
    monkeypatch.setattr(T, "TOP_SPLIT_ROWS", 0)
    ref = T.quadtree(x, leaf_size=4, extra_points=extra)
    monkeypatch.setattr(T, "TOP_SPLIT_BOXES", limits[0])
    monkeypatch.setattr(T, "TOP_SPLIT_ROWS", limits[1])
    got = T.quadtree(x, leaf_size=4, extra_points=extra)
    for name in ("level", "ix", "iy", "parent", "children", "skip", "vertex_order",
                 "vertex_start", "vertex_end", "extra_order", "extra_start", "extra_end",
                 "adjacent_ptr", "adjacent_idx"):
        a, b = getattr(ref, name), getattr(got, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
