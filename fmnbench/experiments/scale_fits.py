"""When the log-log slopes of ``fmnbench scale`` can be read as growth rates: fits need
enough sizes over a wide enough span of N, and a slope below linear only measures fixed
per-call overheads (issue 24: ``scale --n 1e4`` gave slopes of 0.07-0.43)."""

from __future__ import annotations

import numpy as np

#: A log-log slope reads as a growth rate only when fitted over at least this many sizes ...
FIT_MIN_SIZES = 3
#: ... spanning at least this ratio of N (issue 24's rule for every fit against N).
FIT_MIN_SPAN = 10.0
#: Every timed stage does at least linear work in N, so a smaller slope measures fixed
#: per-call costs (launches, allocation, Python) rather than the algorithm.
OVERHEAD_SLOPE = 0.5
#: A fit whose slope between its two largest sizes differs from it by more than this is still
#: bending (fixed costs weigh at the small sizes: at 1e3-1e4 the FMM's local slopes run from
#: about 0.1 to 1.2), so its slope is no growth rate yet.
BEND_MAX = 0.25


def slope_fits(per_n, slopes: dict) -> dict:
    """Per stage of ``slopes`` (:func:`fmnbench.experiments.scale.fit_slopes` of ``per_n``,
    the study's per-N records): the N range and number of sizes it was fitted over, and
    whether it can be read as asymptotic (``asymptotic``; else ``why``:
    fewer than :data:`FIT_MIN_SIZES` sizes, a span under :data:`FIT_MIN_SPAN` x, a slope
    under :data:`OVERHEAD_SLOPE`, or one the two largest sizes bend by more than
    :data:`BEND_MAX`: fixed overheads dominate)."""
    out = {}
    for s, slope in slopes.items():
        pts = sorted((r["n"], r["median_s"][s]) for r in per_n if r["median_s"].get(s, 0) > 0)
        ns = [n for n, _ in pts]
        lo, hi = ns[0], ns[-1]
        (n1, t1), (n2, t2) = pts[-2:]
        last = float(np.log(t2 / t1) / np.log(n2 / n1))
        why = []
        if len(ns) < FIT_MIN_SIZES:
            why.append(f"{len(ns)} sizes (< {FIT_MIN_SIZES})")
        if hi / lo < FIT_MIN_SPAN:
            why.append(f"N spans {hi / lo:.3g}x (< {FIT_MIN_SPAN:g}x)")
        if slope < OVERHEAD_SLOPE:
            why.append(f"slope < {OVERHEAD_SLOPE:g}: fixed overheads dominate")
        elif len(ns) >= 3 and abs(last - slope) > BEND_MAX:
            why.append(f"slope still bending: {last:.2f} over the two largest N")
        out[s] = {"slope": slope, "n_min": lo, "n_max": hi, "sizes": len(ns),
                  "slope_largest_two": last,
                  "asymptotic": not why, "why": "; ".join(why) or None}
    return out


def slope_note(fits: dict) -> str | None:
    """The note a printout or figure of these slopes needs when some are not asymptotic."""
    bad = [s for s, f in fits.items() if not f["asymptotic"]]
    if not bad:
        return None
    return (f"slopes marked * ({', '.join(bad)}) are not asymptotic: a fit needs >= "
            f"{FIT_MIN_SIZES} sizes spanning >= {FIT_MIN_SPAN:g}x, and a slope under "
            f"{OVERHEAD_SLOPE:g} or one still bending at the largest sizes reflects fixed "
            "per-call overheads (larger N helps, e.g. --n 1e6; each reason and the slope "
            "over the two largest sizes are in scale.json's slope_fits)")
