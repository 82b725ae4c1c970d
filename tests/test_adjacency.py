"""The tree's leaf adjacency from colleague rows (``fmnbench.tree.build._adjacency``) against the
walk from the root for every leaf (``_adjacency_walk``, the previous build): the same CSR,
entry for entry, on every kind of tree, under every launch grouping and slot width."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
import fmnbench.tree.build as T
from fmnbench.kernels import tree as K


def _arrays(tree):
    return K, tree.level, tree.ix, tree.iy, tree.children, tree.skip


def _check(tree):
    """The tree's CSR, and the new build on its arrays, equal the walk from the root."""
    want_ptr, want_idx = T._adjacency_walk(*_arrays(tree))
    got_ptr, got_idx = T._adjacency(*_arrays(tree))
    for ptr, idx in ((got_ptr, got_idx), (tree.adjacent_ptr, tree.adjacent_idx)):
        assert ptr.dtype == want_ptr.dtype and np.array_equal(ptr, want_ptr)
        assert idx.dtype == want_idx.dtype and np.array_equal(idx, want_idx)


def _cases():
    rng = np.random.default_rng(np.random.SeedSequence(5))
    yield "empty", np.zeros((0, 2)), None
    yield "one", np.array([[0.3, -0.2]]), None
    yield "two", np.array([[0.0, 0.0], [1.0, 1.0]]), None
    yield "uniform", rng.uniform(-1, 1, (2000, 2)), None
    yield "with_extra", rng.uniform(-1, 1, (800, 2)), rng.uniform(-1, 1, (500, 2))
    yield "skewed_extra", rng.uniform(0, 0.1, (300, 2)), rng.uniform(-3, 3, (200, 2))
    clusters = np.concatenate([c + s * rng.normal(size=(300, 2))
                               for c, s in (((0, 0), 1e-3), ((0.5, 0.7), 1e-6),
                                            ((-0.9, 0.9), 1e-2))])
    yield "clusters", clusters, rng.uniform(-1, 1, (40, 2))
    yield "coincident", np.array([[0.25, 0.25]] * 20 + [[0.5, 0.5]]), None  # depth cap
    yield "coincident_spread", np.concatenate([np.repeat(rng.uniform(-1, 1, (6, 2)), 12, 0),
                                               rng.uniform(-1, 1, (200, 2))]), None
    t = np.linspace(-1, 1, 700)
    yield "collinear", np.stack([t, np.zeros_like(t)], 1), None
    yield "diagonal", np.stack([t, t], 1), None
    g = np.linspace(-1, 1, 33)  # points on split lines
    yield "grid", np.stack(np.meshgrid(g, g), -1).reshape(-1, 2), None
    yield "big_next_to_fine", np.concatenate([rng.uniform(0, 1e-3, (1500, 2)),
                                              rng.uniform(-1, 1, (30, 2))]), None


@pytest.mark.parametrize("name,pts,extra", list(_cases()), ids=[c[0] for c in _cases()])
@pytest.mark.parametrize("leaf_size", [1, 3, 10])
def test_adjacency_equals_walk(name, pts, extra, leaf_size):
    _check(fb.quadtree(pts, leaf_size=leaf_size, extra_points=extra))


@pytest.mark.parametrize("serial", [0, 1, 50, 10**9])
@pytest.mark.parametrize("slots", [1, 3, 16])
@pytest.mark.parametrize("name", ["uniform", "clusters", "coincident_spread",
                                  "big_next_to_fine"])
def test_adjacency_any_grouping_and_slots(name, slots, serial, monkeypatch):
    """Every level alone in parallel (0), small groups, all levels in one serial launch
    (10**9); most leaves (1) or some (3) over the fixed slots, walked again."""
    pts, extra = {c[0]: c[1:] for c in _cases()}[name]
    monkeypatch.setattr(T, "ADJACENCY_SERIAL_BOXES", serial)
    monkeypatch.setattr(T, "ADJ_SLOTS", slots)
    _check(fb.quadtree(pts, leaf_size=2, extra_points=extra))


def test_adjacency_large_levels():
    # levels with more non-leaf boxes than one serial launch takes
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1, 1, (40_000, 2)), 1e-4 * rng.normal(size=(2000, 2))])
    tree = fb.quadtree(x, leaf_size=1)
    inner = tree.level[tree.skip > np.arange(1, tree.n_boxes + 1)]
    assert np.bincount(inner).max() > T.ADJACENCY_SERIAL_BOXES
    _check(tree)


def test_adjacency_stable_trees():
    rng = np.random.default_rng(9)
    p = rng.uniform(-1, 1, (600, 2))
    extra = rng.uniform(-1.2, 1.2, (40, 2))
    tree = fb.tree.stable_quadtree(p, None, 2, leaf_size=3, extra_points=extra)
    _check(tree)
    for step in range(4):
        q = p + rng.normal(0, 0.02, p.shape) + (0.3 if step == 2 else 0.0)
        for incremental in (False, True):
            t = fb.tree.stable_quadtree(q, tree, 2, leaf_size=3, extra_points=extra,
                                  incremental=incremental)
            _check(t)
        tree, p = t, q


@st.composite
def point_sets(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(0, 300))
    kind = draw(st.sampled_from(["uniform", "clusters", "duplicates", "grid", "line"]))
    if kind == "uniform":
        p = rng.uniform(-1, 1, (n, 2))
    elif kind == "clusters":
        k = draw(st.integers(1, 4))
        scale = draw(st.sampled_from([1e-1, 1e-3, 1e-7]))
        p = rng.uniform(-1, 1, (k, 2))[rng.integers(0, k, n)] + scale * rng.normal(size=(n, 2))
    elif kind == "duplicates":
        p = rng.uniform(-1, 1, (max(1, n // 10), 2))[rng.integers(0, max(1, n // 10), n)]
    elif kind == "grid":
        m = draw(st.integers(2, 17))
        p = rng.integers(0, m, (n, 2)) / (m - 1)
    else:
        t = rng.uniform(-1, 1, n)
        p = np.stack([t, draw(st.sampled_from([0.0, 1.0, -0.5])) * t], 1)
    extra = None
    if draw(st.booleans()):
        extra = rng.uniform(-1.5, 1.5, (draw(st.integers(0, 60)), 2))
    return p, extra, draw(st.integers(1, 6)), draw(st.sampled_from([1, 4, 16]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_sets())
def test_adjacency_equals_walk_hypothesis(case):
    p, extra, leaf_size, slots = case
    tree = fb.quadtree(p, leaf_size=leaf_size, extra_points=extra)
    old = T.ADJ_SLOTS
    T.ADJ_SLOTS = slots
    try:
        _check(tree)
    finally:
        T.ADJ_SLOTS = old


@pytest.mark.parametrize("walk_boxes", [0, 10**9])
def test_leaf_adjacency_either_way_equals_the_level_build(monkeypatch, walk_boxes):
    """The build's choice (the walk for small trees, ``ADJACENCY_WALK_BOXES``) gives the
    level-by-level build's CSR on both sides of the threshold."""
    monkeypatch.setattr(T, "ADJACENCY_WALK_BOXES", walk_boxes)
    rng = np.random.default_rng(11)
    for pts in (rng.uniform(-1, 1, (400, 2)), np.repeat(rng.uniform(-1, 1, (7, 2)), 30, 0)
                + rng.normal(0, 1e-4, (210, 2))):
        tree = fb.quadtree(pts, leaf_size=3)
        want = T._adjacency(*_arrays(tree))
        got = T.leaf_adjacency(*_arrays(tree))
        for w, g in zip(want, got):
            assert g.dtype == w.dtype and np.array_equal(g, w)
        for w, g in zip(want, (tree.adjacent_ptr, tree.adjacent_idx)):
            assert np.array_equal(g, w)


def test_small_tree_prepares_no_level_kernels():
    """A fresh process's small FMN takes the walk: the level-by-level kernels' module is
    never imported, so none of its kernels is prepared."""
    import subprocess
    import sys

    code = ("import sys, numpy as np, fmnbench as fb\n"
            "fb.fmn(np.random.default_rng(0).uniform(-1, 1, (1000, 2)))\n"
            "print('fmnbench.kernels.adjacency' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    assert out == "False"
