"""The stable FMN's faster parts against their definitions: the ranked sort of the incremental
tree (tree/incremental.py) against the plain Morton sort, the follow rule's fresh cliques
(numbered in place) against the leaves of the free vertices, and the tree route's bridges
(rounds over grouped components with carried lower bounds) against Kruskal on Delaunay
edges."""

import numpy as np
import pytest

import fmnbench as fb
from fmnbench.graphs import fmn_follow as F
from fmnbench.tree import build as B
from fmnbench.tree import incremental as I


@pytest.mark.parametrize("kind", ["centred", "full", "few"])
def test_ranked_sort_is_the_morton_sort(kind):
    rng = np.random.default_rng(7)
    n = B.RADIX_MIN + 4099
    low = rng.integers(0, 1 << 44, n, dtype=np.uint64)
    if kind == "centred":  # a centred square in a doubled root: 4 of 16 two-level prefixes
        pre = np.array([3, 6, 9, 12], np.uint64)[rng.integers(0, 4, n)]
        keys = (pre << np.uint64(56)) | (rng.integers(0, 1 << 12, n, dtype=np.uint64)
                                         << np.uint64(44)) | low
    elif kind == "full":
        keys = rng.integers(0, 1 << 60, n, dtype=np.uint64)
    else:  # many ties
        keys = rng.integers(0, 50, n, dtype=np.uint64) << np.uint64(40)
    order, sk = I._sorted_ranked(keys)
    want = np.argsort(keys, kind="stable")
    assert np.array_equal(order, want) and np.array_equal(sk, keys[want])


@pytest.mark.parametrize("seed", range(4))
def test_fresh_cliques_are_the_free_vertices_by_leaf(seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (500, 2)) ** 3
    tree = fb.quadtree(x, leaf_size=4, extra_points=rng.uniform(-1, 1, (50, 2)))
    group = np.where(rng.random(500) < 0.4, rng.integers(0, 7, 500), -1)
    first = 7
    got = group.copy()
    boxes = F.fresh_cliques(tree, got, first)
    leaf = tree.leaf_of_vertex()
    free = group < 0
    used = np.unique(leaf[free])  # leaves with a free vertex, in leaf (pre-)order
    assert np.array_equal(got[~free], group[~free])
    assert np.array_equal(got[free], first + np.searchsorted(used, leaf[free]))
    side = tree.side[used]
    assert np.allclose(boxes, np.column_stack([tree.center[used], side]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(3))
def test_tree_bridges_on_lattice_ties_over_many_rounds(seed):
    """Borůvka on the tree (grouped original components, lower bounds carried across rounds)
    against Kruskal on Delaunay edges, on a lattice (every distance tied many times, so the
    margin's second walk runs) with labels in runs, so that several rounds merge."""
    from fmnbench.graphs import fmn_bridges as FB

    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(30), np.arange(30)), -1).reshape(-1, 2).astype(float)
    lab = np.repeat(rng.integers(0, 60, 90), 10)[: len(g)]
    tree = fb.quadtree(g, leaf_size=int(rng.integers(1, 8)))
    calls = []
    within = FB._foreign_within

    def spy(*a):
        calls.append(1)
        return within(*a)

    FB._foreign_within = spy
    try:
        got = FB.bridge_edges(tree.work_vertices, lab, method="tree", tree=tree)
    finally:
        FB._foreign_within = within
    want = FB.bridge_edges(tree.work_vertices, lab, method="delaunay")
    assert sorted(map(tuple, got.tolist())) == sorted(map(tuple, want.tolist()))
    assert len(calls) >= 2  # ties resolved by the exact order, in more than one round


def test_max_by_bin_is_maximum_at_on_floats():
    # non-negative floats of every scale (zeros, subnormals, inf) and empty bins
    rng = np.random.default_rng(5)
    vals = np.concatenate([rng.uniform(0, 1, 200) * 10.0 ** rng.integers(-300, 300, 200),
                           [0.0, 5e-324, np.inf, 1.0, 1.0]])
    bins = rng.integers(0, 9, len(vals))
    bins[bins == 4] = 5  # bin 4 empty
    want = np.zeros(9)
    np.maximum.at(want, bins, vals)
    got = F._max_by_bin(vals, bins, 9)
    assert got.tobytes() == want.tobytes()
