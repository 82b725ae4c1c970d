"""The FMM's interaction lists (multipole._Plan) against the reference kernels of
fmnbench.kernels.lists: the ancestor walk of ``lists_24`` and the per-level ``colleagues``, entry
for entry and in the same order (the FMM sums follow that order)."""

import numpy as np
import pytest

from fmnbench.core import csr
from fmnbench.kernels import lists as KL
from fmnbench.multipole import driver as F


def _points(kind, rng, n):
    if kind == "uniform":
        return rng.uniform(-1, 1, (n, 2))
    if kind == "clusters":  # nested clusters: deep, unbalanced trees with lists 3 and 4
        centres = rng.uniform(-1, 1, (4, 2))
        k = rng.integers(0, 4, n)
        sigma = 10.0 ** -rng.integers(1, 5, n)
        return centres[k] + rng.normal(size=(n, 2)) * sigma[:, None]
    t = rng.uniform(0, 2 * np.pi, n)
    return np.c_[np.cos(t), np.sin(t)]


def _reference(plan):
    """Colleagues level by level and lists 2, 4 by the reference two-pass kernels, list 3 with
    every row filled."""
    col = np.empty((max(plan.B, 1), 9), np.int32)
    lb = plan.level_bounds
    for lev in range(plan.depth + 1):
        if lb[lev + 1] > lb[lev]:
            KL.colleagues(plan.by_level, int(lb[lev]), int(lb[lev + 1]), plan.parent,
                          plan.children, plan.ix, plan.iy, col)
    args24 = (plan.trg_boxes, plan.level, plan.ix, plan.iy, plan.parent, plan.children, col,
              plan.is_leaf, plan.nsrc)
    (p2, p4), (i2, i4), _ = csr.count_fill(
        lambda fill, ptrs, counts, outs: KL.lists_24(*args24, fill, *ptrs, *counts, *outs),
        len(plan.trg_boxes), [(0, np.int32), (1, np.int32)], n_lists=2)
    every = np.arange(len(plan.trg_leaves), dtype=np.int32)  # fill all rows, empty or not
    args3 = (plan.trg_leaves, plan.level, plan.ix, plan.iy, plan.children, plan.skip, col,
             plan.is_leaf, plan.nsrc)
    (p3,), (i3,), _ = csr.count_fill(
        lambda fill, ptrs, counts, outs: KL.list_3_rows(every, *args3, fill, *ptrs, *counts,
                                                        *outs),
        len(plan.trg_leaves), [(0, np.int32)])
    return col, (p2, i2), (p3, i3), (p4, i4)


@pytest.mark.parametrize("kind", ["uniform", "clusters", "circle"])
@pytest.mark.parametrize("separate", [False, True])
@pytest.mark.parametrize("leaf_size", [1, 3, 12])
def test_lists_match_reference_walk(kind, separate, leaf_size):
    rng = np.random.default_rng([len(kind), int(separate), leaf_size])
    x = _points(kind, rng, 2500)
    if separate:
        src = _points("clusters", rng, 40)
        plan = F.plan(src, np.ones(len(src)), targets=x, eps=0.5e-3, leaf_size=leaf_size)
    else:
        plan = F.plan(x, np.ones(len(x)), eps=0.5e-3, leaf_size=leaf_size)
    col, l2, l3, l4 = _reference(plan)
    # the FMM keeps the colleagues holding sources only (the lists hold no other boxes)
    col = col[:plan.B]
    held = np.where((col >= 0) & (plan.nsrc[np.maximum(col, 0)] > 0), col, -1)
    assert np.array_equal(plan.col[:plan.B], held)
    if separate:  # 40 sources, 2500 targets: most rows are empty
        assert (held < 0).sum() > (col < 0).sum()
    for (ptr, idx), got_ptr, got_idx in ((l2, plan.ptr2, plan.idx2), (l3, plan.ptr3, plan.idx3),
                                         (l4, plan.ptr4, plan.idx4)):
        assert np.array_equal(got_ptr, ptr)
        m = int(ptr[-1])
        assert np.array_equal(got_idx[:m], idx[:m])
    sizes = plan.list_sizes()
    if kind == "clusters" and leaf_size == 1:  # the case exercises every list
        assert sizes["list2"] and sizes["list3"] and sizes["list4"]


def test_coarse_table_holds_the_touching_coarser_leaves():
    rng = np.random.default_rng(3)
    x = _points("clusters", rng, 3000)
    plan = F.plan(x, np.ones(len(x)), eps=0.5e-3, leaf_size=2)
    # rebuild the table the plan builds, then check it against its definition
    B = plan.B
    col = np.full((B, 9), -1, np.int32)
    coarse = np.full((B, KL.COARSE_MAX), -1, np.int32)
    c2, c4, ovf = (np.zeros(B, np.int32), np.zeros(B, np.int32), np.zeros(1, np.int32))
    busy = np.zeros(B, np.int32)
    KL.colleagues_level(plan.by_level, 0, B, 1, plan.level, plan.ix, plan.iy, plan.parent,
                        plan.children, plan.is_leaf, plan.nsrc, col, coarse, c2, c4, ovf, busy)
    assert ovf[0] == 0
    # busy: whether a box's rows hold any box (the boxes below one without are skipped)
    np.testing.assert_array_equal(busy, ((col >= 0).any(1) | (coarse >= 0).any(1)))
    lev = plan.level.astype(np.int64)
    s = 30 - lev
    x0, x1 = plan.ix << s, (plan.ix + 1) << s
    y0, y1 = plan.iy << s, (plan.iy + 1) << s
    leaves = np.flatnonzero((plan.is_leaf == 1) & (plan.nsrc > 0))
    for b in range(0, B, 7):
        touch = ((x0[leaves] <= x1[b]) & (x0[b] <= x1[leaves]) & (y0[leaves] <= y1[b])
                 & (y0[b] <= y1[leaves]) & (lev[leaves] < lev[b]))
        want = leaves[touch]
        got = coarse[b][coarse[b] >= 0]
        assert sorted(got) == sorted(want)
        assert list(np.argsort(-lev[got], kind="stable")) == list(range(len(got)))
