"""Where a fresh process's first call goes, kernel by kernel: front end, compile, run.

Runs one stage (``fmm``, ``fmn``, ``graph``: what ``fmnbench graph`` computes, the FMN and its
metrics) in a fresh process with Taichi's ``Kernel`` wrapped by timers:

(``graph``: the ``fmnbench graph --random N`` command, run in the process.)

* ``front``: ``Kernel.materialize``, Taichi's Python AST transform into its IR (per kernel
  instance, once per process);
* ``first``: the first launch of that instance: the offline-cache look-up, the JIT of the
  cached LLVM IR to machine code (or a full compile when the cache misses) and the run;
* ``warm``: the median of the same instance's launches in ``--warm`` further calls of the
  stage (the run alone), so ``first - warm`` is about the compile.

Each figure is given as wall and process CPU seconds (user + sys, all threads: on a loaded
machine the CPU time is the steadier one).

    python bench/bench_cold_kernels.py --stage fmm --n 1e6 [--warm 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import subprocess
import sys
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stage", default="fmm", choices=("fmm", "fmn", "graph"))
    ap.add_argument("--n", default="1e6")
    ap.add_argument("--warm", type=int, default=2)
    ap.add_argument("--json", default=None)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.stage, _count(a.n), a.warm)))
        return
    res = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", "--stage",
                          a.stage, "--n", a.n, "--warm", str(a.warm)], capture_output=True,
                         text=True, check=True)
    r = json.loads(res.stdout.strip().splitlines()[-1])
    print(f"stage {r['stage']} N={r['n']}: import {r['import_s'][0]:.3f} s, init "
          f"{r['init_s'][0]:.3f} s; first call {r['cold'][0]:.3f} s wall / {r['cold'][1]:.3f} s "
          f"CPU; warm {r['warm'][0]:.3f} s / {r['warm'][1]:.3f} s CPU; cold/warm "
          f"{r['cold'][0] / r['warm'][0]:.2f} (wall)")
    print(f"{'kernel':>26} {'inst':>4} {'front s':>8} {'front cpu':>9} {'first s':>8} "
          f"{'first cpu':>9} {'warm s':>8} {'first-warm':>10} {'launches':>8}")
    tot = [0.0, 0.0, 0.0]
    for k in sorted(r["kernels"], key=lambda k: -(k["front"][1] + (k["first"] or [0, 0])[1])):
        first = k["first"] or [0.0, 0.0]
        w = k["warm"][0] or 0.0
        tot[0] += k["front"][1]
        tot[1] += first[1]
        tot[2] += first[0] - w
        print(f"{k['kernel']:>26} {k['instance']:>4} {k['front'][0]:8.3f} {k['front'][1]:9.3f} "
              f"{first[0]:8.3f} {first[1]:9.3f} {w:8.4f} {first[0] - w:10.3f} "
              f"{k['launches_per_call'] or 0:8.1f}")
    print(f"{len(r['kernels'])} kernel instances; front end {tot[0]:.3f} s CPU, first launches "
          f"{tot[1]:.3f} s CPU, first - warm {tot[2]:.3f} s wall")
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=1))


if __name__ == "__main__":
    main()
