"""fig8's runs with the tether's protected-link variants (issue 22): does the fast candidate
source (the last FMN, ``rfmn``) with the incremental forest (``taut`` 0.5) protect the same
connectivity, and reach the goals as well, as the exact MSF refresh over Delaunay candidates
(``msf``, ``taut`` 0: the first design)?

    python bench/bench_keep_links.py [--runs 10] [--quick] [--variants ...] [--json out.json]

Per variant, over fig8's runs of each scenario (the same seeded robots for every variant, fig8's
own ``_run``): runs connected at every step, the smallest fraction of steps connected, the mean
final at-goal fraction, the mean path length, and the median keep seconds per step. ``none``
and ``lambda2`` are the references (``tether`` must reach >= 0.9x ``lambda2``'s goals).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table  # noqa: E402

#: name -> (method, keep_links, keep_taut)
VARIANTS = {
    "none": ("none", "rfmn", 0.5),
    "lambda2": ("lambda2", "rfmn", 0.5),
    "tether rfmn taut 0.5": ("tether", "rfmn", 0.5),
    "tether msf taut 0.5": ("tether", "msf", 0.5),
    "tether rfmn taut 0": ("tether", "rfmn", 0.0),
    "tether msf taut 0": ("tether", "msf", 0.0),
}


def main():
    from fmnbench.experiments import fig8

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=None, help="default: fig8's")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    cfg = fig8.load_fig8_config(quick=args.quick)
    runs = args.runs or cfg["runs"]
    rows, out = [], {}
    for name in args.variants.split(","):
        method, links, taut = VARIANTS[name]
        c = dict(cfg, methods=[method], keep_links=links, keep_taut=taut, gif_scenario=-1)
        t0 = time.perf_counter()
        per = [[fig8.run_numbers(fig8._run(c, i, s), [method])[method] for i in range(runs)]
               for s in range(len(c["scenarios"]))]
        wall = time.perf_counter() - t0
        flat = [r for p in per for r in p]
        res = {
            "always_connected": f"{sum(r['always_connected'] for r in flat)}/{len(flat)}",
            "min_connected_fraction": min(r["connected_fraction"] for r in flat),
            "final_at_goal": [float(np.mean([r["final_at_goal"] for r in p])) for p in per],
            "path_length": [float(np.mean([r["path_length"] for r in p])) for p in per],
            "median_keep_ms": 1e3 * float(np.median([r["median_keep_s"] for r in flat])),
            "wall_s": wall,
        }
        out[name] = res
        rows.append([name, res["always_connected"], f"{res['min_connected_fraction']:.3f}",
                     " / ".join(f"{v:.3f}" for v in res["final_at_goal"]),
                     " / ".join(f"{v:.3f}" for v in res["path_length"]),
                     f"{res['median_keep_ms']:.1f}", f"{wall:.0f}"])
        print(name, res, flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(out, indent=1))
    print()
    table(rows, ["variant", "always connected", "min conn. frac", "final at goal (per scen.)",
                 "path length", "keep ms/step", "wall s"])


if __name__ == "__main__":
    main()
