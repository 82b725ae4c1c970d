"""Per-launch cost of a small Taichi kernel of ten array arguments and two scalars, through
Taichi's own ``Kernel.__call__`` and through fmnbench's short path
(:mod:`fmnbench.core.launch`), interleaved in one process; wall and CPU time.

    python bench/bench_launch.py [--launches 3000] [--repeats 5]
"""

# No "from __future__ import annotations": Taichi reads the annotations as objects.

import argparse
import statistics
import time

import numpy as np

from fmnbench.core import runtime  # (before taichi: its banner stays quiet)
from fmnbench.kernels.types import f64_1d, i32_1d, i64_1d, ti


@ti.kernel
def _touch(a: f64_1d, b: f64_1d, c: f64_1d, d: i64_1d, e: i64_1d, f: i32_1d, g: i32_1d,
           h: i32_1d, i: f64_1d, j: i64_1d, s: ti.f64, k: ti.i32):
    for t in range(a.shape[0]):
        a[t] = b[t] + c[t] * s + d[t] + e[t] + f[t] + g[t] + h[t] + i[t] + j[t] + k


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--launches", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    runtime.ensure_init()
    from taichi.lang import kernel_impl

    fast = kernel_impl.Kernel.__call__  # the short path, installed by ensure_init
    taichi_call = getattr(fast, "__wrapped__", fast)
    f8 = [np.zeros(16) for _ in range(4)]
    i8 = [np.zeros(16, np.int64) for _ in range(3)]
    i4 = [np.zeros(16, np.int32) for _ in range(3)]
    call = (f8[0], f8[1], f8[2], i8[0], i8[1], i4[0], i4[1], i4[2], f8[3], i8[2], 0.5, 3)
    _touch(*call)
    res = {"taichi": [], "fmnbench": []}
    cpu = {"taichi": [], "fmnbench": []}
    for _ in range(args.repeats):
        for name, path in (("taichi", taichi_call), ("fmnbench", fast)):
            kernel_impl.Kernel.__call__ = path
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(args.launches):
                _touch(*call)
            res[name].append((time.perf_counter() - t0) / args.launches)
            cpu[name].append((time.process_time() - c0) / args.launches)
    kernel_impl.Kernel.__call__ = fast
    for name in res:
        print(f"{name:>8}: {statistics.median(res[name]) * 1e6:.1f} us wall, "
              f"{statistics.median(cpu[name]) * 1e6:.1f} us CPU per launch")


if __name__ == "__main__":
    main()
