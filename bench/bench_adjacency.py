"""The tree's leaf adjacency from colleague rows (``fmnbench.tree.build._adjacency``) against
the walk from the root for every leaf (``_adjacency_walk``, the previous build), interleaved in
one run.

    python bench/bench_adjacency.py [--repeats 7] [--cases scenario1e5,uniform1e6,...]

Cases: ``scenario1e5`` (the shipped scenario's robots with its charges as extra points, eps
0.5e-3), ``uniform1e6``, ``uniform1e7`` (uniform in [-1, 1]^2, ``quadtree(x)``),
``clustered1e6`` (20 Gaussian clusters). Prints per case the medians over the repeats of the
adjacency alone (on the built tree's arrays) and of the whole ``quadtree`` with either
adjacency, and checks both give the same CSR.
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


def _case(name):
    from fmnbench.motion.scenario import load_scenario, scenario_robots

    rng = np.random.default_rng(0)
    if name == "scenario1e5":
        sc = load_scenario()
        return scenario_robots(sc, 0, 100000), dict(eps=0.5e-3, extra_points=sc.charges_xy)
    if name.startswith("uniform"):
        return rng.uniform(-1, 1, (int(float(name[7:])), 2)), {}
    if name.startswith("clustered"):
        n = int(float(name[9:]))
        centres = rng.uniform(-1, 1, (20, 2))
        x = centres[rng.integers(0, 20, n)] + rng.normal(0, 0.02, (n, 2))
        return x, {}
    raise ValueError(name)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--cases", default="scenario1e5,uniform1e6,clustered1e6,uniform1e7")
    args = ap.parse_args(argv)
    import fmnbench.tree.build as T
    from fmnbench.kernels import tree as K

    new, old = T._adjacency, T._adjacency_walk
    rows = []
    for name in args.cases.split(","):
        x, kw = _case(name)
        tree = T.quadtree(x, **kw)
        arrays = (K, tree.level, tree.ix, tree.iy, tree.children, tree.skip)
        p0, i0 = old(*arrays)
        p1, i1 = new(*arrays)
        assert np.array_equal(p0, p1) and np.array_equal(i0, i1), name
        times = {k: [] for k in ("adj_old", "adj_new", "tree_old", "tree_new")}
        for r in range(args.repeats):
            for tag, fn in (("old", old), ("new", new))[:: 1 if r % 2 == 0 else -1]:
                t0 = time.perf_counter()
                fn(*arrays)
                times["adj_" + tag].append(time.perf_counter() - t0)
                T._adjacency = fn
                try:
                    t0 = time.perf_counter()
                    T.quadtree(x, **kw)
                    times["tree_" + tag].append(time.perf_counter() - t0)
                finally:
                    T._adjacency = new
        med = {k: 1e3 * statistics.median(v) for k, v in times.items()}
        rows.append([name, tree.n_boxes, len(tree.leaves), f"{med['adj_old']:.1f}",
                     f"{med['adj_new']:.1f}", f"{med['adj_old'] / med['adj_new']:.2f}",
                     f"{med['tree_old']:.1f}", f"{med['tree_new']:.1f}"])
    table(rows, ["case", "boxes", "leaves", "adj old ms", "adj new ms", "speed-up",
                 "tree old ms", "tree new ms"])


if __name__ == "__main__":
    main()
