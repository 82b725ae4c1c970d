"""The dynamics' own update of a motion step (``Simulation.advance``), wall and CPU time.

    python bench/bench_advance.py [--sizes 1e5,1e6] [--steps 8] [--repeats 5]
                                  [--baseline /path/to/another/checkout]

Runs the default motion config for ``--steps`` steps (robots reach the goals, so the goal
rule works), then times ``advance`` on the same state and forces ``--repeats`` times (the
state restored each time): medians. ``--baseline`` runs the same in a fresh process with that
checkout's ``fmnbench`` first on ``PYTHONPATH``, right after, and checks that both give the
same positions, bit for bit (a digest of the state after one more step).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def measure(n: int, steps: int, repeats: int) -> dict:
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation, load_motion_config

    cfg = load_motion_config(robots=n, steps=steps)
    sc = load_scenario(cfg["scenario_path"])
    sim = Simulation(sc, scenario_robots(sc, cfg["seed"], n), MotionParams.from_config(cfg))
    for _ in range(steps):
        res = sim.evaluate()
        sim.advance(res.force)
    res = sim.evaluate()
    state = (sim.x.copy(), sim.v.copy(), sim.frozen.copy(), sim.step_index)
    wall, cpu = [], []
    for _ in range(repeats):
        sim.x, sim.v, sim.frozen = state[0].copy(), state[1].copy(), state[2].copy()
        sim.step_index = state[3]
        t, c = time.perf_counter(), time.process_time()
        sim.advance(res.force)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    digest = hashlib.sha256(sim.x.tobytes() + sim.v.tobytes() + sim.frozen.tobytes())
    return {"n": n, "wall_ms": statistics.median(wall) * 1e3,
            "cpu_ms": statistics.median(cpu) * 1e3, "frozen": float(sim.frozen.mean()),
            "digest": digest.hexdigest()[:16]}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # child output
    a = ap.parse_args()
    sizes = [int(float(s)) for s in a.sizes.split(",")]
    if a.json:
        print(json.dumps([measure(n, a.steps, a.repeats) for n in sizes]))
        return
    for n in sizes:
        rows = {"this": measure(n, a.steps, a.repeats)}
        if a.baseline:
            env = dict(os.environ, PYTHONPATH=os.path.abspath(a.baseline) + os.pathsep
                       + os.environ.get("PYTHONPATH", ""))
            out = subprocess.run([sys.executable, os.path.abspath(__file__), "--json",
                                  "--sizes", str(n), "--steps", str(a.steps), "--repeats",
                                  str(a.repeats)], capture_output=True, text=True, check=True,
                                 env=env, cwd=tempfile.gettempdir())
            rows["baseline"] = json.loads(out.stdout.strip().splitlines()[-1])[0]
        for name, r in rows.items():
            print(f"N={n:.0e} {name:8s} advance {r['wall_ms']:8.2f} ms wall {r['cpu_ms']:8.2f} "
                  f"ms cpu  (at goals {r['frozen']:.2f}; state digest {r['digest']})")
        if a.baseline:
            same = rows["this"]["digest"] == rows["baseline"]["digest"]
            print(f"N={n:.0e} same state bit for bit: {same}; baseline / this: "
                  f"{rows['baseline']['wall_ms'] / rows['this']['wall_ms']:.2f}x wall, "
                  f"{rows['baseline']['cpu_ms'] / rows['this']['cpu_ms']:.2f}x cpu")


if __name__ == "__main__":
    main()
