"""The short launch path for Taichi kernels (fmnbench.core.launch): the same results as
Taichi's own ``Kernel.__call__``, and Taichi's path (with its checks) wherever it does not
apply."""

import os

import numpy as np
import pytest
import taichi as ti

from fmnbench.core import frontend, launch
from fmnbench.core.runtime import ensure_init


@ti.kernel
def _axpy(a: ti.types.ndarray(dtype=ti.f64, ndim=2), idx: ti.types.ndarray(dtype=ti.i32, ndim=1),
          s: ti.f64, k: ti.i32, out: ti.types.ndarray(dtype=ti.f64, ndim=1)) -> ti.i32:
    n = 0
    for i in range(idx.shape[0]):
        out[i] = a[idx[i], 0] * s + a[idx[i], 1] + k
        if out[i] > 0:
            n += 1
    return n


@ti.kernel
def _vec_sums(v: ti.types.ndarray(dtype=ti.types.vector(3, ti.u64), ndim=2),
              out: ti.types.ndarray(dtype=ti.u64, ndim=2)):
    for i in range(v.shape[0]):
        for j in range(v.shape[1]):
            out[i, j] = v[i, j][0] + 2 * v[i, j][1] + 4 * v[i, j][2]


@ti.kernel
def _vec2_norms(v: ti.types.ndarray(dtype=ti.math.vec2, ndim=1),
                out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    for i in range(v.shape[0]):
        out[i] = v[i][0] * v[i][0] + v[i][1] * v[i][1]


@ti.kernel
def _scaled(a: ti.types.ndarray(dtype=ti.f64, ndim=1), w: ti.template()):
    for i in range(a.shape[0]):
        a[i] *= w


def _oracle(a, idx, s, k):
    out = a[idx, 0] * s + a[idx, 1] + k
    return out, int((out > 0).sum())


def _taichi_path():
    from taichi.lang import kernel_impl

    call = kernel_impl.Kernel.__call__
    return getattr(call, "__wrapped__", call)


@pytest.fixture()
def fast():
    ensure_init()
    if not launch.installed():
        pytest.skip("the short launch path is off (FMNBENCH_FAST_LAUNCH=0 or another Taichi)")
    return _axpy._primal


def test_installed_with_checked_taichi():
    ensure_init()
    checked = tuple(ti.__version__[:2]) in frontend.CHECKED
    assert launch.installed() == (checked and os.environ.get("FMNBENCH_FAST_LAUNCH", "1") != "0")


def test_repeated_launches_equal_taichi_and_numpy(fast):
    """Many launches with changing arrays, sizes and scalars: each result (arrays and the
    returned count) is NumPy's and what Taichi's own path gives on the same inputs."""
    rng = np.random.default_rng(5)
    for _ in range(12):
        a = rng.normal(size=(int(rng.integers(1, 40)), 2))
        idx = rng.integers(0, len(a), int(rng.integers(0, 30))).astype(np.int32)
        s, k = float(rng.normal()), int(rng.integers(-3, 3))
        out = np.zeros(len(idx))
        n = _axpy(a, idx, s, k, out)
        ref = np.zeros(len(idx))
        n_ref = _taichi_path()(fast, a, idx, s, k, ref)
        want, n_want = _oracle(a, idx, s, k)
        np.testing.assert_array_equal(out, ref)
        np.testing.assert_allclose(out, want, rtol=1e-14, atol=1e-14)
        assert n == n_ref == n_want
    assert fast._fmnbench_plan["setters"] == (0, 0, "f", "i", 0)


def test_numpy_scalars_and_new_signature(fast):
    """NumPy scalars and a new argument signature (another dtype of a scalar) launch right."""
    a = np.array([[1.0, 2.0], [-3.0, 0.5]])
    idx = np.array([1, 0, 1], np.int32)
    for s, k in ((np.float64(2.0), np.int64(1)), (2, 1), (np.float32(2.0), np.int32(1))):
        out = np.zeros(3)
        n = _axpy(a, idx, s, k, out)
        want, n_want = _oracle(a, idx, 2.0, 1)
        np.testing.assert_allclose(out, want)
        assert n == n_want


def test_non_contiguous_goes_through_taichi(fast):
    """A Fortran-ordered array is not passed as is: Taichi's path copies it and back."""
    a = np.asfortranarray(np.arange(12.0).reshape(6, 2))
    idx = np.arange(6, dtype=np.int32)
    out = np.zeros(6)
    _axpy(np.ascontiguousarray(a), idx, 1.0, 0, out)  # the signature is known
    out2 = np.zeros(6)
    _axpy(a, idx, 1.0, 0, out2)
    np.testing.assert_array_equal(out, out2)
    strided = np.zeros(12)[::2]
    with pytest.raises(ValueError, match="contiguous"):
        _axpy(np.ascontiguousarray(a), idx, 1.0, 0, strided)


def test_bad_arguments_still_raise(fast):
    """Taichi's checks still apply on every launch of a wrong signature."""
    a = np.zeros((3, 2))
    idx = np.zeros(3, np.int32)
    out = np.zeros(3)
    _axpy(a, idx, 1.0, 0, out)
    for _ in range(2):  # a dtype Taichi refuses is refused again (never remembered)
        with pytest.raises(Exception, match="(?i)type|dtype"):
            _axpy(a, idx.astype(np.float64), 1.0, 0, out)
    with pytest.raises(Exception, match="(?i)type|i32"):
        _axpy(a, idx, 1.0, 0.5, out)  # a float for an integer scalar
    with pytest.raises(Exception, match="(?i)argument"):
        _axpy(a, idx, 1.0, 0, out, out)  # too many arguments


def test_int_templates_take_the_short_path(fast):
    """An ``int`` template selects the compiled instance: each value launches its own
    instance on the short path (the same results as Taichi's path); any other template
    value (here a float) goes through Taichi's path, every time."""
    for w in (3, 2, 3, 5, 2):
        a = np.arange(4.0)
        _scaled(a, w)
        np.testing.assert_array_equal(a, np.arange(4.0) * w)
    plan = _scaled._primal._fmnbench_plan
    assert plan["setters"] == (0, "t")
    assert {sig[1] for sig in plan["keys"]} == {(int, 2), (int, 3), (int, 5)}
    for _ in range(2):
        a = np.arange(4.0)
        _scaled(a, 1.5)
        np.testing.assert_array_equal(a, np.arange(4.0) * 1.5)
    a = np.arange(4.0)
    _scaled(a, 3)  # the int instance again, after the float one
    np.testing.assert_array_equal(a, np.arange(4.0) * 3)


def test_vector_elements(fast):
    """An ndarray of vectors (trailing NumPy axis): each launch reads the right elements."""
    rng = np.random.default_rng(2)
    for shape in ((4, 5), (1, 7), (6, 1)):
        v = rng.integers(0, 1000, (*shape, 3)).astype(np.uint64)
        out = np.zeros(shape, np.uint64)
        _vec_sums(v, out)
        np.testing.assert_array_equal(out, v[..., 0] + 2 * v[..., 1] + 4 * v[..., 2])
    assert _vec_sums._primal._fmnbench_plan["setters"] == (1, 0)
    with pytest.raises(ValueError, match="element shape"):  # Taichi's check, every time
        _vec_sums(np.zeros((2, 2, 4), np.uint64), np.zeros((2, 2), np.uint64))


def test_vec2_elements_take_the_short_path(fast):
    """``ti.math.vec2`` elements (their f64 is cooked at ti.init: an object equal to, not
    the same as, Taichi's f64) take the short path and read the right elements."""
    _vec2_norms(np.zeros((1, 2)), np.zeros(1))
    assert _vec2_norms._primal._fmnbench_plan["setters"] == (1, 0)
    rng = np.random.default_rng(3)
    for n in (5, 1, 9):
        v = rng.normal(size=(n, 2))
        out = np.zeros(n)
        _vec2_norms(v, out)
        np.testing.assert_array_equal(out, v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])


def test_taichi_ndarrays_use_taichi_path(fast):
    """A Taichi ndarray where a NumPy array is expected: Taichi's path, every time."""
    a = ti.ndarray(ti.f64, shape=(3, 2))
    a.from_numpy(np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]))
    idx = np.array([2, 0], np.int32)
    for _ in range(3):
        out = np.zeros(2)
        _axpy(a, idx, 2.0, 1, out)
        np.testing.assert_array_equal(out, [5.0 * 2 + 6 + 1, 1.0 * 2 + 2 + 1])


def test_data_pointer_reader_equals_ctypes():
    """The short path's pointer reader gives ``a.ctypes.data`` for arrays, views, slices and
    dtypes it never probed."""
    read = launch.data_pointer_reader()
    rng = np.random.default_rng(9)
    base = rng.normal(size=(50, 6))
    arrays = [base, base[7:], base[:, 2:], base.T, base.astype(np.int8), np.zeros(0),
              np.ascontiguousarray(base[::3]), base.view(np.complex128).reshape(-1)]
    for a in arrays:
        assert read(a) == a.ctypes.data
