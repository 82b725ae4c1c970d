"""Compare two result trees (e.g. two `fmnbench reproduce all --quick --out DIR` runs) array by
array: every NPZ array, CSV cell and JSON value must be identical, except fields that hold wall
times (and the provenance, which names the commit and the folder).

    python bench/compare_results.py results_before results_after

Exits 1 and lists the differences where a non-timing value differs.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

#: A field whose name contains one of these holds a wall time, or a path or commit.
TIMING_WORDS = ("_s", "seconds", "time", "wall", "timing", "speedup", "commit", "source",
                "scope", "cache", "location", "rms_log_residual",
                # the routing study: per-domain reconfiguration seconds, and how many domains
                # had any (which domains update is the algorithm's, not the routes')
                "local_all", "reconfig_local_count")

#: Wall-time columns of 2-D tables saved without names (the R3 study's plan/failure tables).
TIMING_COLUMNS = {"plans": (7, 8), "failures": (7, 10)}

#: Wall-time entries of 1-D arrays saved without names, by the array name's ending (the
#: routing study's ``<family>_F<F>_info``: build and plan seconds).
TIMING_ENTRIES = {"_info": (0, 1)}

#: Claims whose verdicts and intervals are computed from wall times.
TIMED_CLAIMS = ("fmm_linear", "r3_instant_failover", "easily_updated",
                "predictable_reconfiguration", "build_cost")


def is_timing(key) -> bool:
    k = str(key).lower()
    return any(w in k for w in TIMING_WORDS)


def json_diffs(a, b, path: str) -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        if a.get("id") in TIMED_CLAIMS or a.get("key") in TIMED_CLAIMS:
            return []
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if is_timing(k):
                continue
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only on one side")
            else:
                out += json_diffs(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} != {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in json_diffs(x, y, f"{path}[{i}]")]
    both_nan = isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    return [] if a == b or both_nan else [f"{path}: {a!r} != {b!r}"]


def npz_diffs(fa: Path, fb: Path, rel: Path) -> tuple[int, list[str]]:
    za, zb = np.load(fa, allow_pickle=False), np.load(fb, allow_pickle=False)
    if {k for k in za.files if not is_timing(k)} != {k for k in zb.files if not is_timing(k)}:
        return 0, [f"{rel}: array names differ"]
    n, out = 0, []
    for k in za.files:
        if is_timing(k) or k == "json":
            continue
        x, y = za[k], zb[k]
        if k in TIMING_COLUMNS and x.ndim == 2 and x.shape == y.shape:
            keep = [c for c in range(x.shape[1]) if c not in TIMING_COLUMNS[k]]
            x, y = x[:, keep], y[:, keep]
        for end, cols in TIMING_ENTRIES.items():
            if k.endswith(end) and x.ndim == 1 and x.shape == y.shape:
                keep = [c for c in range(x.size) if c not in cols]
                x, y = x[keep], y[keep]
        n += 1
        nan_ok = x.dtype.kind in "fc"
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=nan_ok):
            out.append(f"{rel}:{k} differs")
    return n, out


def csv_diffs(fa: Path, fb: Path, rel: Path) -> list[str]:
    with fa.open() as ha, fb.open() as hb:
        ra, rb = list(csv.DictReader(ha)), list(csv.DictReader(hb))
    if len(ra) != len(rb):
        return [f"{rel}: {len(ra)} != {len(rb)} rows"]
    return [f"{rel}[{i}].{k}: {x[k]} != {y.get(k)}" for i, (x, y) in enumerate(zip(ra, rb))
            for k in x if not is_timing(k) and x[k] != y.get(k)]


def compare(a: Path, b: Path) -> tuple[dict, list[str]]:
    counts = {"npz": 0, "csv": 0, "json": 0, "arrays": 0}
    diffs = []
    for fa in sorted(p for p in a.rglob("*") if p.is_file()):
        rel = fa.relative_to(a)
        fb = b / rel
        if not fb.exists():
            diffs.append(f"{rel}: missing in {b}")
        elif fa.suffix == ".npz":
            n, d = npz_diffs(fa, fb, rel)
            counts["npz"] += 1
            counts["arrays"] += n
            diffs += d
        elif fa.suffix == ".csv":
            counts["csv"] += 1
            diffs += csv_diffs(fa, fb, rel)
        elif fa.suffix == ".json" and fa.name != "provenance.json":
            counts["json"] += 1
            diffs += json_diffs(json.loads(fa.read_text()), json.loads(fb.read_text()), str(rel))
    return counts, diffs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    args = ap.parse_args(argv)
    counts, diffs = compare(args.before, args.after)
    print(f"compared {counts['npz']} NPZ files ({counts['arrays']} arrays), {counts['csv']} CSV "
          f"and {counts['json']} JSON files")
    for d in diffs[:50]:
        print("  " + d)
    print(f"{len(diffs)} differences outside timing fields" if diffs
          else "identical outside timing fields")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
