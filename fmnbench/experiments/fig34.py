"""Figures 3 and 4: restricted graphs of the scenario's robots at r slightly above the
connectivity threshold (r = r_factor x the longest EMST edge; the paper used r = 0.135)."""

from __future__ import annotations

import numpy as np

from .common import start_instance, write_outputs

GRAPHS = {"rgg": "rgg", "rd": "delaunay", "rg": "gabriel", "rfmn": "fmn"}


def at_radius(inst: dict, prefix: str, r: float):
    """The instance's graph of family ``prefix`` restricted to ``r`` (RGG rebuilt at r)."""
    from ..graphs.proximity import restrict, rgg

    if prefix == "rgg":
        return rgg(inst["robots"], r)
    return restrict(inst[GRAPHS[prefix]], r)


def run_pair(name, prefixes, out, config=None, quick=False, seed=None, scenario=None) -> dict:
    from ..metrics import path_efficiency as M

    out, cfg, inst, arrays = start_instance(name, out, config, quick, seed, scenario,
                                            graphs=tuple(GRAPHS[p] for p in prefixes))
    paper_r = cfg["paper_r"]
    summary = {"r": inst["r"], "connectivity_threshold": inst["threshold"],
               "r_over_threshold": inst["r"] / inst["threshold"], "paper_r": paper_r,
               "paper_r_over_threshold": paper_r / inst["threshold"],
               "paper_r_connects_this_draw": bool(paper_r >= inst["threshold"])}
    arrays["paper_r"] = np.float64(paper_r)
    for p in prefixes:
        for key, g in ((p, inst[p]), (f"{p}_paper", at_radius(inst, p, paper_r))):
            arrays.update(g.to_arrays(key))
            arrays[f"{key}_components"] = np.int64(M.n_components(g))
            summary[key] = {"n_edges": g.n_edges, "components": int(arrays[f"{key}_components"]),
                            "efficiency_hop": M.efficiency(g, "hop"),
                            "efficiency_euclidean": M.efficiency(g, "euclidean")}
    write_outputs(out, name, arrays, cfg, summary, inst["timings"], quick)
    return summary
