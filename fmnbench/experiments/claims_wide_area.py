"""The Remark on wide-area routing, checked against a ``fmnbench routing`` run.

"Combining this local approach with a separate (perhaps similar) routing protocol to handle
wide-area network traffic ... can ensure network integrity and basic quality of service." We
read *network integrity* as every source–target pair of the demand delivered end to end after
every failure set of <= F links per domain and per domain pair (where the design can protect:
R3-planned domains, pairs with F + 1 links), and *basic quality of service* as a max link
utilisation within :data:`MLU_BOUND` times that of flat shortest paths recomputed on the same
surviving graph. Per family, paired over the failure sets (same failed links, same pairs):
the delivered fraction minus GPSR's and the MLU ratio's margin below the bound, each with a
bootstrap interval (:mod:`fmnbench.core.stats`).

:func:`load_summary` reads ``wide_area.json`` from the run's ``<sources>/routing`` or, when
there is none, computes one into ``<out>/routing`` at the run's size.
"""

from __future__ import annotations

import numpy as np

QUOTES = {
    "wide_area_integrity": "Combining this local approach with a separate (perhaps similar) "
                           "routing protocol to handle wide-area network traffic ... can ensure "
                           "network integrity and basic quality of service.",
}

#: Max link utilisation, as a multiple of flat shortest paths' on the same graph and failures,
#: up to which the hierarchical routing's QoS counts as basic.
MLU_BOUND = 2.0


def load_summary(sources=None, out=".", quick=False, progress=False) -> tuple[dict, str]:
    """The routing study's summary: from ``<sources>/routing`` when that holds one, else computed
    into ``<out>/routing`` at the run's size (``quick``). Returns (summary, where it came from)."""
    from .common import saved_or_computed
    from .wide_area_study import run

    return saved_or_computed(sources, "routing", "wide_area.json", out,
                             lambda where: run(where, quick=quick, progress=progress))


def _rows(summary: dict, fam: str) -> list[dict]:
    """Every summary row of ``fam``: each F of each trial, then each motion snapshot."""
    per_f = summary["families"][fam]
    rows = [r for F in per_f for r in per_f[F]]
    for snap in summary.get("snapshots", {}).values():
        rows += snap.get(fam, [])
    return rows


def _reconfiguration(rows: list[dict]) -> dict:
    """The worst row's reconfiguration times (ms; wall of the run, reported, not graded):
    local per domain and after one inter-domain link failure (median, max), the flat
    recompute (median), and the least share of single-link updates within 1 ms of CPU."""
    out = {}
    for key, name, pick in (("reconfig_local_s_median", "reconfig_local_ms_median", max),
                            ("reconfig_inter_single_s_median", "reconfig_inter_link_ms_median",
                             max),
                            ("reconfig_inter_single_s_max", "reconfig_inter_link_ms_max", max),
                            ("flat_recompute_s_median", "flat_recompute_ms_median", max),
                            ("reconfig_inter_single_cpu_share_within_1ms",
                             "reconfig_inter_link_cpu_share_within_1ms", min)):
        vals = [r[key] for r in rows if r.get(key) is not None]
        if vals:
            v = pick(vals)
            out[name] = v if "share" in key else v * 1e3
    return out


def wide_area_claims(summary: dict, source: str = "", seed: int = 20190410) -> list[dict]:
    from ..core.seeds import rng
    from ..core.stats import HOLDS, combine, paired_verdict

    gen = rng(seed, "bootstrap")
    per_family, paired, graded, worst = {}, [], [], 1.0
    for fam in summary["families"]:
        d_h, d_g, margin = [], [], []
        for r in _rows(summary, fam):
            d_h += r["delivered"][1:]
            d_g += r["gpsr_delivered"][1:]
            margin += [MLU_BOUND - m / f for m, f in zip(r["mlu"][1:], r["mlu_flat"][1:])
                       if f > 0]
        if not d_h or not margin:
            continue
        vs_gpsr = paired_verdict(np.array(d_h) - np.array(d_g), gen,
                                 f"{fam}: delivered, hierarchical + R3 minus GPSR")
        qos = paired_verdict(np.array(margin), gen,
                             f"{fam}: {MLU_BOUND:g} minus MLU / flat shortest paths' MLU")
        paired += [vs_gpsr, qos]
        graded.append(qos)
        worst = min(worst, min(d_h))
        per_family[fam] = {"failure_sets": len(d_h), "delivered_min": min(d_h),
                           "gpsr_delivered_min": min(d_g),
                           "mlu_over_flat_mean": MLU_BOUND - qos["mean"],
                           **_reconfiguration(_rows(summary, fam))}
    qos_all = combine(graded) if graded else "does not hold"
    full = bool(per_family) and worst >= 1.0 - 1e-12
    verdict = ("holds" if full and qos_all == HOLDS else
               "holds partly" if full or qos_all == HOLDS else "does not hold")
    return [{
        "id": "wide_area_integrity", "quote": QUOTES["wide_area_integrity"], "verdict": verdict,
        "paired": paired,
        "paired_note": "Paired over the failure sets (same failed links, same pairs; every F, "
                       "trial and motion snapshot pooled): mean difference and its 95 % "
                       "bootstrap interval.",
        "measured": {"per_family": per_family, "delivered_min_all_families": worst,
                     "mlu_bound_vs_flat": MLU_BOUND},
        "scope": f"{summary['robots']} scenario robots, {summary['pairs']} uniform pairs, "
                 f"F = {summary['F']} failures per domain and per domain pair, domains of <= "
                 f"{summary['domain_size']}, plus motion snapshots; source {source}",
        "note": "holds: every pair delivered after every failure set, for every family, and "
                f"every family's MLU interval below {MLU_BOUND:g}x flat shortest paths'; "
                "partly: one of the two; the comparison with GPSR is reported, not graded"}]
