"""What a user of ``fmnbench motion`` waits for per step: the CLI itself, from outside.

    python bench/bench_motion_cli.py [--sizes 1e5,1e6] [--steps 10,40] [--repeats 1]
                                     [--baseline /path/to/another/checkout] [--keep DIR]

For each N, ``fmnbench motion --robots N --steps S --no-plots --no-progress`` runs once per
step count S (default recording: the motion config's defaults), each in a fresh process.
The marginal wall time per step is ``(wall(S2) - wall(S1)) / (S2 - S1)`` of the two whole
processes (start, compilation and the files written at the end cancel), set against the median
``step_s`` of the longer run's own ``metrics.csv`` (the FMM + tree + FMN of a step, what the
summary calls a step); target <= 1.5x. CPU time (user + sys of the process, all threads) is
shown beside wall, the steadier figure on a loaded machine.

``--baseline`` runs every case a second time right after, with that checkout's ``fmnbench``
first on ``PYTHONPATH`` (e.g. ``git archive main | tar -x -C /tmp/old``), so both see the same
load; ``--keep DIR`` keeps the runs' folders (to compare their outputs with
``bench/compare_results.py``).
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402


def _cli_run(n: int, steps: int, out: Path, tree: str | None) -> tuple[float, float, float]:
    """(wall s, CPU s, median step_s) of one fresh ``fmnbench motion`` process."""
    env = dict(os.environ)
    cwd = None
    if tree is not None:
        env["PYTHONPATH"] = tree + os.pathsep + env.get("PYTHONPATH", "")
        cwd = tempfile.gettempdir()  # not this checkout's folder first on sys.path
    args = [sys.executable, "-m", "fmnbench.cli.main", "motion", "--robots", str(n),
            "--steps", str(steps), "--no-plots", "--no-progress", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, env=env, cwd=cwd, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(out / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    step = statistics.median(float(r["step_s"]) for r in rows[1:])  # the first compiles
    return wall, cpu, step


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--steps", default="10,40", help="two step counts S1,S2")
    ap.add_argument("--repeats", type=int, default=1, help="pairs of runs per case")
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--keep", default=None, help="keep the output folders here")
    a = ap.parse_args()
    s1, s2 = (int(s) for s in a.steps.split(","))
    if not 0 < s1 < s2:
        raise SystemExit("--steps must be S1,S2 with 0 < S1 < S2")
    trees = {"this": None} if not a.baseline else {"this": None,
                                                    "baseline": str(Path(a.baseline).resolve())}
    root = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_motion_cli_"))
    rows = []
    for size in a.sizes.split(","):
        n = int(float(size))
        got = {name: [] for name in trees}
        for rep in range(a.repeats):
            for name, tree in trees.items():  # interleaved: both see the same load
                runs = [_cli_run(n, s, root / f"{name}_n{n}_s{s}_r{rep}", tree)
                        for s in (s1, s2)]
                got[name].append(runs)
        for name, reps in got.items():
            marg_w = statistics.median((r[1][0] - r[0][0]) / (s2 - s1) for r in reps)
            marg_c = statistics.median((r[1][1] - r[0][1]) / (s2 - s1) for r in reps)
            step = statistics.median(r[1][2] for r in reps)
            rows.append([f"{n:.0e}", name, f"{step * 1e3:.1f}", f"{marg_w * 1e3:.1f}",
                         f"{marg_w / step:.2f}", f"{marg_c * 1e3:.1f}",
                         f"{statistics.median(r[1][0] for r in reps):.1f}"])
    print(f"fmnbench motion, default recording; marginal = (run of {s2} steps - run of {s1}) / "
          f"{s2 - s1}, whole fresh processes; step: median step_s of metrics.csv "
          "(target: marginal wall <= 1.5x step)")
    table(rows, ["N", "tree", "step_s ms", "marginal wall ms", "ratio", "marginal cpu ms",
                 f"wall of {s2} steps s"])
    if not a.keep:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
