"""Results folders, provenance records and a resumable per-trial store."""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
import warnings
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np

PACKAGES = ("fmnbench", "taichi", "numpy", "scipy", "networkx", "click", "matplotlib")


def writable_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """``path`` as a folder this process can write to (created if needed), checked before any
    work starts; otherwise a ValueError naming ``option``, the folder and why."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".write-check.")
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        raise ValueError(f"{option} {str(path)!r}: cannot write there "
                         f"({exc.strerror or exc})") from None
    return path


def writable_file(path: str | os.PathLike, option: str) -> Path:
    """``path`` as a file that can be written (its folder created and checked), before work."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {str(path)!r} is a folder; give a file name")
    writable_dir(path.parent if str(path.parent) else ".", option)
    return path


def results_dir(out: str | os.PathLike | None, name: str) -> Path:
    """``out`` if given, else ``results/<name>``; created and checked writable (``--out``)."""
    return writable_dir(Path(out) if out is not None else Path("results") / name, "--out")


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
    package = Path(__file__).resolve().parents[1]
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
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _umask_at_import() -> int:
    """The umask when fmnbench was imported: from /proc (no side effect) where there is one,
    else by setting and restoring it (done once, at import, before any worker threads)."""
    umask = _proc_umask()
    if umask is None:
        umask = os.umask(0o022)
        os.umask(umask)
    return umask


def _proc_umask() -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    return None


_IMPORT_UMASK = _umask_at_import()


def current_umask() -> int:
    """The process umask, read without changing it (``/proc/self/status``; the umask at import
    where there is no /proc), so it is safe while other threads create files."""
    umask = _proc_umask()
    return _IMPORT_UMASK if umask is None else umask


def file_mode() -> int:
    """The mode a plain ``open(path, "w")`` would give a new file: ``0o666 & ~umask``."""
    return 0o666 & ~current_umask()


def _nonfinite_word(x: float) -> str:
    return "NaN" if math.isnan(x) else ("infinite" if x > 0 else "-infinite")


def _reason_for(name: str, reasons: dict) -> str:
    """The reason of the first key of ``reasons`` that ``name`` starts with."""
    for prefix, why in reasons.items():
        if name.startswith(prefix):
            return why
    return "not a finite number"


def _finite(obj, where: str, found: dict, name: str = ""):
    """``obj`` with numpy values as Python ones and every non-finite float as None; each
    replaced value is counted in ``found[(where with list indices as [*], name of the
    quantity: its innermost key, word)]``."""
    if isinstance(obj, dict):
        return {str(k): _finite(v, f"{where}.{k}" if where else str(k), found, str(k))
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v, f"{where}[*]", found, name) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist(), where, found, name)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isfinite(x):
            return x
        key = (where, name, _nonfinite_word(x))
        found[key] = found.get(key, 0) + 1
        return None
    return obj


def _null_notes(found: dict, reasons: dict) -> list[str]:
    """One line per quantity name and kind of value: what was written null, why, how often
    and where (``per_run_means[*].median_lifetime_FMN``: ``[*]`` stands for every index)."""
    groups: dict = {}
    for (where, name, word), count in found.items():
        g = groups.setdefault((name or where, word), [0, []])
        g[0] += count
        g[1].append(where)
    lines = []
    for (name, word), (count, places) in groups.items():
        more = f" and {len(places) - 1} more place(s)" if len(places) > 1 else ""
        lines.append(f"{name}: {_reason_for(name, reasons)} ({word}), written null "
                     f"({count} value(s), at {places[0]}{more})")
    return lines


def finite_json(data: dict, reasons: dict | None = None) -> dict:
    """``data`` ready for strict JSON: numpy values as Python ones and every non-finite float
    (inf, nan) as None, with one line per quantity in ``data["notes"]`` saying what was
    replaced and why (``reasons``: a quantity's name prefix -> why it is not finite, e.g.
    ``{"median_lifetime_": "no link ended in the run"}``). ``data`` itself is not changed.
    ``notes`` may be missing, a list (lines appended) or a dict of note -> count."""
    found: dict = {}
    clean = _finite(data, "", found)
    if not found:
        return clean
    if not isinstance(clean, dict):
        raise ValueError("non-finite values in a JSON document that is not an object "
                         f"(no place for notes): {sorted(w for w, _, _ in found)}")
    lines = _null_notes(found, reasons or {})
    notes = clean.get("notes")
    if notes is None:
        clean["notes"] = lines
    elif isinstance(notes, list):
        clean["notes"] = [*notes, *lines]
    elif isinstance(notes, dict):
        clean["notes"] = {**notes, **dict.fromkeys(lines, 1)}
    else:
        raise ValueError(f"'notes' of a JSON document is a {type(notes).__name__}; "
                         "expected a list or a dict")
    return clean


def json_text(data, reasons: dict | None = None) -> str:
    """Strict JSON text of ``data`` (:func:`finite_json`; ``allow_nan=False``, so a
    non-finite value that slipped through fails here rather than in a reader)."""
    return json.dumps(finite_json(data, reasons), indent=2, default=_json_default,
                      allow_nan=False)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a unique temporary path beside ``path`` (same suffix, so writers that append one,
    like ``np.savez``, keep it); on success it replaces ``path`` atomically, on error it is
    removed. Concurrent writers of the same file never see or leave half a file: the last
    complete one wins. The file gets ``0o666 & ~umask`` (:func:`file_mode`), as ``open``
    would give it, not mkstemp's 0600."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.",
                               suffix=f".tmp{path.suffix}")
    try:  # mkstemp makes 0600; a result file gets the mode open() would give it
        os.fchmod(fd, file_mode())
    finally:
        os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_npz(path: str | os.PathLike, compressed: bool = True, **arrays) -> Path:
    """``np.savez(_compressed)`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        (np.savez_compressed if compressed else np.savez)(tmp, **arrays)
    return Path(path)


def save_table(path: str | os.PathLike, table, header: str, fmt="%.10g") -> Path:
    """A numeric table as CSV with one header line (``np.savetxt``), atomically."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, delimiter=",", header=header, comments="", fmt=fmt)
    return Path(path)


def write_json(path: str | os.PathLike, data, reasons: dict | None = None) -> Path:
    """Write strict JSON (:func:`json_text`: non-finite values as null, each noted in
    ``notes`` with its reason from ``reasons``) atomically, so an interrupt never leaves half
    a file. The one writer of fmnbench's JSON result files."""
    return write_text(path, json_text(data, reasons))


def write_provenance(directory, config=None, seed=None, **extra) -> Path:
    return write_json(Path(directory) / "provenance.json", provenance(config, seed, **extra))


#: What reading a damaged ``.npz`` raises (truncated zip, bad header, missing member).
DAMAGED = (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError)


class TrialStore:
    """One ``.npz`` file per finished trial in ``directory/trials``; an interrupted sweep
    finds what it finished and continues. ``key`` (e.g. a hash of the config) guards against
    mixing trials of different configurations: a store with another key is refused.

    Safe under concurrency and damage: every file is written to a unique temporary name and
    renamed into place (identical runs on one folder race harmlessly: each trial's bytes are
    the same), and a trial file that cannot be read is reported with a warning, removed and
    computed again (:meth:`load` returns None for it)."""

    def __init__(self, directory, key: str):
        self.dir = Path(directory) / "trials"
        self.dir.mkdir(parents=True, exist_ok=True)
        marker = self.dir / "KEY"
        if marker.exists() and marker.read_text().strip() != key:
            raise ValueError(
                f"{self.dir} holds trials of another configuration; use another --out or "
                "delete that folder"
            )
        write_text(marker, key)

    def path(self, trial: int) -> Path:
        return self.dir / f"trial_{trial:05d}.npz"

    def done(self, trial: int) -> bool:
        """Whether trial ``trial`` is saved and readable (a damaged file is removed)."""
        return self.load(trial) is not None

    def save(self, trial: int, **arrays) -> None:
        save_npz(self.path(trial), compressed=False, **arrays)

    def load(self, trial: int) -> dict | None:
        """The arrays of trial ``trial``, or None when it is missing or damaged."""
        path = self.path(trial)
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as f:
                return {k: f[k] for k in f.files}
        except DAMAGED as exc:
            warnings.warn(f"trial file {path} is damaged ({type(exc).__name__}: {exc}); "
                          "computing that trial again", RuntimeWarning, stacklevel=2)
            with contextlib.suppress(OSError):
                path.unlink()
            return None


def config_key(config: dict) -> str:
    import hashlib

    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:16]
