"""A motion run's recorded frames, streamed straight into ``trajectories.npz``.

The positions of every recorded configuration go, frame by frame, into the ``positions.npy``
member of an uncompressed zip (the npz being written, under a hidden name in the run's
folder), so the frames are written once: no memmap, no second copy when the run ends. The
frozen flags (an eighth of the bytes) go to a ``frozen.npy`` memmap beside it and are copied in
at the end, with the record steps and the caller's arrays (:meth:`TrajectoryWriter.close`),
after which the file is renamed into place. The result reads as ``np.savez`` would have
written it: the same members, in the same order, the same arrays.

A run that stops early (fewer frames than preallocated) still gets its frames: the
``positions.npy`` member's header names the planned frame count, so :meth:`close` copies the
frames written into a fresh npz instead (the old consolidation, only on that path).
``trajectory_progress.txt`` counts the frames written while the run goes.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from ..core.results import save_npz


class TrajectoryWriter:
    """Frames ``(n, 2)`` positions (``dtype``, float32 by default) and ``(n,)`` frozen flags,
    at most ``n_frames`` of them, memory bounded (module docstring). ``flush_every``: frames
    between flushes to the file system and updates of ``trajectory_progress.txt``."""

    def __init__(self, directory, n_frames: int, n: int, flush_every: int = 10,
                 dtype=np.float32):
        from numpy.lib.format import open_memmap

        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.n_frames = int(n_frames)
        self.n = int(n)
        self.dtype = np.dtype(dtype)
        self.frz = open_memmap(self.dir / "frozen.npy", mode="w+", dtype=np.bool_,
                               shape=(self.n_frames, self.n))
        self.steps = np.full(self.n_frames, -1, dtype=np.int64)
        self.count = 0
        self.flush_every = flush_every
        self._frame = np.empty((self.n, 2), dtype=self.dtype)  # one frame, converted
        self._part = self.dir / ".trajectories.part.npz"
        self._zip = zipfile.ZipFile(self._part, mode="w", compression=zipfile.ZIP_STORED,
                                    allowZip64=True)
        self._member = self._zip.open("positions.npy", "w", force_zip64=True)
        _write_header(self._member, (self.n_frames, self.n, 2), self.dtype)
        self._data_offset = self._zip.fp.tell()  # the first frame's byte in the file

    def write(self, step: int, positions, frozen):
        if self.count >= self.n_frames:
            raise ValueError("more frames than preallocated")
        self._frame[...] = positions
        self._member.write(memoryview(self._frame).cast("B"))
        self.frz[self.count] = frozen
        self.steps[self.count] = step
        self.count += 1
        if self.count % self.flush_every == 0 or self.count == self.n_frames:
            self._zip.fp.flush()
            self.frz.flush()
            done = self.steps[:self.count].tolist()
            (self.dir / "trajectory_progress.txt").write_text(
                f"{self.count} of {self.n_frames} frames; steps {done}\n")

    def close(self, path, **extra) -> Path:
        """The frames written, the record steps and ``extra`` (name: array) as the npz at
        ``path``; removes the scratch files."""
        path = Path(path)
        k = self.count
        self._member.close()
        if k == self.n_frames:
            for name, value in dict(frozen=self.frz[:k], steps=self.steps[:k], **extra).items():
                with self._zip.open(f"{name}.npy", "w", force_zip64=True) as fh:
                    np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
            self._zip.close()
            os.replace(self._part, path)
        else:  # the member's header names n_frames: copy the k frames written
            self._zip.close()
            pos = np.memmap(self._part, dtype=self.dtype, mode="r", offset=self._data_offset,
                            shape=(k, self.n, 2)) if k else np.zeros((0, self.n, 2), self.dtype)
            save_npz(path, compressed=False, positions=pos, frozen=self.frz[:k],
                     steps=self.steps[:k], **extra)
            del pos
            _remove(self._part)
        name = self.frz.filename
        del self.frz
        _remove(name)
        _remove(self.dir / "trajectory_progress.txt")
        return path


def _write_header(fh, shape: tuple, dtype: np.dtype) -> None:
    """The ``.npy`` header of a C-order array of ``shape`` and ``dtype``, as ``np.save``
    writes it (format 1.0: a shape of three integers always fits)."""
    np.lib.format.write_array_header_1_0(fh, {
        "descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False,
        "shape": tuple(int(s) for s in shape)})


def _remove(name) -> None:
    try:
        os.remove(name)
    except OSError:
        pass
