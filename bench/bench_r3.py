"""R3 on 50-vertex FMN domains: the LP (matrix build + HiGHS solve) for F = 1 (and 2, 3 on the
densest domain), the online reconfiguration after each single link failure against re-solving
the min-MLU optimum from scratch, and optionally a whole ``fmnbench resilience`` run, all from
one run.

    python bench/bench_r3.py [--robots 2000] [--size 50] [--domains 4] [--whole]

The domains: the quad-tree's local domains (maximal boxes of at most ``--size`` robots) of the
FMN of ``--robots`` scenario robots; those holding exactly ``--size`` robots are measured (the
largest ones when none does; at the default 2000 robots several hold 50, while at 1000 the
largest holds 36). Each is augmented with the shortest non-edges to F+1 edge connectivity where
needed (reported). Targets (issue 9): LP <= 1 s for F = 1; reconfiguration <= 1 ms and >= 1000x
faster than re-solving; whole run <= 3 min.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

import fmnbench as fb  # noqa: E402
from fmnbench.core.config import CONFIG_DIR  # noqa: E402
from fmnbench.motion.scenario import load_scenario  # noqa: E402
from fmnbench.routing.domains import augment, induced  # noqa: E402
from fmnbench.routing.r3_plan import edge_connectivity, min_mlu, uniform_demand  # noqa: E402


def protected(sub, F):
    """``sub`` augmented to F+1 edge connectivity where needed, and the links added."""
    if edge_connectivity(sub) >= F + 1:
        return sub, 0
    target, added, _ = augment(sub, F + 1)
    return target, len(added)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robots", type=int, default=2000)
    ap.add_argument("--size", type=int, default=50)
    ap.add_argument("--domains", type=int, default=4, help="domains measured (at most)")
    ap.add_argument("--recompute", type=int, default=10, help="links re-solved per domain")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--whole", action="store_true", help="also time `fmnbench resilience`")
    args = ap.parse_args()
    scen = load_scenario(CONFIG_DIR / "scenario.toml")
    pts = scen.sample_robots(args.robots, np.random.default_rng(args.seed))
    tree = fb.quadtree(pts, extra_points=scen.charges()[0])
    g = fb.fmn(pts, tree=tree)
    members = sorted(fb.local_domains(tree, args.size).members, key=len, reverse=True)
    exact = [m for m in members if len(m) == args.size] or members[:1]
    subs = [induced(g, m) for m in exact[:args.domains]]
    print(f"{args.robots} robots: {len(exact)} domains of {len(exact[0])} robots; measuring "
          f"{len(subs)}")

    # The first fb.r3 with F = 1 compiles the detour max-flow kernel: timed apart, once.
    k4 = fb.Graph.from_edges(np.eye(4, 2), [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    t0 = time.perf_counter()
    fb.r3(k4, uniform_demand(4, 0.2), F=1)
    print(f"JIT compile of the detour kernel (first F = 1 plan, K4): "
          f"{time.perf_counter() - t0:.2f} s, once per process")

    rows, worst = [], {"lp": 0.0, "reconf": 0.0, "ratio": np.inf}
    for di, sub in enumerate(subs):
        d = uniform_demand(sub.n_nodes, 0.2)
        target, added = protected(sub, 1)
        t0 = time.perf_counter()
        plan = fb.r3(target, d, F=1)
        lp = time.perf_counter() - t0
        pairs = [tuple(e) for e in target.edges.tolist()]
        plan.fail(pairs[:1])  # first call pays numpy's one-off dispatch set-up
        reconf = [plan.fail([p]).seconds for p in pairs]
        step = max(1, len(pairs) // args.recompute)
        recomp = [min_mlu(target, d, 1.0, [p])[1] for p in pairs[::step]]
        r_med, c_med = statistics.median(reconf), statistics.median(recomp)
        worst["lp"] = max(worst["lp"], lp)
        worst["reconf"] = max(worst["reconf"], r_med)
        worst["ratio"] = min(worst["ratio"], c_med / r_med)
        rows.append((di, sub.n_nodes, target.n_edges, added, plan.n_variables,
                     f"{plan.build_seconds:.3f}", f"{plan.solve_seconds:.3f}", f"{lp:.3f}",
                     f"{plan.mu:.4f}", f"{r_med * 1e3:.3f}", f"{max(reconf) * 1e3:.3f}",
                     f"{c_med * 1e3:.1f}", f"{c_med / r_med:.0f}x"))
    print("\nF = 1, per domain (reconfiguration over every single-link failure; recompute: "
          "min-MLU LP from scratch)")
    table(rows, ("dom", "robots", "links", "added", "LP vars", "build s", "solve s", "LP s",
                 "mu", "reconf med ms", "reconf max ms", "recompute ms", "ratio"))

    densest = max(subs, key=lambda s: s.n_edges)
    d = uniform_demand(densest.n_nodes, 0.2)
    rowsF = []
    for F in (1, 2, 3):
        target, added = protected(densest, F)
        t0 = time.perf_counter()
        plan = fb.r3(target, d, F=F)
        total = time.perf_counter() - t0
        rowsF.append((F, target.n_edges, added, plan.n_variables, f"{plan.build_seconds:.3f}",
                      f"{plan.solve_seconds:.3f}", f"{total:.3f}", f"{plan.mu:.4f}"))
    print(f"\nF = 1, 2, 3 on the densest domain ({densest.n_nodes} robots, "
          f"{densest.n_edges} links)")
    table(rowsF, ("F", "links", "added", "LP vars", "build s", "solve s", "total s", "mu"))
    print(f"\nworst over the domains, F = 1: LP {worst['lp']:.3f} s (target <= 1 s); "
          f"reconfiguration median {worst['reconf'] * 1e3:.3f} ms (<= 1 ms); "
          f"recompute / reconfiguration {worst['ratio']:.0f}x (>= 1000x)")

    if args.whole:
        from fmnbench.experiments.resilience import run

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            s = run(Path(tmp), progress=False)
            print(f"whole `fmnbench resilience` (robots {s['robots']}, F {s['F']}, "
                  f"families {', '.join(s['families'])}): {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
