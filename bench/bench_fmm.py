"""Benchmark of fmnbench.multipole against fmm2d (fmm2dpy) and FMMLIB2D (pyfmmlib), side by
side, with a roofline-style account of its two heaviest stages.

    .venv/bin/python bench/bench_fmm.py [--n 1e6] [--eps 0.5e-6] [--repeats 5]
        [--peer-repeats 3] [--no-peers] [--json out.json]

N uniform sources in [-1, 1]^2 with mixed-sign charges; potential + gradient at the sources.
Reports the compile (cold) time separately from warm runs, medians over the repeats (per-stage
medians for the main case), the relative error against the direct sum on a sample of targets,
the scaling ladder 1e4, 1e5, 1e6 (and N) with its fitted log-log slope (of the medians), peak
memory (max RSS, before the peers run), and P2P / M2L against ceilings measured with the same
kernels on cache-resident regular work (bench/roofline.py). The peers run in a virtual
environment of their own (bench/peers.py builds ``.bench-peers/`` once: fmm2dpy needs
numpy < 2; skipped with a message when it cannot be built); each peer run is followed by one of
ours, so both see the same machine load, and the speedup is the ratio of their medians. Ours
builds its tree with its own leaf size (``fmm_leaf_size``, 32 at eps = 0.5e-6); the peers use
FMMLIB2D's table (15), so ours is also timed on that leaf size and that ratio printed too. Set
FMNBENCH_OFFLINE_CACHE=0 for a compile time without Taichi's on-disk kernel cache.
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
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmnbench.multipole import driver as F
from fmnbench.tree.build import leaf_size_for_eps


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def sample_error(x, q, pot, grad, idx):
    pd, gd = F.direct(x, q, x[idx])
    return rel(pot[idx], pd), rel(grad[idx], gd)


def roofline(F, x, q, eps, stages, p, report):
    """P2P and M2L against the ceilings of bench/roofline.py (same kernels, in cache)."""
    from roofline import m2l_ceiling, p2p_ceiling, work_of_plan

    work = work_of_plan(F.plan(x, q, eps=eps))
    pairs_s, trans_s = p2p_ceiling(), m2l_ceiling(p)
    cmadd = p * p + 2 * p
    rows = [("p2p", work["p2p_pairs"], "pairs", pairs_s, stages["p2p"]),
            ("m2l", work["m2l_translations"], "translations", trans_s, stages["m2l"])]
    print(f"roofline (this CPU, all threads; ceilings = the same kernels on cache-resident "
          f"regular work): P2P {pairs_s / 1e9:.2f} G pairs/s; M2L {trans_s / 1e6:.2f} M "
          f"translations/s = {trans_s * cmadd / 1e9:.1f} G complex multiply-adds/s (p = {p})")
    report["roofline"] = {"p2p_pairs_per_s": pairs_s, "m2l_translations_per_s": trans_s,
                          "m2l_complex_madds_per_s": trans_s * cmadd, "stages": {}}
    for name, count, unit, rate, measured in rows:
        ideal = count / rate
        report["roofline"]["stages"][name] = {"work": count, "unit": unit, "ceiling_s": ideal,
                                              "measured_s": measured}
        print(f"  {name}: {count:.3e} {unit}; at the ceiling {ideal:.3f} s, measured "
              f"{measured:.3f} s ({measured / ideal:.2f}x the ceiling)")
    other = sum(v for k, v in stages.items() if k not in ("p2p", "m2l", "total"))
    print(f"  the other stages (tree, lists, p2m, m2m, p2l, l2l, l2p, m2p): {other:.3f} s")


def compare_peers(args, x, q, eps, res, idx, ours_ladder, report):
    """fmm2d and pyfmmlib in their own venv (bench/peers.py), each run followed by one of
    ours so that both see the same machine load; speed-ups are ratios of the medians."""
    from peers import peer_python, run_peer

    py, why = peer_python()
    if py is None:
        print(f"peers skipped: {why}")
        return
    table_leaf = leaf_size_for_eps(eps)
    for which in ("fmm2d", "pyfmmlib"):
        theirs, ours, ours_table = [], [], []
        for _ in range(max(1, args.peer_repeats)):
            dt, pp, pg = run_peer(py, which, x, q, eps)
            theirs.append(dt)
            t = time.perf_counter()
            F.fmm(x, q, eps=eps)
            ours.append(time.perf_counter() - t)
            t = time.perf_counter()
            F.fmm(x, q, eps=eps, leaf_size=table_leaf)
            ours_table.append(time.perf_counter() - t)
        dt, ours_again = statistics.median(theirs), statistics.median(ours)
        ours_tab = statistics.median(ours_table)
        e1, e2 = sample_error(x, q, pp, pg, idx)
        report[which] = {"seconds": dt, "ours_right_after_s": ours_again,
                         "speedup": dt / ours_again, "speedup_vs_ladder": dt / ours_ladder,
                         "ours_table_leaf_s": ours_tab, "speedup_table_leaf": dt / ours_tab,
                         "rel_err": {"potential": e1, "gradient": e2},
                         "ours_vs_peer": {"potential": rel(res.potential, pp),
                                          "gradient": rel(res.gradient, pg)}}
        print(f"{which} (eps {eps:g}): {dt:.2f} s, ours right after each: {ours_again:.2f} s "
              f"(medians of {len(theirs)}) -> speedup {dt / ours_again:.1f}x "
              f"({dt / ours_ladder:.1f}x against the ladder median); its rel. error: "
              f"potential {e1:.2e}, gradient {e2:.2e}")
        print(f"  {which} against ours on the peers' own leaf size ({table_leaf}, FMMLIB2D's "
              f"table; ours picks {F.fmm_leaf_size(F.nterms(eps))}): ours {ours_tab:.2f} s -> "
              f"speedup {dt / ours_tab:.1f}x")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1e6)
    ap.add_argument("--eps", type=float, default=0.5e-6)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--peer-repeats", type=int, default=3)
    ap.add_argument("--sample", type=int, default=1000)
    ap.add_argument("--no-peers", action="store_true")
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
    print(f"stages (s, medians; leaf size {F.fmm_leaf_size(res.p)}):", stages)
    idx = rng.choice(n, min(args.sample, n), replace=False)
    ep, eg = sample_error(x, q, res.potential, res.gradient, idx)
    report["ours_rel_err"] = {"potential": ep, "gradient": eg}
    print(f"ours rel. L2 error on {len(idx)} targets: potential {ep:.2e}, gradient {eg:.2e}")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    report["peak_rss_gb_ours"] = rss
    print(f"peak RSS (ours, whole process): {rss:.2f} GB")

    roofline(F, x, q, eps, stages, res.p, report)
    if not args.no_peers:
        compare_peers(args, x, q, eps, res, idx, times[n], report)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
