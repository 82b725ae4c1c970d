"""Figures 3 and 4: restricted graphs of the scenario's robots at r slightly above the
connectivity threshold (r = r_factor x the longest EMST edge; the paper used r = 0.135)."""

from __future__ import annotations

from pathlib import Path

from ..config import CONFIG_DIR
from .common import build_instance, load_instance_config, save_instance_base, write_outputs

GRAPHS = {"rgg": "rgg", "rd": "delaunay", "rg": "gabriel", "rfmn": "fmn"}


def run_pair(name, prefixes, out, config=None, quick=False, seed=None, scenario=None) -> dict:
    from .. import metrics as M

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_instance_config(config or CONFIG_DIR / f"{name}.toml", quick, seed, scenario)
    inst = build_instance(cfg, graphs=tuple(GRAPHS[p] for p in prefixes))
    arrays = save_instance_base(out, inst)
    summary = {"r": inst["r"], "connectivity_threshold": inst["threshold"],
               "r_over_threshold": inst["r"] / inst["threshold"], "paper_r": 0.135}
    for p in prefixes:
        g = inst[p]
        arrays.update(g.to_arrays(p))
        summary[p] = {"n_edges": g.n_edges, "components": M.n_components(g),
                      "efficiency_hop": M.efficiency(g, "hop"),
                      "efficiency_euclidean": M.efficiency(g, "euclidean")}
    write_outputs(out, name, arrays, cfg, summary, inst["timings"])
    return summary
