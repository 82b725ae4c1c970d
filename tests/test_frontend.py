"""The memos for Taichi's front end (fmnbench.core.frontend): same text, same kernels."""

import numpy as np
import pytest
import taichi as ti

from fmnbench.core import frontend
from fmnbench.core.runtime import ensure_init


@ti.func
def _scaled(x, k: ti.template()):
    return x * (k + 1)


@ti.kernel
def _unrolled_sum(a: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    for i in range(a.shape[0]):
        s = 0.0
        for k in ti.static(range(6)):
            if a[i] > k:
                s += _scaled(a[i], k)
        out[i] = s


def _oracle(a):
    return np.array([sum(x * (k + 1) for k in range(6) if x > k) for x in a])


def test_installed_with_taichi_17():
    ensure_init()
    assert frontend.installed() == (tuple(ti.__version__[:2]) in frontend.CHECKED)


def test_memo_text_equals_taichi_text_at_every_visit(monkeypatch):
    """Every position text the memo hands out, across the unrolled copies and the inlined
    ti.func, equals the text Taichi computes afresh for that node."""
    ensure_init()
    if not frontend.installed():
        pytest.skip("memos not installed for this Taichi")
    from taichi.lang.ast import ast_transformer_utils

    context = ast_transformer_utils.ASTTransformerContext
    memo = context.get_pos_info
    fresh = memo.__wrapped__
    seen = []

    def spy(ctx, node):
        text = memo(ctx, node)
        seen.append(text == fresh(ctx, node))
        return text

    monkeypatch.setattr(context, "get_pos_info", spy)

    @ti.kernel
    def fresh_kernel(a: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for i in range(a.shape[0]):
            s = 0.0
            for k in ti.static(range(4)):
                s += _scaled(a[i], k)
            out[i] = s

    a = np.linspace(-1.0, 7.0, 11)
    out = np.zeros_like(a)
    fresh_kernel(a, out)
    assert len(seen) > 50 and all(seen)
    np.testing.assert_array_equal(out, a * 10.0)


def test_kernel_with_unrolled_func_calls_matches_oracle():
    ensure_init()
    a = np.random.default_rng(3).uniform(-1.0, 7.0, 101)
    out = np.zeros_like(a)
    _unrolled_sum(a, out)
    np.testing.assert_allclose(out, _oracle(a), rtol=1e-15)


def test_error_in_unrolled_copy_names_its_line():
    """A compile error in an inlined ti.func reached from an unrolled loop still reports the
    function, the line and its source text (the memo keeps Taichi's messages)."""
    ensure_init()

    @ti.func
    def broken(x):
        return x + undefined_name  # noqa: F821

    @ti.kernel
    def calls_broken(a: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for i in range(a.shape[0]):
            for k in ti.static(range(3)):
                a[i] = broken(a[i]) + k

    with pytest.raises(Exception) as info:
        calls_broken(np.zeros(3))
    text = str(info.value)
    assert "undefined_name" in text and "in broken" in text
    assert "^" in text  # the caret hint under the offending source


def test_switch_off_leaves_taichi_unchanged(monkeypatch):
    monkeypatch.setitem(frontend._state, "installed", False)
    monkeypatch.setenv("FMNBENCH_FRONTEND_MEMO", "0")
    assert frontend.install() is False


def test_class_kernels_still_found_inside_their_class():
    """The decorators' class check (read from the source line): a kernel in a
    ``ti.data_oriented`` class binds to its instance, a module-level one does not."""
    ensure_init()
    from taichi.lang import kernel_impl

    if frontend.installed():
        assert kernel_impl._inside_class.__wrapped__ is not None

    @ti.data_oriented
    class Scaler:
        def __init__(self, k):
            self.k = k

        @ti.kernel
        def apply(self, a: ti.types.ndarray(dtype=ti.f64, ndim=1)):
            for i in range(a.shape[0]):
                a[i] *= self.k

    a = np.arange(5.0)
    Scaler(3.0).apply(a)
    np.testing.assert_array_equal(a, 3.0 * np.arange(5.0))
    assert _unrolled_sum._is_classkernel is False
    assert Scaler.apply._is_classkernel is True
