"""R3 on a 50-vertex FMN domain: LP (matrix build + HiGHS solve) for F = 1, 2, 3, the online
reconfiguration after one link failure vs re-solving the optimum, and optionally a whole
``fmnbench resilience`` run, all from one run.

    python bench/bench_r3.py [--robots 1000] [--size 50] [--whole]

The domain: the FMN of ``--robots`` scenario robots, induced on the tree box (a maximal box of
at most ``--size`` robots) holding the most robots; augmented with the shortest non-edges to
F+1 edge connectivity where needed (reported). Targets (issue 9): LP <= 1 s for F = 1;
reconfiguration <= 1 ms and >= 1000x faster than re-solving; whole run <= 3 min.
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
from fmnbench.config import CONFIG_DIR  # noqa: E402
from fmnbench.domains import augment, induced  # noqa: E402
from fmnbench.r3 import edge_connectivity, min_mlu, uniform_demand  # noqa: E402
from fmnbench.scenario import load_scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--size", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--whole", action="store_true", help="also time `fmnbench resilience`")
    args = ap.parse_args()
    scen = load_scenario(CONFIG_DIR / "scenario.toml")
    pts = scen.sample_robots(args.robots, np.random.default_rng(args.seed))
    tree = fb.quadtree(pts, extra_points=scen.charges()[0])
    g = fb.fmn(pts, tree=tree)
    dom = fb.local_domains(tree, args.size)
    sub = induced(g, max(dom.members, key=len))
    lam = edge_connectivity(sub)
    print(f"domain: {sub.n_nodes} robots, {sub.n_edges} links, edge connectivity {lam}")
    d = uniform_demand(sub.n_nodes, 0.2)
    rows = []
    for F in (1, 2, 3):
        target, note = sub, ""
        if lam < F + 1:
            target, added, _ = augment(sub, F + 1)
            note = f"+{len(added)} links to reach λ = {F + 1}"
        t0 = time.perf_counter()
        plan = fb.r3(target, d, F=F)
        total = time.perf_counter() - t0
        rows.append((F, target.n_edges, plan.n_variables, f"{plan.build_seconds:.3f}",
                     f"{plan.solve_seconds:.3f}", f"{total:.3f}", f"{plan.mu:.4f}", note))
        if F == 1:
            plan1, target1 = plan, target
    table(rows, ("F", "links", "LP vars", "build s", "solve s", "total s", "mu", "note"))

    pairs = [tuple(e) for e in target1.edges.tolist()]
    reconf = [plan1.fail([p]).seconds for p in pairs]
    recomp = [min_mlu(target1, d, 1.0, [p])[1] for p in pairs[:: max(1, len(pairs) // 20)]]
    r_med, c_med = statistics.median(reconf), statistics.median(recomp)
    print(f"reconfiguration after one link failure: median {r_med * 1e3:.3f} ms, max "
          f"{max(reconf) * 1e3:.3f} ms over {len(reconf)} links")
    print(f"re-solving the min-MLU optimum: median {c_med * 1e3:.1f} ms over {len(recomp)} "
          f"links; ratio {c_med / r_med:.0f}x")

    if args.whole:
        from fmnbench.experiments.resilience import run

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            s = run(Path(tmp), progress=False)
            print(f"whole `fmnbench resilience` (robots {s['robots']}, F {s['F']}, "
                  f"families {', '.join(s['families'])}): {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
