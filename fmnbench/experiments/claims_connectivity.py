"""The Remarks' claim on network integrity in motion, checked against the seeded runs of
Figure 8 (:mod:`fmnbench.experiments.fig8`).

The paper suggests that obstacle potentials preventing the loss of basic connectivity (Zavlanos
& Pappas 2007, not harmonic) "can be adapted to the present context". Our harmonic adaptation
is the ``tether`` (:mod:`fmnbench.motion.keep_connected`). Every comparison is paired per run
(same robots, same scenario, different methods) with a seeded 95 % bootstrap interval
(:mod:`fmnbench.core.stats`), run values pooled over fig8's scenarios. The verdict: the tether
keeps UDG(R) connected more often than the plain motion and never less than Ji-Egerstedt's
non-harmonic law; the price in goal progress against ``none``, ``ji-egerstedt`` and ``lambda2``
is listed beside it (it decides nothing: it is the price).
"""

from __future__ import annotations

import numpy as np

from ..core.seeds import rng
from ..core.stats import FAILS, HOLDS, combine, paired_verdict

QUOTE = ("Combining this local approach with a separate (perhaps similar) routing protocol to "
         "handle wide-area network traffic and obstacle potentials that prevent deterioration "
         "of basic connectivity can ensure network integrity and basic quality of service "
         "(QoS). [...] [Zavlanos & Pappas] shows how to construct artificial potentials that "
         "discourage loss of connectivity. Although these fields are not harmonic, it is "
         "plausible that this idea can be adapted to the present context.")


def load_summary(sources=None, out=".", quick=False, progress=False) -> tuple[dict, str]:
    """The fig8 study's summary: from ``<sources>/fig8`` when that holds one, else computed
    into ``<out>/fig8`` at the run's size (``quick``). Returns (summary, where it came from)."""
    from .common import saved_or_computed
    from .fig8 import run

    return saved_or_computed(sources, "fig8", "summary.json", out,
                             lambda where: run(where, quick=quick, progress=progress))


def connectivity_claims(summary: dict, source: str, seed: int) -> list[dict]:
    """The claim (``id``, ``quote``, ``verdict``, ``paired``, ``measured``)."""
    methods = summary["methods"]
    runs = [r for per_scenario in summary["per_run"] for r in per_scenario]
    streams = iter(range(1000))

    def col(m, key):
        return np.array([float(r[m][key]) for r in runs])

    def verdict(diffs, label):
        return paired_verdict(diffs, rng(seed, "bootstrap", 7000 + next(streams)), label)

    if "tether" not in methods:
        return []
    deciding = []
    if "none" in methods:
        deciding.append(verdict(col("tether", "connected_fraction")
                                - col("none", "connected_fraction"),
                                "steps with UDG(R) connected: tether - none"))
    others = [m for m in methods if m != "tether"]
    beside = []
    for m in others:
        if m == "ji-egerstedt":
            d = col("tether", "connected_fraction") - col(m, "connected_fraction")
            beside.append(verdict(d, f"steps with UDG(R) connected: tether - {m}"))
    for m in others:
        beside.append(verdict(col("tether", "final_at_goal") - col(m, "final_at_goal"),
                              f"price: robots at a goal at the end, tether - {m}"))
    always = {m: int(col(m, "always_connected").sum()) for m in methods}
    # the report's three words: a tie (not shown better than none) does not hold
    verdict_all = HOLDS if combine(deciding) == HOLDS else FAILS
    if verdict_all == HOLDS and always["tether"] < len(runs):
        verdict_all = "holds partly"  # better than none, but some run lost connectivity
    means = {m: {k: float(np.mean(col(m, k))) for k in
                 ("connected_fraction", "final_at_goal", "mean_lambda2", "max_cut_off",
                  "path_length", "median_step_s")} for m in methods}
    goal_ratio = {m: (means["tether"]["final_at_goal"] / means[m]["final_at_goal"]
                      if means[m]["final_at_goal"] > 0 else None) for m in others}
    return [{
        "id": "connectivity_keeping_potentials",
        "quote": QUOTE,
        "verdict": verdict_all,
        "paired": deciding + beside,
        "paired_note": ("Paired per-run comparisons over fig8's runs (each run and scenario: "
                        "one value per method from the same start; 95 % bootstrap interval). "
                        "The first row decides; the rest are listed beside it (the price in "
                        "goal progress decides nothing):"),
        "measured": {"source": source, "runs_times_scenarios": len(runs),
                     "scenarios": summary["scenarios"], "robots": summary["robots"],
                     "steps": summary["steps"], "range": summary["range"],
                     "runs_connected_at_every_step": always,
                     "tether_goal_fraction_over_other": goal_ratio,
                     "mean_over_runs": means},
        "scope": f"{summary['robots']} robots, R = {summary['range']}, "
                 f"{summary['runs']} runs of each of {', '.join(summary['scenarios'])}",
        "note": "holds: tether connected more often than none and connected at every step of "
                "every run; partly: more often, not always",
    }]
