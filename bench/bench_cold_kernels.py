"""Where a fresh process's first call goes, kernel by kernel: front end, compile, run.

Runs one stage (``fmm``: ``fb.fmm`` at eps 0.5e-6; ``fmn``: ``fb.fmn``; ``graph``: the
``fmnbench graph --random N`` command itself, in the process) on N uniform points in a fresh
process, with Taichi's ``Kernel`` wrapped by timers:

* ``front``: ``Kernel.materialize``, Taichi's Python AST transform into its IR (per kernel
  instance, once per process);
* ``first``: the first launch of that instance: the offline-cache look-up, the JIT of the
  cached LLVM IR to machine code (or a full compile when the cache misses) and the run;
* ``warm``: the median of the same instance's launches in ``--warm`` further calls of the
  stage (the run alone); ``prepare`` = front + first - warm: what the instance cost the
  process beyond its run.

Each figure is given as wall and process CPU seconds (user + sys, all threads: on a loaded
machine the CPU time is the steadier one).

    python bench/bench_cold_kernels.py --stage fmm --n 1e6 [--warm 2] [--json out.json]
                                       [--baseline /path/to/another/checkout]

``--baseline`` runs the same stage right after with that checkout's ``fmnbench`` first on
``PYTHONPATH`` (e.g. ``git archive`` of an older commit) and prints both kernels' costs.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FMM_EPS = 0.5e-6


def _count(text: str) -> int:
    return int(float(text))


def _clock():
    return time.perf_counter(), time.process_time()


def child(stage: str, n: int, warm: int) -> dict:
    t0 = _clock()
    import numpy as np
    from taichi.lang import kernel_impl

    import fmnbench as fb
    from fmnbench.core.runtime import ensure_init

    t1 = _clock()
    ensure_init()
    t2 = _clock()
    rows: dict = collections.defaultdict(lambda: dict(front=[0.0, 0.0], first=None, runs=[]))
    phase = {"warm": False}
    materialize = kernel_impl.Kernel.materialize
    launch = kernel_impl.Kernel.launch_kernel

    def timed_materialize(self, key=None, args=None, arg_features=None):
        if key is not None and key in self.compiled_kernels:
            return materialize(self, key, args, arg_features)
        s = _clock()
        out = materialize(self, key, args, arg_features)
        e = _clock()
        row = rows[self.func.__name__, key[1] if key else 0]
        row["front"] = [row["front"][0] + e[0] - s[0], row["front"][1] + e[1] - s[1]]
        return out

    def timed_launch(self, t_kernel, *args):
        import taichi as ti

        s = _clock()
        out = launch(self, t_kernel, *args)
        ti.sync()
        e = _clock()
        key = next((k for k, v in self.compiled_kernels.items() if v is t_kernel), None)
        row = rows[self.func.__name__, key[1] if key else 0]
        dt = [e[0] - s[0], e[1] - s[1]]
        if row["first"] is None:
            row["first"] = dt
        elif phase["warm"]:
            row["runs"].append(dt)
        return out

    kernel_impl.Kernel.materialize = timed_materialize
    kernel_impl.Kernel.launch_kernel = timed_launch
    rng = np.random.default_rng(np.random.SeedSequence(n))
    pts = rng.uniform(-1.0, 1.0, (n, 2))
    if stage == "fmm":
        q = np.random.default_rng(1).standard_normal(n)

        def call():
            return fb.fmm(pts, q, eps=FMM_EPS)
    elif stage == "fmn":
        def call():
            return fb.fmn(pts)
    else:  # the CLI command itself, in this process (its output folder is a temporary one)
        import tempfile

        from fmnbench.cli.main import cli
        out = tempfile.mkdtemp(prefix="bench_cold_kernels_")

        def call():
            cli.main(["graph", "--random", str(n), "--out", out], standalone_mode=False)
    s = _clock()
    call()
    e = _clock()
    cold = [e[0] - s[0], e[1] - s[1]]
    phase["warm"] = True
    warms = []
    for _ in range(warm):
        s = _clock()
        call()
        e = _clock()
        warms.append([e[0] - s[0], e[1] - s[1]])
    out = []
    for (name, inst), r in rows.items():
        runs = r["runs"]
        out.append(dict(kernel=name, instance=inst, front=r["front"], first=r["first"],
                        warm=[statistics.median(x[0] for x in runs) if runs else None,
                              statistics.median(x[1] for x in runs) if runs else None],
                        launches_per_call=len(runs) / warm if warm else None))
    return dict(stage=stage, n=n, import_s=[t1[0] - t0[0], t1[1] - t0[1]],
                init_s=[t2[0] - t1[0], t2[1] - t1[1]], cold=cold,
                warm=[statistics.median(w[0] for w in warms),
                      statistics.median(w[1] for w in warms)] if warms else None, kernels=out)


def _run(a, tree: str | None) -> dict:
    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = tree + os.pathsep + env.get("PYTHONPATH", "")
    res = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", "--stage",
                          a.stage, "--n", a.n, "--warm", str(a.warm)], capture_output=True,
                         text=True, check=True, env=env, cwd=tempfile.gettempdir())
    return json.loads(res.stdout.strip().splitlines()[-1])


def _prepare_cpu(k: dict) -> float:
    """CPU seconds a kernel instance cost the process beyond its run: front end + first
    launch - a warm launch."""
    first = (k["first"] or [0.0, 0.0])[1]
    return k["front"][1] + first - (k["warm"][1] or 0.0)


def _report(name: str, r: dict) -> None:
    print(f"{name}: stage {r['stage']} N={r['n']}: import {r['import_s'][0]:.3f} s, init "
          f"{r['init_s'][0]:.3f} s; first call {r['cold'][0]:.3f} s wall / {r['cold'][1]:.3f} s "
          f"CPU; warm {r['warm'][0]:.3f} s / {r['warm'][1]:.3f} s CPU; cold/warm "
          f"{r['cold'][0] / r['warm'][0]:.2f} wall, {r['cold'][1] / r['warm'][1]:.2f} CPU")
    print(f"{'kernel':>26} {'inst':>4} {'front cpu':>9} {'first s':>8} {'first cpu':>9} "
          f"{'warm s':>8} {'warm cpu':>8} {'prepare cpu':>11} {'launches':>8}")
    for k in sorted(r["kernels"], key=lambda k: -_prepare_cpu(k)):
        first = k["first"] or [0.0, 0.0]
        print(f"{k['kernel']:>26} {k['instance']:>4} {k['front'][1]:9.3f} {first[0]:8.3f} "
              f"{first[1]:9.3f} {k['warm'][0] or 0.0:8.4f} {k['warm'][1] or 0.0:8.4f} "
              f"{_prepare_cpu(k):11.3f} {k['launches_per_call'] or 0:8.1f}")
    print(f"{len(r['kernels'])} kernel instances; front end "
          f"{sum(k['front'][1] for k in r['kernels']):.3f} s CPU, prepare (front + first - warm) "
          f"{sum(_prepare_cpu(k) for k in r['kernels']):.3f} s CPU")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stage", default="fmm", choices=("fmm", "fmn", "graph"))
    ap.add_argument("--n", default="1e6")
    ap.add_argument("--warm", type=int, default=2)
    ap.add_argument("--json", default=None)
    ap.add_argument("--baseline", default=None,
                    help="another checkout, run right after (its fmnbench first on the path)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.stage, _count(a.n), a.warm)))
        return
    print(f"load average at start: {os.getloadavg()}")
    runs = {"this": _run(a, None)}
    if a.baseline:
        runs["baseline"] = _run(a, a.baseline)
    for name, r in runs.items():
        _report(name, r)
    if a.baseline:
        print("\nprepare CPU s per kernel (front end + first launch - warm launch):")
        this, base = ({k["kernel"]: _prepare_cpu(k) for k in r["kernels"]}
                      for r in (runs["this"], runs["baseline"]))
        for name in sorted(set(this) | set(base), key=lambda n: -max(this.get(n, 0.0),
                                                                      base.get(n, 0.0))):
            t, b = this.get(name), base.get(name)
            print(f"{name:>26} {'-' if t is None else f'{t:.3f}':>8} "
                  f"{'-' if b is None else f'{b:.3f}':>8}")
        print(f"{'all':>26} {sum(this.values()):8.3f} {sum(base.values()):8.3f}")
    print(f"load average at end: {os.getloadavg()}")
    if a.json:
        Path(a.json).write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
