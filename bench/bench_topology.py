"""Topology-control families at large N beside scipy's Delaunay on the same points.

    python bench/bench_topology.py [--n 1e6] [--degree 20] [--seed 0] [--threads 2]

For each family: one call timed, interleaved with one ``scipy.spatial.Delaunay`` of the same
points just before it, and the ratio family / Delaunay (the acceptance bound is 2). Families
with a radio range use ``r = sqrt(degree / (π N))`` on the unit square (mean UDG degree about
``degree``); the others run without one (``r = None``). A warm-up at N = 2000 compiles the Taichi
kernels first (reported as the cold time).

``--stretch-sources m`` (default 8) adds the row ``stretch(m src)``: the length stretch of the
Gabriel graph restricted to ``r`` against ``UDG(r)`` from ``m`` sampled sources (as ``fmnbench
scale``'s stretch stage; both graphs built outside the timing). ``--only stretch`` runs it
alone.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table, timed  # noqa: E402

import fmnbench as fb  # noqa: E402


def families(r):
    return [
        ("emst", lambda p: fb.emst(p)),
        ("emst(r)", lambda p: fb.emst(p, r)),
        ("rng", lambda p: fb.rng(p)),
        ("beta_skeleton(1.5)", lambda p: fb.beta_skeleton(p, 1.5)),
        ("xtc", lambda p: fb.xtc(p)),
        ("xtc(r)", lambda p: fb.xtc(p, r)),
        ("lmst(r)", lambda p: fb.lmst(p, r)),
        ("lmst(r, intersection)", lambda p: fb.lmst(p, r, "intersection")),
        ("yao6", lambda p: fb.yao(p, 6)),
        ("yao6(r)", lambda p: fb.yao(p, 6, r)),
        ("theta6", lambda p: fb.theta(p, 6)),
        ("cbtc(2π/3, r)", lambda p: fb.cbtc(p, r)),
        ("cbtc(2π/3, r)+shrink", lambda p: fb.cbtc(p, r, shrink_back=True)),
        ("knn6", lambda p: fb.knn(p, 6)),
        ("knn6 mutual", lambda p: fb.knn(p, 6, mutual=True)),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", default="1e6")
    ap.add_argument("--degree", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--only", default=None, help="comma-separated family labels to run")
    ap.add_argument("--stretch-sources", type=int, default=8)
    args = ap.parse_args()
    fb.configure(threads=args.threads)
    from scipy.spatial import Delaunay

    n = int(float(args.n))
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    pts = rng.random((n, 2))
    r = math.sqrt(args.degree / (math.pi * n))
    small = rng.random((2000, 2))
    chosen = families(r)
    if args.only:
        keep = set(args.only.split(","))
        chosen = [f for f in chosen if f[0] in keep]
    cold = sum(timed(f, small)[1] for _, f in families(math.sqrt(args.degree / (math.pi * 2000))))
    print(f"N = {n}, r = {r:.3g} (mean UDG degree ~{args.degree:g}); warm-up of all families "
          f"at N = 2000 (Taichi compile included): {cold:.2f} s")
    rows = []
    for label, f in chosen:
        _, t_del = timed(Delaunay, pts)
        g, t_fam = timed(f, pts)
        rows.append((label, g.n_edges, f"{t_del:.2f}", f"{t_fam:.2f}", f"{t_fam / t_del:.2f}"))
        print(*rows[-1], flush=True)
    if args.only is None or "stretch" in args.only.split(","):
        m = args.stretch_sources
        udg, g = fb.rgg(pts, r), fb.restrict(fb.gabriel(pts), r)
        fb.stretch(fb.restrict(fb.gabriel(small), 0.05), fb.rgg(small, 0.05), sources=m)
        _, t_del = timed(Delaunay, pts)
        _, t_st = timed(fb.stretch, g, udg, sources=m, seed=args.seed)
        rows.append((f"stretch({m} src)", g.n_edges, f"{t_del:.2f}", f"{t_st:.2f}",
                     f"{t_st / t_del:.2f}"))
        print(*rows[-1], flush=True)
    print()
    table(rows, ("family", "edges", "Delaunay s", "family s", "ratio"))


if __name__ == "__main__":
    main()
