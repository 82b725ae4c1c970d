"""The incremental stable tree (``stable_quadtree(..., incremental=True)``) against the full
build of the same tree (``incremental=False``), in one run, interleaved.

    python bench/bench_tree_incremental.py [--sizes 1e5,1e6] [--steps 12] [--noise 0.01]
                                           [--drift 0.01] [--h 0.25] [--seed 0]
                                           [--motions drift,scenario] [--repeats 1]

Motions: ``drift``: uniform points in [-1, 1]^2, each step a common drift plus Gaussian noise
per robot (bench/bench_stable_fmn.py's); ``scenario``: the shipped scenario's robots moving in
its potential (:class:`fmnbench.motion.Simulation` with ``hysteresis=--h``; the tree's extra
points are the scenario's charges). Each step, on the same points and previous tree, both
builds run (order alternating), then the FMN on the tree: plain (``fmn(x, tree=t)``) and
stable (``fmn(x, tree=t, previous=..., hysteresis=h)``); the trees are checked identical.
Prints per motion and N the medians over the steps (the first step is dropped; ``--repeats``
runs of both builds per step) of the tree
time and its stages, tree + plain FMN and tree + stable FMN, fresh and incremental, and the
share of all steps that took the incremental path (``previous_root == (0, 0, 0)``).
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

TREE_ARRAYS = ("level", "ix", "iy", "parent", "children", "skip", "vertex_order",
               "extra_order", "vertex_start", "vertex_end", "extra_start", "extra_end",
               "adjacent_ptr", "adjacent_idx")
STAGES = ("keys", "sort", "split", "order", "adjacency")


def _check_same(a, b):
    for name in TREE_ARRAYS:
        if not np.array_equal(getattr(a, name), getattr(b, name)):
            raise AssertionError(f"incremental tree differs from the full build in {name}")


def step(x, prev_tree, prev_graph, extra, k, h, flip, rec, repeats=1):
    """Both builds and the FMNs on them, appended to ``rec``; returns the (identical) tree
    and the stable FMN."""
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.tree.stable import stable_quadtree

    out = {}
    for inc in ((True, False) if flip else (False, True)) * repeats:
        t0 = time.perf_counter()
        t = stable_quadtree(x, prev_tree, k, extra_points=extra, incremental=inc)
        t1 = time.perf_counter()
        fmn(x, tree=t)
        t2 = time.perf_counter()
        g = fmn(x, tree=t, previous=prev_graph, hysteresis=h)
        t3 = time.perf_counter()
        name = "inc" if inc else "fresh"
        rec[f"{name}.tree"].append(t1 - t0)
        rec[f"{name}.tree+fmn"].append(t2 - t0)
        rec[f"{name}.tree+stable"].append((t1 - t0) + (t3 - t2))
        for s in STAGES:
            rec[f"{name}.{s}"].append(t.timings[s])
        out[name] = (t, g)
    _check_same(out["inc"][0], out["fresh"][0])
    rec["incremental path"].append(float(out["inc"][0].previous_root == (0, 0, 0)))
    return out["inc"]


def run_drift(n, args, rec):
    import fmnbench as fb
    from fmnbench.graphs.fmn_rules import DEFAULT_SPLIT_HYSTERESIS

    rng = np.random.default_rng(np.random.SeedSequence([args.seed, n]))
    x = rng.uniform(-1, 1, (n, 2))
    drift = args.drift * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    g = fb.fmn(x)
    tree = g.meta["tree"]
    for i in range(args.steps):
        x = x + drift + rng.normal(0, args.noise, x.shape)
        tree, g = step(x, tree, g, None, DEFAULT_SPLIT_HYSTERESIS, args.h, i % 2, rec,
                       args.repeats)


def run_scenario(n, args, rec):
    from fmnbench.graphs.fmn_rules import DEFAULT_SPLIT_HYSTERESIS
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation

    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, args.seed, n), MotionParams(hysteresis=args.h))
    r = sim.evaluate()
    sim.advance(r.force)
    for i in range(args.steps):
        prev = sim._last.graph
        step(sim.x, prev.meta["tree"], prev, sim._sources, DEFAULT_SPLIT_HYSTERESIS, args.h,
             i % 2, rec, args.repeats)
        r = sim.evaluate()
        sim.advance(r.force)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--steps", type=int, default=12)
    ap.add_argument("--drift", type=float, default=0.01)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--repeats", type=int, default=1,
                    help="runs of both builds per step (alternating)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--motions", default="drift,scenario")
    args = ap.parse_args()

    import fmnbench as fb

    fb.fmn(np.random.default_rng(0).uniform(-1, 1, (2000, 2)))  # compile
    runs = {"drift": run_drift, "scenario": run_scenario}
    for motion in args.motions.split(","):
        rows = []
        for n in (int(float(s)) for s in args.sizes.split(",")):
            rec = {}
            names = ["tree", *STAGES, "tree+fmn", "tree+stable"]
            for name in ("fresh", "inc"):
                for s in names:
                    rec[f"{name}.{s}"] = []
            rec["incremental path"] = []
            runs[motion](n, args, rec)
            med = {k: statistics.median(v[args.repeats:])  # the first step's runs dropped
                   for k, v in rec.items() if k != "incremental path"}
            share = float(np.mean(rec["incremental path"]))
            for s in names:
                f, i = med[f"fresh.{s}"] * 1e3, med[f"inc.{s}"] * 1e3
                rows.append((f"{n:.0e}", s, f"{f:.1f}", f"{i:.1f}", f"{f / i:.2f}x"))
            rows.append((f"{n:.0e}", "incremental path", "", f"{share:.2f}",
                         ""))
        print(f"\n{motion} motion ({args.steps} steps, medians of steps 2..; ms)" +
              (f", drift {args.drift}, noise {args.noise}" if motion == "drift" else
               f", hysteresis {args.h}"))
        table(rows, ["N", "stage", "fresh", "incremental", "speed-up"])


if __name__ == "__main__":
    main()
