"""Taichi kernels that bucket edges by their smaller endpoint in O(E) (a counting sort).

The order inside a bucket depends on thread scheduling; callers sort each (short) bucket
afterwards, which makes the final order depend on the keys only.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import i8_1d, i64_1d, i64_2d


@ti.kernel
def scatter_by_first(edges: i64_2d, kinds: i8_1d, cursor: i64_1d, second: i64_1d, kind_out: i8_1d):
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        lo, hi = ti.min(u, v), ti.max(u, v)
        pos = ti.atomic_add(cursor[lo], ti.i64(1))
        second[pos] = hi
        kind_out[pos] = kinds[e]


@ti.kernel
def count_first(edges: i64_2d, counts: i64_1d):
    for e in range(edges.shape[0]):
        ti.atomic_add(counts[ti.min(edges[e, 0], edges[e, 1])], ti.i64(1))
