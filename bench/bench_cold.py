"""Cold and warm: what a fresh process waits for, stage by stage, against the same call warm.

Each (stage, N, points) case runs in its own fresh Python process, which times
``import fmnbench`` and Taichi's start (``ensure_init``), then the stage's first call (cold:
Taichi's front-end transform of the stage's kernels, the offline-cache load or compile, page
faults of first-touched memory, and the work) and ``--warm`` further calls (warm: the median,
wall and CPU; for ``fmm`` also each stage's). The offline cache is whatever earlier runs left
(run the script twice to see it filled).

Stages: ``tree`` (``fb.quadtree``, eps 0.5e-3), ``fmn`` (``fb.fmn``: tree + FMN rules),
``fmm`` (``fb.fmm`` at eps 0.5e-6, sources = targets, unit-variance charges), ``efficiency``
(hop efficiency of the FMN, sampled from 64 sources; the FMN is built before the timing).
Points: ``uniform`` in [-1, 1]^2, ``clustered`` in 50 tight discs (``bench_fmn.clustered``).
Last, the whole-process wall time of two commands a user types: a ``python -c`` that builds the
FMN of 1000 points, and ``fmnbench graph --random 1000``.

    python bench/bench_cold.py [--sizes 1e3,1e5,1e6] [--stages tree,fmn,fmm,efficiency]
                               [--points uniform,clustered] [--warm 3] [--json out.json]
                               [--baseline /path/to/another/checkout]

``--baseline`` runs every case and command a second time right after, with that checkout's
``fmnbench`` first on ``PYTHONPATH`` (e.g. ``git worktree add /tmp/old main``), so both see
the same load. Numbers on a loaded machine swing; the cold/warm ratio of one process, the
first call's CPU time (``cold cpu``, all threads) and the process's CPU time (user + sys,
``cpu s``) are the robust figures.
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

STAGES = ("tree", "fmn", "fmm", "efficiency")
POINTS = ("uniform", "clustered")
FMM_EPS = 0.5e-6


def _points(kind: str, n: int):
    import numpy as np

    sys.path.insert(0, str(Path(__file__).parent))
    from bench_fmn import clustered

    rng = np.random.default_rng(np.random.SeedSequence(n))
    return rng.uniform(-1.0, 1.0, (n, 2)) if kind == "uniform" else clustered(rng, n)


def child(stage: str, n: int, kind: str, warm: int) -> dict:
    """Runs in the fresh process: times import, init, the first call and the warm calls."""
    t0 = time.perf_counter()
    import numpy as np

    import fmnbench as fb
    from fmnbench.core.runtime import ensure_init

    t1 = time.perf_counter()
    ensure_init()
    t2 = time.perf_counter()
    pts = _points(kind, n)
    if stage == "tree":
        def call():
            return fb.quadtree(pts, eps=0.5e-3)
    elif stage == "fmn":
        def call():
            return fb.fmn(pts)
    elif stage == "fmm":
        q = np.random.default_rng(1).standard_normal(n)

        def call():
            return fb.fmm(pts, q, eps=FMM_EPS, return_timings=True)
    else:
        g = fb.fmn(pts)
        t2 = time.perf_counter()  # the FMN's own cold start is not this stage's

        def call():
            return fb.efficiency(g, "hop", sources=min(64, n), seed=0)
    s, c = time.perf_counter(), time.process_time()
    call()
    cold = time.perf_counter() - s
    cold_cpu = time.process_time() - c  # all threads: the robust figure on a loaded machine
    times, cpus, stages = [], [], []
    for _ in range(warm):
        s, c = time.perf_counter(), time.process_time()
        out = call()
        times.append(time.perf_counter() - s)
        cpus.append(time.process_time() - c)
        if stage == "fmm":
            stages.append(out.timings)
    # the FMM's warm stages (medians, wall s): where a change of the kernels shows
    parts = {k: statistics.median(t[k] for t in stages) for k in stages[0]} if stages else None
    return dict(stage=stage, n=n, points=kind, import_s=t1 - t0, init_s=t2 - t1, cold_s=cold,
                cold_cpu_s=cold_cpu,
                warm_s=statistics.median(times) if times else None, warm_all=times,
                warm_cpu_s=statistics.median(cpus) if cpus else None, warm_stages=parts)


def _fresh(args: list[str], tree: str | None = None) -> tuple[float, float, str]:
    """(wall s, CPU s of the process, stdout); ``tree``: a checkout put first on the path."""
    import resource

    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = tree + os.pathsep + env.get("PYTHONPATH", "")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    # from a neutral folder: ``python -c`` puts the working folder first on the path
    out = subprocess.run(args, capture_output=True, text=True, check=True, env=env,
                         cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stdout


def _fmnbench_command() -> list[str]:
    """The ``fmnbench`` script beside this Python (what a user runs), else ``-m``."""
    script = Path(sys.executable).parent / "fmnbench"
    return [str(script)] if script.exists() else [sys.executable, "-m", "fmnbench.cli.main"]


def _count(text: str) -> int:
    return int(float(text))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1e3,1e5,1e6")
    ap.add_argument("--stages", default=",".join(STAGES))
    ap.add_argument("--points", default=",".join(POINTS))
    ap.add_argument("--warm", type=int, default=3, help="warm calls after the first")
    ap.add_argument("--commands", type=int, default=3,
                    help="fresh runs of each user command (0: skip them)")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    ap.add_argument("--baseline", default=None,
                    help="another checkout to time right after each case (see above)")
    ap.add_argument("--child", nargs=3, metavar=("STAGE", "N", "POINTS"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.child[0], _count(a.child[1]), a.child[2], a.warm)))
        return
    stages = [s for s in a.stages.split(",") if s]
    kinds = [k for k in a.points.split(",") if k]
    for s in stages:
        if s not in STAGES:
            raise SystemExit(f"--stages: unknown stage {s!r} (choose from {', '.join(STAGES)})")
    for k in kinds:
        if k not in POINTS:
            raise SystemExit(f"--points: unknown points {k!r} (choose from {', '.join(POINTS)})")
    sizes = [_count(x) for x in a.sizes.split(",") if x]
    print(f"load average at start: {os.getloadavg()}; CPUs: {os.cpu_count()}")
    trees = {"this": None} if not a.baseline else {"this": None, "baseline": a.baseline}
    rows = []
    print(f"{'tree':>8} {'stage':>10} {'N':>8} {'points':>9} {'import s':>8} {'init s':>7} "
          f"{'cold s':>8} {'cold cpu':>8} {'warm s':>8} {'cold/warm':>9} {'cpu s':>7}")
    for stage in stages:
        for n in sizes:
            for kind in kinds:
                for name, tree in trees.items():
                    _, cpu, out = _fresh([sys.executable, str(Path(__file__).resolve()),
                                          "--warm", str(a.warm), "--child", stage, str(n),
                                          kind], tree)
                    r = json.loads(out.strip().splitlines()[-1])
                    r.update(tree=name, cpu_s=cpu)
                    rows.append(r)
                    ratio = r["cold_s"] / r["warm_s"] if r["warm_s"] else float("nan")
                    print(f"{name:>8} {stage:>10} {n:>8} {kind:>9} {r['import_s']:8.3f} "
                          f"{r['init_s']:7.3f} {r['cold_s']:8.3f} {r['cold_cpu_s']:8.3f} "
                          f"{r['warm_s'] or float('nan'):8.4f} {ratio:9.1f} {cpu:7.2f}",
                          flush=True)
                    if r.get("warm_stages"):
                        print(f"{'':>8} warm CPU {r['warm_cpu_s']:.3f} s; warm stages (ms): "
                              + ", ".join(f"{k} {1e3 * v:.0f}" for k, v in
                                          r["warm_stages"].items() if k != "total"),
                              flush=True)
    commands = {
        "python -c 'fb.fmn(1000 points)'": [
            sys.executable, "-c",
            "import numpy as np, fmnbench as fb; "
            "fb.fmn(np.random.default_rng(0).uniform(-1, 1, (1000, 2)))"],
        "fmnbench graph --random 1000": [
            *_fmnbench_command(), "graph", "--random", "1000",
            "--out", str(Path(os.environ.get("TMPDIR", "/tmp")) / "bench_cold_graph")],
    }
    walls = {}
    if a.commands:
        print("\nwhole process (fresh processes, one after the other; trees alternate):")
        for name, cmd in commands.items():
            runs = {t: [] for t in trees}
            for _ in range(a.commands):
                for t, tree in trees.items():
                    runs[t].append(_fresh(cmd, tree)[:2])
            for t, rs in runs.items():
                walls[f"{t}: {name}"] = rs
                w, c = [x[0] for x in rs], [x[1] for x in rs]
                print(f"  {t:>8} {name:34s} wall median {statistics.median(w):.2f} s "
                      f"(runs {', '.join(f'{x:.2f}' for x in w)}), CPU median "
                      f"{statistics.median(c):.2f} s", flush=True)
    print(f"load average at end: {os.getloadavg()}")
    if a.json:
        Path(a.json).write_text(json.dumps(dict(rows=rows, commands=walls), indent=1))


if __name__ == "__main__":
    main()
