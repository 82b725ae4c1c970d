"""Compressed sparse rows: the offsets of counted rows, and the count → offsets → fill pattern
of the two-pass kernels (numpy only).

A two-pass kernel is called twice with a ``fill`` flag: with ``fill == 0`` it writes how many
entries each row has into ``counts``; with ``fill == 1`` it writes row r's entries at
``out[ptr[r]:ptr[r + 1]]``, where ``ptr = offsets(counts)``. :func:`count_fill` runs that
pair once for all callers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def offsets(counts, dtype=np.int64) -> np.ndarray:
    """Row pointer of rows with ``counts`` entries: ``ptr[0] = 0``,
    ``ptr[r + 1] = ptr[r] + counts[r]``; length ``len(counts) + 1``."""
    counts = np.asarray(counts).reshape(-1)
    ptr = np.zeros(counts.size + 1, dtype)
    np.cumsum(counts, out=ptr[1:])
    return ptr


def count_fill(
    run: Callable[[int, list, list, list], None],
    n_rows: int,
    outputs: Sequence[tuple],
    n_lists: int = 1,
    count_dtype=np.int32,
):
    """Run a two-pass kernel pair that builds ``n_lists`` CSR lists over ``n_rows`` rows.

    ``run(fill, ptrs, counts, outs)`` calls the kernel: ``ptrs`` and ``counts`` hold one
    array per list, ``outs`` one array per entry of ``outputs``, each given as
    ``(list_index, dtype)`` or ``(list_index, dtype, trailing_shape)``. ``run`` is not called
    when ``n_rows`` is 0. In the counting pass the pointers and outputs are one-row stand-ins.

    Returns ``(ptrs, outs, counts)``: int64 row pointers of length ``n_rows + 1``, the output
    buffers (at least one row each, since Taichi needs non-empty arrays; the entries of list
    ``l`` are the first ``ptrs[l][-1]`` rows) and the counts buffers (at least one element).
    """
    specs = [(int(s[0]), s[1], tuple(s[2]) if len(s) > 2 else ()) for s in outputs]
    counts = [np.zeros(max(n_rows, 1), count_dtype) for _ in range(n_lists)]
    if n_rows:
        ptr0 = np.zeros(n_rows + 1, np.int64)
        run(0, [ptr0] * n_lists, counts, [np.zeros((1, *shape), dt) for _, dt, shape in specs])
    ptrs = [offsets(c[:n_rows]) for c in counts]
    outs = [np.zeros((max(int(ptrs[lst][-1]), 1), *shape), dt) for lst, dt, shape in specs]
    if n_rows:
        run(1, ptrs, counts, outs)
    return ptrs, outs, counts


def take_rows(ptr: np.ndarray, idx: np.ndarray, rows: np.ndarray):
    """The CSR of rows ``rows`` of ``(ptr, idx)``, in that order: ``(ptr', idx')``."""
    rows = np.asarray(rows, dtype=np.int64)
    start = np.asarray(ptr, dtype=np.int64)[rows]
    counts = np.asarray(ptr, dtype=np.int64)[rows + 1] - start
    out_ptr = offsets(counts)
    at = np.repeat(start - out_ptr[:-1], counts) + np.arange(out_ptr[-1])
    return out_ptr, np.asarray(idx)[at]


def concat_rows(parts: Sequence[tuple]):
    """One CSR from several over the same rows: row r holds part 0's row r, then part 1's, and
    so on. ``parts``: ``(ptr, idx)`` pairs, each ``ptr`` of the same length (``idx`` may be
    longer than ``ptr[-1]``: padding). Returns ``(ptr, idx)``, ``idx`` of ``idx``'s dtype."""
    counts = sum(np.diff(np.asarray(ptr, dtype=np.int64)) for ptr, _ in parts)
    out_ptr = offsets(counts)
    out = np.empty(int(out_ptr[-1]), dtype=np.asarray(parts[0][1]).dtype)
    before = out_ptr[:-1].copy()  # where each row's next part goes
    for ptr, idx in parts:
        ptr = np.asarray(ptr, dtype=np.int64)
        c = np.diff(ptr)
        total = int(ptr[-1])
        out[np.repeat(before - ptr[:-1], c) + np.arange(total)] = np.asarray(idx)[:total]
        before += c
    return out_ptr, out
