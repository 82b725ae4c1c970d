"""The paper's dynamic claims, checked against the seeded motion runs of Figure 7.

Every comparison is paired per run (same robots, same motion, different families) with a
seeded 95 % bootstrap interval (:mod:`fmnbench.core.stats`). :func:`load_summary` reads the
``summary.json`` of the run's ``fmnbench reproduce fig7`` (``<sources>/fig7``) or computes one
into ``<out>/fig7`` at the run's size.
"""

from __future__ import annotations

import numpy as np

from ..core.seeds import rng
from ..core.stats import combine, paired_verdict

QUOTES = {
    "easily_updated": "as robots use the FMM to efficiently compute their motion according to a "
                      "navigation function supplied by a superposition of point charges, the FMN "
                      "is easily updated and efficiently represented.",
    "predictable_reconfiguration": "the FMM/FMN approach enables dynamic and predictable "
                                   "network topology reconfiguration with minimal cost and "
                                   "effort.",
    "anticipates_next_step": "FMNs are (re)formed by linking nearby charges in a way that "
                             "partially anticipates the next timestep of dynamical evolution.",
}


def load_summary(sources=None, out=".", quick=False, progress=False) -> tuple[dict, str]:
    """The fig7 study's summary: from ``<sources>/fig7`` when that holds one, else computed
    into ``<out>/fig7`` at the run's size (``quick``). Returns (summary, where it came from)."""
    from .common import saved_or_computed
    from .fig7 import run

    return saved_or_computed(sources, "fig7", "summary.json", out,
                             lambda where: run(where, quick=quick, progress=progress))


def dynamic_claims(summary: dict, source: str, seed: int) -> list[dict]:
    """The three claims (``id``, ``quote``, ``verdict``, ``paired``, ``measured``)."""
    runs = summary["per_run_means"]
    fams = summary["families"]
    stable = [f for f in fams if f.startswith("FMN(h=")]
    streams = iter(range(1000))

    def col(key):  # null in the saved JSON: an infinite median lifetime (fig7.NULL_REASONS)
        fill = np.inf if key.startswith("median_lifetime_") else np.nan
        return np.array([fill if r[key] is None else r[key] for r in runs], float)

    def verdict(diffs, label):
        return paired_verdict(diffs, rng(seed, "bootstrap", 5000 + next(streams)), label)

    means = {k: float(np.mean(col(k))) for k in runs[0]}
    # 1. easily updated: cheaper to rebuild than Gabriel, and (for the routing layer) as stable
    cost = [verdict(np.log(col("build_s_G") / col(f"build_s_{f}")),
                    f"log rebuild time G / {f}") for f in ("FMN", *stable)]
    stab = [verdict(col(f"survival_{f}") - col("survival_G"), f"link survival {f} - G")
            for f in ("FMN", *stable)]
    # 2. predictable reconfiguration: the next graph foreseen from x + v dt as well as G's
    pred = [verdict(col(f"predictability_{f}") - col("predictability_G"),
                    f"predictability {f} - G") for f in ("FMN", *stable)]
    # 3. anticipates: the graph on x + v dt predicts the next graph better than today's does
    anti = [verdict(col(f"predictability_{f}") - col(f"jaccard_{f}"),
                    f"{f}: predictability - Jaccard with the previous step")
            for f in ("FMN", *stable)]
    note = ("Paired per-run comparisons (each run: the mean over its steps; 95 % bootstrap "
            "interval; the paper's FMN decides the verdict, the stable FMN variants are "
            "listed beside it):")
    measured = {"source": source, "runs": len(runs), "robots": summary["robots"],
                "steps": summary["steps"], "mean_over_runs": means}
    kinds = []
    if summary.get("kinds"):  # the stable FMN on every kind of motion, paired per run
        kinds = [row for k in summary["kinds"].values() for row in k["paired"]]
        measured["kinds"] = {k: {"survival_mean": v["survival_mean"],
                                 "eff_per_edge_vs_fmn": v["eff_per_edge_vs_fmn"],
                                 "build_vs_fmn": v["build_vs_fmn"], "runs": v["runs"]}
                             for k, v in summary["kinds"].items()}
    # index 0 of each list is the paper's FMN: the verdicts; the stable variants are beside it
    return [
        {"id": "easily_updated", "quote": QUOTES["easily_updated"],
         "verdict": combine([cost[0], stab[0]]), "paired": cost + stab + kinds,
         "paired_note": note, "measured": measured,
         "note": "Rebuild cost and link survival of the paper's FMN against Gabriel (the "
                 "verdict), with the stable FMN variants beside it"
                 + ("; then, on every kind of motion (fmnbench.motion.kinds), the stable FMN "
                    f"(h = {summary.get('kinds_h')}) against the FMN and Gabriel and its hop "
                    "efficiency per edge against 0.95x the FMN's, paired per run" if kinds
                    else "") + "."},
        {"id": "predictable_reconfiguration", "quote": QUOTES["predictable_reconfiguration"],
         "verdict": combine([pred[0], cost[0]]), "paired": pred + cost[:1], "paired_note": note,
         "measured": measured},
        {"id": "anticipates_next_step", "quote": QUOTES["anticipates_next_step"],
         "verdict": combine(anti[:1]), "paired": anti, "paired_note": note,
         "measured": measured},
    ]
