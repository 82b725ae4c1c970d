"""The stable FMN (``fmn(previous=..., hysteresis=h)``) beside the plain FMN, in one run.

    python bench/bench_stable_fmn.py [--n 2000] [--steps 40] [--h 0.25] [--k K]
                                     [--drift 0.01] [--noise 0.01] [--seed 0]

Synthetic motion: uniform points in [-1, 1]^2, each step a common drift plus Gaussian noise
per robot; both FMNs are rebuilt every step on a fresh tree of the moved points. Prints, per
family, the mean per-step edge survival (share of the previous step's edges still present),
the mean hop efficiency per edge, and the median build time (tree + FMN), with the ratios.
``--k`` is the stable FMN's split hysteresis (default: :func:`fmnbench.fmn`'s).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

import fmnbench as fb  # noqa: E402
from fmnbench.metrics import path_efficiency as metrics  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--k", type=int, default=None, help="split hysteresis (default: fmn's)")
    ap.add_argument("--drift", type=float, default=0.01)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    x = rng.uniform(-1, 1, (args.n, 2))
    drift = args.drift * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    fb.fmn(x)  # compile
    kw = {} if args.k is None else {"split_hysteresis": args.k}
    name = f"FMN(h={args.h:g})" if args.k is None else f"FMN(h={args.h:g}, k={args.k})"
    fams = {"FMN": lambda p, prev: fb.fmn(p),
            name: lambda p, prev: fb.fmn(p, previous=prev, hysteresis=args.h, **kw)}
    stats = {f: {"survival": [], "eff": [], "time": [], "edges": []} for f in fams}
    prev = dict.fromkeys(fams)
    for _ in range(args.steps + 1):
        for f, build in fams.items():
            t0 = time.perf_counter()
            g = build(x, prev[f])
            stats[f]["time"].append(time.perf_counter() - t0)
            stats[f]["eff"].append(metrics.efficiency_per_edge(g, "hop"))
            stats[f]["edges"].append(g.n_edges)
            if prev[f] is not None:
                old = prev[f].edge_set()
                stats[f]["survival"].append(len(old & g.edge_set()) / len(old))
            prev[f] = g
        x = x + drift + rng.normal(0, args.noise, x.shape)
    rows = []
    base = stats["FMN"]
    for f, s in stats.items():
        surv, eff = np.mean(s["survival"]), np.mean(s["eff"])
        t = statistics.median(s["time"][1:])
        rows.append((f, f"{np.mean(s['edges']):.0f}", f"{surv:.3f}", f"{eff:.3e}",
                     f"{eff / np.mean(base['eff']):.3f}", f"{t * 1e3:.1f}",
                     f"{t / statistics.median(base['time'][1:]):.2f}x"))
    print(f"N={args.n}, {args.steps} steps, drift {args.drift}, noise {args.noise}")
    table(rows, ["family", "edges", "survival", "hop eff/edge", "eff vs FMN", "build ms",
                 "cost vs FMN"])


if __name__ == "__main__":
    main()
