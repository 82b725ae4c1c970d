"""Benchmark of fmnbench.multipole against pyfmmlib's lfmm2dparttarg (FMMLIB2D), side by side.

    .venv/bin/python bench/bench_fmm.py [--n 1e6] [--eps 0.5e-6] [--repeats 5]
        [--pyfmmlib-repeats 1] [--no-pyfmmlib] [--json out.json]

N uniform sources in [-1, 1]^2 with mixed-sign charges; potential + gradient at the sources.
Reports the compile (cold) time separately from warm runs, medians over the repeats (per-stage
medians for the main case), the relative error against the direct sum on a sample of targets,
the scaling ladder 1e4, 1e5, 1e6 with its fitted log-log slope (of the medians), and peak memory
(max RSS, measured before pyfmmlib runs). pyfmmlib and our FMM then run alternately, each
pyfmmlib run followed by one of ours, so that both see the same machine load; the speedup is
the ratio of their medians. Set FMNBENCH_OFFLINE_CACHE=0 for a compile time without Taichi's
on-disk kernel cache.
"""

import argparse
import json
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fmnbench import multipole as F


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def pyfmmlib_run(x, q):
    import pyfmmlib

    n = len(x)
    t = time.perf_counter()
    out = pyfmmlib.lfmm2dparttarg(
        2, np.asfortranarray(x.T), 1, q.astype(complex), 0, np.zeros(n, complex),
        np.zeros((2, n)), 1, 1, 0, 0, np.zeros((2, 1)), 0, np.zeros(1, complex), 0,
        np.zeros((2, 1), complex), 0, np.zeros((3, 1), complex))
    dt = time.perf_counter() - t
    if out[0] != 0:
        raise RuntimeError(f"pyfmmlib ier={out[0]}")
    return dt, out[1].real, out[2].T.real


def sample_error(x, q, pot, grad, idx):
    pd, gd = F.direct(x, q, x[idx])
    return rel(pot[idx], pd), rel(grad[idx], gd)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1e6)
    ap.add_argument("--eps", type=float, default=0.5e-6)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--pyfmmlib-repeats", type=int, default=1)
    ap.add_argument("--sample", type=int, default=1000)
    ap.add_argument("--no-pyfmmlib", action="store_true")
    ap.add_argument("--json", type=str, default=None)
    args = ap.parse_args()
    n, eps = int(args.n), args.eps
    rng = np.random.default_rng(0)
    report = {"n": n, "eps": eps}

    # compile (cold) vs warm on a small problem
    xs = rng.uniform(-1, 1, (10_000, 2))
    qs = rng.normal(size=len(xs))
    t = time.perf_counter()
    F.fmm(xs, qs, eps=eps)
    F.direct(xs[:10], qs[:10])
    cold = time.perf_counter() - t
    t = time.perf_counter()
    F.fmm(xs, qs, eps=eps)
    warm_small = time.perf_counter() - t
    report["compile_s"] = cold - warm_small
    print(f"compile (first call minus warm call, N=1e4): {cold - warm_small:.2f} s")

    # scaling ladder
    ladder = [10**k for k in range(4, 7) if 10**k <= n] or [n]
    if n not in ladder:
        ladder.append(n)
    times = {}
    for m in ladder:
        x = rng.uniform(-1, 1, (m, 2))
        q = rng.normal(size=m)
        runs = []
        for _ in range(max(1, args.repeats)):
            t = time.perf_counter()
            res = F.fmm(x, q, eps=eps, return_timings=True)
            runs.append((time.perf_counter() - t, res.timings))
        times[m] = statistics.median(r[0] for r in runs)
        print(f"N={m:>8d}: median {times[m]:.3f} s, min {min(r[0] for r in runs):.3f} s"
              f" over {len(runs)} runs  (p={res.p})")
    slope = float(np.polyfit(np.log(list(times)), np.log(list(times.values())), 1)[0]) \
        if len(times) > 1 else float("nan")
    report["ladder_s"] = {str(k): v for k, v in times.items()}
    report["slope"] = slope
    print(f"fitted log-log slope: {slope:.3f}")

    # the main case: x, q of size n from the ladder
    stages = {k: round(statistics.median(r[1][k] for r in runs), 4) for k in runs[0][1]}
    report["stages_s"] = stages
    report["ours_s"] = times[n]
    print("stages (s, medians):", stages)
    idx = rng.choice(n, min(args.sample, n), replace=False)
    ep, eg = sample_error(x, q, res.potential, res.gradient, idx)
    report["ours_rel_err"] = {"potential": ep, "gradient": eg}
    print(f"ours rel. L2 error on {len(idx)} targets: potential {ep:.2e}, gradient {eg:.2e}")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    report["peak_rss_gb_ours"] = rss
    print(f"peak RSS (ours, whole process): {rss:.2f} GB")

    if not args.no_pyfmmlib:
        try:
            import pyfmmlib  # noqa: F401
        except ImportError:
            print("pyfmmlib not installed: comparison skipped")
        else:
            theirs, ours = [], []
            for _ in range(max(1, args.pyfmmlib_repeats)):
                dt, pp, pg = pyfmmlib_run(x, q)
                theirs.append(dt)
                t = time.perf_counter()
                F.fmm(x, q, eps=eps)
                ours.append(time.perf_counter() - t)
            dt, ours_again = statistics.median(theirs), statistics.median(ours)
            e1, e2 = sample_error(x, q, pp, pg, idx)
            report.update(pyfmmlib_s=dt, ours_again_s=ours_again,
                          pyfmmlib_rel_err={"potential": e1, "gradient": e2},
                          speedup=dt / ours_again, speedup_vs_ladder=dt / times[n],
                          ours_vs_pyfmmlib={"potential": rel(res.potential, pp),
                                            "gradient": rel(res.gradient, pg)})
            print(f"pyfmmlib iprec=2: {dt:.2f} s, ours right after each: {ours_again:.2f} s"
                  f" (medians of {len(theirs)}) -> speedup {report['speedup']:.1f}x"
                  f" ({report['speedup_vs_ladder']:.1f}x against the ladder median)")
            print(f"pyfmmlib rel. error: potential {e1:.2e}, gradient {e2:.2e}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
