"""The CSR helper shared by the two-pass kernels."""

import numpy as np

from fmnbench.core import csr


def test_offsets():
    assert csr.offsets([]).tolist() == [0]
    ptr = csr.offsets(np.array([2, 0, 3], np.int32))
    assert ptr.dtype == np.int64 and ptr.tolist() == [0, 2, 2, 5]
    assert csr.offsets([1, 1], np.int32).dtype == np.int32


def test_count_fill_two_lists():
    rows = [[3, 1], [], [4]]  # list 0: row r holds rows[r]; list 1: r copies of r

    def run(fill, ptrs, counts, outs):
        for r, vals in enumerate(rows):
            counts[0][r], counts[1][r] = len(vals), r
            if fill:
                outs[0][ptrs[0][r]:ptrs[0][r + 1]] = vals
                outs[1][ptrs[1][r]:ptrs[1][r + 1]] = np.array([[r, -r]] * r).reshape(-1, 2)
                outs[2][ptrs[0][r]:ptrs[0][r + 1]] = len(vals)

    spec = [(0, np.int32), (1, np.int64, (2,)), (0, np.int8)]
    (p0, p1), (a, b, c), counts = csr.count_fill(run, 3, spec, n_lists=2)
    assert p0.tolist() == [0, 2, 2, 3] and p1.tolist() == [0, 0, 1, 3]
    assert a.tolist() == [3, 1, 4] and b.tolist() == [[1, -1], [2, -2], [2, -2]]
    assert c.dtype == np.int8 and c.tolist() == [2, 2, 1]
    assert counts[0].tolist() == [2, 0, 1]


def test_count_fill_empty():
    def run(fill, ptrs, counts, outs):
        raise AssertionError("not called without rows")

    (ptr,), (out,), _ = csr.count_fill(run, 0, [(0, np.int32)])
    assert ptr.tolist() == [0] and out.shape == (1,)  # Taichi needs a non-empty buffer
