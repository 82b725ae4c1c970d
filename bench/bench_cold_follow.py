"""The first following stable FMN rebuild in a fresh process (its kernels' preparation
included), N = 2000: run it fresh, with ``FMNBENCH_OFFLINE_CACHE=0`` for a cold kernel
cache, and against another checkout with bench/with_checkout.py.

    python bench/bench_cold_follow.py [--n 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fmnbench as fb


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000)
    args = ap.parse_args()
    x = np.random.default_rng(0).uniform(-1, 1, (args.n, 2))
    previous = fb.fmn(x)
    t, c = time.perf_counter(), time.process_time()
    fb.fmn(x + 0.001, previous=previous, hysteresis=0.25)
    print(f"first follow rebuild: {time.perf_counter() - t:.3f} s, "
          f"CPU {time.process_time() - c:.3f} s")


if __name__ == "__main__":
    main()
