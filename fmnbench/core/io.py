"""Reading point sets from CSV / NPY files with clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .validate import as_points


def load_points(path, name: str = "points") -> np.ndarray:
    """(N, 2) points from a ``.npy`` file or a CSV/whitespace text file. Fields are separated
    by commas or whitespace and may be quoted (``"0.1","0.2"``); blank lines and lines starting
    with ``#`` are skipped. Without a header the first two columns are x, y; a header (a first
    row of names) that names ``x`` and ``y`` picks those columns, and one that does not is
    refused when the rows have more than two columns (``id,x,y`` must not put the ids in x).

    Raises a one-line ValueError for a missing, unreadable, binary, empty or header-only file
    ("no points in <file>")."""
    path = Path(path)
    label = f"{name} file {str(path)!r}"
    if not path.exists():
        raise ValueError(f"{label} does not exist")
    if not path.is_file():
        raise ValueError(f"{label} is not a file")
    if path.suffix == ".npy":
        try:
            with open(path, "rb") as fh:
                magic = fh.read(6)
        except OSError as exc:
            raise ValueError(f"{label}: cannot read it: {exc.strerror or exc}") from None
        if magic != b"\x93NUMPY":
            raise ValueError(f"{label}: cannot read it: it is not a valid .npy file")
        try:
            arr = np.load(path, allow_pickle=False)
        except ValueError as exc:
            msg = str(exc)
            why = ("it holds Python objects (pickled), which are not loaded"
                   if "allow_pickle" in msg or "pickle" in msg else "it is not a valid .npy file")
            raise ValueError(f"{label}: cannot read it: {why}") from None
        except (OSError, EOFError) as exc:
            raise ValueError(f"{label}: cannot read it as .npy: {exc}") from None
        if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "iuf":
            raise ValueError(f"{label}: expected a numeric (N, 2) array; got "
                             f"{getattr(arr, 'dtype', type(arr).__name__)}")
        if arr.size == 0:
            raise ValueError(f"no points in {label}")
    else:
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise ValueError(f"{label}: cannot read it: {exc.strerror or exc}") from None
        if b"\0" in raw:
            raise ValueError(f"{label} is not a text or .npy file")
        try:
            text = raw.decode("utf-8-sig").splitlines()
        except UnicodeDecodeError:
            raise ValueError(f"{label} is not a text or .npy file") from None
        rows = [ln for ln in text if ln.strip() and not ln.lstrip().startswith("#")]
        pick = (0, 1)
        if rows and not _numeric(rows[0]):
            names = _split(rows[0])
            rows = rows[1:]
            if rows:
                found = header_columns(names, ("x", "y"), label, required=len(names) > 2)
                pick = (found["x"], found["y"]) if found else (0, 1)
        if not rows:
            raise ValueError(f"no points in {label}")
        values = []
        for r in rows:
            fields = _split(r)
            if len(fields) <= max(pick):
                raise ValueError(f"{label} must have two columns x, y; a row has {len(fields)}: "
                                 f"{r.strip()[:40]!r}")
            cols = [fields[i] for i in pick]
            try:
                values.append([float(v) for v in cols])
            except ValueError as exc:
                raise ValueError(f"{label}: {exc}") from None
        arr = np.array(values, dtype=np.float64)
    return as_points(arr, f"{name} in {path.name}")


def header_columns(names, wanted, label: str, required: bool = True) -> dict | None:
    """The column index of each name in ``wanted`` within a header row ``names`` (matched
    case-insensitively, surrounding quotes and spaces ignored), shared by the point reader and
    the trajectory reader (:mod:`fmnbench.motion.trajectories`). A header lacking some of them
    is a ValueError when ``required``, else None; a name given twice is a ValueError."""
    clean = [str(n).strip().strip("\"'").strip().lower() for n in names]
    missing = [w for w in wanted if w not in clean]
    if missing:
        if not required:
            return None
        raise ValueError(f"{label}: the header {','.join(clean)!r} does not name the column(s) "
                         f"{', '.join(missing)}; name them ({','.join(wanted)}) in the header")
    for w in wanted:
        if clean.count(w) > 1:
            raise ValueError(f"{label}: the header names the column {w!r} twice")
    return {w: clean.index(w) for w in wanted}


def split_fields(line: str) -> list[str]:
    """The fields of a comma- or whitespace-separated line."""
    return _split(line)


def _split(line: str):
    # spreadsheets quote fields ("0.1","0.2"): the quotes around a field are not part of it
    return [f.strip("\"'") for f in line.replace(",", " ").split()]


def _numeric(line: str) -> bool:
    try:
        [float(v) for v in _split(line)]
        return True
    except ValueError:
        return False
