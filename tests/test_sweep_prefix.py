"""The sweep's graph at each radius (its family's shortest edges) is taken from the family's
canonical graph without sorting again: the same Graph as canonicalising the prefix."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fmnbench.core.graph import Graph
from fmnbench.experiments import sweep as S


@pytest.mark.parametrize("kind", ["uniform", "lattice"])
def test_prefix_graph_is_the_canonical_prefix(kind):
    rng = np.random.default_rng(3)
    pts = (rng.random((300, 2)) if kind == "uniform" else  # lattice: many equal lengths
           0.1 * np.array(list(itertools.product(range(20), range(15))), dtype=float))
    pairs = cKDTree(pts).query_pairs(0.25, output_type="ndarray")
    pairs = pairs[rng.permutation(len(pairs))][:, ::-1]  # any order, either orientation
    g, order, lengths = S._sorted_family(pts, pairs)
    assert np.all(np.diff(lengths) >= 0)
    by_length = g.edges[order]
    for k in (0, 1, 7, len(order) // 3, len(order)):
        want = Graph.from_edges(pts, by_length[:k])
        got = S._prefix_graph(g, order, k)
        assert got.edges.dtype == want.edges.dtype
        assert np.array_equal(got.edges, want.edges)
        assert np.array_equal(got.points, want.points)
        assert np.array_equal(got.lengths(), want.lengths())
