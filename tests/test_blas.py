"""core/blas.py: one OpenBLAS thread for a block, restored after."""

import numpy as np

from fmnbench.core.blas import _openblas_controls, single_blas_thread


def test_single_blas_thread_sets_one_and_restores():
    ctl = _openblas_controls()
    before = [get() for _, get in ctl]
    a = np.random.default_rng(0).normal(size=(60, 60))
    a = a + a.T
    with single_blas_thread():
        assert all(get() == 1 for _, get in ctl)
        w = np.linalg.eigvalsh(a)
    assert [get() for _, get in ctl] == before
    assert np.allclose(np.sort(w), np.sort(np.linalg.eigvals(a).real), atol=1e-9)


def test_single_blas_thread_restores_after_an_error():
    ctl = _openblas_controls()
    before = [get() for _, get in ctl]
    try:
        with single_blas_thread():
            raise RuntimeError("inside")
    except RuntimeError:
        pass
    assert [get() for _, get in ctl] == before
