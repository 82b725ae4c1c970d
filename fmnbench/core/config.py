"""TOML configuration files with validation.

A *schema* is a dict ``key -> spec``; a spec is

* a :class:`Field` (a typed value with an optional default and check),
* a nested schema dict (a TOML table), or
* a one-element list ``[schema]`` (an array of tables, e.g. ``[[goals]]``).

:func:`load_config` reads a file with :mod:`tomllib`, rejects unknown keys and ill-typed
values with a ``ValueError`` naming the key and the file, fills in defaults and returns a plain
dict. Every error message has the form ``"<file>: key 'a.b': <what is wrong>"``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REQUIRED = object()


def _checkout_root() -> Path | None:
    """The repository root when this package is imported from a source checkout (an editable
    install, or the source tree on ``PYTHONPATH``), else None."""
    root = Path(__file__).resolve().parents[2]
    if (root / "pyproject.toml").is_file() and (root / "configs").is_dir():
        return root
    return None


def _installed_config_dir() -> Path | None:
    """The folder of the package data ``fmnbench.configs`` of an installed fmnbench (a wheel or
    ``pip install .``), or None where it cannot be imported or does not lie on the disk."""
    try:
        found = resources.files("fmnbench.configs")
    except ModuleNotFoundError:
        return None
    if isinstance(found, Path):
        return found
    # configs/ has no __init__.py, so fmnbench.configs is a namespace package and ``files``
    # gives a MultiplexedPath over its folders; the shipped TOML files lie in one of them.
    for entry in found.iterdir():
        if isinstance(entry, Path) and entry.suffix == ".toml":
            return entry.parent
    return None


def _config_dir() -> Path:
    # A checkout first: there the code and configs/ next to it belong together (setuptools'
    # editable finder cannot import the namespace package fmnbench.configs, and a source tree
    # on PYTHONPATH has no fmnbench.configs at all).
    root = _checkout_root()
    if root is not None:
        return root / "configs"
    installed = _installed_config_dir()
    if installed is not None:
        return installed
    return Path(__file__).resolve().parents[1] / "configs"  # missing: errors name this path


#: The folder holding the shipped configs: ``configs/`` at the repository root in a source
#: checkout (editable install or ``PYTHONPATH``); in an installed fmnbench the same files,
#: installed as the package data ``fmnbench.configs`` (``site-packages/fmnbench/configs``).
CONFIG_DIR: Path = _config_dir()


@dataclass(frozen=True)
class Field:
    """A typed config value.

    ``kind`` is one of ``"int"``, ``"float"``, ``"bool"``, ``"str"``, ``"xy"`` (two floats),
    ``"floats"`` (a list of floats), ``"strs"`` (a list of strings; with ``choices``, each
    one of them). ``check`` returns an error string or None.
    """

    kind: str
    default: Any = REQUIRED
    check: Callable[[Any], str | None] | None = None
    choices: tuple | None = None
    help: str = ""


def positive(x):
    return None if x > 0 else f"must be > 0; got {x}"


def at_least(lo):
    def chk(x):
        return None if x >= lo else f"must be >= {lo}; got {x}"

    return chk


def in_open_unit(x):
    return None if 0 < x < 1 else f"must be in (0, 1); got {x}"


def in_unit(x):
    return None if 0 <= x <= 1 else f"must be in [0, 1]; got {x}"


def _coerce(kind: str, value, where: str):
    def bad(expected):
        return ValueError(f"{where}: expected {expected}; got {value!r} ({type(value).__name__})")

    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        return int(value)
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad("a number")
        if not math.isfinite(value):
            raise bad("a finite number")
        return float(value)
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if kind == "strs":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise bad("a list of strings")
        return list(value)
    if kind in ("xy", "floats"):
        if not isinstance(value, list):
            raise bad("a list of numbers")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise bad("a list of finite numbers")
            out.append(float(v))
        if kind == "xy" and len(out) != 2:
            raise bad("a pair [x, y]")
        return out
    raise AssertionError(kind)  # pragma: no cover


def validate(data: dict, schema: dict, source: str = "<config>", prefix: str = "") -> dict:
    """Check ``data`` against ``schema``; return a new dict with defaults filled in."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: key '{prefix.rstrip('.') or '<root>'}': expected a table")
    unknown = sorted(set(data) - set(schema))
    if unknown:
        allowed = ", ".join(sorted(schema))
        raise ValueError(
            f"{source}: unknown key '{prefix}{unknown[0]}' (allowed here: {allowed})"
        )
    out = {}
    for key, spec in schema.items():
        name = f"{prefix}{key}"
        where = f"{source}: key '{name}'"
        if isinstance(spec, Field):
            if key not in data:
                if spec.default is REQUIRED:
                    raise ValueError(f"{where}: missing (required)")
                out[key] = spec.default
                continue
            value = _coerce(spec.kind, data[key], where)
            values = value if spec.kind == "strs" else [value]
            if spec.choices is not None and any(v not in spec.choices for v in values):
                raise ValueError(f"{where}: must be one of {', '.join(map(str, spec.choices))}; "
                                 f"got {value!r}")
            if spec.check is not None:
                msg = spec.check(value)
                if msg:
                    raise ValueError(f"{where}: {msg}")
            out[key] = value
        elif isinstance(spec, dict):
            out[key] = validate(data.get(key, {}), spec, source, name + ".")
        elif isinstance(spec, list):
            items = data.get(key, [])
            if not isinstance(items, list):
                raise ValueError(f"{where}: expected an array of tables ([[{name}]])")
            out[key] = [validate(it, spec[0], source, f"{name}[{i}].")
                        for i, it in enumerate(items)]
        else:  # pragma: no cover
            raise AssertionError(spec)
    return out


def read_toml(path) -> dict:
    path = Path(path)
    if not path.exists():
        raise ValueError(f"config file {str(path)!r} does not exist")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None


def load_config(path, schema: dict, overrides: dict | None = None) -> dict:
    """Read and validate the TOML file ``path`` against ``schema``, then apply the non-None
    top-level ``overrides`` (command-line options named like the keys) and validate again, so
    that a bad option is reported as the command line's, not the file's."""
    path = Path(path)
    cfg = validate(read_toml(path), schema, str(path))
    over = {k: v for k, v in (overrides or {}).items() if v is not None}
    if not over:
        return cfg
    unknown = sorted(set(over) - set(schema))
    if unknown:
        raise ValueError(f"command line: unknown option {unknown[0]!r}")
    return validate({**cfg, **over}, schema, "command line")


def resolve(path, relative_to=None) -> Path:
    """``path`` as given if it exists, else relative to ``relative_to``'s folder, else to
    :data:`CONFIG_DIR`."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    if relative_to is not None:
        q = Path(relative_to).parent / p
        if q.exists():
            return q
    return CONFIG_DIR / p
