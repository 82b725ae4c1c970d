"""Sticky adjacency of the following stable FMN: the kernel path
(``fmn_sticky.keep_sticky_adjacent``) against the previous one
(``fmn_parts.keep_previous_adjacent``, the tests' oracle), interleaved in one process on
the inputs of one rebuild of bench/bench_stable_rebuild.py's motion; checks both give the
same edges. Prints medians, wall and process CPU (all threads).

    python bench/bench_follow_sticky.py [--n 100000] [--repeats 9] [--h 0.25] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import fmnbench as fb
from fmnbench.graphs import fmn_sticky
from fmnbench.graphs.fmn_parts import keep_previous_adjacent


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    x = rng.uniform(-1, 1, (args.n, 2))
    drift = 0.01 * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    prev = fb.fmn(x)
    for _ in range(2):
        x = x + drift + rng.normal(0, 0.01, x.shape)
        prev = fb.fmn(x, previous=prev, hysteresis=args.h)
    seen = {}
    kernel_path = fmn_sticky.keep_sticky_adjacent

    def capture(adjacent, pairs, n_groups, work, h, old_groups):
        seen.update(adjacent=adjacent.copy(), pairs=pairs, g=n_groups, work=work,
                    old_groups=old_groups)
        kernel_path(adjacent, pairs, n_groups, work, h, old_groups)

    fmn_sticky.keep_sticky_adjacent = capture
    x = x + drift + rng.normal(0, 0.01, x.shape)
    fb.fmn(x, previous=prev, hysteresis=args.h)
    fmn_sticky.keep_sticky_adjacent = kernel_path
    s = seen
    runs = {"previous (fmn_parts)": [], "kernel (fmn_sticky)": []}
    for _ in range(args.repeats):
        for name in runs:
            adjacent = s["adjacent"].copy()
            t0, c0 = time.perf_counter(), time.process_time()
            if name.startswith("previous"):
                keep_previous_adjacent(adjacent, s["pairs"], s["g"], None, None, s["work"],
                                       args.h, s["old_groups"])
            else:
                kernel_path(adjacent, s["pairs"], s["g"], s["work"], args.h, s["old_groups"])
            runs[name].append((time.perf_counter() - t0, time.process_time() - c0, adjacent))
    a, b = (r[-1][2] for r in runs.values())
    if not np.array_equal(a, b):
        raise SystemExit("Error: the two paths gave different edges")
    print(f"N={args.n}: {len(s['old_groups'][0])} previous adjacent edges, "
          f"{len(s['pairs'])} clique pairs; same edges")
    for name, r in runs.items():
        print(f"  {name:>22}: {1000 * statistics.median(t[0] for t in r):.2f} ms, "
              f"CPU {1000 * statistics.median(t[1] for t in r):.2f} ms")


if __name__ == "__main__":
    main()
