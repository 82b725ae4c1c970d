"""The ``[run]`` table of a study's TOML (the R3 and wide-area studies): ``[quick]`` applied on
request, command-line overrides, and comma lists of names checked against what is allowed."""

from __future__ import annotations

import os
from pathlib import Path

from ..core.config import CONFIG_DIR, load_config


def load_run_table(path, default_name: str, schema: dict, quick: bool, overrides: dict):
    """``(path, config, run)``: the config file read (default ``configs/<default_name>``), its
    checked tables, and a copy of its ``[run]`` with ``[quick]`` when ``quick`` and every
    override that is not None (an unknown key is a ValueError); ``workers = 0`` becomes the CPU
    count."""
    path = Path(path) if path is not None else CONFIG_DIR / default_name
    cfg = load_config(path, schema)
    run = dict(cfg["run"])
    if quick:
        run.update({k: v for k, v in cfg["quick"].items() if v is not None})
    for k, v in overrides.items():
        if v is None:
            continue
        if k not in run:
            raise ValueError(f"unknown option {k!r}")
        run[k] = v
    if run.get("workers") == 0:
        run["workers"] = os.cpu_count() or 1
    return path, cfg, run


def run_table_key(run: dict, version: int) -> str:
    """The cache key of a ``[run]`` table: every setting but ``trials`` and ``workers`` (they
    do not change a result), the scenario file's text rather than its path, and ``version``
    (bumped when the study's results change for the same settings)."""
    from ..core.results import config_key

    k = {key: v for key, v in run.items() if key not in ("trials", "workers")}
    k["scenario"] = Path(run["scenario"]).read_text()
    k["version"] = version
    return config_key(k)


def comma_names(spec: str, allowed, name: str) -> list[str]:
    """The names of the comma list ``spec``, each once in order; a ValueError naming ``name``
    when it is empty or holds a name outside ``allowed``."""
    vals = [s.strip() for s in str(spec).split(",") if s.strip()]
    bad = [v for v in vals if v not in allowed]
    if not vals or bad:
        raise ValueError(f"{name} must be a comma list of {', '.join(allowed)}; got {spec!r}")
    return list(dict.fromkeys(vals))
