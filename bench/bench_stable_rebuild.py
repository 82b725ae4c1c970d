"""Rebuild time of the stable FMN (following cliques, the default, and grid cliques) against
the plain FMN, interleaved in one run; build only (tree + edges), no metrics, so it runs at
N = 1e5 and 1e6.

    python bench/bench_stable_rebuild.py [--n 100000] [--steps 4] [--h 0.25] [--seed 0]
                                         [--cpu-stages]

Motion: uniform points in [-1, 1]^2, each step a drift of 0.01 plus Gaussian noise 0.01 per
robot (as bench/bench_stable_fmn.py). Prints the median seconds per step (wall, and process
CPU time: all threads, less disturbed by a loaded machine) and the ratio to the plain FMN,
and the following rule's median stage timings. Target (issue 21): <= 1.5x.

``--cpu-stages``: the stage timings (and the wall column) in process CPU time instead, by
replacing ``time.perf_counter``, which the FMN's stage timers read, with
``time.process_time`` (less disturbed by a loaded machine; to compare two versions of the
code, run under each, e.g. ``PYTHONPATH=<other checkout>``, alternating).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import fmnbench as fb


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpu-stages", action="store_true")
    args = ap.parse_args()
    if args.cpu_stages:
        time.perf_counter = time.process_time
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    x = rng.uniform(-1, 1, (args.n, 2))
    drift = 0.01 * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    fb.fmn(x[:1000])  # compile
    prev = {"follow": fb.fmn(x), "grid": fb.fmn(x)}
    times = {"plain": [], "follow": [], "grid": []}
    cpu = {k: [] for k in times}
    stages = []
    for _ in range(args.steps):
        x = x + drift + rng.normal(0, 0.01, x.shape)
        t0, c0 = time.perf_counter(), time.process_time()
        fb.fmn(x)
        times["plain"].append(time.perf_counter() - t0)
        cpu["plain"].append(time.process_time() - c0)
        for rule in ("follow", "grid"):
            t0, c0 = time.perf_counter(), time.process_time()
            prev[rule] = fb.fmn(x, previous=prev[rule], hysteresis=args.h, cliques=rule)
            times[rule].append(time.perf_counter() - t0)
            cpu[rule].append(time.process_time() - c0)
        stages.append(prev["follow"].meta["timings"])
    base = statistics.median(times["plain"])
    base_cpu = statistics.median(cpu["plain"])
    print(f"N={args.n}, {args.steps} steps, h={args.h}")
    for rule, t in times.items():
        m, c = statistics.median(t), statistics.median(cpu[rule])
        print(f"  {rule:>6}: {m:.3f} s  ({m / base:.2f}x plain); CPU {c:.3f} s "
              f"({c / base_cpu:.2f}x plain)")
    median = {k: round(statistics.median(s[k] for s in stages), 3) for k in stages[-1]}
    print("  follow stages (median, s):", median)


if __name__ == "__main__":
    main()
