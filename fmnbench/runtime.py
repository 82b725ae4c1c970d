"""The one place where Taichi is initialised.

Kernels never call ``ti.init`` themselves; they call :func:`ensure_init`, which initialises
Taichi lazily on first use with the settings chosen by :func:`configure` (the CLI's
``--arch/--threads`` options) or with the defaults (CPU backend, f64, all cores).

Only the CPU backend is accepted (see :data:`CPU_ONLY`).
"""

from __future__ import annotations

import os

from .limits import check_threads

#: Why ``configure`` refuses any ``arch`` but ``"cpu"``.
CPU_ONLY = (
    "only the CPU backend is supported: the kernels rely on CPU behaviour (flush-to-zero in "
    "fmm_ops._log, chunk strides tuned to CPU threads) and no other backend is tested"
)

_settings = {"arch": "cpu", "threads": None}
_initialised = False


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


def ensure_init() -> None:
    """Initialise Taichi once, with f64 as the default float type."""
    global _initialised
    if _initialised:
        return
    import taichi as ti

    kwargs = dict(arch=ti.cpu, default_fp=ti.f64, default_ip=ti.i32, log_level=ti.WARN)
    threads = _settings["threads"] or _env_threads()
    if threads:
        kwargs["cpu_max_num_threads"] = threads
    if os.environ.get("FMNBENCH_OFFLINE_CACHE", "1") == "0":
        kwargs["offline_cache"] = False
    ti.init(**kwargs)
    _initialised = True


def _env_threads() -> int | None:
    value = os.environ.get("FMNBENCH_THREADS")
    if not value:
        return None
    try:
        return check_threads(int(value))
    except ValueError as exc:
        raise ValueError(f"FMNBENCH_THREADS={value!r}: {exc}") from None
