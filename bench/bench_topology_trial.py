"""CPU seconds of one ``reproduce topology`` trial at the default size (and the serial estimate).

    python bench/bench_topology_trial.py [--trials 0,1] [--save values.npz] [--profile FILE]

Runs ``experiments.topology.compute_trial`` on the default config for each trial after one
warm-up trial (Taichi's kernels compiled), and prints the process CPU seconds (every thread)
and the wall seconds of each, then the serial estimate for the config's trial count (mean wall
x trials). ``--save``: the trials' ``values`` arrays, to compare two versions bit for bit
(``--compare A.npz B.npz``). Run the baseline and the change in one session, one after the
other, and name the machine state (quiet or loaded) with the numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", default="0,1")
    ap.add_argument("--save", default=None)
    ap.add_argument("--profile", default=None, help="cProfile stats (CPU-time timer) to FILE")
    ap.add_argument("--compare", nargs=2, default=None, metavar=("A", "B"))
    args = ap.parse_args()
    if args.compare:
        a, b = (np.load(p) for p in args.compare)
        same = sorted(a.files) == sorted(b.files) and all(
            np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
        print("bit-identical" if same else "DIFFERENT")
        raise SystemExit(0 if same else 1)

    from fmnbench.experiments import topology as T

    cfg = T.load_topology_config()
    T.compute_trial(dict(cfg, n_points=200), 0)  # warm-up: compiles the kernels
    saved = {}
    cpu, wall = [], []
    for i in (int(x) for x in args.trials.split(",")):
        c0, w0 = time.process_time(), time.perf_counter()
        if args.profile:
            import cProfile

            prof = cProfile.Profile(time.process_time)
            out = prof.runcall(T.compute_trial, cfg, i)
            prof.dump_stats(args.profile)
        else:
            out = T.compute_trial(cfg, i)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        saved[f"trial{i}"] = out["values"]
        print(f"trial {i}: {cpu[-1]:.2f} s CPU, {wall[-1]:.2f} s wall")
    print(f"mean {np.mean(cpu):.2f} s CPU, {np.mean(wall):.2f} s wall a trial; "
          f"{cfg['trials']} trials serially: about {cfg['trials'] * np.mean(wall):.0f} s wall "
          f"({cfg['trials'] * np.mean(cpu):.0f} s CPU)")
    if args.save:
        np.savez(args.save, **saved)


if __name__ == "__main__":
    main()
