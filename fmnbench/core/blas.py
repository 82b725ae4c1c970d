"""One BLAS thread for small dense linear algebra (the Fiedler vector of a few hundred robots).

NumPy's and SciPy's OpenBLAS start a thread per core and keep them spinning between calls; with
Taichi's worker threads on the same cores (and other processes on a shared machine) a 100 x 100
``eigh`` was measured at 460 ms instead of 1 ms (2 cores, loaded). :func:`single_blas_thread`
sets every loaded OpenBLAS to one thread for the block and restores it after, through the
libraries' own ``*_set_num_threads`` entry points (found in ``/proc/self/maps``, as
threadpoolctl does; a no-op where none is found).
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager

_NAMES = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
          "openblas_set_num_threads64_", "openblas_set_num_threads")
_controls: list | None = None


def _openblas_controls() -> list:
    """(set, get) function pairs of every loaded OpenBLAS (cached after the first call)."""
    global _controls
    if _controls is not None:
        return _controls
    import numpy  # noqa: F401 - both OpenBLAS copies must be loaded to be found
    import scipy.linalg  # noqa: F401

    found, seen = [], set()
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower()}
    except OSError:
        paths = set()
    for path in sorted(paths):
        if not path.endswith(".so") and ".so." not in path or path in seen:
            continue
        seen.add(path)
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _NAMES:
            setter = getattr(lib, name, None)
            getter = getattr(lib, name.replace("set_num", "get_num"), None)
            if setter is not None and getter is not None:
                getter.restype = ctypes.c_int
                found.append((setter, getter))
                break
    _controls = found
    return found


@contextmanager
def single_blas_thread():
    """Run the block with every loaded OpenBLAS on one thread (module docstring)."""
    ctl = _openblas_controls()
    before = [get() for _, get in ctl]
    for set_, _ in ctl:
        set_(1)
    try:
        yield
    finally:
        for (set_, _), n in zip(ctl, before):
            set_(n)
