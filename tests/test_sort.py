"""The radix sort of the tree's keys (:func:`fmnbench.tree.morton_sort`, kernels in
:mod:`fmnbench.kernels.sort`) is ``np.argsort(keys, kind="stable")`` exactly: same permutation
(ties in input order), int64, and the keys in that order; and trees built with it are the
trees of the NumPy path."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
import fmnbench.tree.build as T
from fmnbench.tree.build import morton_argsort, morton_sort, numpy_argsort

TREE_ARRAYS = ("level", "ix", "iy", "parent", "children", "skip", "vertex_order",
               "extra_order", "vertex_start", "vertex_end", "extra_start", "extra_end",
               "adjacent_ptr", "adjacent_idx")


def check(keys, radix_min=2):
    keys = np.asarray(keys, dtype=np.uint64)
    before = keys.copy()
    ref = np.argsort(keys, kind="stable")
    order, sorted_keys = morton_sort(keys, radix_min=radix_min)
    assert order.dtype == np.int64 and sorted_keys.dtype == np.uint64
    assert np.array_equal(order, ref)
    assert np.array_equal(sorted_keys, keys[ref])
    assert np.array_equal(keys, before)  # the input is left alone


def _keys(kind, n, rng):
    full = rng.integers(0, 2**63, n, dtype=np.uint64) * np.uint64(2) + rng.integers(
        0, 2, n, dtype=np.uint64)  # all 64 bits
    if kind == "random60":
        return full >> np.uint64(4)
    if kind == "random64":
        return full
    if kind == "duplicates":
        return rng.integers(0, 7, n, dtype=np.uint64) * np.uint64(0x0123456789ABCDE)
    if kind == "equal":
        return np.full(n, 0xDEADBEEF, np.uint64)
    if kind == "sorted":
        return np.sort(full >> np.uint64(4))
    if kind == "reverse":
        return np.sort(full >> np.uint64(4))[::-1].copy()
    if kind == "few_bits":  # a few live bits, far apart, with gaps between them
        return full & np.uint64((1 << 59) | (1 << 40) | (0b101 << 20) | 1)
    if kind == "low_bits":
        return full & np.uint64(0b111)
    if kind == "high_bits":
        return full & np.uint64(0xF << 60)
    if kind == "top_tie":  # equal top bits, distinct low bits: one big bucket
        k = full >> np.uint64(40)
        k[: n // 2] = np.uint64(1 << 55)
        return k
    raise ValueError(kind)


KINDS = ("random60", "random64", "duplicates", "equal", "sorted", "reverse", "few_bits",
         "low_bits", "high_bits", "top_tie")


@pytest.mark.parametrize("n", [0, 1, 2, 3, 47, 48, 49, 1000, 65537, 3 * 65536 + 5])
@pytest.mark.parametrize("kind", KINDS)
def test_equals_stable_argsort(kind, n):
    check(_keys(kind, n, np.random.default_rng(n)))


@pytest.mark.parametrize("n", [2, 3, 1000, 1024, 1025, 65537])
@pytest.mark.parametrize("kind", KINDS)
def test_numpy_path_equals_stable_argsort(kind, n):
    # below radix_min: the packed (top bits, index) sort and its repair of top-bit ties
    check(_keys(kind, n, np.random.default_rng(n + 1)), radix_min=n + 1)


@pytest.mark.parametrize("n", [5, 1000, 4097])
def test_numpy_path_ties_below_the_packed_bits(n):
    """Keys that differ only in the low bits the packing drops (60-bit keys and an index of
    up to 13 bits leave 51 of them): the repair orders them by the full key, ties by index."""
    rng = np.random.default_rng(n)
    top = rng.integers(0, 4, n, dtype=np.uint64) << np.uint64(58)
    low = rng.integers(0, 64, n, dtype=np.uint64)  # below the kept bits
    check(top | low, radix_min=n + 1)
    check(np.repeat(top[: n // 5 + 1] | low[: n // 5 + 1], 5), radix_min=5 * n)
    check(top | (low << np.uint64(12)), radix_min=n + 1)  # distinct in the kept bits


@pytest.mark.parametrize("kind", ["random60", "duplicates", "top_tie", "few_bits"])
def test_equals_stable_argsort_many_chunks(kind):
    # more keys than RADIX_CHUNK * RADIX_CHUNKS: full chunks and a short last chunk
    n = T.RADIX_CHUNK * T.RADIX_CHUNKS + 12345
    check(_keys(kind, n, np.random.default_rng(1)))


def test_morton_keys_of_clusters():
    # Morton keys of tight clusters: most keys in a few buckets of the first pass
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.normal(0.3, 1e-6, (60000, 2)), rng.normal(0.7, 1e-3, (30000, 2)),
                        rng.random((10000, 2))])
    from fmnbench.core import runtime
    from fmnbench.kernels import tree as K

    runtime.ensure_init()
    keys = np.empty(len(x), np.uint64)
    K.morton_keys(x, 0.0, 0.0, 0.0, 0.0, 1.0, keys)
    check(keys)
    check(np.repeat(keys[:5000], 20))  # heavy ties, each run many keys long


def test_big_buckets_use_lsd():
    # a bucket of the first pass with sub-buckets above INSERTION_MAX keys
    rng = np.random.default_rng(3)
    n = 200000
    keys = rng.integers(0, 2**40, n, dtype=np.uint64)
    keys[: n // 2] &= np.uint64(2**20 - 1)  # half the keys share their top 20 bits
    check(keys)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.integers(0, 2**64 - 1), max_size=300),
       st.integers(0, 64), st.integers(0, 64), st.integers(1, 8))
def test_hypothesis_keys(values, lo, width, repeat):
    keys = np.array(values, dtype=np.uint64)
    mask = np.uint64(((1 << width) - 1) << lo & (2**64 - 1)) if width else np.uint64(0)
    keys = np.repeat(keys & mask, repeat)  # only bits lo..lo+width-1 live, runs of ties
    check(keys)
    check(keys, radix_min=len(keys) + 1)  # the NumPy path


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(1, 5000), st.integers(0, 2**32 - 1), st.sampled_from(KINDS))
def test_hypothesis_sizes(n, seed, kind):
    check(_keys(kind, n, np.random.default_rng(seed)))


def test_default_threshold_paths():
    # below RADIX_MIN the NumPy path, from it the kernels: the same result either way
    rng = np.random.default_rng(4)
    keys = rng.integers(0, 2**60, T.RADIX_MIN + 3, dtype=np.uint64)
    ref = np.argsort(keys, kind="stable")
    assert np.array_equal(morton_argsort(keys), ref)
    assert np.array_equal(morton_argsort(keys[:1000]), ref[ref < 1000])
    assert np.array_equal(numpy_argsort(keys), ref)


@pytest.mark.parametrize("kind", ["uniform", "clustered", "coincident"])
def test_tree_same_with_radix_sort(kind, monkeypatch):
    rng = np.random.default_rng(5)
    n = 30000
    if kind == "uniform":
        x = rng.random((n, 2))
    elif kind == "clustered":
        x = np.concatenate([rng.normal(0.2, 1e-5, (n // 2, 2)), rng.random((n // 2, 2))])
    else:
        x = np.repeat(rng.random((300, 2)), 100, axis=0)
    extra = rng.random((2000, 2))
    ref = fb.quadtree(x, extra_points=extra)
    monkeypatch.setattr(T, "RADIX_MIN", 2)
    t = fb.quadtree(x, extra_points=extra)
    for name in TREE_ARRAYS:
        assert np.array_equal(getattr(t, name), getattr(ref, name)), name
