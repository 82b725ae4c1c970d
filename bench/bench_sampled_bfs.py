"""The sampled hop efficiency's per-source BFS (``HopSampler.source_sums``) on the FMN of N
uniform points, CPU and wall time per source, this checkout against another.

    python bench/bench_sampled_bfs.py [--sizes 1e5,1e6] [--sources 8] [--repeats 4]
                                      [--baseline /path/to/another/checkout] [--rounds 2]

Each case runs in a fresh process (``FMNBENCH_THREADS`` as set; 1 gives the per-source cost of
one thread); with ``--baseline`` the two checkouts alternate, ``--rounds`` times, so both see
the same load. Prints the medians over the warm repeats and a digest of the sums (equal digests:
the same bits).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

_CASE = r"""
import hashlib, statistics, sys, time
import numpy as np
import fmnbench as fb
from fmnbench.metrics.step_sampling import HopSampler
n, m, repeats = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
g = fb.fmn(np.random.default_rng(0).random((n, 2)))
h = HopSampler(g)
src = np.linspace(0, n - 1, m).astype(np.int64)
cpu, wall = [], []
for _ in range(repeats + 1):
    c, w = time.process_time(), time.perf_counter()
    sums = h.source_sums(src)
    cpu.append((time.process_time() - c) / m)
    wall.append((time.perf_counter() - w) / m)
print(statistics.median(cpu[1:]), statistics.median(wall[1:]),
      hashlib.sha1(sums.tobytes()).hexdigest()[:12])
"""


def _case(n: int, m: int, repeats: int, tree: str | None):
    env = dict(os.environ)
    cwd = None
    if tree is not None:
        env["PYTHONPATH"] = tree + os.pathsep + env.get("PYTHONPATH", "")
        cwd = tempfile.gettempdir()  # not this checkout's folder first on sys.path
    out = subprocess.run([sys.executable, "-c", _CASE, str(n), str(m), str(repeats)],
                         check=True, env=env, cwd=cwd, capture_output=True, text=True)
    cpu, wall, digest = out.stdout.split()[-3:]
    return float(cpu), float(wall), digest


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--sources", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--baseline", default=None)
    a = ap.parse_args()
    trees = {"this": None}
    if a.baseline:
        trees["baseline"] = str(Path(a.baseline).resolve())
    rows = []
    for size in a.sizes.split(","):
        n = int(float(size))
        for r in range(a.rounds):
            for name, tree in trees.items():
                cpu, wall, digest = _case(n, a.sources, a.repeats, tree)
                rows.append([f"{n:.0e}", name, r, f"{cpu * 1e3:.1f}", f"{wall * 1e3:.1f}",
                             digest])
    print(f"per-source BFS on the FMN of N uniform points, {a.sources} sources, medians of "
          f"{a.repeats} warm calls (FMNBENCH_THREADS={os.environ.get('FMNBENCH_THREADS', '')})")
    table(rows, ["N", "tree", "round", "cpu ms / source", "wall ms / source", "sums digest"])


if __name__ == "__main__":
    main()
