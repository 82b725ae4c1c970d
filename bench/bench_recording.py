"""What recording a motion step costs, against the step itself, in one run.

    python bench/bench_recording.py [--sizes 1e5,1e6] [--steps 6] [--sources 200]

Part 1, per recorded metric (interleaved with the steps, medians over the warm steps): the
simulation step (FMM + tree + FMN, ``step_s``), the CSR build, the sampled hop efficiency per
source (this branch's per-source BFS, and the bit-parallel ``efficiency(graph, sources=...)``
for the old cost at ``--sources``), components, edge lengths, the closest pair, churn.

Part 2, the run a user gets: ``run_motion`` with the motion config's defaults (trajectory
written to a temporary folder, like ``fmnbench motion``); the marginal wall time per step,
``(wall - first configuration) / steps``, against the median warm ``step_s``; target <= 1.5x.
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
from common import table, timed  # noqa: E402


def parts(n: int, steps: int, sources: int, old: bool):
    from fmnbench.metrics import path_efficiency as M
    from fmnbench.metrics.step_sampling import HopSampler, edge_length_array, min_pair_distance
    from fmnbench.motion.linkstats import churn, edge_keys
    from fmnbench.motion.recording import efficiency_sample
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation

    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, 0, n), MotionParams())
    sample = efficiency_sample(n, sources, 0)
    few = sample[: max(2, sources // 10)]
    rows = {k: [] for k in ("step", "csr", "bfs/src", "old/src", "components", "lengths",
                            "closest", "churn")}
    prev = None
    for k in range(steps + 1):
        res, dt = timed(sim.evaluate)
        g = res.graph
        h, t_csr = timed(HopSampler, g)
        _, t_few = timed(h.efficiency, few)
        _, t_cc = timed(h.n_components)
        lengths, t_len = timed(edge_length_array, g)
        _, t_cp = timed(min_pair_distance, res.positions, float(lengths.min()))
        keys = edge_keys(g.edges, n)
        _, t_ch = timed(churn, prev, keys)
        prev = keys
        t_old = float("nan")
        if old and k == steps:
            _, t_old = timed(M.efficiency, g, "hop", sources=sample)
        sim.advance(res.force)
        if k == 0:
            continue  # compilation
        for key, v in zip(rows, (dt, t_csr, t_few / len(few), t_old / len(sample), t_cc, t_len,
                                 t_cp, t_ch)):
            rows[key].append(v)
    med = {k: statistics.median(v) if k != "old/src" else v[-1] for k, v in rows.items()}
    return med


def user_run(n: int, steps: int):
    from fmnbench.motion.recording import run_motion
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, load_motion_config

    cfg = load_motion_config(robots=n, steps=steps)
    sc = load_scenario(cfg["scenario_path"])
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        first = []
        run = run_motion(sc, scenario_robots(sc, cfg["seed"], n), MotionParams.from_config(cfg),
                         steps=steps, record_every=cfg["record_every"], seed=cfg["seed"],
                         efficiency_exact_max=cfg["efficiency_exact_max"],
                         efficiency_sources=cfg["efficiency_sources"],
                         efficiency_every=cfg["efficiency_every"], trajectory_dir=tmp,
                         on_record=lambda r, s: first.append(time.perf_counter())
                         if not first else None)
        wall = time.perf_counter() - t0
    step_med = float(np.median(run.step_seconds[1:]))
    marginal = (wall - (first[0] - t0)) / steps
    return cfg, step_med, marginal


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--sources", type=int, default=200)
    ap.add_argument("--no-old", action="store_true", help="skip the bit-parallel BFS timing")
    ap.add_argument("--no-run", action="store_true", help="skip part 2")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    import fmnbench as fb

    fb.configure(threads=args.threads)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rows = []
    for n in sizes:
        med = parts(n, args.steps, args.sources, not args.no_old)
        step = med["step"]
        rows.append([f"{n:.0e}"] + [f"{med[k] * 1e3:.2f}" for k in med]
                    + [f"{med['bfs/src'] / step:.4f}"])
    print("per recorded step, ms (medians over warm steps; old/src: bit-parallel BFS, "
          f"{args.sources} sources, one call)")
    table(rows, ["N", "step", "csr", "bfs/src", "old/src", "components", "lengths", "closest",
                 "churn", "bfs/src / step"])
    if args.no_run:
        return
    out = []
    for n in sizes:
        cfg, step_med, marginal = user_run(n, args.steps)
        out.append([f"{n:.0e}", cfg["efficiency_sources"], cfg["efficiency_every"],
                    f"{step_med * 1e3:.1f}", f"{marginal * 1e3:.1f}",
                    f"{marginal / step_med:.2f}"])
    print("\nrun_motion with the config's defaults (marginal = (wall - first configuration) / "
          "steps; target <= 1.5x step)")
    table(out, ["N", "sources", "every", "step_s ms", "marginal ms", "ratio"])


if __name__ == "__main__":
    main()
