"""When the log-log slopes of ``fmnbench scale`` can be read as growth rates: fits need
enough sizes over a wide enough span of N, and a slope below linear only measures fixed
per-call overheads (issue 24: ``scale --n 1e4`` gave slopes of 0.07-0.43)."""

from __future__ import annotations

#: A log-log slope reads as a growth rate only when fitted over at least this many sizes ...
FIT_MIN_SIZES = 3
#: ... spanning at least this ratio of N (issue 24's rule for every fit against N).
FIT_MIN_SPAN = 10.0
#: Every timed stage does at least linear work in N, so a smaller slope measures fixed
#: per-call costs (launches, allocation, Python) rather than the algorithm.
OVERHEAD_SLOPE = 0.5


def slope_fits(per_n, slopes: dict) -> dict:
    """Per stage of ``slopes`` (:func:`fmnbench.experiments.scale.fit_slopes` of ``per_n``,
    the study's per-N records): the N range and number of sizes it was fitted over, and
    whether it can be read as asymptotic (``asymptotic``; else ``why``:
    fewer than :data:`FIT_MIN_SIZES` sizes, a span under :data:`FIT_MIN_SPAN` x, or a slope
    under :data:`OVERHEAD_SLOPE`, dominated by fixed overheads)."""
    out = {}
    for s, slope in slopes.items():
        ns = [r["n"] for r in per_n if r["median_s"].get(s, 0) > 0]
        lo, hi = min(ns), max(ns)
        why = []
        if len(ns) < FIT_MIN_SIZES:
            why.append(f"{len(ns)} sizes (< {FIT_MIN_SIZES})")
        if hi / lo < FIT_MIN_SPAN:
            why.append(f"N spans {hi / lo:.3g}x (< {FIT_MIN_SPAN:g}x)")
        if slope < OVERHEAD_SLOPE:
            why.append(f"slope < {OVERHEAD_SLOPE:g}: fixed overheads dominate")
        out[s] = {"slope": slope, "n_min": lo, "n_max": hi, "sizes": len(ns),
                  "asymptotic": not why, "why": "; ".join(why) or None}
    return out


def slope_note(fits: dict) -> str | None:
    """The note a printout or figure of these slopes needs when some are not asymptotic."""
    bad = [s for s, f in fits.items() if not f["asymptotic"]]
    if not bad:
        return None
    return (f"slopes marked * ({', '.join(bad)}) are not asymptotic: a fit needs >= "
            f"{FIT_MIN_SIZES} sizes spanning >= {FIT_MIN_SPAN:g}x, and a slope under "
            f"{OVERHEAD_SLOPE:g} only reflects fixed per-call overheads (use larger N, "
            "e.g. --n 1e6)")
