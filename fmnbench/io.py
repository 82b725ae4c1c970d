"""Reading point sets from CSV / NPY files with clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .validate import as_points


def load_points(path, name: str = "points") -> np.ndarray:
    """(N, 2) points from a ``.npy`` file or a CSV/whitespace text file (an optional header
    line of non-numeric names is skipped; the first two columns are x, y)."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{name} file {str(path)!r} does not exist")
    if path.suffix == ".npy":
        arr = np.load(path, allow_pickle=False)
    else:
        text = path.read_text().splitlines()
        rows = [ln for ln in text if ln.strip() and not ln.lstrip().startswith("#")]
        if rows and not _numeric(rows[0]):
            rows = rows[1:]
        try:
            arr = np.array([[float(v) for v in _split(r)[:2]] for r in rows], dtype=np.float64)
        except ValueError as exc:
            raise ValueError(f"{name} file {str(path)!r}: {exc}") from None
        if arr.size == 0:
            arr = arr.reshape(0, 2)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise ValueError(f"{name} file {str(path)!r} must have two columns x, y")
    return as_points(arr, f"{name} in {path.name}")


def _split(line: str):
    return line.replace(",", " ").split()


def _numeric(line: str) -> bool:
    try:
        [float(v) for v in _split(line)]
        return True
    except ValueError:
        return False
