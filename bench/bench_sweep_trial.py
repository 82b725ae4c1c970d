"""One trial of the fig5 sweep (configs/fig5.toml), as a worker of ``reproduce fig5`` runs it.

    python bench/bench_sweep_trial.py [--trials 8] [--threads 1] [--repeats 2]
                                      [--baseline /path/to/another/checkout]

Computes trial 0 (Taichi's preparation), then trials 1..N, and prints the CPU and wall time
per trial (medians over ``--repeats`` runs of the N trials) with ``--threads`` Taichi threads
(1: what an ``auto``/``processes`` worker uses). ``--baseline`` alternates with a fresh process
of that checkout (its ``fmnbench`` first on ``PYTHONPATH``), so both see the same load.
``reproduce fig5``'s sweep takes about trials x CPU per trial / workers.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def measure(trials: int, threads: int) -> dict:
    import fmnbench as fb

    fb.configure(threads=threads)
    from fmnbench.experiments import sweep as S
    from fmnbench.experiments.sweepfig import sweep_config_for
    from fmnbench.motion.scenario import load_scenario

    sw = sweep_config_for("fig5")["sweep"]
    charges, _ = load_scenario(sw["scenario"]).charges()
    rs = S.radii(sw)
    S.compute_trial(sw, charges, 0, rs)
    c, t = time.process_time(), time.perf_counter()
    for i in range(1, trials + 1):
        S.compute_trial(sw, charges, i, rs)
    return {"cpu": (time.process_time() - c) / trials, "wall": (time.perf_counter() - t) / trials}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # child output
    a = ap.parse_args()
    if a.json:
        print(json.dumps(measure(a.trials, a.threads)))
        return
    trees = {"this": None} if not a.baseline else {"this": None,
                                                    "baseline": os.path.abspath(a.baseline)}
    got = {name: [] for name in trees}
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for _ in range(a.repeats):
        for name, tree in trees.items():  # fresh processes, alternating
            env = dict(os.environ, PYTHONPATH=(tree or here) + os.pathsep
                       + os.environ.get("PYTHONPATH", ""))
            out = subprocess.run([sys.executable, os.path.abspath(__file__), "--json",
                                  "--trials", str(a.trials), "--threads", str(a.threads)],
                                 capture_output=True, text=True, check=True, env=env,
                                 cwd=tempfile.gettempdir())
            got[name].append(json.loads(out.stdout.strip().splitlines()[-1]))
    for name, runs in got.items():
        cpu = statistics.median(r["cpu"] for r in runs)
        wall = statistics.median(r["wall"] for r in runs)
        print(f"{name:8s} fig5 trial ({a.threads} thread(s)): {cpu:.3f} s CPU, {wall:.3f} s wall "
              f"(median of {a.repeats} x {a.trials} trials)")


if __name__ == "__main__":
    main()
