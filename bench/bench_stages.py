"""Per-stage wall times of tree, FMM and FMN against N (uniform points), for finding where
the growth from 1e5 to 1e7 comes from; also the peak RSS after each N.

Points: uniform in [-1, 1]^2 (numpy.random.default_rng(SeedSequence(seed))); the FMM's sources
are the points themselves with charges +-1 (potential and gradient at the sources); the tree
holds only the points. One warm-up call at N = 2000 first (compile / offline-cache load, printed
apart), then --repeat calls per N; the medians are printed. Tree stages: keys, sort, split,
order, adjacency (QuadTree.timings); FMM stages: FMMResult.timings; FMN stages: the graph's
meta["timings"] (fmnbench.graphs.fmn_rules, not owned by this script's author, timed only).

    python bench/bench_stages.py [--n 1e5,1e6,1e7] [--eps 0.5e-6] [--repeat 1]
"""

import argparse
import resource
import time

import numpy as np


def peak_rss_gb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2


def one(n, eps, rng):
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.multipole.driver import fmm
    from fmnbench.tree.build import quadtree

    pts = rng.uniform(-1.0, 1.0, (n, 2))
    q = rng.choice([-1.0, 1.0], n)
    out = {}
    t0 = time.perf_counter()
    tree = quadtree(pts, eps=eps)
    out["tree"] = time.perf_counter() - t0
    out.update({f"tree.{k}": v for k, v in tree.timings.items() if k != "total"})
    t0 = time.perf_counter()
    res = fmm(pts, q, eps=eps, tree=tree, return_timings=True)
    out["fmm"] = time.perf_counter() - t0
    out.update({f"fmm.{k}": float(v) for k, v in res.timings.items()})
    del res
    t0 = time.perf_counter()
    g = fmn(pts, tree=tree)
    out["fmn"] = time.perf_counter() - t0
    out.update({f"fmn.{k}": float(v) for k, v in g.meta["timings"].items() if k != "tree"})
    out["edges"] = g.n_edges
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="1e5,1e6")
    ap.add_argument("--eps", type=float, default=0.5e-6)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    ns = [int(float(s)) for s in args.n.split(",")]
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    t0 = time.perf_counter()
    one(2000, args.eps, rng)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    one(2000, args.eps, rng)
    print(f"warm-up N=2000: first {first:.2f} s (compile/cache load), warm "
          f"{time.perf_counter() - t0:.3f} s")
    cols, rows = [], []
    for n in ns:
        runs = [one(n, args.eps, rng) for _ in range(args.repeat)]
        med = {k: float(np.median([r[k] for r in runs])) for k in runs[0]}
        med["tree+fmn"] = med["tree"] + med["fmn"]
        med["peak_rss_gb"] = peak_rss_gb()
        rows.append((n, med))
        cols += [k for k in med if k not in cols]
    print(f"{'stage':<22}" + "".join(f"{n:>12.0e}" for n, _ in rows)
          + ("   slope" if len(rows) > 1 else ""))
    for k in cols:
        vals = [m.get(k, float("nan")) for _, m in rows]
        line = f"{k:<22}" + "".join(f"{v:>12.4g}" for v in vals)
        if len(rows) > 1 and k not in ("peak_rss_gb",) and min(vals) > 0:
            s = np.polyfit(np.log([n for n, _ in rows]), np.log(vals), 1)[0]
            line += f"{s:>8.2f}"
        print(line)


if __name__ == "__main__":
    main()
