"""The one place where Taichi is initialised.

Kernels never call ``ti.init`` themselves; they call :func:`ensure_init`, which initialises
Taichi lazily on first use with the settings chosen by :func:`configure` (the CLI's
``--arch/--threads`` options) or with the defaults (CPU backend, f64, all cores).

Only the CPU backend is accepted (see :data:`CPU_ONLY`).
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import sys

from .frontend import install as install_frontend_memos
from .limits import check_threads

#: Why ``configure`` refuses any ``arch`` but ``"cpu"``.
CPU_ONLY = (
    "only the CPU backend is supported: the kernels rely on CPU behaviour (flush-to-zero in "
    "fmm_ops._log, chunk strides tuned to CPU threads) and no other backend is tested"
)

#: The user's own ``ENABLE_TAICHI_HEADER_PRINT`` (None: not set). Taichi prints a version
#: banner when it is imported and "[Taichi] Starting on arch=..." at every ``ti.init``; both
#: stay quiet unless the user set this to a true value. The kernels import taichi at their
#: own import, so the default is set here, at fmnbench's first import: ``fmnbench/__init__``
#: imports ``core`` before any kernel (``tests/test_cli_messages.py`` checks it in a fresh
#: process). A process that imported taichi before fmnbench keeps the banner it printed.
_USER_HEADER = os.environ.get("ENABLE_TAICHI_HEADER_PRINT")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

#: The line ``ti.init`` prints to stdout whatever its log level.
_ARCH_LINE = "[Taichi] Starting on arch="

_settings = {"arch": "cpu", "threads": None}
_initialised = False
_heap_kept = False

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def configure(arch: str = "cpu", threads: int | None = None) -> None:
    """Choose the Taichi settings before the first kernel runs.

    ``arch`` must be ``"cpu"`` (any other backend raises ValueError, see :data:`CPU_ONLY`);
    ``threads`` caps the number of CPU threads (None: all cores). Calling it again after Taichi
    started with other settings is an error, because Taichi cannot be re-initialised without
    losing compiled kernels.
    """
    if arch != "cpu":
        raise ValueError(f"{CPU_ONLY}; got arch={arch!r}")
    threads = check_threads(threads)
    new = {"arch": arch, "threads": threads}
    if _initialised and new != _settings:
        raise RuntimeError(
            f"Taichi already initialised with {_settings}; cannot switch to {new} in one process"
        )
    _settings.update(new)


def settings() -> dict:
    """The settings Taichi runs (or will run) with."""
    return dict(_settings, initialised=_initialised)


def thread_setting() -> int | None:
    """The thread count Taichi is told (``configure(threads=)``, else ``FMNBENCH_THREADS``);
    None: Taichi's default, every core."""
    return _settings["threads"] or _env_threads()


def ensure_init() -> None:
    """Initialise Taichi once, with f64 as the default float type."""
    global _initialised
    if _initialised:
        return
    import taichi as ti

    kwargs = dict(arch=ti.cpu, default_fp=ti.f64, default_ip=ti.i32, log_level=ti.WARN)
    threads = thread_setting()
    if threads:
        kwargs["cpu_max_num_threads"] = threads
    if os.environ.get("FMNBENCH_OFFLINE_CACHE", "1") == "0":
        kwargs["offline_cache"] = False
    keep_freed_memory()
    install_frontend_memos()
    from .launch import install as install_fast_launch  # here: `import fmnbench` stays light

    install_fast_launch()
    if taichi_banners():
        ti.init(**kwargs)
    else:
        said = io.StringIO()
        try:
            with contextlib.redirect_stdout(said):
                ti.init(**kwargs)
        finally:  # whatever else it printed still shows, also when it failed
            sys.stdout.write("".join(line for line in said.getvalue().splitlines(keepends=True)
                                     if not line.startswith(_ARCH_LINE)))
    _initialised = True


def taichi_banners() -> bool:
    """Whether Taichi's banners print: only when the user set ``ENABLE_TAICHI_HEADER_PRINT``
    to a true value (Taichi's reading: anything but false, 0, f)."""
    return _USER_HEADER is not None and _USER_HEADER.lower() not in ("false", "0", "f")


def keep_freed_memory() -> bool:
    """Ask glibc to serve large arrays from its heap and to keep freed memory there.

    By default glibc maps every allocation above ~32 MB afresh and unmaps it when freed, so
    each tree, FMM and FMN build page-faults its buffers in again (a fresh 540 MB edge list
    costs ~60 ms of faults before any work, the same list reused from the heap ~1.5 ms); at
    N = 1e7 that is a sizeable part of a warm build. Raising the mmap and trim thresholds
    lets the repeated builds of a sweep, a motion run or a benchmark reuse their memory; the
    price is that the process keeps its peak heap. Applied once, at Taichi's initialisation;
    ``FMNBENCH_MALLOC_KEEP=0`` turns it off, and it is skipped where the C library is not
    glibc. Returns whether it is in effect."""
    global _heap_kept
    if _heap_kept:
        return True
    if os.environ.get("FMNBENCH_MALLOC_KEEP", "1") == "0" or not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.gnu_get_libc_version.restype = ctypes.c_char_p  # glibc only
        if not libc.gnu_get_libc_version():
            return False
    except (OSError, AttributeError):
        return False
    _heap_kept = bool(libc.mallopt(_M_MMAP_THRESHOLD, 1 << 30)
                      and libc.mallopt(_M_TRIM_THRESHOLD, (1 << 31) - 1))
    return _heap_kept


def _env_threads() -> int | None:
    value = os.environ.get("FMNBENCH_THREADS")
    if not value:
        return None
    try:
        return check_threads(int(value))
    except ValueError as exc:
        raise ValueError(f"FMNBENCH_THREADS={value!r}: {exc}") from None
