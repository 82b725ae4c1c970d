"""CLAIMS.md's topology-control section, from a saved ``fmnbench reproduce topology`` run.

For each FMN variant (full, star, mst, gabriel leaf cliques) against every other family of the
study, at the study's Pareto radius and for each point distribution: paired per-trial 95 %
bootstrap intervals (:func:`fmnbench.core.stats.paired_verdict`) on hop efficiency per edge
(higher is better), mean interference and power cost (lower is better); "holds" means the FMN
variant is better. Plus the table "which family is best for what" (means over trials).
:func:`load_summary` reads ``<sources>/topology`` (``topology.npz`` and ``summary.json``) of
the run's results or computes one into ``<out>/topology``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.seeds import rng
from ..core.stats import FAILS, HOLDS, paired_verdict

PARTLY = "holds partly"

#: (metric, higher is better, label) of the paired comparisons.
COMPARED = (("eff_hop_per_edge", True, "hop efficiency per edge"),
            ("interference_mean", False, "mean interference"),
            ("power", False, "power cost"))
#: (metric, higher is better, label) of the table "which family is best for what".
BEST_FOR = (("eff_hop", True, "hop efficiency"), ("eff_euclidean", True, "Euclidean efficiency"),
            ("eff_hop_per_edge", True, "hop efficiency per edge"),
            ("eff_euclidean_per_energy", True, "Euclidean efficiency per unit energy"),
            ("degree", False, "lowest mean degree"),
            ("physical_degree", False, "lowest physical degree"),
            ("interference_mean", False, "lowest mean interference"),
            ("receiver_interference_max", False, "lowest max receiver interference"),
            ("power", False, "lowest power cost"), ("stretch_mean", False, "lowest mean stretch"),
            ("crossings", False, "fewest crossings"))


def load_summary(sources=None, out=".", quick=False, progress=False) -> tuple[dict, str]:
    """``(data, source)``: the study's summary plus its per-trial ``values`` and ``r``, from
    ``<sources>/topology`` when that holds a run, else computed into ``<out>/topology`` at the
    run's size (``quick``; resumed from its cache there)."""
    from .common import saved_source, source_label
    from .topology import run

    p = saved_source(sources, "topology")
    if p is not None:
        source = str(p)
    else:
        p = Path(out) / "topology"
        run(p, quick=quick, progress=progress)
        source = f"{source_label(p, out)} (computed by this run)"
    data = json.loads((p / "summary.json").read_text())
    with np.load(p / "topology.npz") as z:
        data["values"], data["r"] = z["values"], z["r"]
    return data, source


def topology_section(data: dict, source: str, seed: int) -> dict:
    """The paired comparisons per FMN variant and the best-family table (JSON-ready)."""
    values, rs = data["values"], np.asarray(data["r"])
    fams, metrics, dists = data["families"], data["metrics"], data["distributions"]
    k = int(np.argmin(np.abs(rs - data["r_pareto"])))
    count = iter(range(100000))
    variants = []
    for v in data["fmn_variants"]:
        fv = fams.index(v)
        rows = []
        for other in fams:
            if other in data["fmn_variants"]:
                continue
            fo = fams.index(other)
            cells = []
            for d, dist in enumerate(dists):
                for m, higher, label in COMPARED:
                    j = metrics.index(m)
                    a, b = values[:, d, fv, k, j], values[:, d, fo, k, j]
                    diffs = a - b if higher else b - a
                    cells.append(dict(paired_verdict(
                        diffs, rng(seed, "bootstrap", 9000 + next(count)),
                        f"{v} vs {other}: {label} ({dist})"), metric=m, distribution=dist))
            rows.append({"family": other, "cells": cells})
        all_cells = [c for r in rows for c in r["cells"]]
        holds = sum(c["verdict"] == HOLDS for c in all_cells)
        # the claim "better than every family on all three": holds when every comparison
        # does, partly when some do, not at all when none does
        verdict = HOLDS if holds == len(all_cells) else (PARTLY if holds else FAILS)
        variants.append({"variant": v, "rows": rows, "verdict": verdict,
                         "holds": holds,
                         "fails": sum(c["verdict"] == FAILS for c in all_cells),
                         "comparisons": len(all_cells)})
    mean = values.mean(axis=0)
    best = []
    for m, higher, label in BEST_FOR:
        j = metrics.index(m)
        for d, dist in enumerate(dists):
            col = mean[d, :, k, j]
            order = np.argsort(-col if higher else col, kind="stable")
            fmn_rank = min(int(np.flatnonzero(order == fams.index(v))[0])
                           for v in data["fmn_variants"]) + 1
            best.append({"what": label, "metric": m, "distribution": dist,
                         "best": fams[order[0]], "best_value": float(col[order[0]]),
                         "second": fams[order[1]], "second_value": float(col[order[1]]),
                         "best_fmn_rank": fmn_rank, "families": len(fams)})
    return {"source": source, "r": float(rs[k]), "trials": int(values.shape[0]),
            "n_points": data["n_points"], "distributions": dists, "variants": variants,
            "best_for": best}


def topology_claims(section: dict) -> list[dict]:
    """One claim entry per FMN variant for the report's table (the detail is the section)."""
    out = []
    for v in section["variants"]:
        out.append({
            "id": f"topology_{v['variant']}",
            "quote": f"(ours) {v['variant']} is more efficient per edge, interferes less and "
                     "costs less power than every topology-control family and baseline.",
            "verdict": v["verdict"], "paired": [],
            "measured": {"source": section["source"], "r": section["r"],
                         "trials": section["trials"], "comparisons": v["comparisons"],
                         "holds": v["holds"], "fails": v["fails"]},
            "note": "the paired intervals are in the section 'FMNs against topology control'"})
    return out


def topology_markdown(section: dict | None) -> list[str]:
    """The CLAIMS.md section: one matrix per FMN variant and the best-family table."""
    if not section:
        return []
    lines = ["## FMNs against topology control", "",
             f"From `fmnbench reproduce topology` ({section['source']}): {section['trials']} "
             f"trials of N = {section['n_points']} points, r = {section['r']:.3g}. Each cell: "
             "mean paired difference (> 0: the FMN variant is better), 95 % bootstrap "
             f"interval, verdict ({HOLDS}: the FMN variant is better).", ""]
    for v in section["variants"]:
        heads = [f"{c['metric']} ({c['distribution']})" for c in v["rows"][0]["cells"]]
        lines += [f"### {v['variant']}: better in {v['holds']} of {v['comparisons']} "
                  f"comparisons, worse in {v['fails']}", "",
                  "| family | " + " | ".join(heads) + " |",
                  "|---|" + "---|" * len(heads)]
        for r in v["rows"]:
            lines.append(f"| {r['family']} | " + " | ".join(
                f"{c['mean']:.3g} [{c['ci95'][0]:.3g}, {c['ci95'][1]:.3g}] {c['verdict']}"
                for c in r["cells"]) + " |")
        lines.append("")
    lines += ["### Which family is best for what", "",
              "| what | points | best | value | second | value | best FMN variant's rank |",
              "|---|---|---|---|---|---|---|"]
    for b in section["best_for"]:
        lines.append(f"| {b['what']} | {b['distribution']} | {b['best']} | "
                     f"{b['best_value']:.4g} | {b['second']} | {b['second_value']:.4g} | "
                     f"{b['best_fmn_rank']} of {b['families']} |")
    lines.append("")
    return lines
