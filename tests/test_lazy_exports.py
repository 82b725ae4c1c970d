"""Lazy public API (fmnbench.core.lazy_exports): same names and objects, fewer imports."""

import subprocess
import sys

import pytest

import fmnbench as fb


def _fresh(code: str) -> str:
    """The last line a fresh Python prints (Taichi prints its banner first)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    return out.strip().splitlines()[-1]


def test_every_public_name_is_its_modules_object():
    import importlib

    assert set(fb.__all__) == set(fb._EXPORTS)
    for name, module in fb._EXPORTS.items():
        assert getattr(fb, name) is getattr(importlib.import_module(module, "fmnbench"), name)
    from fmnbench import efficiency, fmn, quadtree  # noqa: F401  (the from-import form)

    assert set(fb.__all__) <= set(dir(fb))


def test_graphs_package_names_resolve():
    import fmnbench.graphs as G
    from fmnbench.graphs import proximity

    assert G.rgg is proximity.rgg and G.fmn is fb.fmn
    assert set(G.__all__) <= set(dir(G))


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        fb.no_such_name  # noqa: B018
    with pytest.raises(ImportError):
        from fmnbench import no_such_name  # noqa: F401


def test_subpackage_reachable_as_an_attribute():
    assert fb.metrics.field_measures.power_sum_log2 is not None
    assert fb.tree.stable_quadtree is not None


def test_import_fmnbench_imports_no_layer_and_no_heavy_library():
    out = _fresh("import sys, fmnbench\n"
                 "print(sorted(m for m in sys.modules if m.split('.')[0] in "
                 "('scipy', 'networkx', 'matplotlib', 'click', 'taichi', 'fmnbench')))")
    # core.runtime (and its limits) come first: they turn Taichi's banners off before taichi loads
    assert eval(out) == ["fmnbench", "fmnbench.core", "fmnbench.core.frontend",
                         "fmnbench.core.lazy_exports", "fmnbench.core.limits",
                         "fmnbench.core.runtime"]


def test_building_an_fmn_imports_only_its_layers():
    out = _fresh("import sys, numpy as np, fmnbench as fb\n"
                 "fb.fmn(np.random.default_rng(0).uniform(-1, 1, (50, 2)))\n"
                 "print(sorted(m for m in sys.modules if m.split('.')[0] in "
                 "('scipy', 'networkx', 'matplotlib', 'click', 'fmnbench')))")
    loaded = eval(out)
    assert not [m for m in loaded if not m.startswith("fmnbench")], loaded
    assert not [m for m in loaded if m.split(".")[1:2] in (["routing"], ["metrics"],
                                                           ["multipole"], ["motion"])], loaded
    assert "fmnbench.graphs.proximity" not in loaded
