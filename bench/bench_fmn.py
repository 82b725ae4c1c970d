"""FMN construction (tree + edges) vs scipy Delaunay + Gabriel, side by side in one run.

    python bench/bench_fmn.py [--sizes 1e4,1e5,1e6] [--repeats 3] [--threads 2]

Reports the first (cold: includes Taichi JIT compilation) call separately from the warm
median, and the warm ratio Delaunay+Gabriel / FMN for each N.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import median_time, table, timed  # noqa: E402

import fmnbench as fb  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="1e4,1e5,1e6")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    fb.configure(threads=args.threads)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))

    _, cold = timed(fb.fmn, rng.uniform(-1, 1, (1000, 2)))
    print(f"cold first call (Taichi JIT compile + run, N=1000): {cold:.2f} s")
    rows = []
    for n in sizes:
        pts = rng.uniform(-1, 1, (n, 2))
        g = fb.fmn(pts)
        t_fmn = median_time(fb.fmn, args.repeats, pts)
        t_tree = median_time(fb.quadtree, args.repeats, pts)
        reps = 1 if n >= 10**6 else args.repeats
        t_del = median_time(fb.delaunay, reps, pts)
        t_gab = median_time(fb.gabriel, reps, pts)  # includes its own triangulation
        rows.append((n, g.n_edges, f"{t_tree:.3f}", f"{t_fmn:.3f}", f"{t_del:.3f}",
                     f"{t_gab:.3f}", f"{t_gab / t_fmn:.1f}x"))
    table(rows, ["N", "FMN edges", "tree s", "FMN s", "Delaunay s", "Delaunay+Gabriel s",
                 "ratio"])


if __name__ == "__main__":
    main()
