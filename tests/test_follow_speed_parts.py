"""The stable FMN's faster parts against their definitions: the ranked sort of the incremental
tree (tree/incremental.py) against the plain Morton sort, and the follow rule's per-vertex
kernels (kernels/follow.py) against NumPy's formulas (the code they replaced, kept for
small inputs), and the tree route's bridges against Kruskal on Delaunay edges."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 300), st.integers(1, 40), st.integers(0, 2**32 - 1),
       st.sampled_from([0.0, 0.25, 1.0]), st.booleans())
def test_carried_cliques_kernels_are_numpy(n, n_old, seed, h, lattice):
    rng = np.random.default_rng(seed)
    if lattice:  # points and boxes on a lattice: members exactly on the box sides
        prev_x = rng.integers(-4, 5, (n, 2)).astype(np.float64) / 4
        x = prev_x + rng.integers(-2, 3, (n, 2)) / 8
        box = np.column_stack([rng.integers(-4, 5, (n_old, 2)) / 4,
                               2.0 ** -rng.integers(0, 3, n_old)])
    else:
        prev_x = rng.normal(size=(n, 2))
        x = prev_x + rng.normal(0, 0.1, (n, 2))
        box = np.column_stack([rng.normal(size=(n_old, 2)), rng.uniform(0.1, 2, n_old)])
    clique_of = rng.integers(-1, n_old, n)
    got = F.carried_cliques(x, clique_of, box, prev_x, h, kernels=True)
    want = F.carried_cliques(x, clique_of, box, prev_x, h, kernels=False)
    assert np.array_equal(got[0], want[0])
    assert np.array_equal(got[1], want[1])  # bit for bit: the same sums in the same order


@pytest.mark.parametrize("kernels", [True, False])
@pytest.mark.parametrize("seed", range(4))
def test_fresh_cliques_are_the_free_vertices_by_leaf(seed, kernels):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (500, 2)) ** 3
    tree = fb.quadtree(x, leaf_size=4, extra_points=rng.uniform(-1, 1, (50, 2)))
    group = np.where(rng.random(500) < 0.4, rng.integers(0, 7, 500), -1)
    first = 7
    got = group.copy()
    boxes = F.fresh_cliques(tree, got, first, kernels=kernels)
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
