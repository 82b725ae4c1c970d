"""The variants table: is there a reading of the paper under which its claims hold, and what
does that reading cost?

The paper leaves open the scenario's ambient charges, what "adjacent leaf boxes" means, the
leaf size and whether a leaf's vertices form a full clique. Each *cell* changes one of these
from the default reading (toy scenario, touching boxes, leaf size from eps, full cliques):

* scenario: ``toy``, ``dense`` (walls and disc of many charges), ``uniform`` (no ambient
  charges in the tree);
* adjacency: ``touching``, ``edge``, ``colleague``;
* leaf size: the config's list (3, 5, 8, 10, 15, 20);
* clique: ``full``, ``star``, ``mst``, ``gabriel``.

``topology`` (command-line names, e.g. ``["lmst", "xtc", "yao"]``) adds topology-control
families as rivals of claims 1 and 3 in every cell; the main sweep must have computed them
(the same names in its ``[sweep] topology``).

Only the FMN depends on these, so a cell recomputes RFMN on the first trials of the main
sweep (same points; RGG, RD, RG reused) as a cached, resumable sweep of its own, and judges
the claims with the same paired bootstrap as the main report.
"""

from __future__ import annotations

import numpy as np

from ..core.config import Field, at_least
from ..core.trialdata import FAMILIES, derived, stack
from ..graphs.topology_families import TOPOLOGY
from . import sweep as S
from .claims_sweep import sweep_claims
from .sweep_topology import labels

AXES = ("scenario", "adjacency", "leaf_size", "clique")

SCHEMA = {
    "trials": Field("int", 30, at_least(1), help="first trials of the main sweep per cell"),
    "scenarios": Field("strs", ["toy", "dense", "uniform"], choices=("toy", "dense", "uniform")),
    "adjacency": Field("strs", list(S.ADJACENCY_READINGS), choices=S.ADJACENCY_READINGS),
    "leaf_sizes": Field("floats", [3, 5, 8, 10, 15, 20]),
    "cliques": Field("strs", list(S.CLIQUE_VARIANTS), choices=S.CLIQUE_VARIANTS),
    "topology": Field("strs", [], choices=TOPOLOGY,
                      help="topology-control families of the main sweep that claims 1 and 3 "
                           "compare RFMN and RGG with too"),
}
QUICK_SCHEMA = {"trials": Field("int", 2, at_least(1)),
                "leaf_sizes": Field("floats", [5, 20])}

#: The claims a variant can change (the others do not depend on the FMN's rules).
CLAIMS = ("best_hop_per_edge", "rfmn_equals_fmn", "energy_order")


def cells(cfg: dict, sw: dict) -> list[dict]:
    """The default cell, then every one-axis change of it, as ``{axis, value, overrides}``."""
    from ..motion.scenario import READINGS, scenario_path

    out = [{"axis": "default", "value": "default", "overrides": {}}]
    for name in cfg["scenarios"]:
        if name == "toy":
            continue
        if name in READINGS:  # the same reading as `--scenario uniform`
            over = dict(READINGS[name][1])
        else:
            over = {"scenario": str(scenario_path(name))}
        out.append({"axis": "scenario", "value": name, "overrides": over})
    for reading in cfg["adjacency"]:
        if reading != sw["adjacency"]:
            out.append({"axis": "adjacency", "value": reading,
                        "overrides": {"adjacency": reading}})
    for ls in cfg["leaf_sizes"]:
        out.append({"axis": "leaf_size", "value": int(ls), "overrides": {"leaf_size": int(ls)}})
    for clique in cfg["cliques"]:
        if clique != sw["clique"]:
            out.append({"axis": "clique", "value": clique, "overrides": {"clique": clique}})
    return out


def _merged(base: list[dict], rows: list[dict]) -> dict:
    """The main trials with their RFMN rows replaced by a cell's, stacked."""
    trials = []
    for t, new in zip(base, rows, strict=True):
        merged = dict(t)
        merged.update({k: v for k, v in new.items() if k.endswith("_RFMN")
                       or k == "components_paper"})
        trials.append(merged)
    return {k: stack(trials, k) for k in trials[0] if not k.startswith("degree_")}


def _cost(data: dict) -> dict:
    """What the reading costs at r_max (where RFMN = FMN): mean RFMN edges, energy, and the
    hop and Euclidean efficiency it keeps."""
    return {q: float(derived(data, "RFMN", q)[:, -1].mean())
            for q in ("edges", "energy_uni", "eff_hop", "eff_euclidean")}


def variants_table(sw: dict, main_trials: list[dict], cfg: dict, marginal: float, out,
                   progress=True, cache=None, executor=None) -> dict:
    """Every cell's verdicts (with the paired intervals) and cost; see the module docstring."""
    base = main_trials[: min(cfg["trials"], len(main_trials))]
    extra = labels(cfg.get("topology", []))
    missing = [f for f in extra if f"edges_{f}" not in base[0]]
    if missing:
        raise ValueError(f"variants.topology: the main sweep has no {', '.join(missing)}; add "
                         f"{', '.join(cfg['topology'])} to its [sweep] topology")
    families = FAMILIES + extra
    rows_out = []
    for cell in cells(cfg, sw):
        v = dict(sw, trials=len(base), **cell["overrides"])
        rows = S.run_sweep(v, out, progress=progress, desc=f"variant {cell['axis']}="
                           f"{cell['value']}", cache=cache, executor=executor, only_fmn=True)
        data = _merged(base, rows)
        c = sweep_claims(data, marginal, sw["seed"], families)
        rows_out.append({
            "axis": cell["axis"], "value": cell["value"], "trials": len(base),
            **{k: c[k]["verdict"] for k in CLAIMS},
            "paired": {k: c[k].get("paired", []) for k in CLAIMS},
            "longest_FMN_edge_max": c["rfmn_equals_fmn"]["measured"]["longest_FMN_edge_max"],
            "paper_rules_disconnected": int(np.sum(data["components_paper"] > 1)),
            "cost": _cost(data)})
    default = rows_out[0]
    for r in rows_out:
        r["cost_vs_default"] = {k: r["cost"][k] / default["cost"][k] if default["cost"][k]
                                else None for k in r["cost"]}
    table = {"cells": rows_out, "axes": list(AXES), "trials": len(base)}
    if extra:  # (absent otherwise: the paper's table keeps its form)
        table["families"] = list(families)
    return table


def where_claims_hold(table: dict) -> dict:
    """For each claim, the cells in which it holds (with their cost relative to default)."""
    out = {}
    for claim in CLAIMS:
        out[claim] = [{"axis": r["axis"], "value": r["value"],
                       "cost_vs_default": r["cost_vs_default"]}
                      for r in table["cells"] if r[claim] == "holds"]
    return out
