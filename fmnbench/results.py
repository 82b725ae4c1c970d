"""Results folders, provenance records and a resumable per-trial store."""

from __future__ import annotations

import json
import os
import platform
import socket
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

PACKAGES = ("fmnbench", "taichi", "numpy", "scipy", "networkx", "click", "matplotlib")


def results_dir(out: str | os.PathLike | None, name: str) -> Path:
    """``out`` if given, else ``results/<name>``; created."""
    path = Path(out) if out is not None else Path("results") / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def _version() -> str | None:
    try:
        return metadata.version("fmnbench")
    except metadata.PackageNotFoundError:  # a source tree on PYTHONPATH, not installed
        return None


def commit_info() -> dict:
    """Git commit, branch and dirty flag of the source checkout fmnbench runs from, with the
    fmnbench version and the folder it was imported from. ``id``, ``branch`` and ``dirty`` are
    None outside a git checkout (e.g. installed in site-packages, where git is not run at all)
    or where git fails."""
    package = Path(__file__).resolve().parent
    root = package.parent
    in_checkout = (root / ".git").exists()  # a folder, or a file in a git worktree

    def git(*args):
        if not in_checkout:
            return None
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                                  timeout=10, check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no")
    return {
        "id": commit,
        "branch": git("rev-parse", "--abbrev-ref", "HEAD"),
        "dirty": None if status is None else bool(status),
        "version": _version(),
        "location": str(package),
    }


def machine_info() -> dict:
    from . import runtime

    return {
        "node": socket.gethostname(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "system": platform.system(),
        "release": platform.release(),
        "python": sys.version.split()[0],
        "cpu_count": os.cpu_count(),
        "taichi": runtime.settings(),
    }


def package_versions() -> dict:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def provenance(config: dict | None = None, seed=None, **extra) -> dict:
    """A JSON-ready provenance record: commit, packages, machine, seed, config, time."""
    return {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "command": sys.argv,
        "commit_info": commit_info(),
        "machine_info": machine_info(),
        "packages": package_versions(),
        "seed": seed,
        "config": config,
        **extra,
    }


def _json_default(obj):
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def write_json(path: str | os.PathLike, data) -> Path:
    """Write JSON atomically (temp file + rename), so an interrupt never leaves half a file."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_json_default, sort_keys=False))
    os.replace(tmp, path)
    return path


def write_provenance(directory, config=None, seed=None, **extra) -> Path:
    return write_json(Path(directory) / "provenance.json", provenance(config, seed, **extra))


class TrialStore:
    """One ``.npz`` file per finished trial in ``directory/trials``; an interrupted sweep
    finds what it finished and continues. ``key`` (e.g. a hash of the config) guards against
    mixing trials of different configurations: a store with another key is refused."""

    def __init__(self, directory, key: str):
        self.dir = Path(directory) / "trials"
        self.dir.mkdir(parents=True, exist_ok=True)
        marker = self.dir / "KEY"
        if marker.exists() and marker.read_text().strip() != key:
            raise ValueError(
                f"{self.dir} holds trials of another configuration; use another --out or "
                "delete that folder"
            )
        marker.write_text(key)

    def path(self, trial: int) -> Path:
        return self.dir / f"trial_{trial:05d}.npz"

    def done(self, trial: int) -> bool:
        return self.path(trial).exists()

    def save(self, trial: int, **arrays) -> None:
        tmp = self.dir / f".trial_{trial:05d}.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, self.path(trial))

    def load(self, trial: int) -> dict:
        with np.load(self.path(trial)) as f:
            return {k: f[k] for k in f.files}


def config_key(config: dict) -> str:
    import hashlib

    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:16]
