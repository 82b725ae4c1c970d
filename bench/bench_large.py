"""Scaling to N = 1e7: tree + FMN and the FMM (eps 0.5e-6) at 1e5, 1e6, 1e7 uniform points.

    python bench/bench_large.py [--sizes 1e5,1e6,1e7] [--repeats 2] [--threads N]

For each N: the first call (Taichi JIT or cache load at the smallest N) is dropped, then the
warm median of ``--repeats`` (default 3) calls of ``fb.quadtree(x)`` + ``fb.fmn(x, tree=...)``
(eps 0.5e-3, the FMN's defaults) and of ``fb.fmm(x, q, eps=0.5e-6)`` (its own tree), with
their stage timings and every run's time (at 1e7 the first warm runs are slower: the process's
heap is still growing, see ``fmnbench.core.runtime.keep_freed_memory``); then the log-log slopes
over the sizes (least squares on the medians) and the peak RSS of the process. Targets
(issue 13): at 1e7, tree + FMN <= 4 s, FMM <= 7 s, slopes <= 1.05, peak RSS <= 8 GB.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6,1e7")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    import fmnbench as fb

    fb.configure(threads=args.threads)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    warm = rng.uniform(-1, 1, (2000, 2))
    t = time.perf_counter()
    fb.fmn(warm)
    fb.fmm(warm, np.ones(len(warm)))
    print(f"first calls (JIT or kernel cache, N=2000): {time.perf_counter() - t:.2f} s")

    rows, net_t, fmm_t = [], [], []
    for n in sizes:
        x = rng.uniform(-1, 1, (n, 2))
        q = rng.normal(size=n)
        nets, fmms = [], []
        for _ in range(args.repeats + 1):  # the first of each size is not counted
            t0 = time.perf_counter()
            tree = fb.quadtree(x)
            t1 = time.perf_counter()
            g = fb.fmn(x, tree=tree)
            t2 = time.perf_counter()
            nets.append((t2 - t0, t1 - t0, t2 - t1, tree.timings, g.meta["timings"], g.n_edges))
            del g, tree
            t0 = time.perf_counter()
            res = fb.fmm(x, q, eps=0.5e-6, return_timings=True)
            fmms.append((time.perf_counter() - t0, res.timings))
            del res
        nets, fmms = nets[1:], fmms[1:]
        mid = sorted(range(len(nets)), key=lambda i: nets[i][0])[len(nets) // 2]
        tot, tt, ft, tstages, fstages, m = nets[mid]
        fmid = sorted(range(len(fmms)), key=lambda i: fmms[i][0])[len(fmms) // 2]
        net_t.append(statistics.median(v[0] for v in nets))
        fmm_t.append(statistics.median(v[0] for v in fmms))
        rows.append((f"{n:.0e}", f"{net_t[-1]:.3f}", f"{tt:.3f}", f"{ft:.3f}", f"{m}",
                     f"{fmm_t[-1]:.3f}"))
        print(f"N={n:.0e}: runs (s): tree+FMN {[round(v[0], 3) for v in nets]}, "
              f"FMM {[round(v[0], 3) for v in fmms]}")
        print(f"          tree stages {_fmt(tstages)}")
        print(f"          FMN stages  {_fmt(fstages, skip=('tree', 'edges'))}")
        print(f"          FMM stages  {_fmt(fmms[fmid][1], skip=('total',))}", flush=True)
    print()
    table(rows, ["N", "tree+FMN s", "tree s", "FMN s", "edges", "FMM s"])
    if len(sizes) > 1:
        ln = np.log(sizes)
        s_net = float(np.polyfit(ln, np.log(net_t), 1)[0])
        s_fmm = float(np.polyfit(ln, np.log(fmm_t), 1)[0])
        print(f"log-log slopes {sizes[0]:.0e}..{sizes[-1]:.0e}: tree+FMN {s_net:.3f}, "
              f"FMM {s_fmm:.3f} (target <= 1.05)")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    print(f"peak RSS (whole process): {rss:.2f} GB (target <= 8 GB)")
    if sizes[-1] >= 10**7:
        print(f"at N={sizes[-1]:.0e}: tree+FMN {net_t[-1]:.2f} s (target <= 4 s), "
              f"FMM {fmm_t[-1]:.2f} s (target <= 7 s)")


def _fmt(d, skip=("total",)):
    return ", ".join(f"{k} {v:.3f}" for k, v in d.items() if k not in skip)


if __name__ == "__main__":
    main()
