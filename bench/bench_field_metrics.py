"""Wall times of the topology-control field's measures on the Delaunay and Gabriel graphs of
uniform points, with scipy's Delaunay on the same points as the yardstick (one run each, after
a warm-up call on 2000 points that compiles the range kernels).

    python bench/bench_field_metrics.py [--sizes 1e4,1e5,1e6] [--graphs delaunay,gabriel]
                                        [--stretch-sources 8]

Per size and graph: physical degree, sender and receiver interference, power cost, crossings
and the length stretch against the graph itself restricted to the RGG connectivity-scale
radius from ``--stretch-sources`` sampled sources (the stretch's cost is its 2 x sources
Dijkstra runs; the reference is built outside the timing).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402


def _timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    fn(*args, **kwargs)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1e4,1e5,1e6")
    ap.add_argument("--graphs", default="delaunay,gabriel")
    ap.add_argument("--stretch-sources", type=int, default=8)
    args = ap.parse_args(argv)
    from scipy.spatial import Delaunay

    import fmnbench as fb

    warm = fb.delaunay(np.random.default_rng(1).uniform(-1, 1, (2000, 2)))
    for f in (fb.physical_degree, fb.interference, fb.crossings):
        f(warm)
    fb.interference(warm, "receiver")
    rows = []
    for n in (int(float(s)) for s in args.sizes.split(",")):
        pts = np.random.default_rng(0).uniform(-1, 1, (n, 2))
        t_scipy = _timed(Delaunay, pts)
        for name in args.graphs.split(","):
            g = getattr(fb, name)(pts)
            r = 2.0 * np.sqrt(np.log(n) / n)
            ref = fb.restrict(g, r)
            times = {
                "physical_degree": _timed(fb.physical_degree, g),
                "sender": _timed(fb.interference, g, "sender"),
                "receiver": _timed(fb.interference, g, "receiver"),
                "power_cost": _timed(fb.power_cost, g),
                "crossings": _timed(fb.crossings, g),
                "stretch": _timed(fb.stretch, ref, ref, sources=args.stretch_sources),
            }
            rows.append([n, name, g.n_edges, f"{t_scipy:.3f}"]
                        + [f"{t:.3f}" for t in times.values()])
            print(f"N={n} {name}: " + ", ".join(f"{k} {v:.3f} s" for k, v in times.items()),
                  flush=True)
    table(rows, ["N", "graph", "edges", "scipy_delaunay_s", "physical_degree_s", "sender_s",
                 "receiver_s", "power_cost_s", "crossings_s",
                 f"stretch_{args.stretch_sources}src_s"])


if __name__ == "__main__":
    main()
