"""Reconfiguration after inter-domain link failures: the incremental border-graph update
(``fmnbench.routing.border_update``) against rebuilding the border graph from scratch
(``border_tables``, the oracle), interleaved, on the routing study's scenario robots.

    python bench/bench_border_update.py [--robots 1000] [--size 50] [--F 1,2]
                                        [--families FMN,FMN-star,D,G,RGG] [--links 400]
                                        [--sets 4]

Per family and F (the routed graph augmented for F, as in ``fmnbench routing``): every
inter-domain link failed alone (up to ``--links`` of them), then ``--sets`` of the study's
failure sets (F links of every adjacent domain pair and of every R3 domain). Each update is
checked equal to the from-scratch tables. Times: wall and process CPU (user + sys) of the
whole update, serially (the border graph, then every exit table that changed); the critical
path where the domains update their own tables in parallel (border graph + the slowest
domain) beside it. Target (issue 23): <= 1 ms.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

import fmnbench as fb  # noqa: E402


def _timed(fn, *args):
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0, time.process_time() - c0


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for p, q in ((a.exits, b.exits), (a.choice, b.choice),
                                                 (a.cost, b.cost)) for x, y in zip(p, q))


def _stats(v) -> str:
    v = np.asarray(v) * 1e3
    return (f"{np.median(v):.3f} / {np.percentile(v, 90):.3f} / {v.max():.3f} "
            f"({(v <= 1.0).mean():.0%})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--size", type=int, default=50)
    ap.add_argument("--F", default="1,2")
    ap.add_argument("--families", default="FMN,FMN-star,D,G,RGG")
    ap.add_argument("--links", type=int, default=400)
    ap.add_argument("--sets", type=int, default=4)
    a = ap.parse_args(argv)

    from fmnbench.core.seeds import rng
    from fmnbench.experiments.wide_area_study import (
        _domains,
        draw_failures,
        family_graphs,
        load_wide_area_config,
    )
    from fmnbench.motion.scenario import load_scenario
    from fmnbench.routing.border_tables import border_tables
    from fmnbench.routing.border_update import border_base

    run = load_wide_area_config(robots=a.robots, domain_size=a.size)["run"]
    scen = load_scenario(run["scenario"])
    pts = scen.sample_robots(a.robots, rng(run["seed"], "wide_area", 0))
    tree, dom = _domains(pts, scen, run)
    fams = a.families.split(",")
    graphs, _ = family_graphs(pts, tree, run, fams)
    rows, bad = [], 0
    for fam in fams:
        for F in (int(f) for f in a.F.split(",")):
            wa = fb.wide_area(graphs[fam], dom, F=F, protect=False)  # exits need no R3 plan
            base, built_s, _ = _timed(border_base, wa)
            gen = np.random.default_rng(0)
            links = wa.cross[:a.links]
            cases = [np.array([k]) for k in links.tolist()]
            cases += [np.intersect1d(wa.link_indices(draw_failures(wa, F, gen)), wa.cross)
                      for _ in range(a.sets)]
            inc, cpu, crit, scr, scr_cpu = [], [], [], [], []
            for idx in cases:  # interleaved: incremental, then from scratch, per case
                t_inc, w, c = _timed(base.tables, idx)
                t_scr, ws, cs = _timed(border_tables, wa, np.setdiff1d(wa.cross, idx),
                                       np.ones(len(wa), bool))
                bad += not _same(t_inc, t_scr)
                inc.append(w)
                cpu.append(c)
                crit.append(t_inc.border_seconds + t_inc.local_seconds.max())
                scr.append(ws)
                scr_cpu.append(cs)
            n = len(links)
            for what, sl in (("one link", slice(0, n)), (f"set ({cases[-1].size} links)",
                                                         slice(n, None))):
                if not len(inc[sl]):
                    continue
                rows.append((fam, F, what, len(inc[sl]), _stats(inc[sl]), _stats(cpu[sl]),
                             _stats(crit[sl]), _stats(scr[sl]), _stats(scr_cpu[sl]),
                             f"{built_s * 1e3:.1f}"))
    print(f"{a.robots} scenario robots, domains of <= {a.size}; ms: median / p90 / max "
          "(share <= 1 ms)")
    table(rows, ["family", "F", "failures", "n", "incremental wall", "incremental CPU",
                 "critical path (wall)", "from scratch wall", "from scratch CPU",
                 "base built (ms)"])
    print("every update equal to the from-scratch tables" if not bad
          else f"{bad} updates DIFFER from the from-scratch tables")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
