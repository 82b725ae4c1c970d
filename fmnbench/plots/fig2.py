"""Figure 2 from saved data: the scenario's FMN, nodes by betweenness, edges by rule."""

from __future__ import annotations

from pathlib import Path

from ..core.graph import Graph
from ..core.trialdata import load_npz
from .drawing import draw_graph
from .fig1 import SavedTree
from .style import save_figure, use_agg


def plot(out) -> list[str]:
    plt = use_agg()

    out = Path(out)
    d = load_npz(out / "fig2_data.npz")
    g = Graph.from_arrays(d, "fmn", d["robots"], "FMN")
    fig, ax = plt.subplots(figsize=(9, 8))
    draw_graph(ax, g, tree=SavedTree(d["leaf_rects"], d["root"]), node_values=d["betweenness"],
               node_label="betweenness centrality (normalised)", node_size=9, linewidth=0.6,
               title=f"FMN of the {d['scenario_name']} scenario: {g.n_nodes} nodes, "
                     f"{g.n_edges} edges (leaf boxes grey)")
    fig.tight_layout()
    return save_figure(fig, out / "fig2")
