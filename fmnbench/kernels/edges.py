"""Taichi kernels that put edge lists in canonical order (i < j, sorted, unique) in O(E).

A counting sort by the first endpoint (parallel scatter), then an insertion sort of each
(short) row by (second endpoint, kind). The final order is fully determined by the keys, so
it does not depend on the nondeterministic order of the scatter.
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.
import taichi as ti

i8_1d = ti.types.ndarray(dtype=ti.i8, ndim=1)
i64_1d = ti.types.ndarray(dtype=ti.i64, ndim=1)
i64_2d = ti.types.ndarray(dtype=ti.i64, ndim=2)


@ti.kernel
def scatter_by_first(edges: i64_2d, kinds: i8_1d, cursor: i64_1d, second: i64_1d, kind_out: i8_1d):
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        lo, hi = ti.min(u, v), ti.max(u, v)
        pos = ti.atomic_add(cursor[lo], ti.i64(1))
        second[pos] = hi
        kind_out[pos] = kinds[e]


@ti.kernel
def sort_rows(ptr: i64_1d, second: i64_1d, kind: i8_1d):
    for r in range(ptr.shape[0] - 1):
        s, e = ti.cast(ptr[r], ti.i32), ti.cast(ptr[r + 1], ti.i32)
        for a in range(s + 1, e):
            kv = second[a]
            kk = kind[a]
            b = a - 1
            while b >= s and (second[b] > kv or (second[b] == kv and kind[b] > kk)):
                second[b + 1] = second[b]
                kind[b + 1] = kind[b]
                b -= 1
            second[b + 1] = kv
            kind[b + 1] = kk


@ti.kernel
def count_first(edges: i64_2d, counts: i64_1d):
    for e in range(edges.shape[0]):
        ti.atomic_add(counts[ti.min(edges[e, 0], edges[e, 1])], ti.i64(1))


@ti.kernel
def count_unique(ptr: i64_1d, second: i64_1d, uniq: i64_1d):
    # Rows are sorted, so a repeat sits right after its first copy; self-loops are dropped.
    for r in range(ptr.shape[0] - 1):
        c = ti.i64(0)
        for a in range(ti.cast(ptr[r], ti.i32), ti.cast(ptr[r + 1], ti.i32)):
            if second[a] != r and (a == ptr[r] or second[a] != second[a - 1]):
                c += 1
        uniq[r] = c


@ti.kernel
def write_unique(
    ptr: i64_1d, second: i64_1d, kind: i8_1d, out_ptr: i64_1d, out: i64_2d, out_kind: i8_1d
):
    for r in range(ptr.shape[0] - 1):
        k = out_ptr[r]
        for a in range(ti.cast(ptr[r], ti.i32), ti.cast(ptr[r + 1], ti.i32)):
            if second[a] != r and (a == ptr[r] or second[a] != second[a - 1]):
                out[k, 0] = r
                out[k, 1] = second[a]
                out_kind[k] = kind[a]
                k += 1
