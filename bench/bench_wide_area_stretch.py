"""Mean hop stretch of the hierarchical routing against flat shortest paths (no failures) for
each exit rule (``domain_metric``: border, hops, centroid), per family, on scenario robots at
step 0 and optionally after some motion steps (the study's snapshots).

    python bench/bench_wide_area_stretch.py [--robots 1000] [--size 50] [--pairs 600]
        [--families FMN,FMN-star,D,G,RGG] [--steps 0,60,120] [--metrics border,hops]
        [--no-direct]

No R3 plans are solved (``protect=False``): without failures the routes do not use them.
Target (issue 23): mean hop stretch <= 1.3 for every family and snapshot.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--size", type=int, default=50)
    ap.add_argument("--pairs", type=int, default=600)
    ap.add_argument("--families", default="FMN,FMN-star,D,G,RGG")
    ap.add_argument("--steps", default="0")
    ap.add_argument("--metrics", default="border,hops,centroid")
    ap.add_argument("--no-direct", action="store_true",
                    help="no delivery straight to a target neighbour (wide_area direct=False)")
    a = ap.parse_args(argv)

    from fmnbench.experiments.wide_area_study import (
        _domains,
        _pairs,
        _positions,
        family_graphs,
        load_wide_area_config,
    )
    from fmnbench.routing.flat import flat_routing
    from fmnbench.routing.hierarchical import wide_area

    steps = [int(s) for s in a.steps.split(",")]
    snaps = ",".join(str(s) for s in steps if s > 0)
    run = load_wide_area_config(None, robots=a.robots, domain_size=a.size, pairs=a.pairs,
                                snapshots=snaps)["run"]
    scen, pts, moved = _positions(run, 0)
    at = {0: pts, **dict(moved)}
    metrics = a.metrics.split(",")
    rows = []
    for step in steps:
        x = at[step]
        tree, dom = _domains(x, scen, run)
        pairs = _pairs(len(x), run, np.random.default_rng(step))
        graphs, _ = family_graphs(x, tree, run, a.families.split(","))
        for fam, g in graphs.items():
            row = [step, fam]
            for m in metrics:
                wa = wide_area(g, dom, F=1, protect=False, domain_metric=m,
                               direct=not a.no_direct)
                st, flat = wa.state(), flat_routing(wa.graph)
                h = np.array([len(st.route(int(s), int(t))[0]) - 1 for s, t in pairs], float)
                f = flat.hops[pairs[:, 0], pairs[:, 1]]
                row.append(f"{np.mean(h / f):.3f}")
            rows.append(row)
    table(rows, ["step", "family"] + [f"{m} stretch" for m in metrics])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
