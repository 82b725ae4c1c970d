"""Cost of connectivity keeping (issue 22), interleaved on one machine state.

    python bench/bench_keep_connected.py [--sizes 1e5] [--steps 6] [--lambda2-robots 1000]

* step: at each N, robots of the toy scenario at radio range R = 0.2 sqrt(1000 / N) * 1.5 (the
  same expected degree as N = 1000 at R = 0.3); per method (``none``, ``tether`` with new
  links from the FMN (``rfmn``) or Delaunay (``msf``) and the incremental forest (``taut``
  0.5) or the full MSF refresh with every link charged through the FMM (``taut`` 0: the first
  design), ``ji-egerstedt``) the warm median of one full step, wall and CPU (process time, all
  threads): links refreshed + FMM (with the tether's link charges) + tree + FMN + the
  dynamics + the guard. The methods' steps are interleaved (one step of each in turn, all
  from the same start), so load drifts hit them alike. Target: tether <= 1.3x none at 1e5.
* lambda2: at 1000 robots (R = 0.2) over ``--lambda2-steps`` steps of the toy scenario, the
  mean lambda_2 work per step, wall and CPU: the method's force (UDG(R) pairs, Laplacian,
  warm-started Fiedler vector, gradient) plus the step's radio-range record (which now shares
  the force's lambda_2; it used to solve again), and the whole recorded step; ``none`` at the
  same range for reference (its record solves lambda_2 once). Target <= 50 ms.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402


def _stepper(scen, x0, method, links, r, refresh=1, taut=0.5):
    from fmnbench.motion import MotionParams, Simulation
    from fmnbench.motion.keep_connected import Keeper, KeepParams

    sim = Simulation(scen, x0, MotionParams())
    keeper = Keeper(KeepParams(method=method, range=r, links=links, refresh=refresh, taut=taut))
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
    variants = {"none": ("none", "rfmn", 1, 0.5),
                "tether (rfmn, taut 0.5: default)": ("tether", "rfmn", 1, 0.5),
                "tether (msf, taut 0.5)": ("tether", "msf", 1, 0.5),
                "tether (msf, taut 0: first design)": ("tether", "msf", 1, 0.0),
                "tether (rfmn, taut 0)": ("tether", "rfmn", 1, 0.0),
                "ji-egerstedt (rfmn)": ("ji-egerstedt", "rfmn", 1, 0.5)}
    steppers = {k: _stepper(scen, x0, *v[:2], r, *v[2:]) for k, v in variants.items()}
    times = {k: [] for k in variants}
    cpu = {k: [] for k in variants}
    for k in variants:  # first step of each: JIT / cache loading, not counted
        steppers[k]()
    for _ in range(steps):
        for k in variants:
            c0 = time.process_time()
            times[k].append(steppers[k]())
            cpu[k].append(time.process_time() - c0)
    base = statistics.median(times["none"])
    base_cpu = statistics.median(cpu["none"])
    rows = []
    for k, t in times.items():
        med, mc = statistics.median(t), statistics.median(cpu[k])
        rows.append([f"{n:.0e}", f"{r:.4f}", k, f"{med * 1e3:.1f}", f"{med / base:.2f}",
                     f"{mc * 1e3:.1f}", f"{mc / base_cpu:.2f}"])
    return rows


def _timed(owner, name, acc: dict):
    """Wrap ``owner.name`` to add its wall and CPU seconds to ``acc`` (the lambda_2 work)."""
    fn = getattr(owner, name)

    def wrapped(*a, **k):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            return fn(*a, **k)
        finally:
            acc["wall"] += time.perf_counter() - t0
            acc["cpu"] += time.process_time() - c0

    setattr(owner, name, wrapped)
    return fn


def bench_lambda2(n: int, steps: int, seed: int) -> list:
    """The ``lambda2`` method's lambda_2 work per step, wall and CPU: its force (UDG(R), the
    Laplacian, the warm-started Fiedler vector, the gradient) plus the radio-range record of
    the same configuration (which shares the force's lambda_2), over ``steps`` steps of the toy
    scenario at 1000 robots; also whole recorded steps of ``lambda2`` and ``none`` (same R)."""
    from fmnbench.motion import MotionParams, load_scenario, recording, scenario_robots
    from fmnbench.motion.keep_connected import Keeper, KeepParams
    from fmnbench.motion.scenario import DEFAULT_SCENARIO

    scen = load_scenario(DEFAULT_SCENARIO)
    x0 = scenario_robots(scen, seed, n)
    rows = []
    for method in ("none", "lambda2"):
        acc = {"wall": 0.0, "cpu": 0.0}
        saved = [(Keeper, "extra_force", _timed(Keeper, "extra_force", acc)),
                 (recording, "_range_record", _timed(recording, "_range_record", acc))]
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            recording.run_motion(scen, x0, MotionParams(), steps=steps, efficiency_exact_max=0,
                                 efficiency_sources=2, keep=KeepParams(method=method, range=0.2))
            w, c = time.perf_counter() - t0, time.process_time() - c0
        finally:
            for owner, name, fn in saved:
                setattr(owner, name, fn)
        k = steps + 1
        rows.append([f"{n}", "0.2", f"{steps}", method, f"{acc['wall'] / k * 1e3:.1f}",
                     f"{acc['cpu'] / k * 1e3:.1f}", f"{w / k * 1e3:.1f}", f"{c / k * 1e3:.1f}"])
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--lambda2-robots", type=int, default=1000)
    ap.add_argument("--lambda2-steps", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows = []
    for s in args.sizes.split(","):
        rows += bench_steps(int(float(s)), args.steps, args.seed)
    table(rows, ["N", "R", "method", "step ms (median)", "x none", "CPU ms", "CPU x none"])
    print()
    table(bench_lambda2(args.lambda2_robots, args.lambda2_steps, args.seed),
          ["N", "R", "steps", "method", "lambda2 work ms (wall)", "(CPU)", "step ms (wall)",
           "(CPU)"])


if __name__ == "__main__":
    main()
