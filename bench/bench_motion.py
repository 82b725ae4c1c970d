"""One motion step (FMM + quad-tree + FMN) at N robots in the scenario, and the FMN rebuild vs
the Delaunay + Gabriel rebuild, side by side in one run.

    python bench/bench_motion.py [--sizes 1e4,1e5] [--repeats 7] [--threads N] [--repel]
                                 [--steps-only] [--baseline /path/to/another/checkout]

* compile: the first step (Taichi JIT compilation + run) is reported separately;
* step: warm median of ``Simulation.evaluate()`` + ``advance()`` (the robots really move, so
  every step builds a new tree and FMN from the FMM's tree); targets: N = 1e4 <= 40 ms,
  N = 1e5 <= 60 ms, N = 1e6 <= 0.6 s (eps = 0.5e-3);
* rebuild: on the same configuration, interleaved, the FMN from the FMM's tree
  (``fmn(x, tree=...)``, what a motion step adds), tree + FMN from scratch (``fmn(x)``), and
  ``gabriel(x)`` (scipy Delaunay + Gabriel test); ratio Delaunay+Gabriel / FMN (target >= 10x at
  1e5); plus the edge survival of both graphs over a few real steps.

``--steps-only`` skips the rebuild table (the Delaunay + Gabriel side takes ~30 s at 1e6).
The step columns are wall times (``step``: the evaluate, FMM + tree + FMN, what the CLI's
``step_s`` times); ``step CPU`` is the process's CPU time (all threads) of the same
evaluate, the steadier figure on a loaded machine. ``--baseline`` runs the step table of
that checkout (its ``fmnbench`` first on ``PYTHONPATH``, e.g. ``git archive`` of an older
commit) in fresh processes alternating with this one's, per size and ``--rounds`` times, and
prints both (same scenario, seed and steps, so the same work).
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


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e4,1e5")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--eps", type=float, default=0.5e-3)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repel", action="store_true",
                    help="robots are charges too, each 2/N (total 2, as N=1000 at the default)")
    ap.add_argument("--gabriel-repeats", type=int, default=3)
    ap.add_argument("--steps-only", action="store_true")
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    if args.baseline:
        return _alternate(args)

    import fmnbench as fb
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.graphs.proximity import gabriel
    from fmnbench.motion.linkstats import churn, edge_keys
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation

    fb.configure(threads=args.threads)
    sc = load_scenario()
    params = MotionParams(eps=args.eps, robots_repel=args.repel)
    targets = {10**4: 0.040, 10**5: 0.060, 10**6: 0.600}

    t = time.perf_counter()
    sim = Simulation(sc, scenario_robots(sc, args.seed, 1000), params)
    sim.evaluate()
    sim.advance()
    print(f"compile (first step, N=1000, Taichi JIT + run): {time.perf_counter() - t:.2f} s")
    gabriel(scenario_robots(sc, args.seed, 1000))

    step_rows, rebuild_rows = [], []
    for n in (int(float(s)) for s in args.sizes.split(",")):
        if args.repel:
            params = MotionParams(eps=args.eps, robots_repel=True, robot_charge=2.0 / n)
        sim = Simulation(sc, scenario_robots(sc, args.seed, n), params)
        t = time.perf_counter()
        sim.evaluate()
        sim.advance()
        first = time.perf_counter() - t
        tot, parts, cpu = [], {"fmm": [], "tree": [], "fmn": []}, []
        adv = []
        for _ in range(args.repeats):
            t, c = time.perf_counter(), time.process_time()
            res = sim.evaluate()
            t1 = time.perf_counter()
            cpu.append(time.process_time() - c)
            sim.advance(res.force)
            t2 = time.perf_counter()
            tot.append(t1 - t)
            adv.append(t2 - t1)
            for k in parts:
                parts[k].append(res.timings[k])
        med = statistics.median(tot)
        tgt = targets.get(n)
        step_rows.append((n, f"{first:.3f}", f"{med * 1e3:.1f}",
                          f"{statistics.median(cpu) * 1e3:.1f}",
                          *(f"{statistics.median(parts[k]) * 1e3:.1f}" for k in parts),
                          f"{statistics.median(adv) * 1e3:.1f}",
                          "" if tgt is None
                          else f"{tgt * 1e3:.0f} ({'ok' if med <= tgt else 'MISS'})"))
        if args.steps_only:
            continue

        # rebuild side by side on the same configuration, interleaved
        x = sim.x.copy()
        res = sim.evaluate()
        tree = res.graph.meta["tree"]
        t_fmn, t_scratch, t_gab = [], [], []
        for i in range(max(args.repeats, args.gabriel_repeats)):
            t = time.perf_counter()
            fmn(x, tree=tree)
            t_fmn.append(time.perf_counter() - t)
            t = time.perf_counter()
            fmn(x, eps=args.eps)
            t_scratch.append(time.perf_counter() - t)
            if i < args.gabriel_repeats:
                t = time.perf_counter()
                gabriel(x)
                t_gab.append(time.perf_counter() - t)
        mf, ms, mg = (statistics.median(v) for v in (t_fmn, t_scratch, t_gab))
        # edge survival over 3 real steps
        surv_f, surv_g = [], []
        pf = pg = None
        for _ in range(4):
            r = sim.evaluate()
            kf, kg = edge_keys(r.graph.edges, n), edge_keys(gabriel(r.positions).edges, n)
            if pf is not None:
                surv_f.append(churn(pf, kf)["survival"])
                surv_g.append(churn(pg, kg)["survival"])
            pf, pg = kf, kg
            sim.advance(r.force)
        rebuild_rows.append((n, f"{mf * 1e3:.1f}", f"{ms * 1e3:.1f}", f"{mg * 1e3:.1f}",
                             f"{mg / mf:.1f}x", f"{mg / ms:.1f}x",
                             f"{np.mean(surv_f):.3f}", f"{np.mean(surv_g):.3f}"))

    print(f"\nmotion step, warm medians of {args.repeats} (eps={args.eps}, "
          f"robots_repel={args.repel}); ms unless noted")
    table(step_rows, ["N", "first step s", "step", "step CPU", "FMM", "tree", "FMN", "advance",
                      "target"])
    if args.steps_only:
        return
    print("\nrebuild per step (ms, medians) and edge survival (kept / previous, mean of 3 steps)")
    table(rebuild_rows, ["N", "FMN (FMM tree)", "tree+FMN", "Delaunay+Gabriel",
                         "D+G / FMN", "D+G / (tree+FMN)", "FMN survival", "Gabriel survival"])


def _alternate(args):
    """The step table of this checkout and of ``--baseline``, fresh processes alternating."""
    import os
    import subprocess

    here = str(Path(__file__).resolve())
    base_env = dict(os.environ, PYTHONPATH=os.path.abspath(args.baseline) + os.pathsep
                    + os.environ.get("PYTHONPATH", ""))
    flags = ["--repeats", str(args.repeats), "--eps", str(args.eps), "--seed", str(args.seed),
             "--steps-only"] + (["--repel"] if args.repel else []) + (
        ["--threads", str(args.threads)] if args.threads else [])
    print("N, first step s, step, step CPU, FMM, tree, FMN, advance (ms), target")
    for n in args.sizes.split(","):
        for r in range(args.rounds):
            for name, env in (("this", None), ("baseline", base_env)):
                out = subprocess.run([sys.executable, here, "--sizes", n, *flags], env=env,
                                     capture_output=True, text=True, check=True).stdout
                row = out.strip().splitlines()[-1]
                print(f"round {r + 1} {name:>8}: {row}")


if __name__ == "__main__":
    main()
