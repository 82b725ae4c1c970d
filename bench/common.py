"""Shared helpers for the side-by-side benchmark scripts."""

from __future__ import annotations

import statistics
import time


def timed(fn, *args, **kwargs):
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t


def median_time(fn, repeats: int, *args, **kwargs) -> float:
    return statistics.median(timed(fn, *args, **kwargs)[1] for _ in range(repeats))


def table(rows, header):
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    line = "  ".join(str(h).rjust(w) for h, w in zip(header, widths))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(str(c).rjust(w) for c, w in zip(r, widths)))
