"""Recorded trajectories read frame by frame: text/CSV rows or frames x agents x 2 arrays.

Formats (:func:`open_trajectories`, ``fmt``):

* ``text``: whitespace- or comma-separated rows ``id frame x y [more columns]`` (PeTrack's and
  many tracking tools' export), ``#`` comment lines and blank lines skipped; ``columns`` names
  another order (``"frame,id,x,y"``; other names are ignored columns). A first row of names
  is a header and is obeyed (it must name id, frame, x and y);
* ``csv``: the same rows with a header naming id, frame, x, y (required, unless ``columns``);
* ``npz`` (``.npz`` or ``.npy``): an array of shape frames x agents x 2, NaN where an agent is
  absent; agent ids are the column numbers, frames the row numbers. A ``.npz`` takes its
  ``positions`` array (what ``fmnbench motion`` writes to ``trajectories.npz``) or its only
  array; its ``charges_xy``, if any, are the scenario's ambient charges (:attr:`extra`).

Rows are read in chunks of :data:`CHUNK_ROWS` into a temporary binary table (frame, id, x,
y, line), so a file larger than memory streams; frames are then handed out in increasing
order. Bad input (ValueError naming the line): a non-numeric or missing field, a non-integer
id or frame, an infinite coordinate, an agent twice in one frame, an empty file. Documented
handling, counted in :attr:`Trajectories.notes`: a row with a NaN coordinate is the agent
absent from that frame; rows not sorted by frame are sorted (then an index of the frames,
8 bytes a row, is held in memory); frames with fewer than two agents are skipped (no graph).
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.io import header_columns, split_fields

FORMATS = ("auto", "text", "csv", "npz")
REQUIRED = ("id", "frame", "x", "y")
DEFAULT_COLUMNS = "id,frame,x,y"
#: Rows parsed per chunk of a text file.
CHUNK_ROWS = 200_000
#: Ids and frames must fit here (exact in float64, and int64 keys of id pairs stay unique).
INDEX_MAX = 2**31 - 1
_ROW = np.dtype([("frame", np.int64), ("id", np.int64), ("x", np.float64), ("y", np.float64),
                 ("line", np.int64)])


@dataclass
class Frame:
    """One frame: its number, the present agents' ids (sorted, unique) and positions."""

    frame: int
    ids: np.ndarray  # (k,) int64
    xy: np.ndarray  # (k, 2) float64


def parse_frames(spec: str | None) -> tuple[int | None, int | None]:
    """``"A:B"`` (either side may be empty) as ``(A, B)``: frames A <= f < B."""
    if spec is None:
        return None, None
    parts = str(spec).split(":")
    if len(parts) != 2:
        raise ValueError(f"--frames must be A:B (either may be empty, B excluded); got {spec!r}")
    try:
        a, b = (int(p) if p.strip() else None for p in parts)
    except ValueError:
        raise ValueError(f"--frames must be A:B with integer frame numbers; got {spec!r}") from None
    if a is not None and b is not None and b <= a:
        raise ValueError(f"--frames A:B needs B > A; got {spec!r}")
    return a, b


def parse_columns(spec: str | None) -> dict | None:
    """``"frame,id,x,y"`` as ``{name: index}`` of id, frame, x, y (other names: ignored
    columns)."""
    if spec is None:
        return None
    names = [n.strip().lower() for n in str(spec).split(",")]
    return header_columns(names, REQUIRED, f"--columns {spec!r}")


@dataclass
class Trajectories:
    """An opened trajectory file (:func:`open_trajectories`); iterate for :class:`Frame`\\ s."""

    path: Path
    fmt: str
    scale: float = 1.0
    every: int = 1
    frames: tuple = (None, None)
    extra: np.ndarray | None = None  # ambient charges (a fmnbench motion trajectories.npz)
    notes: Counter = field(default_factory=Counter)
    _table: object = None  # the parsed rows (text formats)
    _array: object = None  # frames x agents x 2 reader (npz formats)

    def __iter__(self):
        lo, hi = self.frames
        kept = 0
        source = self._array_frames() if self._array is not None else self._table_frames()
        for number, ids, xy in source:
            if (lo is not None and number < lo) or (hi is not None and number >= hi):
                continue
            kept += 1
            if (kept - 1) % self.every:
                continue
            if len(ids) < 2:
                self.notes["frames with fewer than 2 agents, skipped"] += 1
                continue
            yield Frame(int(number), ids, xy * self.scale if self.scale != 1.0 else xy)

    def _array_frames(self):
        for number, pos in enumerate(self._array()):
            pos = np.asarray(pos, dtype=np.float64)
            if np.isfinite(pos).all():  # every agent present (a copy: pos may be mapped)
                yield number, np.arange(len(pos), dtype=np.int64), np.array(pos, order="C")
                continue
            nan = np.isnan(pos)
            if np.isinf(pos).any():
                a = int(np.flatnonzero(np.isinf(pos).any(axis=1))[0])
                raise ValueError(f"{self.path.name}: frame {number}, agent {a} has an infinite "
                                 "coordinate")
            half = nan.any(axis=1) & ~nan.all(axis=1)
            if half.any():
                self.notes["agents with one NaN coordinate, taken as absent"] += int(half.sum())
            present = np.flatnonzero(~nan.any(axis=1))
            yield number, present.astype(np.int64), np.ascontiguousarray(pos[present])

    def _table_frames(self):
        rows, order = self._table
        n = len(rows)
        if n == 0:
            return
        frame_col = rows["frame"] if order is None else rows["frame"][order]
        starts = np.flatnonzero(np.diff(frame_col)) + 1 if n > 1 else np.zeros(0, np.int64)
        bounds = np.concatenate([[0], starts, [n]])
        for a, b in zip(bounds[:-1], bounds[1:]):
            chunk = rows[a:b] if order is None else rows[order[a:b]]
            o = np.argsort(chunk["id"], kind="stable")
            chunk = chunk[o]
            ids = chunk["id"]
            dup = np.flatnonzero(ids[1:] == ids[:-1])
            if dup.size:
                i = int(dup[0])
                first, second = sorted((int(chunk["line"][i]), int(chunk["line"][i + 1])))
                raise ValueError(f"{self.path.name} line {second}: agent {int(ids[i])} appears "
                                 f"twice in frame {int(chunk['frame'][0])} (also on line "
                                 f"{first})")
            xy = np.column_stack([chunk["x"], chunk["y"]])
            ok = ~np.isnan(xy).any(axis=1)
            if not ok.all():
                self.notes["rows with a NaN coordinate, agent taken as absent"] += int(
                    (~ok).sum())
            yield int(chunk["frame"][0]), ids[ok].astype(np.int64), np.ascontiguousarray(xy[ok])


def detect_format(path: Path, fmt: str) -> str:
    if fmt not in FORMATS:
        raise ValueError(f"--format must be one of {', '.join(FORMATS)}; got {fmt!r}")
    if fmt != "auto":
        return fmt
    suffix = path.suffix.lower()
    if suffix in (".npz", ".npy"):
        return "npz"
    return "csv" if suffix == ".csv" else "text"


def open_trajectories(path, fmt: str = "auto", columns: str | None = None, scale: float = 1.0,
                      every: int = 1, frames: str | None = None, workdir=None) -> Trajectories:
    """Open ``path`` (module docstring) and check it; text rows are parsed now into a
    temporary table under ``workdir`` (default: the system's), removed when the returned
    object is garbage collected."""
    path = Path(path)
    label = f"trajectory file {str(path)!r}"
    if not path.exists():
        raise ValueError(f"{label} does not exist")
    if not path.is_file():
        raise ValueError(f"{label} is not a file")
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"--scale must be a finite number > 0; got {scale}")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"--every must be an integer >= 1; got {every!r}")
    fmt = detect_format(path, fmt)
    cols = parse_columns(columns)
    out = Trajectories(path, fmt, float(scale), every, parse_frames(frames))
    if fmt == "npz":
        if cols is not None:
            raise ValueError("--columns applies to text and csv files, not to arrays")
        out._array, out.extra = _array_reader(path, label)
    else:
        out._table = _parse_rows(path, label, fmt, cols, out.notes, workdir)
    return out


# ---- arrays ------------------------------------------------------------------------------------


def _array_reader(path: Path, label: str):
    """A callable yielding the (agents, 2) frames of the array one by one, without loading
    it whole (plain reads, not a memory map: what was read stays neither in memory nor in
    this process's resident pages), and the ambient charges (or None)."""
    if path.suffix.lower() == ".npy":
        with open(path, "rb") as fh:
            try:
                shape, fortran, dtype = _npy_header(fh)
            except (ValueError, EOFError):
                raise ValueError(f"{label}: cannot read it: it is not a valid .npy "
                                 "file") from None
            start = fh.tell()
        if dtype.hasobject:
            raise ValueError(f"{label}: cannot read it: it holds Python objects")
        _check_shape(shape, dtype, label)
        need = start + int(np.prod(shape)) * dtype.itemsize
        if path.stat().st_size < need:
            raise ValueError(f"{label}: cannot read it: the array is truncated "
                             f"({path.stat().st_size} bytes, its header says {need})")
        return (lambda: _streamed(lambda: open(path, "rb"), shape, fortran, dtype, label,
                                  "array")), None
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError):
        raise ValueError(f"{label}: cannot read it: it is not a valid .npz file") from None
    with zf:
        names = [n[:-4] for n in zf.namelist() if n.endswith(".npy")]
        extra = None
        if "charges_xy" in names:
            with zf.open("charges_xy.npy") as fh:
                extra = np.lib.format.read_array(fh, allow_pickle=False).astype(np.float64)
    key = "positions" if "positions" in names else (names[0] if len(names) == 1 else None)
    if key is None:
        raise ValueError(f"{label}: name the frames array 'positions' (it holds "
                         f"{', '.join(names) or 'no arrays'})")

    with zipfile.ZipFile(path) as zf, zf.open(f"{key}.npy") as fh:
        try:
            shape, fortran, dtype = _npy_header(fh)
        except ValueError:
            raise ValueError(f"{label}: its {key!r} array is not a valid .npy member") from None
    _check_shape(shape, dtype, label)

    def member():
        with zipfile.ZipFile(path) as zf:
            return zf.open(f"{key}.npy")

    return (lambda: _streamed(member, shape, fortran, dtype, label, f"array {key!r}")), extra


def _npy_header(fh):
    """``(shape, fortran order, dtype)`` of the .npy stream ``fh``, left at its data."""
    version = np.lib.format.read_magic(fh)
    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
            else np.lib.format.read_array_header_2_0)
    return read(fh)


def _streamed(open_stream, shape, fortran, dtype, label: str, name: str):
    """The frames of a frames x agents x 2 .npy stream, read one by one."""
    with open_stream() as fh:
        _npy_header(fh)
        if fortran:  # not frame-contiguous: read whole (rare; np.save writes C order)
            count = int(np.prod(shape))
            buf = fh.read(count * dtype.itemsize)
            if len(buf) != count * dtype.itemsize:
                raise ValueError(f"{label}: the {name} is truncated")
            yield from np.frombuffer(buf, dtype=dtype).reshape(shape, order="F")
            return
        size = int(np.prod(shape[1:])) * dtype.itemsize
        for _ in range(shape[0]):
            buf = fh.read(size)
            if len(buf) != size:
                raise ValueError(f"{label}: the {name} is truncated")
            yield np.frombuffer(buf, dtype=dtype).reshape(shape[1:])


def _check_shape(shape, dtype, label: str):
    if len(shape) != 3 or shape[2] != 2:
        raise ValueError(f"{label}: expected an array of shape frames x agents x 2; got "
                         f"{tuple(shape)}")
    if np.dtype(dtype).kind not in "iuf":
        raise ValueError(f"{label}: expected a numeric array; got {dtype}")
    if shape[0] == 0 or shape[1] == 0:
        raise ValueError(f"no trajectories in {label}: the array has shape {tuple(shape)}")


# ---- text rows ---------------------------------------------------------------------------------


def _parse_rows(path: Path, label: str, fmt: str, cols, notes: Counter, workdir):
    """The rows as a memory-mapped table (and the frame order when the file is not sorted)."""
    fd, tmp = tempfile.mkstemp(prefix="fmnbench-track-", suffix=".bin", dir=workdir)
    n_rows = 0
    last_frame = None
    ordered = True
    try:
        with os.fdopen(fd, "wb") as out, open(path, "rb") as fh:
            lines = _numbered_lines(fh, label)
            first = next(lines, None)
            if first is not None and not _numeric_row(first[1]):
                names = split_fields(first[1])
                if cols is None:
                    cols = header_columns(names, REQUIRED, f"{label} line {first[0]}")
                first = None
            if cols is None:
                if fmt == "csv":
                    raise ValueError(f"{label}: a csv file needs a header naming id, frame, x, "
                                     "y (or give --columns, or --format text)")
                cols = parse_columns(DEFAULT_COLUMNS)
            pick = [cols[c] for c in REQUIRED]
            chunk = [] if first is None else [first]
            for item in lines:
                chunk.append(item)
                if len(chunk) >= CHUNK_ROWS:
                    table = _parse_chunk(chunk, pick, label)
                    ordered, last_frame = _order(table, ordered, last_frame)
                    out.write(table.tobytes())
                    n_rows += len(table)
                    chunk = []
            if chunk:
                table = _parse_chunk(chunk, pick, label)
                ordered, last_frame = _order(table, ordered, last_frame)
                out.write(table.tobytes())
                n_rows += len(table)
        if n_rows == 0:
            raise ValueError(f"no trajectory rows in {label}")
        rows = np.memmap(tmp, dtype=_ROW, mode="r", shape=(n_rows,))
    finally:
        # the open memmap keeps the data; the name goes at once (POSIX)
        try:
            os.remove(tmp)
        except OSError:  # pragma: no cover
            pass
    order = None
    if not ordered:
        order = np.argsort(rows["frame"], kind="stable")
        notes["rows not sorted by frame, sorted"] += n_rows
    return rows, order


def _order(table, ordered: bool, last):
    f = table["frame"]
    if ordered:
        if last is not None and f[0] < last:
            ordered = False
        elif len(f) > 1 and (np.diff(f) < 0).any():
            ordered = False
    return ordered, int(f[-1])


def _numbered_lines(fh, label: str):
    """(line number, text) of every non-blank, non-comment line."""
    for number, raw in enumerate(fh, start=1):
        if b"\0" in raw:
            raise ValueError(f"{label} is not a text file (line {number} holds binary data)")
        try:
            line = raw.decode("utf-8-sig" if number == 1 else "utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"{label} line {number} is not UTF-8 text") from None
        s = line.strip()
        if s and not s.startswith("#"):
            yield number, s


def _numeric_row(line: str) -> bool:
    try:
        [float(v) for v in split_fields(line)]
        return True
    except ValueError:
        return False


def _parse_chunk(chunk, pick, label: str) -> np.ndarray:
    """Rows of (line number, text) as a :data:`_ROW` table; ValueError naming the first bad
    line."""
    need = max(pick) + 1
    fields = [split_fields(text) for _, text in chunk]
    short = [i for i, f in enumerate(fields) if len(f) < need]
    if short:
        number, text = chunk[short[0]]
        raise ValueError(f"{label} line {number}: expected at least {need} fields (id, frame, "
                         f"x, y); got {len(fields[short[0]])}: {text[:60]!r}")
    picked = [[f[i] for i in pick] for f in fields]
    try:
        values = np.array(picked, dtype=np.float64)
    except ValueError:
        for (number, _), row in zip(chunk, picked):
            for name, v in zip(REQUIRED, row):
                try:
                    float(v)
                except ValueError:
                    raise ValueError(f"{label} line {number}: {name} {v[:30]!r} is not a "
                                     "number") from None
        raise  # pragma: no cover
    values = values.reshape(-1, 4)
    lines = np.fromiter((n for n, _ in chunk), np.int64, len(chunk))
    for col, name in ((0, "id"), (1, "frame")):
        v = values[:, col]
        bad = ~((v == np.floor(v)) & (np.abs(v) <= INDEX_MAX))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{label} line {lines[i]}: {name} {picked[i][col]!r} is not an "
                             f"integer from {-INDEX_MAX} to {INDEX_MAX}")
    inf = np.isinf(values[:, 2:]).any(axis=1)
    if inf.any():
        i = int(np.flatnonzero(inf)[0])
        raise ValueError(f"{label} line {lines[i]}: an infinite coordinate")
    table = np.empty(len(chunk), _ROW)
    table["id"] = values[:, 0].astype(np.int64)
    table["frame"] = values[:, 1].astype(np.int64)
    table["x"], table["y"] = values[:, 2], values[:, 3]
    table["line"] = lines
    return table
