"""The tree's key sort: the radix kernels (:func:`fmnbench.tree.morton_sort`) against the
NumPy path (:func:`fmnbench.tree.build.numpy_sort`: (top bits, index) packed in one uint64,
NumPy's sort, ties of the top bits repaired; the sort below ``RADIX_MIN``), in one run,
interleaved.

    python bench/bench_sort.py [--sizes 1e3,1e4,1e5,1e6,1e7] [--repeats 5] [--seed 0]
                               [--points uniform,clustered] [--tree-sizes 1e6,1e7]
                               [--tree-repeats 3]

Points: ``uniform`` in [0, 1]^2; ``clustered``: 20 Gaussian clusters of widths 1e-4 .. 1e-2
(log-uniform) around uniform centres. Per kind and size it sorts the points' Morton keys (in
their fitted root, as :func:`fmnbench.quadtree` computes them) and the tree's padded box keys
(the pre-order sort), both ways, checks the results equal, and prints the medians. Then the
tree build's ``sort`` and ``order`` stages (``quadtree(x).timings``) with the NumPy path
(``RADIX_MIN`` raised above N) and with the kernels, alternating, trees checked identical.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

TREE_ARRAYS = ("level", "ix", "iy", "parent", "children", "skip", "vertex_order",
               "extra_order", "vertex_start", "vertex_end", "extra_start", "extra_end",
               "adjacent_ptr", "adjacent_idx")


def points(kind: str, n: int, rng) -> np.ndarray:
    if kind == "uniform":
        return rng.random((n, 2))
    if kind == "clustered":
        centres = rng.random((20, 2))
        widths = 10.0 ** rng.uniform(-4, -2, 20)
        c = rng.integers(0, 20, n)
        return centres[c] + widths[c, None] * rng.standard_normal((n, 2))
    raise ValueError(f"unknown points {kind!r}")


def point_keys(x: np.ndarray) -> np.ndarray:
    from fmnbench.core import runtime
    from fmnbench.core.validate import frame_and_box
    from fmnbench.kernels import tree as K
    from fmnbench.tree.build import _fitted_root, _raw_keys

    runtime.ensure_init()
    frame, lo, hi = frame_and_box(x, np.zeros((0, 2)))
    return _raw_keys(K, frame.to_work(x), np.zeros((0, 2)), _fitted_root(frame, lo, hi))[0]


def box_keys_of(tree) -> np.ndarray:
    """The padded box keys the tree build sorts for pre-order (in pre-order here; the build
    sorts them in level order: shuffled back to that order)."""
    from fmnbench.tree.build import MAX_LEVEL

    lev = tree.level.astype(np.uint64)
    sh = np.uint64(MAX_LEVEL) - lev
    ix, iy = tree.ix.astype(np.uint64) << sh, tree.iy.astype(np.uint64) << sh
    keys = _spread(ix) | (_spread(iy) << np.uint64(1))
    return keys[np.argsort(tree.level, kind="stable")]


def _spread(v: np.ndarray) -> np.ndarray:
    x = v & np.uint64(0xFFFFFFFF)
    for s, m in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF), (4, 0x0F0F0F0F0F0F0F0F),
                 (2, 0x3333333333333333), (1, 0x5555555555555555)):
        x = (x | (x << np.uint64(s))) & np.uint64(m)
    return x


def old_sort(keys):
    from fmnbench.tree.build import numpy_sort

    return numpy_sort(keys)


def new_sort(keys):
    from fmnbench.tree.build import morton_sort

    return morton_sort(keys, radix_min=2)


def compare(keys, repeats):
    ref = np.argsort(keys, kind="stable")
    times = {"old": [], "new": []}
    for r in range(repeats):
        for name in (("old", "new") if r % 2 == 0 else ("new", "old")):
            fn = old_sort if name == "old" else new_sort
            t = time.perf_counter()
            order, sk = fn(keys)
            times[name].append(time.perf_counter() - t)
            if not (np.array_equal(order, ref) and np.array_equal(sk, keys[ref])):
                raise AssertionError(f"{name} sort differs from np.argsort(kind='stable')")
    return statistics.median(times["old"]), statistics.median(times["new"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1e3,1e4,1e5,1e6,1e7")
    ap.add_argument("--points", default="uniform,clustered")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--tree-sizes", default="1e6,1e7")
    ap.add_argument("--tree-repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    import fmnbench.tree.build as T
    from fmnbench import quadtree

    sizes = [int(float(s)) for s in args.sizes.split(",") if s]
    kinds = [k for k in args.points.split(",") if k]
    rng = np.random.default_rng(args.seed)
    new_sort(np.arange(10, dtype=np.uint64)[::-1].copy())  # compile the kernels
    print(f"load average at start: {os.getloadavg()}")
    rows = []
    for kind in kinds:
        for n in sizes:
            x = points(kind, n, rng)
            keys = point_keys(x)
            live = int(np.bitwise_or.reduce(keys) ^ np.bitwise_and.reduce(keys)).bit_length()
            old, new = compare(keys, args.repeats)
            rows.append((kind, n, "points", live, f"{old * 1e3:.2f}", f"{new * 1e3:.2f}",
                         f"{old / new:.2f}"))
            if n <= 10**6 or n == max(sizes):
                bk = box_keys_of(quadtree(x))
                live = int(np.bitwise_or.reduce(bk) ^ np.bitwise_and.reduce(bk)).bit_length()
                old, new = compare(bk, args.repeats)
                rows.append((kind, n, f"boxes ({len(bk)})", live, f"{old * 1e3:.2f}",
                             f"{new * 1e3:.2f}", f"{old / new:.2f}"))
            print(*rows[-1], flush=True)
    table(rows, ("points", "N", "keys", "top bit", "numpy ms", "radix ms", "speed-up"))

    rows = []
    tsizes = [int(float(s)) for s in args.tree_sizes.split(",") if s]
    saved = T.RADIX_MIN
    for kind in kinds:
        for n in tsizes:
            x = points(kind, n, rng)
            rec = {"old": [], "new": []}
            trees = {}
            for r in range(args.tree_repeats):
                for name in (("old", "new") if r % 2 == 0 else ("new", "old")):
                    T.RADIX_MIN = (n + 1) if name == "old" else saved
                    try:
                        trees[name] = quadtree(x)
                    finally:
                        T.RADIX_MIN = saved
                    rec[name].append(trees[name].timings)
            for a in TREE_ARRAYS:
                if not np.array_equal(getattr(trees["old"], a), getattr(trees["new"], a)):
                    raise AssertionError(f"trees differ in {a}")
            med = {name: {s: statistics.median(t[s] for t in rec[name])
                          for s in ("sort", "order", "total")} for name in rec}
            rows.append((kind, n, *(f"{med[m][s]:.3f}" for s in ("sort", "order", "total")
                                    for m in ("old", "new"))))
            print(*rows[-1], flush=True)
    table(rows, ("points", "N", "sort old", "sort new", "order old", "order new",
                 "tree old", "tree new"))
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
