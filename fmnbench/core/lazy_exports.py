"""Package exports imported on first use (PEP 562), so that importing a package costs only
what its caller reads.

``import fmnbench`` used to import every layer's modules up front (the routing, metrics,
multipole and topology modules: about half of its import time) although a script that
builds one FMN reads none of them. A package that lists its exports as ``name -> module``
and installs :func:`lazy_exports`' pair keeps the same names (``from pkg import name``,
``pkg.name``, ``dir(pkg)``, ``__all__``) and imports a module when one of its names is
first read; the value is then stored in the package, so later reads are plain look-ups.
A name that is not an export but one of the package's modules is imported as a module
(``fb.tree``, as the eager imports left it).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, str],
                 namespace: dict) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` whose ``exports`` map each public name to
    the module holding it (relative, e.g. ``".graphs.fmn_rules"``); ``namespace`` is the
    package's ``globals()``, where a name is stored once imported."""

    def __getattr__(name: str):
        module = exports.get(name)
        if module is not None:
            value = getattr(importlib.import_module(module, package), name)
        elif not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}"):
            # a subpackage or module, as the eager imports used to leave it (``pkg.tree``)
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
