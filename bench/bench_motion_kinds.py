"""The stable FMN against the plain FMN (and Gabriel) on several kinds of motion, in one run.

    python bench/bench_motion_kinds.py [--n 2000] [--steps 40] [--h 0.25] [--seed 0]
                                       [--kinds drift,converge,...] [--gabriel]

Kinds: :mod:`fmnbench.motion.kinds` (drift + noise, convergence to the scenario's goals, two
crossing flows, rotation, expansion and contraction, the pedestrian corridor). Each family runs
through :func:`fmnbench.motion.track_run.run_track` (what ``fmnbench track`` runs). Prints per
kind and family the mean per-step link survival, hop efficiency per edge against the plain FMN,
and the median build time against the plain FMN (the first frame, with compilation, left
out). Targets (issue 21): survival >= 0.90 for FMN(h=0.25), efficiency per edge >= 0.95x, build
<= 1.5x.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

from fmnbench.motion import kinds as motion_kinds  # noqa: E402
from fmnbench.motion.track_run import run_track, stable_name  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kinds", default=",".join(motion_kinds.KINDS))
    ap.add_argument("--gabriel", action="store_true", help="also Gabriel")
    args = ap.parse_args()
    stable = stable_name(args.h)
    fams = ("fmn", stable) + (("gabriel",) if args.gabriel else ())
    rows = []
    for kind in args.kinds.split(","):
        frames = list(motion_kinds.frames(kind, args.n, args.steps, args.seed))
        res = run_track(frames, fams, extra=motion_kinds.extra_points(kind))
        per = {f: [r for r in res["rows"] if r["family"] == f] for f in fams}

        def stat(f, q, per=per):
            v = np.array([r[q] for r in per[f]], float)
            return float(np.nanmean(v))

        base_eff = stat("fmn", "eff_per_edge")
        base_t = statistics.median(r["build_s"] for r in per["fmn"][1:])
        for f in fams:
            t = statistics.median(r["build_s"] for r in per[f][1:])
            rows.append((kind, f, f"{stat(f, 'agents'):.0f}", f"{stat(f, 'edges'):.0f}",
                         f"{stat(f, 'survival'):.3f}",
                         f"{stat(f, 'eff_per_edge') / base_eff:.3f}",
                         f"{t * 1e3:.1f}", f"{t / base_t:.2f}x"))
    print(f"N={args.n}, {args.steps} steps, h={args.h}, seed {args.seed}")
    table(rows, ["motion", "family", "agents", "edges", "survival", "eff/edge vs FMN",
                 "build ms", "build vs FMN"])


if __name__ == "__main__":
    main()
