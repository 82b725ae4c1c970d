"""Taichi kernels that bucket edges by their smaller endpoint in O(E) (a counting sort).

The order inside a bucket depends on thread scheduling; callers sort each (short) bucket
afterwards, which makes the final order depend on the keys only.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

from .types import i8_1d, i64_1d, i64_2d


@ti.kernel
def bucket_by_first(edges: i64_2d, kinds: i8_1d, fill: ti.i32, cursor: i64_1d, second: i64_1d,
                    kind_out: i8_1d):
    """Both passes of the counting sort by smaller endpoint, chosen by ``fill``: with 0, the
    count of each bucket added to ``cursor`` (``kinds``, ``second``, ``kind_out`` unread);
    with 1, each edge's larger endpoint and kind to the next place of its bucket,
    ``cursor`` holding the buckets' starts (and then their ends). ``fill`` is a runtime
    flag, not a template: one compiled kernel, one front-end transform and JIT per process."""
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        lo = ti.min(u, v)
        pos = ti.atomic_add(cursor[lo], ti.i64(1))
        if fill != 0:
            second[pos] = ti.max(u, v)
            kind_out[pos] = kinds[e]
