"""Sticky adjacency of the following stable FMN (fmn_sticky.keep_sticky_adjacent) against
its oracle, fmn_parts.keep_previous_adjacent, on random and lattice points (lattice lengths
tie, and with h = 0.25 some previous edges are exactly (1 + h) times their pair's closest)."""

import numpy as np
import pytest

from fmnbench.core import runtime
from fmnbench.graphs.fmn_parts import keep_previous_adjacent
from fmnbench.graphs.fmn_sticky import keep_sticky_adjacent


def _case(seed, lattice):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 300))
    g = int(rng.integers(2, 40))
    if lattice:
        work = rng.integers(0, 6, (n, 2)).astype(np.float64)
    else:
        work = rng.uniform(-1, 1, (n, 2))
    group = rng.integers(0, g, n)
    pairs = np.unique(np.sort(rng.integers(0, g, (int(rng.integers(1, 3 * g)), 2)), axis=1),
                      axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    if not len(pairs):
        pairs = np.array([[0, 1]])
    adjacent = rng.integers(0, n, (len(pairs), 2))
    old = np.unique(np.sort(rng.integers(0, n, (int(rng.integers(0, 4 * n)), 2)), axis=1),
                    axis=0)
    old = old[old[:, 0] != old[:, 1]].reshape(-1, 2).astype(np.int64)
    groups = (old, group[old[:, 0]].astype(np.int64), group[old[:, 1]].astype(np.int64))
    return adjacent, pairs.astype(np.int64), g, group, work, groups


@pytest.mark.parametrize("lattice", [False, True])
@pytest.mark.parametrize("h", [0.0, 0.25, 0.5])
def test_sticky_adjacent_is_the_oracles(lattice, h):
    for seed in range(12):
        adjacent, pairs, g, group, work, groups = _case(seed, lattice)
        want, got = adjacent.copy(), adjacent.copy()
        runtime.ensure_init()  # (the oracle's kernel expects its caller to have done it)
        keep_previous_adjacent(want, pairs, g, group, None, work, h, groups)
        keep_sticky_adjacent(got, pairs, g, work, h, groups)
        np.testing.assert_array_equal(got, want)


def test_sticky_keeps_an_edge_exactly_one_plus_h_longer():
    # cliques 0 = {0, 2}, 1 = {1, 3}; closest pair (0, 1) of length 4, previous edge (2, 3)
    # of length 5 = 1.25 * 4: kept with h = 0.25, not with a smaller h
    work = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 1.0], [3.0, 5.0]])
    group = np.array([0, 1, 0, 1])
    old = np.array([[2, 3]])
    groups = (old, group[old[:, 0]], group[old[:, 1]])
    pairs = np.array([[0, 1]])
    for h, want in ((0.25, [2, 3]), (0.2499, [0, 1])):
        adjacent = np.array([[0, 1]])
        keep_sticky_adjacent(adjacent, pairs, 2, work, h, groups)
        assert adjacent.tolist() == [want]


@pytest.mark.parametrize("shrink, kept", [(0.0, True), (1e-12, False), (-1e-12, True)])
def test_sticky_within_the_squares_margin_takes_the_exact_test(shrink, kept):
    # the previous edge (2, 3), length 5, against a closest pair (0, 1) of length
    # 4 * (1 - shrink): within 1e-9 of (1 + h) on the squares, so neither cut nor kept by
    # them; the exact test (np.hypot) decides, as the oracle's
    work = np.array([[0.0, 0.0], [4.0 * (1 - shrink), 0.0], [0.0, 1.0], [3.0, 5.0]])
    group = np.array([0, 1, 0, 1])
    old = np.array([[2, 3]])
    groups = (old, group[old[:, 0]], group[old[:, 1]])
    pairs = np.array([[0, 1]])
    want, got = np.array([[0, 1]]), np.array([[0, 1]])
    runtime.ensure_init()
    keep_previous_adjacent(want, pairs, 2, group, None, work, 0.25, groups)
    keep_sticky_adjacent(got, pairs, 2, work, 0.25, groups)
    assert got.tolist() == want.tolist() == [[2, 3] if kept else [0, 1]]
