"""``fmnbench track`` end to end on synthetic recorded motion: frames per second and memory.

    python bench/bench_track.py [--agents 1000] [--frames 400] [--families fmn]
                                [--format npy|npz|text] [--seed 0] [--repeats 1]

Writes a drift + noise trajectory (:mod:`fmnbench.motion.kinds`) of ``--agents`` agents and
``--frames`` frames in a temporary folder in the chosen format, then runs what ``fmnbench track``
runs (:func:`fmnbench.motion.track_report.track_and_save`, no plots) and prints the warm rate
(the first frame, which compiles the kernels, left out), the rate over the whole run, the
file's size and the process's peak memory. With ``--repeats K`` the run is repeated in the
same process (the later runs find the kernels compiled) and each prints its process CPU time
per frame too (all threads; less disturbed than wall time on a loaded machine). Target
(issue 21): >= 300 frames/s for fmn on 1000 agents.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from fmnbench.motion import kinds
from fmnbench.motion.track_report import track_and_save


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--agents", type=int, default=1000)
    ap.add_argument("--frames", type=int, default=400)
    ap.add_argument("--families", default="fmn")
    ap.add_argument("--format", choices=("npy", "npz", "text"), default="npy")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pos = np.stack([f.xy for f in kinds.frames("drift", args.agents, args.frames - 1,
                                                   args.seed)])
        path = tmp / f"traj.{'txt' if args.format == 'text' else args.format}"
        if args.format == "npy":
            np.save(path, pos)
        elif args.format == "npz":
            np.savez(path, positions=pos)
        else:
            with open(path, "w") as fh:
                for f in range(pos.shape[0]):
                    fh.writelines(f"{a} {f} {x!r} {y!r}\n"
                                  for a, (x, y) in enumerate(pos[f].tolist()))
        del pos
        size = path.stat().st_size
        for rep in range(max(args.repeats, 1)):
            c0 = time.process_time()
            s = track_and_save(path, tmp / f"out{rep}", families=args.families.split(","),
                               animation_frames=0)
            cpu = (time.process_time() - c0) / s["frames"]
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            print(f"{args.agents} agents, {s['frames']} frames ({args.format}, "
                  f"{size / 2**20:.1f} MiB), families {args.families}: warm "
                  f"{s['frames_per_s_warm']:.0f} frames/s, whole run {s['frames_per_s']:.0f} "
                  f"frames/s; CPU {cpu * 1e3:.2f} ms per frame (run {rep + 1}); peak memory "
                  f"{peak:.0f} MiB", flush=True)


if __name__ == "__main__":
    main()
