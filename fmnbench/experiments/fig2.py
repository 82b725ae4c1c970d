"""Figure 2: the FMN of the scenario, nodes coloured by betweenness centrality."""

from __future__ import annotations

import numpy as np

from ..core.graph import Kind
from ..core.results import save_table
from .common import start_instance, write_outputs

NAME = "fig2"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    out, cfg, inst, arrays = start_instance(NAME, out, config, quick, seed, scenario,
                                            graphs=("fmn",), betweenness=True)
    g = inst["fmn"]
    arrays.update(g.to_arrays("fmn"))
    arrays["betweenness"] = inst["betweenness"]
    save_table(out / "fmn_edges.csv", np.column_stack([g.edges, g.kinds]),
               f"i,j,{Kind.header()}", fmt="%d")
    summary = {"n_nodes": g.n_nodes, "n_edges": g.n_edges, "kind_counts": g.kind_counts(),
               "components_paper_rules": int(g.meta.get("components_paper", 1)),
               "longest_edge": float(g.lengths().max()) if g.n_edges else 0.0,
               "betweenness_max": float(inst["betweenness"].max()),
               "betweenness_mean": float(inst["betweenness"].mean()),
               "tree": inst["tree"].summary()}
    write_outputs(out, NAME, arrays, cfg, summary, inst["timings"], quick)
    return {"summary": summary}
