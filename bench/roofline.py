"""Roofline-style ceilings for the FMM's two heaviest stages on this CPU, from its own kernels.

Each ceiling runs the production kernel (fmnbench.kernels.fmm_ops) on a synthetic problem whose
data sit in cache and whose work is perfectly regular, with every thread busy, so it is the rate
that kernel's arithmetic reaches here when nothing else (memory traffic, uneven lists, small
leaves) gets in the way:

* P2P: 8192 target leaves of 32 targets, each with 8 neighbour entries that all name the same
  32-source leaf: pairs per second (enough leaves that the outer loop spreads over threads);
* M2L: 16384 target boxes, each with 27 list-2 entries that all name one source box (offset
  (3, 0)): translations per second; one translation of order p costs about p^2 real-by-complex
  multiply-adds (the binomial sums) plus 2p complex multiplies, so complex multiply-adds per
  second are reported as (p^2 + 2p) times that.

:func:`work_of_plan` counts the same units in a real FMM plan, so work / ceiling is the time the
stage would take at the ceiling.
"""

from __future__ import annotations

import time

import numpy as np


def _best(fn, repeats=5):
    fn()  # compile
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def p2p_ceiling(leaves=8192, per_leaf=32, neighbours=8, repeats=5) -> float:
    """Pairs per second of ``fmm_ops.p2p`` on cache-resident, perfectly regular work."""
    import taichi as ti

    from fmnbench.kernels import fmm_ops as K

    T, m = leaves, per_leaf
    rng = np.random.default_rng(1)
    tpts = rng.uniform(0.0, 1.0, (T * m, 2))
    spts = rng.uniform(2.0, 3.0, (m, 2))
    sq = rng.normal(size=m)
    S = T  # the one source leaf
    box = np.arange(T + 1)
    tstart = np.where(box < T, m * box, 0).astype(np.int32)
    tend = np.where(box < T, m * (box + 1), 0).astype(np.int32)
    sstart = np.zeros(T + 1, np.int32)
    send = np.where(box == S, m, 0).astype(np.int32)
    adj_ptr = (neighbours * np.arange(T + 1)).astype(np.int64)  # rows: the leaves
    adj_idx = np.full(neighbours * T, S, np.int32)
    pot, grad = np.zeros(T * m), np.zeros((T * m, 2))
    leaves_arr = np.arange(T, dtype=np.int32)

    def run():
        K.p2p(leaves_arr, adj_ptr, adj_idx, sstart, send, tstart, tend, spts, sq, tpts, pot,
              grad)
        ti.sync()

    return T * m * m * neighbours / _best(run, repeats)


def m2l_ceiling(p: int, boxes=16384, entries=27, repeats=5) -> float:
    """Translations per second of ``fmm_ops.m2l_unrolled`` at order ``p`` on cache-resident,
    perfectly regular lists."""
    import taichi as ti

    from fmnbench.kernels import fmm_ops as K
    from fmnbench.multipole import driver as F

    T = boxes
    shifts, log_d = F._m2l_offsets(p)
    ix = np.zeros(T + 1, np.int64)
    iy = np.zeros(T + 1, np.int64)
    ix[T] = 3  # the source box sits at offset (3, 0) from every target box
    side = np.ones(T + 1)
    ptr = (entries * np.arange(T + 1)).astype(np.int64)
    idx = np.full(entries * T, T, np.int32)
    M = np.random.default_rng(2).normal(size=(T + 1, p + 1, 2))
    L = np.zeros((T + 1, p + 1, 2))
    targets = np.arange(T, dtype=np.int32)

    def run():
        K.m2l_unrolled(targets, ptr, idx, ix, iy, side, shifts, log_d, p, M, L)
        ti.sync()

    return T * entries / _best(run, repeats)


def work_of_plan(plan) -> dict:
    """P2P pairs and M2L translations of an FMM plan (``fmnbench.multipole.driver.plan``)."""
    leaves = plan.trg_leaves
    adj_ptr, adj_idx = plan.adj_ptr, plan.adj_idx
    n_adj = int(adj_ptr[-1])
    src_of_adj = plan.nsrc[adj_idx[:n_adj]].astype(np.int64)
    csum = np.r_[0, np.cumsum(src_of_adj)]
    neighbour_sources = csum[adj_ptr[leaves + 1]] - csum[adj_ptr[leaves]]
    pairs = int((plan.ntrg[leaves].astype(np.int64)
                 * (plan.nsrc[leaves].astype(np.int64) + neighbour_sources)).sum())
    return {"p2p_pairs": pairs, "m2l_translations": int(plan.ptr2[-1])}
