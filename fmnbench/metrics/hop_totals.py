"""The exact hop efficiency's batch totals in NumPy, the same numbers as the Taichi kernel.

:func:`fmnbench.kernels.paths.hop_half_totals` is fast once compiled, but a fresh process pays
its compile first (Taichi's front end and the JIT: ~0.15 s of CPU on this machine, a hundred
times its run on 1000 vertices). For small graphs :func:`hop_batch_totals` computes the same
batch totals, bit for bit, in NumPy: the same Morton relabelling (15-bit keys), the same
batches of ``HBATCH`` sources, the same pairs counted by each batch (targets of its own and
later batches, the later ones twice) and the same float operations in the same order (each
level's integer count divided by the level, added to the batch's total; the kernel's
``count * (1 / d)`` is compiled as ``count / d`` under Taichi's fast math). The BFS is
bit-parallel over all sources at once: vertex ``v`` holds one bit per source, and a level ORs
each vertex's bits with its neighbours'.

Also the Morton labels the metrics' kernels run on (:func:`spatial_labels`).
"""

from __future__ import annotations

import time

import numpy as np

#: Sources per batch and u64 words per vertex of a batch: those of ``hop_half_totals``
#: (``kernels.paths.HBATCH``, ``HWORDS``; the kernels' module is not imported here, which
#: would import Taichi: ``tests/test_hop_totals.py`` checks they agree).
HBATCH = 512
HWORDS = HBATCH // 64
#: Bits per coordinate of the kernel's Morton keys (``kernels.paths.KEY_BITS``).
KEY_BITS = 15


#: Set bits of each byte value (numpy < 2.0 has no ``bitwise_count``).
_BYTE_BITS = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def _bit_counts(words: np.ndarray) -> np.ndarray:
    """Set bits of an (n, w) u64 array: (n, w) counts, or (n, 8 w) counts of its bytes (a
    word's count is the sum of its bytes'; the caller sums whole words)."""
    if hasattr(np, "bitwise_count"):
        return np.bitwise_count(words)
    return _BYTE_BITS[words.view(np.uint8)]


def spread_bits(v: np.ndarray) -> np.ndarray:
    """16-bit integers with a zero bit inserted above each bit (Morton interleaving)."""
    v = v.astype(np.uint32)
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    return (v | (v << 1)) & 0x55555555


def spatial_labels(points: np.ndarray, bits: int = 16) -> np.ndarray:
    """New int32 label of each vertex: its rank along a Morton (Z-order) curve through the
    points (``2**bits`` cells a side over the bounding box, ties in index order), so that
    vertices near in the plane are near in memory (measured: the BFS and Dijkstra kernels run
    faster on the relabelled graph). Efficiency does not depend on the labels. Identity when
    the points are not all finite."""
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n == 0 or p.ndim != 2 or p.shape[1] < 2 or not np.all(np.isfinite(p[:, :2])):
        return np.arange(n, dtype=np.int32)
    p = p[:, :2]
    lo = p.min(axis=0)
    span = float((p.max(axis=0) - lo).max())
    top = float((1 << bits) - 1)
    scale = top / span if span > 0 else 0.0
    q = np.minimum((p - lo) * scale, top).astype(np.uint32)
    key = spread_bits(q[:, 0]) | (spread_bits(q[:, 1]) << 1)
    labels = np.empty(n, dtype=np.int32)
    labels[np.argsort(key, kind="stable")] = np.arange(n, dtype=np.int32)
    return labels


def hop_batch_totals(points: np.ndarray, edges: np.ndarray,
                     deadline: float | None = None) -> np.ndarray | None:
    """``out[b]``: batch ``b``'s weighted sum of ``1 / d`` (hop), as ``hop_half_totals``
    writes it; their sum is the sum over ordered pairs. ``points``: (n, 2) float64 (the
    kernel's relabelling reads them), ``edges``: (m, 2) with ``m >= 1``. Memory and time grow
    like ``n**2`` times the hop diameter (one bit per source and vertex, one pass per level):
    meant for a few thousand vertices. ``deadline``: a ``time.perf_counter()`` time after
    which it gives up between levels and returns None (a long path graph has thousands)."""
    n = len(points)
    lab = spatial_labels(points, KEY_BITS)
    e = lab[np.asarray(edges)]
    src = np.concatenate([e[:, 0], e[:, 1]])
    dst = np.concatenate([e[:, 1], e[:, 0]])
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    deg = np.bincount(src, minlength=n)
    # neighbour j of every vertex of degree > j, one gather per j (a padded table without
    # the padding: ~30% faster than an OR-reduceat over the CSR rows)
    rank = np.arange(len(src)) - np.repeat(np.cumsum(deg) - deg, deg)
    by_rank = np.argsort(rank, kind="stable")
    cuts = np.searchsorted(rank[by_rank], np.arange(int(deg.max()) + 1))
    columns = [(src[by_rank[a:b]], dst[by_rank[a:b]]) for a, b in zip(cuts[:-1], cuts[1:])]
    n_batches = -(-n // HBATCH)
    vis = np.zeros((n, n_batches * HWORDS), dtype=np.uint64)
    s = np.arange(n)
    vis[s, s // 64] = np.left_shift(np.uint64(1), (s % 64).astype(np.uint64))
    # the pairs batch b counts: targets of b itself once, of later batches twice
    first = np.arange(n_batches) * HBATCH
    v = s[:, None]
    weight = np.where(v < first, 0, np.where(v < first + HBATCH, 1, 2))
    totals = [0.0] * n_batches
    d = 0
    while True:
        if deadline is not None and time.perf_counter() > deadline:
            return None
        d += 1
        reach = vis.copy()
        for rows, nbrs in columns:
            if len(rows) == n:
                reach |= vis[nbrs]
            else:
                reach[rows] |= vis[nbrs]
        new = reach & ~vis
        if not new.any():
            break
        per = _bit_counts(new).reshape(n, n_batches, -1).sum(axis=2, dtype=np.int64)
        level = (per * weight).sum(axis=0)
        for b in range(n_batches):
            totals[b] += float(level[b]) / d
        vis = reach
    return np.array(totals, dtype=np.float64)
