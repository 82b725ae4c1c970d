"""Write the pedestrian-corridor trajectories shipped in tests/data (the README track example).

    python bench/make_pedestrian_data.py [--frames 150] [--seed 1] [--out FILE]
"""

from __future__ import annotations

import argparse

from fmnbench.motion.pedestrians import Corridor, write_text


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="tests/data/pedestrians.txt")
    args = ap.parse_args()
    rows = write_text(args.out, args.frames, args.seed, Corridor(rate=3.0))
    print(f"wrote {args.out}: {rows} rows")


if __name__ == "__main__":
    main()
