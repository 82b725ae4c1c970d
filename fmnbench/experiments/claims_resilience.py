"""The Remarks' claims on resilient routing, checked against a ``fmnbench resilience`` run.

:func:`load_summary` reads ``resilience.json`` from the run's ``<sources>/resilience`` or,
when there is none, computes one into ``<out>/resilience`` at the run's size;
:func:`resilience_claims` returns claims (``id``, ``quote``, ``verdict``, ``measured``) for
``fmnbench reproduce claims``.
"""

from __future__ import annotations

QUOTES = {
    "r3_lp_50_nodes": "Incorporating resilient routing reconfiguration \\cite{Wang2010,"
                      "Decleene2019} on $(F+1)$-connected local subgraphs of the FMN can be done "
                      "with reasonable computational effort (e.g., the key linear program is "
                      "quickly and easily solved in MATLAB for realistic networks of $\\approx "
                      "50$ nodes).",
    "r3_instant_failover": "This enables virtually instantaneous failover and rerouting in the "
                           "presence of $\\le F$ link failures.",
    "r3_connected_local_subgraphs": "on $(F+1)$-connected local subgraphs of the FMN",
}

#: LP seconds (50 nodes, F = 1) up to which "quickly solved" holds; "partly" up to 10x that.
LP_QUICK_S = 1.0
#: Reconfiguration seconds up to which failover counts as virtually instantaneous.
FAILOVER_S = 1e-3


def load_summary(sources=None, out=".", quick=False, progress=False) -> tuple[dict, str]:
    """The resilience study's summary: from ``<sources>/resilience`` when that holds one, else
    computed into ``<out>/resilience`` at the run's size (``quick``). Returns (summary, where
    it came from)."""
    from .common import saved_or_computed
    from .resilience import run

    return saved_or_computed(sources, "resilience", "resilience.json", out,
                             lambda where: run(where, quick=quick, progress=progress))


def _near(timing, size, F):
    rows = [r for r in timing if r["F"] == F and "lp_s" in r]
    return min(rows, key=lambda r: abs(r["size"] - size)) if rows else None


def _grade(value, yes: bool, partly: bool) -> str:
    """The verdict words of the claims report (``holds``, ``holds partly``, ``does not
    hold``); a quantity that was not measured does not hold."""
    if value is None:
        return "does not hold"
    return "holds" if yes else "holds partly" if partly else "does not hold"


def resilience_claims(summary: dict, source: str = "") -> list[dict]:
    fams = summary["families"]
    timing = summary["timing"]
    lp = {F: _near(timing, 50, F) for F in (1, 2, 3)}
    lp_meas = {f"F{F}": (None if r is None else {"robots": r["size"], "links": r["links"],
                                                  "lp_seconds": r["lp_s"], "mu": r["mu"]})
               for F, r in lp.items()}
    domain_lp = {f: fams[f]["uniform"]["lp_seconds_median"] for f in fams if "uniform" in fams[f]}
    lp_sizes = ", ".join(str(n) for n in sorted({r["size"] for r in lp.values() if r}))
    t1 = None if lp[1] is None else lp[1]["lp_s"]
    v1 = _grade(t1, t1 is not None and t1 <= LP_QUICK_S, t1 is not None and t1 <= 10 * LP_QUICK_S)
    c1 = {"id": "r3_lp_50_nodes", "quote": QUOTES["r3_lp_50_nodes"], "verdict": v1,
          "measured": {"lp_seconds_at_about_50_robots": lp_meas,
                       "median_lp_seconds_per_domain_uniform": domain_lp,
                       "target_seconds": LP_QUICK_S},
          "scope": f"HiGHS (highspy) on one core, F = 1 by cutting planes (exact); LP sizes "
                   f"{lp_sizes or 'none'} robots; source {source}",
          "note": f"holds: <= {LP_QUICK_S:g} s for about 50 robots and F = 1; partly: <= "
                  f"{10 * LP_QUICK_S:g} s"}

    rec = [r for f in fams.values() for m, r in f.items() if isinstance(r, dict) and "plans" in r]
    worst = max((r["reconfig_seconds_max"] for r in rec), default=None)
    med = max((r["reconfig_seconds_median"] for r in rec), default=None)
    delivered = min((r["r3_delivered_min"] for r in rec), default=None)
    below = sum(r["r3_below_recompute"] for r in rec)
    ratio = [r["speedup"] for r in timing if "speedup" in r]
    noprot = {f: {m: fams[f][m]["noprot_delivered_median"] for m in summary["capacity_models"]
                  if m in fams[f]} for f in fams}
    full = worst is not None and delivered >= 1 - 1e-9
    v2 = _grade(worst, full and worst <= FAILOVER_S and below == 0, full and med <= FAILOVER_S)
    c2 = {"id": "r3_instant_failover", "quote": QUOTES["r3_instant_failover"], "verdict": v2,
          "measured": {"reconfig_seconds_median_worst_family": med,
                       "reconfig_seconds_max": worst,
                       "speedup_vs_resolving_min": min(ratio) if ratio else None,
                       "r3_delivered_fraction_min": delivered,
                       "r3_mlu_below_optimum_cases": below,
                       "no_protection_delivered_median": noprot,
                       "r3_over_optimum_mlu_median": {
                           f: {m: fams[f][m]["r3_over_recompute_median"]
                               for m in summary["capacity_models"] if m in fams[f]}
                           for f in fams}},
          "scope": f"failures of <= F = {summary['F']} links inside each protected domain; "
                   f"{summary['robots']} scenario robots, {summary['trials']} trial(s)",
          "note": f"holds: every reconfiguration <= {FAILOVER_S * 1e3:g} ms, all demand delivered,"
                  " never below the optimum; partly: the median <= that"}

    F = summary["F"]
    conn = {f: {f"F{k}": fams[f][f"fraction_connected_F{k}"] for k in (1, 2, 3)} for f in fams}
    energy = {f: {"added_links": fams[f]["augment_edges"],
                  "energy_fraction_of_family": fams[f]["augment_energy_fraction"]}
              for f in fams}
    fmn = fams.get("FMN")
    share = None if fmn is None else fmn[f"fraction_connected_F{F}"]
    v3 = _grade(share, share is not None and share >= 0.95, share is not None and share >= 0.5)
    best = max(conn, key=lambda f: conn[f][f"F{F}"])
    note = ("FMN not in the run" if share is None else
            f"{share:.0%} of FMN domains are {F + 1}-edge-connected; most often {best}")
    c3 = {"id": "r3_connected_local_subgraphs", "quote": QUOTES["r3_connected_local_subgraphs"],
          "verdict": v3, "measured": {"fraction_of_domains_F_plus_1_connected": conn,
                                      f"augmentation_to_F{F}_plus_1": energy,
                                      "domains": fmn["domains"] if fmn else None,
                                      "domain_sizes": summary["domain_sizes"]},
          "scope": f"{summary['robots']} scenario robots, domains of <= "
                   f"{summary['domain_size']}, {summary['trials']} trial(s)", "note": note}
    return [c1, c2, c3]
