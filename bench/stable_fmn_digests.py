"""Digests (SHA-256 of edges and kinds) of the stable FMN, step by step, on the motions of
bench/bench_stable_rebuild.py (drift + noise) and of every motion kind, to compare edge lists
bit for bit between two versions of the code (run it on both, diff the outputs).

    python bench/stable_fmn_digests.py [--n 2000,100000] [--steps 4] [--kinds-n 2000]
                                       [--kinds-steps 40] [--h 0.25] [--cliques follow,grid]
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

import fmnbench as fb
from fmnbench.motion import kinds as motion_kinds


def digest(g) -> str:
    h = hashlib.sha256(np.ascontiguousarray(g.edges, np.int64).tobytes())
    h.update(np.ascontiguousarray(g.kinds, np.int8).tobytes())
    return h.hexdigest()[:16]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", default="2000,100000")
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--kinds-n", type=int, default=2000)
    ap.add_argument("--kinds-steps", type=int, default=40)
    ap.add_argument("--h", type=float, default=0.25)
    ap.add_argument("--cliques", default="follow,grid")
    args = ap.parse_args()
    rules = args.cliques.split(",")
    for n in (int(float(v)) for v in args.n.split(",") if v):
        rng = np.random.default_rng(np.random.SeedSequence(0))  # as bench_stable_rebuild.py
        x = rng.uniform(-1, 1, (n, 2))
        drift = 0.01 * np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
        prev = {r: fb.fmn(x) for r in rules}
        for step in range(args.steps):
            x = x + drift + rng.normal(0, 0.01, x.shape)
            for r in rules:
                prev[r] = fb.fmn(x, previous=prev[r], hysteresis=args.h, cliques=r)
                print(f"drift n={n} step={step} {r}: {digest(prev[r])} "
                      f"bridges={prev[r].meta['n_bridge_edges']}", flush=True)
    if args.kinds_steps > 0:  # through run_track, as bench/bench_motion_kinds.py
        from fmnbench.motion.track_run import run_track, stable_name

        fams = ("fmn", stable_name(args.h))
        for kind in motion_kinds.KINDS:
            out = {f: hashlib.sha256() for f in fams}

            def on_frame(k, fr, graphs, out=out):
                for f, g in graphs.items():
                    out[f].update(digest(g).encode())

            frames = motion_kinds.frames(kind, args.kinds_n, args.kinds_steps, 0)
            res = run_track(frames, fams, extra=motion_kinds.extra_points(kind),
                            on_frame=on_frame)
            for f in fams:
                rows = [r for r in res["rows"] if r["family"] == f]
                surv = np.nanmean([r["survival"] for r in rows])
                eff = np.nanmean([r["eff_per_edge"] for r in rows])
                print(f"kind {kind} n={args.kinds_n} {f}: {out[f].hexdigest()[:16]} "
                      f"survival={surv:.6f} eff_per_edge={eff:.6e}", flush=True)

if __name__ == "__main__":
    main()
