"""How big a run this machine can hold: memory estimates checked before the work starts.

The estimates are peak resident bytes per point, measured on this project's runs (uniform
points, 2-core machine): the FMN from its tree ~340 B, the FMM ~410 B, Delaunay + Gabriel
~950 B per point at N = 1e6. One budget of :data:`BYTES_PER_POINT` covers every command's
largest stage; a run whose estimate exceeds the memory available now is refused with both
numbers instead of ending in a MemoryError or the OOM killer.
"""

from __future__ import annotations

import math
import os

#: Peak bytes per point of the most memory-hungry stage of a command (Delaunay + Gabriel).
BYTES_PER_POINT = 1024
#: The largest point count any command accepts (int32 indices inside the kernels).
MAX_POINTS = 2**31 - 1


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation now (Linux ``MemAvailable``), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _gb(b: float) -> str:
    return f"{b / 1e9:.3g} GB"


def parse_count(value, name: str) -> int:
    """A point count from an int, a float or text such as ``1e5`` or ``100000``: a whole number
    >= 0 and <= :data:`MAX_POINTS`, else a ValueError naming ``name``."""
    try:
        x = float(str(value).strip()) if not isinstance(value, int) else value
    except ValueError:
        raise ValueError(f"{name} must be a whole number like 1000 or 1e5; got {value!r}") from None
    if isinstance(x, float) and (not math.isfinite(x) or x != int(x)):
        raise ValueError(f"{name} must be a finite whole number; got {value!r}")
    n = int(x)
    if n < 0:
        raise ValueError(f"{name} must be >= 0; got {value!r}")
    if n > MAX_POINTS:
        raise ValueError(f"{name} must be at most {MAX_POINTS}; got {value!r}")
    return n


def check_memory(n_points: int, name: str, bytes_per_point: int = BYTES_PER_POINT) -> None:
    """Refuse (ValueError) a run over ``n_points`` whose estimated peak memory exceeds what this
    machine has available now; the message gives both."""
    need = int(n_points) * bytes_per_point
    have = available_memory()
    if have is not None and need > have:
        raise ValueError(f"{name} = {n_points} needs about {_gb(need)} of memory "
                         f"({bytes_per_point} bytes per point); this machine has {_gb(have)} "
                         "available")


def estimate_text(n_points: int, bytes_per_point: int = BYTES_PER_POINT) -> str:
    """A line stating the memory estimate of a run over ``n_points`` and what is available."""
    have = available_memory()
    return (f"memory estimate for N = {n_points}: about {_gb(n_points * bytes_per_point)} "
            f"peak; {_gb(have) if have is not None else 'unknown'} available")


def check_threads(threads: int | None) -> int | None:
    """``threads`` within 1 .. the CPU count (None: all cores), else a ValueError."""
    if threads is None:
        return None
    cpus = os.cpu_count() or 1
    if isinstance(threads, bool) or int(threads) != threads or not 1 <= threads <= cpus:
        raise ValueError(f"threads must be a whole number from 1 to this machine's CPU count "
                         f"({cpus}); got {threads!r}")
    return int(threads)
