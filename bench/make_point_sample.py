"""Write the sample point file shipped as fmnbench/data/points.csv (the README's `graph` example).

    python bench/make_point_sample.py [--n 150] [--seed 7] [--out FILE]

Robots of a field test in metres: three loose groups and stragglers in a 60 m x 40 m yard,
with robot ids 101.. in the first column (so a reader that took the first column for x would
show it at once).
"""

from __future__ import annotations

import argparse

import numpy as np


def sample_points(n: int, seed: int) -> np.ndarray:
    """(n, 2) positions in metres: 3 Gaussian groups (sigma 5 m) and a uniform quarter."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    centres = np.array([[12.0, 10.0], [40.0, 28.0], [48.0, 8.0]])
    n_free = n // 4
    group = rng.integers(0, len(centres), n - n_free)
    grouped = centres[group] + rng.normal(0.0, 5.0, (n - n_free, 2))
    free = rng.uniform([0.0, 0.0], [60.0, 40.0], (n_free, 2))
    return np.clip(np.vstack([grouped, free]), [0.0, 0.0], [60.0, 40.0])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=150)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="fmnbench/data/points.csv")
    args = ap.parse_args()
    pts = sample_points(args.n, args.seed)
    with open(args.out, "w") as fh:
        fh.write(f"# fmnbench sample: {args.n} robot positions in metres (60 m x 40 m yard), "
                 f"made by bench/make_point_sample.py --seed {args.seed}\n")
        fh.write("id,x,y\n")
        for k, (x, y) in enumerate(pts):
            fh.write(f"{101 + k},{x:.3f},{y:.3f}\n")
    print(f"wrote {args.out}: {len(pts)} points")


if __name__ == "__main__":
    main()
