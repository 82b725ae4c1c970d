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


def test_take_rows_and_concat_rows_against_lists():
    rng = np.random.default_rng(3)
    rows_a = [list(rng.integers(0, 50, rng.integers(0, 5))) for _ in range(30)]
    rows_b = [list(rng.integers(0, 50, rng.integers(0, 3))) for _ in range(30)]

    def as_csr(rows):
        ptr = csr.offsets([len(r) for r in rows])
        idx = np.array([v for r in rows for v in r] + [-7], np.int32)  # padded by one
        return ptr, idx

    def as_lists(ptr, idx):
        return [list(idx[ptr[i]:ptr[i + 1]]) for i in range(len(ptr) - 1)]

    pick = rng.integers(0, 30, 40)
    ptr, idx = csr.take_rows(*as_csr(rows_a), pick)
    assert as_lists(ptr, idx) == [rows_a[i] for i in pick]
    ptr, idx = csr.concat_rows([as_csr(rows_a), as_csr(rows_b)])
    assert idx.dtype == np.int32 and len(idx) == ptr[-1]
    assert as_lists(ptr, idx) == [a + b for a, b in zip(rows_a, rows_b)]
    ptr, idx = csr.take_rows(*as_csr(rows_a), np.zeros(0, np.int64))
    assert ptr.tolist() == [0] and len(idx) == 0
