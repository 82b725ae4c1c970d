"""FMN construction (tree + edges) vs scipy Delaunay + Gabriel and the fastest peer, side by
side in one run.

    python bench/bench_fmn.py [--sizes 1e4,1e5,1e6] [--repeats 3] [--threads 2] [--cgal-max N]

Reports the first (cold: includes Taichi JIT compilation) call separately from the warm
median, and the warm ratio Delaunay+Gabriel / FMN for each N; beside Qhull the peers of
:mod:`fmnbench.graphs.peer_delaunay`: Qhull + the Gabriel kernel, Triangle and Triangle +
the kernel (``pip install 'fmnbench[peers]'``), CGAL up to ``--cgal-max`` points (its Python
bindings take one object per point); the fastest Delaunay + Gabriel against tree + FMN (target
>= 5x at 1e6); then, at the largest N, the FMN
on 50 far-apart clusters (several components under the paper's rules, so the bridge rule does
real work) beside the uniform FMN, and the clique variants' cost at min(N, 1e5).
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
    ap.add_argument("--cgal-max", type=int, default=100_000)
    args = ap.parse_args()
    from fmnbench.graphs import peer_delaunay as peers

    engines = peers.available_engines()
    print(f"Delaunay engines here: {', '.join(engines)}")
    peers.gabriel_by(np.random.default_rng(1).random((1000, 2)), "qhull")  # kernel compile
    fb.configure(threads=args.threads)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))

    _, cold = timed(fb.fmn, rng.uniform(-1, 1, (1000, 2)))
    print(f"cold first call (Taichi JIT compile + run, N=1000): {cold:.2f} s")
    rows, peer_rows = [], []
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
        dl = {"qhull": t_del}
        gb = {"qhull": t_gab, "qhull+kernel": median_time(peers.gabriel_by, reps, pts, "qhull")}
        for e in engines[1:]:
            if e == "cgal" and n > args.cgal_max:
                continue
            dl[e] = median_time(peers.delaunay_by, reps, pts, e)
            gb[f"{e}+kernel"] = median_time(peers.gabriel_by, reps, pts, e)
        bd, bg = min(dl, key=dl.get), min(gb, key=gb.get)
        peer_rows.append((n, " ".join(f"{k} {v:.3f}" for k, v in dl.items()),
                          " ".join(f"{k} {v:.3f}" for k, v in gb.items()),
                          f"{bd} {dl[bd]:.3f}", f"{bg} {gb[bg]:.3f}",
                          f"{gb[bg] / t_fmn:.1f}x"))
    table(rows, ["N", "FMN edges", "tree s", "FMN s", "Delaunay s", "Delaunay+Gabriel s",
                 "ratio"])
    print("\nfastest peers (s; FMN s above is tree + FMN):")
    table(peer_rows, ["N", "Delaunay", "Delaunay + Gabriel", "fastest D", "fastest D + G",
                      "fastest D + G / FMN"])

    n = sizes[-1]
    uni, clu = rng.uniform(-1, 1, (n, 2)), clustered(rng, n)
    t_uni = median_time(fb.fmn, args.repeats, uni)
    g = fb.fmn(clu)
    t_clu = median_time(fb.fmn, args.repeats, clu)
    print(f"\nclustered FMN (N={n}, 50 clusters, {g.meta['components_paper']} components under "
          f"the paper's rules, bridge {g.meta['timings']['bridge']:.3f} s): {t_clu:.3f} s; "
          f"uniform FMN: {t_uni:.3f} s; ratio {t_clu / t_uni:.2f}x")

    m = min(n, 10**5)
    pts = rng.uniform(-1, 1, (m, 2))
    tree = fb.quadtree(pts)
    rows = []
    for clique in ("full", "star", "mst", "gabriel"):
        g = fb.fmn(pts, tree=tree, clique=clique)
        rows.append((clique, g.n_edges,
                     f"{median_time(fb.fmn, args.repeats, pts, tree=tree, clique=clique):.3f}"))
    print(f"\nclique variants, N={m}, tree given:")
    table(rows, ["clique", "edges", "FMN s"])


def clustered(rng, n, k=50):
    """``n`` points uniform in ``k`` discs of radius 0.05 on a 10 x 5 grid in [-0.9, 0.9]^2."""
    grid = np.stack(np.meshgrid(np.linspace(-0.9, 0.9, 10), np.linspace(-0.9, 0.9, 5)), -1)
    centres = grid.reshape(-1, 2)[:k]
    r = 0.05 * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(0, 2 * np.pi, n)
    return centres[rng.integers(0, k, n)] + np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


if __name__ == "__main__":
    main()
