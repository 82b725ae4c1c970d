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


_SHORT_TEXTS = ["", " ", "   ", "x", "  a = b  ", "\tindent", "a\u00e9b", "  ^^^^   ", "a\nb",
                "x" * 80, "x" * 80 + " ", " " * 79 + "^", "word " * 16, "word " * 17,
                "a-b-c " * 20, "    for k in ti.static(range(8)):  # comment  "]


@pytest.mark.parametrize("width", [80, 10])
@pytest.mark.parametrize("text", _SHORT_TEXTS)
def test_short_line_wrapper_equals_textwrap(text, width):
    import textwrap

    assert frontend.ShortLineWrapper(width=width).wrap(text) == \
        textwrap.TextWrapper(width=width).wrap(text)


def test_short_line_wrapper_equals_textwrap_on_any_text():
    import textwrap

    from hypothesis import given, settings
    from hypothesis import strategies as st

    alphabet = st.sampled_from(list(" \t^ab-_.,:()[]#=\u00e9\u00a0\n"))

    @settings(max_examples=300, deadline=None)
    @given(st.text(alphabet, max_size=120), st.integers(1, 100))
    def check(text, width):
        assert frontend.ShortLineWrapper(width=width).wrap(text) == \
            textwrap.TextWrapper(width=width).wrap(text)

    check()


def test_wrapper_in_place_of_taichis():
    ensure_init()
    if not frontend.installed():
        pytest.skip("memos not installed for this Taichi")
    from taichi.lang.ast import ast_transformer_utils

    assert ast_transformer_utils.TextWrapper is frontend.ShortLineWrapper


def test_frozen_import_frame_is_not_a_class_like_taichi_says(tmp_path, monkeypatch):
    """A module-level decorator's check frame is the import system's (frozen, no source):
    the fast check says False, as Taichi's own does, without falling back to Taichi's."""
    ensure_init()
    if not frontend.installed():
        pytest.skip("memos not installed for this Taichi")
    import importlib
    import sys

    from taichi.lang import kernel_impl

    fast = kernel_impl._inside_class
    # frame 0: the check, 1: the module body, 2: the import system running it
    (tmp_path / "frozen_probe_19.py").write_text(
        "import sys\n"
        "from taichi.lang import kernel_impl as k\n"
        "FILE = sys._getframe(1).f_code.co_filename\n"
        "TAICHI = k._inside_class.__wrapped__(2)\n"
        "FAST = k._inside_class(2)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    calls = []
    for cell, name in zip(fast.__closure__, fast.__code__.co_freevars):
        if name == "taichi_check":
            def counted(level, original=cell.cell_contents):
                calls.append(level)
                return original(level)

            monkeypatch.setattr(cell, "cell_contents", counted)
    try:
        probe = importlib.import_module("frozen_probe_19")
    finally:
        sys.modules.pop("frozen_probe_19", None)
    assert probe.FILE.startswith("<frozen ")
    assert probe.TAICHI is False and probe.FAST is False
    assert calls == []


_AT_IMPORT = '''
import sys
import fmnbench.core.frontend as F

seen = []
line_check = F._line_inside_class


def both(kernel_impl):
    fast = line_check(kernel_impl)

    def check(level_of_class_stackframe):  # Taichi passes it by name
        level = level_of_class_stackframe
        a, b = fast(level + 1), fast.__wrapped__(level + 1)
        seen.append(a == b)
        return a

    check._fmnbench_line_check = True
    check.__wrapped__ = fast.__wrapped__
    return check


F._line_inside_class = both
assert F.install_at_taichi_import()
import taichi
from taichi.lang import kernel_impl
print(len(seen), all(seen), kernel_impl._inside_class is not None
      and getattr(kernel_impl._inside_class, "_fmnbench_line_check", False))
'''


def test_class_check_at_taichi_import_agrees_with_taichis():
    """The hook swaps the class check in while ``import taichi`` decorates Taichi's own
    functions, and says what Taichi's check says at each of them."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _AT_IMPORT], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    count, agree, swapped = out.split()
    assert int(count) > 50 and agree == "True" and swapped == "True"


def test_class_check_hook_not_set_once_taichi_is_imported():
    import taichi  # noqa: F401

    assert frontend.install_at_taichi_import() is False
