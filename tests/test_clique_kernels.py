"""The small kernels of the following stable FMN (fmnbench.kernels.clique_pairs) against
NumPy: pair rows by search, joined pairs that touch only once grown, the stable counting
sort of vertices by clique."""

import numpy as np
import pytest

from fmnbench.core import csr
from fmnbench.core.runtime import ensure_init
from fmnbench.graphs.fmn_follow import touching


@pytest.mark.parametrize("seed", range(4))
def test_pair_slots_find_each_pair_or_minus_one(seed):
    from fmnbench.kernels import clique_pairs as KC

    ensure_init()
    rng = np.random.default_rng(seed)
    g = int(rng.integers(2, 60))
    a, b = np.triu_indices(g, 1)
    pick = rng.random(len(a)) < rng.choice([0.05, 0.5])
    pairs = np.stack([a[pick], b[pick]], axis=1).astype(np.int64)
    lo = rng.integers(0, g, 300)
    hi = np.where(rng.random(300) < 0.2, lo, rng.integers(0, g, 300))
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    ptr = csr.offsets(np.bincount(pairs[:, 0], minlength=g)[:g])
    out = np.empty(300, np.int64)
    KC.pair_slots(ptr, np.ascontiguousarray(pairs[:, 1]), lo, hi, out)
    index = {(int(p), int(q)): i for i, (p, q) in enumerate(pairs)}
    want = [index.get((int(p), int(q)), -1) if p != q else -1 for p, q in zip(lo, hi)]
    assert out.tolist() == want


@pytest.mark.parametrize("seed", range(4))
def test_joined_grown_is_numpy_touching(seed):
    from fmnbench.kernels import clique_pairs as KC

    ensure_init()
    rng = np.random.default_rng(seed)
    g = 80
    # a lattice (exact contacts) or random squares
    if seed % 2:
        k = np.arange(g)
        box = np.stack([k % 9 * 0.6, k // 9 * 0.6, np.full(g, 0.5)], axis=1)
    else:
        box = np.stack([*rng.uniform(-1, 1, (2, g)), rng.uniform(0.01, 0.6, g)], axis=1)
    h = float(rng.choice([0.1, 0.25, 1.0]))
    a, b = np.triu_indices(g, 1)
    keys = a * g + b
    out = np.empty(len(keys), np.int32)
    KC.joined_grown(box, keys, g, 0.5 + h, out)
    want = touching(box[a], box[b], h) & ~touching(box[a], box[b])
    assert want.any()
    assert (out == 1).tolist() == want.tolist()


@pytest.mark.parametrize("seed", range(3))
def test_group_order_is_a_stable_argsort(seed):
    from fmnbench.kernels import clique_pairs as KC

    ensure_init()
    rng = np.random.default_rng(seed)
    group = rng.integers(0, int(rng.integers(1, 50)), int(rng.integers(1, 2000)))
    count = np.bincount(group)
    order = np.empty(len(group), np.int64)
    KC.group_order(group, csr.offsets(count)[:-1].copy(), order)
    assert order.tolist() == np.argsort(group, kind="stable").tolist()


@pytest.mark.parametrize("seed", range(4))
def test_group_components_are_scipys(seed):
    """Components over cliques by the union-find kernel: scipy's count and numbering."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from fmnbench.graphs.fmn_parts import group_components

    ensure_init()
    rng = np.random.default_rng(seed)
    g = int(rng.integers(1, 300))
    group_of = rng.integers(0, g, int(rng.integers(1, 600)))
    pairs = np.sort(rng.integers(0, g, (int(rng.integers(0, g)), 2)), axis=1)
    isolated = rng.integers(0, len(group_of), (int(rng.integers(0, 5)), 2))
    e = np.concatenate([pairs, group_of[isolated]]).reshape(-1, 2)
    m = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(g, g))
    _, lab = connected_components(m, directed=False)
    n, label = group_components(g, group_of, pairs, isolated)
    assert label.tolist() == lab[group_of].tolist()
    assert n == len(np.unique(lab[group_of]))
