"""Memos for Taichi's Python front end, which redoes the same work at every unrolled copy.

Taichi turns a kernel's Python AST into its IR in every process (the offline cache is keyed
by that IR, so it cannot skip the transform). Two parts of that transform are pure functions
of the source but are recomputed for each visit of a node:

* the position text of every AST node (file, line, the source line with a caret hint,
  re-wrapped by ``textwrap``), built eagerly for every node although it is only read by
  error messages and the IR's debug info. A ``ti.static`` loop visits its body once per
  unrolled copy, so the same node's text is rebuilt up to hundreds of times;
* the source of a ``ti.func``, fetched with ``inspect`` (a scan of ``sys.modules`` per
  call) each time the function is inlined, i.e. at every call site of every unrolled copy.

A third cost comes earlier, at import: every ``@ti.kernel`` and ``@ti.func`` decorator asks
whether it sits in a class body by reading its caller's source line through
``inspect.getframeinfo``, which also scans ``sys.modules`` (fmnbench's ~170 decorated
functions paid ~0.3 s of a fresh process for it). :func:`install` reads that one line
straight from ``linecache`` (the cache ``inspect`` itself reads) and tests it with
Taichi's own patterns, falling back to Taichi's check where the line is not there. Install
before the kernel modules are imported (``fmnbench.kernels`` does, on import).

:func:`install` wraps both with memos keyed by what their results depend on, so the IR, the
debug text and the compiled kernels are exactly the same (the offline cache keeps hitting
the same entries); only the repeated Python work goes. In fmnbench's kernels this halves
Taichi's front-end time or better. It applies to the Taichi versions it was checked
against (:data:`CHECKED`), installs once, and ``FMNBENCH_FRONTEND_MEMO=0`` leaves Taichi as
it is.
"""

from __future__ import annotations

import os
import textwrap

#: Taichi versions (major, minor) whose front end has the functions wrapped here.
CHECKED = ((1, 7),)

_state = {"installed": False}


def installed() -> bool:
    """Whether the memos are in effect in this process."""
    return _state["installed"]


def install() -> bool:
    """Wrap Taichi's position-text and source look-ups with memos (once per process).

    Returns whether they are in effect: False when ``FMNBENCH_FRONTEND_MEMO=0`` or when the
    installed Taichi is not a version in :data:`CHECKED` (then Taichi runs unchanged)."""
    if _state["installed"]:
        return True
    if os.environ.get("FMNBENCH_FRONTEND_MEMO", "1") == "0":
        return False
    import taichi as ti
    from taichi.lang import kernel_impl
    from taichi.lang.ast import ast_transformer_utils

    if tuple(ti.__version__[:2]) not in CHECKED:
        return False
    context = ast_transformer_utils.ASTTransformerContext
    if not all(hasattr(obj, name) for obj, name in (
            (context, "get_pos_info"), (kernel_impl, "getsourcelines"),
            (kernel_impl, "getsourcefile"))):
        return False
    _use_line_class_check(kernel_impl)
    if getattr(ast_transformer_utils, "TextWrapper", None) is textwrap.TextWrapper:
        ast_transformer_utils.TextWrapper = ShortLineWrapper
    context.get_pos_info = _memo_pos_info(context.get_pos_info)
    kernel_impl.getsourcelines = _memo_by_function(kernel_impl.getsourcelines)
    kernel_impl.getsourcefile = _memo_by_function(kernel_impl.getsourcefile)
    _state["installed"] = True
    return True


def _use_line_class_check(kernel_impl) -> None:
    """Put the one-line class check (:func:`_line_inside_class`) in place of Taichi's, once."""
    check = getattr(kernel_impl, "_inside_class", None)
    if check is None or not hasattr(kernel_impl, "_KERNEL_CLASS_STACKFRAME_STMT_RES"):
        return
    if getattr(check, "_fmnbench_line_check", False):
        return
    kernel_impl._inside_class = _line_inside_class(kernel_impl)


class _ClassCheckAtTaichiImport:
    """A one-shot import hook: when ``taichi.lang.kernel_impl`` has run, before the rest of
    ``import taichi`` decorates Taichi's own ~90 ``ti.func``s (~1/3 of that import's time
    was their class checks), swap in the one-line class check. Only for a checked Taichi
    version, read from its core library, already loaded by then."""

    NAME = "taichi.lang.kernel_impl"

    def find_spec(self, name, path=None, target=None):
        if name != self.NAME:
            return None
        import importlib.machinery
        import sys

        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module):
            run(module)
            core = getattr(module, "_ti_core", None)
            try:
                version = (core.get_version_major(), core.get_version_minor())
            except AttributeError:
                return
            if version in CHECKED:
                _use_line_class_check(module)

        loader.exec_module = exec_module
        return spec


def install_at_taichi_import() -> bool:
    """Have the one-line class check in place from the start of ``import taichi`` (when
    Taichi is not imported yet and ``FMNBENCH_FRONTEND_MEMO`` is not 0); returns whether
    the hook was set. ``fmnbench`` sets it on import; :func:`install` does the rest."""
    import sys

    if "taichi" in sys.modules or os.environ.get("FMNBENCH_FRONTEND_MEMO", "1") == "0":
        return False
    if not any(isinstance(f, _ClassCheckAtTaichiImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _ClassCheckAtTaichiImport())
    return True


def _line_inside_class(kernel_impl):
    """Taichi's ``_inside_class(level)``: whether the frame ``level`` up from the check
    starts with a class statement or ``@ti.data_oriented``, from its one source line."""
    import linecache
    import sys

    taichi_check = kernel_impl._inside_class
    patterns = kernel_impl._KERNEL_CLASS_STACKFRAME_STMT_RES

    def inside_class(level_of_class_stackframe):
        try:
            frame = sys._getframe(level_of_class_stackframe)
        except ValueError:
            return False
        filename = frame.f_code.co_filename
        if filename.startswith("<frozen "):
            # a module-level decorator, run by the import system: Taichi's check finds no
            # source for the frozen frame and says False, after a scan of sys.modules
            return False
        line = linecache.getline(filename, frame.f_lineno).strip()
        if not line:  # no source file (an interactive shell, a notebook): Taichi's way
            return taichi_check(level_of_class_stackframe + 1)
        return any(p.match(line) for p in patterns)

    inside_class.__wrapped__ = taichi_check
    inside_class._fmnbench_line_check = True
    return inside_class


class ShortLineWrapper(textwrap.TextWrapper):
    """``textwrap.TextWrapper`` that answers a line already short enough without its
    regex chunking: most of Taichi's position-text cost is wrapping source lines (and caret
    hints) that fit in the width. The answer is the same list of lines: a printable ASCII
    text of at most ``width`` characters is one line less its trailing spaces (none if it
    is all spaces); anything else, or any non-default option, goes to ``TextWrapper``."""

    def wrap(self, text):
        if (len(text) <= self.width and text.isascii() and text.isprintable()
                and self._plain_options()):
            line = text.rstrip(" ")
            return [line] if line else []
        return super().wrap(text)

    def _plain_options(self):
        return (self.initial_indent == "" and self.subsequent_indent == ""
                and self.drop_whitespace and self.max_lines is None
                and not self.fix_sentence_endings)


def _memo_pos_info(get_pos_info):
    """``get_pos_info(ctx, node)`` memoised on what its text is made of: the file, the
    function (its name and first line), the indent and the node's kind and span."""
    memo: dict = {}

    def memo_get_pos_info(ctx, node):
        body = getattr(node, "body", None)  # a statement list (For, If, ...) or an expr
        key = (ctx.file, ctx.func.func.__name__, ctx.lineno_offset, ctx.indent,
               type(node), node.lineno, node.end_lineno, node.col_offset, node.end_col_offset,
               body[0].lineno if isinstance(body, list) and body else None)
        text = memo.get(key)
        if text is None:
            text = memo[key] = get_pos_info(ctx, node)
        return text

    memo_get_pos_info.__wrapped__ = get_pos_info
    return memo_get_pos_info


def _memo_by_function(lookup):
    """``lookup(func)`` memoised per function object (a function's source does not change
    while the process runs; Taichi already reads it once per kernel compile)."""
    memo: dict = {}

    def memo_lookup(func):
        key = id(func)
        hit = memo.get(key)
        if hit is None or hit[0] is not func:
            hit = memo[key] = (func, lookup(func))
        return hit[1]

    memo_lookup.__wrapped__ = lookup
    return memo_lookup
