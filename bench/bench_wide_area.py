"""Wide-area routing on the FMN of scenario robots: reconfiguration after a failure set (each
domain's local update against the flat all-pairs recompute, interleaved), the cost of routing
a packet (hierarchical, flat, GPSR), and optionally a whole ``fmnbench routing`` run.

    python bench/bench_wide_area.py [--robots 1000] [--size 50] [--F 1] [--sets 10] [--whole]

Targets (issue 23): local reconfiguration <= 1 ms against the flat recompute's time; the whole
run <= 3 min at its default size, <= 20 s with --quick.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

import fmnbench as fb  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--size", type=int, default=50)
    ap.add_argument("--F", type=int, default=1)
    ap.add_argument("--sets", type=int, default=10)
    ap.add_argument("--pairs", type=int, default=500)
    ap.add_argument("--whole", action="store_true", help="also time fmnbench routing (+ --quick)")
    a = ap.parse_args(argv)

    from fmnbench.core.seeds import rng
    from fmnbench.experiments.wide_area_study import draw_failures
    from fmnbench.motion.scenario import load_scenario

    scen = load_scenario()
    pts = scen.sample_robots(a.robots, rng(20190410, "wide_area", 0))
    tree = fb.quadtree(pts, extra_points=scen.charges()[0])
    g = fb.fmn(pts, tree=tree)
    t0 = time.perf_counter()
    wa = fb.wide_area(g, fb.local_domains(tree, a.size), F=a.F)
    print(f"{a.robots} robots, {len(wa)} domains, F = {a.F}: build {time.perf_counter() - t0:.2f} s"
          f" (R3 plans {wa.plan_seconds:.2f} s), {len(wa.added_intra)} + {len(wa.added_inter)} "
          "links added")
    gen = np.random.default_rng(0)
    local, flat_s, border_s = [], [], []
    for _ in range(a.sets):  # interleaved: one local, one flat per failure set
        failed = draw_failures(wa, a.F, gen)
        st = wa.state(failed)
        local += st.local_seconds[st.local_seconds > 0].tolist()
        border_s.append(st.domain_seconds)
        flat_s.append(fb.flat_routing(wa.graph, failed).recompute_seconds)
    rows = [("local, per domain (median)", statistics.median(local) * 1e3),
            ("local, per domain (p95)", float(np.percentile(local, 95)) * 1e3),
            ("border graph / domain graph (median)", statistics.median(border_s) * 1e3),
            ("flat all-pairs recompute (median)", statistics.median(flat_s) * 1e3)]
    table([(r, f"{v:.3f}") for r, v in rows], ["reconfiguration", "ms"])
    pairs = gen.integers(0, a.robots, (a.pairs, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    st, flat, geo = wa.state(), fb.flat_routing(wa.graph), fb.gpsr(g)
    t0 = time.perf_counter()
    wa.next_hops()  # the batch's intra-domain table, built once per WideArea
    per = [("(batch table, once)", f"{(time.perf_counter() - t0) * 1e6:.0f} total")]
    for name, fn in (("hierarchical", lambda s, t: st.route(s, t)),
                     ("flat", flat.route), ("GPSR", geo.route)):
        t0 = time.perf_counter()
        for s, t in pairs.tolist():
            fn(s, t)
        per.append((name, f"{(time.perf_counter() - t0) / len(pairs) * 1e6:.0f}"))
    st_f = wa.state(failed)  # the last failure set: R3 detours in every domain
    for name, fn in (("hierarchical, batch (routes)", lambda: st.routes(pairs)),
                     ("hierarchical after failures, per packet",
                      lambda: [st_f.route(s, t) for s, t in pairs.tolist()]),
                     ("hierarchical after failures, batch", lambda: st_f.routes(pairs))):
        t0 = time.perf_counter()
        fn()
        per.append((name, f"{(time.perf_counter() - t0) / len(pairs) * 1e6:.0f}"))
    table(per, ["route", "us per packet"])
    if a.whole:
        from fmnbench.experiments.wide_area_study import run

        for quick in (True, False):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                run(d, quick=quick, progress=False)
                print(f"fmnbench routing{' --quick' if quick else ''}: "
                      f"{time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
