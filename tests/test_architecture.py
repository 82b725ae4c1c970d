"""The layering of ARCHITECTURE.md, kept true: no module imports from a higher layer, and no
import circle exists between files or between folders.

Every ``import`` and ``from ... import`` in the package (at any depth, lazy imports in
functions included) is parsed with :mod:`ast` and resolved to a ``fmnbench`` module; its layer
must not exceed the importing module's. Each layer is one folder of ``fmnbench/`` (a
subpackage) or one top-level module, so the folder listing is the stack.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fmnbench"

#: Lowest first; a module belongs to the layer of the longest prefix that names it.
LAYERS = (
    ("fmnbench.core", "fmnbench.configs"),  # plain types and services
    ("fmnbench.kernels",),  # Taichi kernels
    ("fmnbench.tree",),  # the quad-tree
    ("fmnbench.graphs",),  # graph families: proximity graphs, the FMN rules
    ("fmnbench.multipole",),  # the FMM
    ("fmnbench.metrics",),  # measures of a graph
    ("fmnbench.routing",),  # local domains, R3
    ("fmnbench",),  # the public API (re-exports of the layers below)
    ("fmnbench.motion",),  # scenario, dynamics, runs, link statistics
    ("fmnbench.experiments",),
    ("fmnbench.plots",),
    ("fmnbench.registry", "fmnbench.publish"),
    ("fmnbench.cli",),
)


def layer_of(module: str) -> int:
    best, layer = -1, None
    for i, names in enumerate(LAYERS):
        for name in names:
            # the package root names itself only (its submodules each need a layer)
            prefix = module.startswith(name + ".") and name != "fmnbench"
            if (module == name or prefix) and len(name) > best:
                best, layer = len(name), i
    if layer is None:
        raise AssertionError(f"{module} is in no layer of LAYERS: add it (and to ARCHITECTURE.md)")
    return layer


def package_modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        is_pkg = parts[-1] == "__init__"
        name = ".".join(parts[:-1] if is_pkg else parts)
        yield name, is_pkg, path


def imported_modules(name: str, is_pkg: bool, tree: ast.AST):
    """(line, fmnbench module) for every import of the package in ``tree``."""
    package = name if is_pkg else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "fmnbench":
                    yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "fmnbench":
                continue
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                # `from pkg import submodule` imports the submodule; else a name of `mod`
                yield node.lineno, sub if _is_module(sub) else mod


def _is_module(dotted: str) -> bool:
    rel = Path(*dotted.split(".")[1:])
    return (PACKAGE / rel).with_suffix(".py").exists() or (PACKAGE / rel / "__init__.py").exists()


def upward_imports():
    bad = []
    for name, is_pkg, path in package_modules():
        here = layer_of(name)
        for line, target in imported_modules(name, is_pkg, ast.parse(path.read_text())):
            if layer_of(target) > here:
                bad.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {name} (layer {here}) "
                           f"imports {target} (layer {layer_of(target)})")
    return bad


def test_no_module_imports_from_a_higher_layer():
    bad = upward_imports()
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_every_module_has_a_layer():
    for name, _, _ in package_modules():
        layer_of(name)


def test_plots_and_experiments_do_not_import_each_other():
    for name, is_pkg, path in package_modules():
        targets = {t for _, t in imported_modules(name, is_pkg, ast.parse(path.read_text()))}
        if name.startswith("fmnbench.plots"):
            assert not any(t.startswith("fmnbench.experiments") for t in targets), name
        if name.startswith("fmnbench.experiments"):
            assert not any(t.startswith("fmnbench.plots") for t in targets), name


@pytest.mark.parametrize("source, expected", [
    ("from ..core.graph import Graph", "fmnbench.core.graph"),
    ("from .. import metrics", "fmnbench.metrics"),
    ("from . import sweep", "fmnbench.experiments.sweep"),
    ("import fmnbench.plots.style", "fmnbench.plots.style"),
    ("def f():\n    from ..plots import fig1", "fmnbench.plots.fig1"),
])
def test_import_resolution(source, expected):
    found = [t for _, t in imported_modules("fmnbench.experiments.fig1", False, ast.parse(source))]
    assert found == [expected]


def test_a_module_outside_the_table_has_no_layer():
    with pytest.raises(AssertionError, match="no layer"):
        layer_of("fmnbench.brand_new_module")


def test_the_check_catches_an_upward_import():
    src = ast.parse("from ..plots.style import save_figure")
    (_, target), = imported_modules("fmnbench.experiments.fig9", False, src)
    assert layer_of(target) > layer_of("fmnbench.experiments.fig9")


def import_graph() -> dict[str, set[str]]:
    """Module -> the fmnbench modules it imports (a package's ``__init__`` is its own node)."""
    graph = {}
    for name, is_pkg, path in package_modules():
        targets = {t for _, t in imported_modules(name, is_pkg, ast.parse(path.read_text()))}
        graph[name] = {t for t in targets if t != name}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def folder_of(module: str) -> str:
    """``fmnbench.X`` for a module in folder X (or the top-level module X); the root itself."""
    parts = module.split(".")
    return ".".join(parts[:2])


def test_no_import_circle_between_files():
    found = circles(import_graph())
    assert not found, "import circles between files:\n" + "\n".join(map(" <-> ".join, found))


def test_no_import_circle_between_folders():
    folders: dict[str, set[str]] = {}
    for src, targets in import_graph().items():
        folders.setdefault(folder_of(src), set()).update(
            folder_of(t) for t in targets if folder_of(t) != folder_of(src))
    found = circles(folders)
    assert not found, "import circles between folders:\n" + "\n".join(
        map(" <-> ".join, found))


def test_the_circle_check_finds_a_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert circles(graph) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_each_folder_says_what_it_owns_and_may_import():
    for init in sorted(PACKAGE.glob("*/__init__.py")):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert "May import" in doc, f"{init.relative_to(PACKAGE.parent)} needs a docstring " \
            "saying what the folder owns and what it may import"


def test_the_top_level_holds_only_layers():
    """``ls fmnbench/`` shows the layers: folders, plus the API root, registry and publish."""
    loose = sorted(p.stem for p in PACKAGE.glob("*.py"))
    assert loose == ["__init__", "publish", "registry"], loose
