"""The FMN's row assembly (network._assemble: leaf ids sorted per leaf, rows merged with the
other rules' edges) against a plain numpy construction of the same canonical edge list."""

import numpy as np
import pytest

from fmnbench.core import runtime
from fmnbench.graphs import fmn_rules as NW
from fmnbench.tree.build import quadtree


def _reference(tree, other, other_kinds, cliques):
    order = tree.vertex_order
    rows = [np.zeros((0, 2), np.int64)]
    if cliques:
        for b in tree.leaves:
            ids = order[tree.vertex_start[b]:tree.vertex_end[b]]
            u, v = np.triu_indices(len(ids), 1)
            rows.append(np.stack([np.minimum(ids[u], ids[v]), np.maximum(ids[u], ids[v])], 1))
    clique = np.concatenate(rows)
    lo, hi = np.minimum(other[:, 0], other[:, 1]), np.maximum(other[:, 0], other[:, 1])
    e = np.concatenate([clique, np.stack([lo, hi], 1)])
    k = np.concatenate([np.zeros(len(clique), np.int8), other_kinds])
    o = np.lexsort((e[:, 1], e[:, 0]))
    return e[o], k[o]


@pytest.mark.parametrize("cliques", [True, False])
@pytest.mark.parametrize("n,leaf_size", [(0, 4), (1, 4), (7, 4), (500, 3), (3000, 12)])
def test_assemble_matches_sorted_reference(n, leaf_size, cliques):
    runtime.ensure_init()
    from fmnbench.kernels import fmn as K

    rng = np.random.default_rng(n + leaf_size)
    x = rng.random((n, 2))
    if n > 20:
        x[:10] = x[10:20]  # coincident points share leaves
    tree = quadtree(x, leaf_size=leaf_size)
    leaf_of = tree.leaf_of_vertex() if n else np.zeros(0, np.int32)
    # other edges between different leaves, in random orientation and order
    m = 3 * n
    u, v = rng.integers(0, max(n, 1), m), rng.integers(0, max(n, 1), m)
    keep = (u != v) & (leaf_of[u % max(n, 1)] != leaf_of[v % max(n, 1)]) if n else u < 0
    pairs = np.unique(np.stack([np.minimum(u, v), np.maximum(u, v)], 1)[keep], axis=0)
    pairs = pairs[rng.permutation(len(pairs))]
    flip = rng.random(len(pairs)) < 0.5
    pairs[flip] = pairs[flip][:, ::-1]
    kinds = rng.integers(1, 4, len(pairs)).astype(np.int8)
    edges, got_kinds = NW._assemble(K, n, tree.leaves, tree.vertex_start,
                                    tree.vertex_end, tree.vertex_order, pairs.astype(np.int64),
                                    kinds, cliques=cliques)
    want, want_kinds = _reference(tree, pairs.astype(np.int64), kinds, cliques)
    assert edges.dtype == np.int64 and got_kinds.dtype == np.int8
    assert np.array_equal(edges, want)
    assert np.array_equal(got_kinds, want_kinds)
