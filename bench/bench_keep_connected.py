"""Cost of connectivity keeping (issue 22), interleaved on one machine state.

    python bench/bench_keep_connected.py [--sizes 1e5] [--steps 6] [--lambda2-robots 1000]

* step: at each N, robots of the toy scenario at radio range R = 0.2 sqrt(1000 / N) * 1.5 (the
  same expected degree as N = 1000 at R = 0.3); per method (``none``, ``tether`` with the
  protected links from Delaunay (``msf``) and from the FMN (``rfmn``, refreshed every step or
  every 5th), ``ji-egerstedt``) the warm
  median of one full step: links refreshed + FMM (with the tether's link charges) + tree + FMN
  + the dynamics + the guard. The methods' steps are interleaved (one step of each in turn, all
  from the same start), so load drifts hit them alike. Target: tether <= 1.3x none at 1e5.
* lambda2: the ``lambda2`` method at 1000 robots (R = 0.2) over a run of ``--lambda2-steps``
  steps of the toy scenario; the median of its per-step work (UDG(R) pairs, Laplacian,
  warm-started Fiedler vector, gradient). Target <= 50 ms.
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


def _stepper(scen, x0, method, r, links, refresh=1):
    from fmnbench.motion import MotionParams, Simulation
    from fmnbench.motion.keep_connected import Keeper, KeepParams

    sim = Simulation(scen, x0, MotionParams())
    keeper = Keeper(KeepParams(method=method, range=r, links=links, refresh=refresh))
    last = {"graph": None}

    def step() -> float:
        t0 = time.perf_counter()
        keeper.prepare(sim, last["graph"])
        res = sim.evaluate()
        extra = keeper.extra_force(sim.x)
        force = res.force if extra is None else res.force + extra
        x_old, frozen_old = sim.x, sim.frozen.copy()
        sim.advance(force)
        keeper.guard(sim, x_old, frozen_old)
        last["graph"] = res.graph
        return time.perf_counter() - t0

    return step


def bench_steps(n: int, steps: int, seed: int) -> list:
    from fmnbench.motion import load_scenario, scenario_robots
    from fmnbench.motion.scenario import DEFAULT_SCENARIO

    scen = load_scenario(DEFAULT_SCENARIO)
    x0 = scenario_robots(scen, seed, n)
    r = 0.3 * (1000 / n) ** 0.5
    variants = {"none": ("none", "msf", 1), "tether (msf)": ("tether", "msf", 1),
                "tether (rfmn)": ("tether", "rfmn", 1),
                "tether (rfmn, refresh 5)": ("tether", "rfmn", 5),
                "ji-egerstedt (rfmn)": ("ji-egerstedt", "rfmn", 1)}
    steppers = {k: _stepper(scen, x0, v[0], r, v[1], v[2]) for k, v in variants.items()}
    times = {k: [] for k in variants}
    for k in variants:  # first step of each: JIT / cache loading, not counted
        steppers[k]()
    for _ in range(steps):
        for k in variants:
            times[k].append(steppers[k]())
    base = statistics.median(times["none"])
    rows = []
    for k, t in times.items():
        med = statistics.median(t)
        rows.append([f"{n:.0e}", f"{r:.4f}", k, f"{med * 1e3:.1f}", f"{med / base:.2f}"])
    return rows


def bench_lambda2(n: int, steps: int, seed: int) -> list:
    from fmnbench.motion import MotionParams, load_scenario, scenario_robots
    from fmnbench.motion.keep_connected import KeepParams
    from fmnbench.motion.recording import run_motion
    from fmnbench.motion.scenario import DEFAULT_SCENARIO

    scen = load_scenario(DEFAULT_SCENARIO)
    x0 = scenario_robots(scen, seed, n)
    run = run_motion(scen, x0, MotionParams(), steps=steps, efficiency_exact_max=0,
                     efficiency_sources=2, keep=KeepParams(method="lambda2", range=0.2))
    keep = [r["keep_s"] for r in run.records[1:]]
    step = [r["step_s"] for r in run.records[1:]]
    return [[f"{n}", "0.2", f"{steps}", f"{statistics.median(keep) * 1e3:.1f}",
             f"{np.percentile(keep, 90) * 1e3:.1f}", f"{statistics.median(step) * 1e3:.1f}"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5")
    ap.add_argument("--steps", type=int, default=10, help="a multiple of 5 (refresh 5)")
    ap.add_argument("--lambda2-robots", type=int, default=1000)
    ap.add_argument("--lambda2-steps", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows = []
    for s in args.sizes.split(","):
        rows += bench_steps(int(float(s)), args.steps, args.seed)
    table(rows, ["N", "R", "method", "step ms (median)", "x none"])
    print()
    table(bench_lambda2(args.lambda2_robots, args.lambda2_steps, args.seed),
          ["N", "R", "steps", "lambda2 work ms (median)", "p90 ms", "whole step ms"])


if __name__ == "__main__":
    main()
