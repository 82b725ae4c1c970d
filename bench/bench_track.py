"""``fmnbench track`` end to end on synthetic recorded motion: frames per second, serial and on
several cores, each run a fresh ``fmnbench track`` process (what a user waits for).

    python bench/bench_track.py [--agents 1000] [--frames 300] [--families fmn]
                                [--format npy|npz|text] [--workers 1,2] [--repeats 3]
                                [--seed 0] [--cold]

Writes a drift + noise trajectory (:mod:`fmnbench.motion.kinds`) of ``--agents`` agents and
``--frames`` frames in a temporary folder in the chosen format, then runs
``fmnbench track FILE --families ... --no-plots --workers W`` in a fresh process for every W
of ``--workers``, interleaved, ``--repeats`` times, and prints per W the medians of

* ``command``: frames / the whole command's wall time (Python's start, imports, Taichi's start
  and its kernels' preparation, reading, every frame, the files);
* ``run``: frames / the run's wall time (``summary.json``'s ``frames_per_s``: from opening the
  file to the last frame);
* ``warm``: the run without its first frame (``frames_per_s_warm``: the first frame prepares
  the kernels; on several cores the workers' start still counts);
* ``CPU``: the command's process CPU time (user + sys, its worker processes included) per
  frame, less disturbed than wall time on a loaded machine;
* peak memory: the largest resident set of the command and its workers.

The kernels' offline cache is left as the earlier runs made it (warm: a second run of the
same version); ``--cold`` turns it off (``FMNBENCH_OFFLINE_CACHE=0``: every process compiles
every kernel). The outputs of the settings are compared (``bench/compare_results.py``'s
rule: identical outside timing fields). Target (issue 21): >= 300 frames/s for fmn on 1000
agents.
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
from pathlib import Path

import numpy as np

from fmnbench.motion import kinds

HERE = Path(__file__).resolve().parent


def write_trajectory(path: Path, fmt: str, agents: int, frames: int, seed: int) -> Path:
    pos = np.stack([f.xy for f in kinds.frames("drift", agents, frames - 1, seed)])
    path = path / f"traj.{'txt' if fmt == 'text' else fmt}"
    if fmt == "npy":
        np.save(path, pos)
    elif fmt == "npz":
        np.savez(path, positions=pos)
    else:
        with open(path, "w") as fh:
            for f in range(pos.shape[0]):
                fh.writelines(f"{a} {f} {x!r} {y!r}\n"
                              for a, (x, y) in enumerate(pos[f].tolist()))
    return path


def run_once(traj: Path, out: Path, families: str, workers: str, cold: bool) -> dict:
    env = dict(os.environ)
    if cold:
        env["FMNBENCH_OFFLINE_CACHE"] = "0"
    log = out.with_suffix(".stderr")
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as err, open(os.devnull, "w") as null:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "fmnbench.cli.main", "track", str(traj),
                                 "--families", families, "--no-plots", "--workers", workers,
                                 "--out", str(out)], env=env, stdout=null, stderr=err)
        # this child's own resource use, its reaped worker processes included
        _, status, use = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
    said = log.read_text()
    if os.waitstatus_to_exitcode(status):
        sys.exit(f"fmnbench track failed:\n{said}")
    s = json.loads((out / "summary.json").read_text())
    return dict(command=s["frames"] / wall, run=s["frames_per_s"],
                warm=s["frames_per_s_warm"],
                cpu_ms=(use.ru_utime + use.ru_stime) / s["frames"] * 1e3,
                peak_mib=use.ru_maxrss / 1024, frames=s["frames"],
                parallel="results identical to --workers 1" in said)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--agents", type=int, default=1000)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--families", default="fmn")
    ap.add_argument("--format", choices=("npy", "npz", "text"), default="npy")
    ap.add_argument("--workers", default="1,2",
                    help="comma-separated --workers settings to compare (default 1,2: serial "
                         "and two cores; auto may choose 1 on a busy machine)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cold", action="store_true",
                    help="no offline kernel cache (every process compiles its kernels)")
    args = ap.parse_args()
    settings = [w.strip() for w in args.workers.split(",") if w.strip()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        traj = write_trajectory(tmp, args.format, args.agents, args.frames, args.seed)
        size = traj.stat().st_size
        got = {w: [] for w in settings}
        for rep in range(max(args.repeats, 1)):
            for w in settings:
                got[w].append(run_once(traj, tmp / f"out_{w}_{rep}", args.families, w,
                                       args.cold))
        print(f"{args.agents} agents, {args.frames} frames ({args.format}, "
              f"{size / 2**20:.1f} MiB), families {args.families}, "
              f"{'cold' if args.cold else 'warm'} kernel cache, medians of "
              f"{max(args.repeats, 1)} fresh processes:")
        for w in settings:
            med = {q: statistics.median(r[q] for r in got[w])
                   for q in ("command", "run", "warm", "cpu_ms", "peak_mib")}
            mode = "parallel" if all(r["parallel"] for r in got[w]) else (
                "serial" if not any(r["parallel"] for r in got[w]) else "mixed")
            print(f"  --workers {w} ({mode}): command {med['command']:.0f} frames/s, run "
                  f"{med['run']:.0f}, warm {med['warm']:.0f}; CPU {med['cpu_ms']:.2f} ms per "
                  f"frame; peak memory {med['peak_mib']:.0f} MiB (largest process)",
                  flush=True)
        if len(settings) > 1:
            outs = [str(tmp / f"out_{w}_0") for w in settings]
            for other in outs[1:]:
                res = subprocess.run([sys.executable, str(HERE / "compare_results.py"),
                                      outs[0], other], capture_output=True, text=True)
                print(f"  {Path(other).name} vs {Path(outs[0]).name}: "
                      + (res.stdout.strip().splitlines() or ["?"])[-1])


if __name__ == "__main__":
    main()
