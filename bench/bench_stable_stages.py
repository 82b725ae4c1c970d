"""Stage timings of the following stable FMN's rebuild against the plain FMN, in process CPU
time (all threads; a loaded machine disturbs it less than wall time), on the motion of
bench/bench_stable_rebuild.py (drift 0.01 plus Gaussian noise 0.01 per robot and step).

    python bench/bench_stable_stages.py [--n 100000] [--steps 4] [--h 0.25] [--seed 0]

For the stage times the process's ``time.perf_counter`` (which the FMN's stage timers read)
is replaced by ``time.process_time``, so each stage is the CPU time it took. To compare two
versions of the code, run this script under each (e.g. ``PYTHONPATH=<other checkout>``),
alternating, and compare the medians.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    time.perf_counter = time.process_time  # the stage timers read CPU time from here on
    import fmnbench as fb

    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    x = rng.uniform(-1, 1, (args.n, 2))
    drift = 0.01 * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    fb.fmn(x[:1000])  # compile
    prev = fb.fmn(x)
    plain, follow, total = [], [], {"plain": [], "follow": []}
    for _ in range(args.steps):
        x = x + drift + rng.normal(0, 0.01, x.shape)
        c0 = time.process_time()
        g = fb.fmn(x)
        total["plain"].append(time.process_time() - c0)
        plain.append(g.meta["timings"])
        c0 = time.process_time()
        prev = fb.fmn(x, previous=prev, hysteresis=args.h)
        total["follow"].append(time.process_time() - c0)
        follow.append(prev.meta["timings"])
    base = statistics.median(total["plain"])
    print(f"N={args.n}, {args.steps} steps, h={args.h} (CPU seconds, medians)")
    for name, runs in (("plain", plain), ("follow", follow)):
        m = statistics.median(total[name])
        stages = {k: round(statistics.median(s[k] for s in runs), 4) for k in runs[-1]}
        print(f"  {name:>6}: {m:.4f} s ({m / base:.2f}x plain)  {stages}")


if __name__ == "__main__":
    main()
