"""Figure 2 from saved data: the scenario's FMN, nodes by betweenness, edges by rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot(out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..experiments.common import graph_from_arrays
    from .drawing import draw_graph, save_figure
    from .fig1 import SavedTree

    out = Path(out)
    d = dict(np.load(out / "fig2_data.npz"))
    g = graph_from_arrays(d, "fmn", d["robots"], "FMN")
    fig, ax = plt.subplots(figsize=(9, 8))
    draw_graph(ax, g, tree=SavedTree(d["leaf_rects"], d["root"]), node_values=d["betweenness"],
               node_label="betweenness centrality (normalised)", node_size=9, linewidth=0.6,
               title=f"FMN of the scenario: {g.n_nodes} nodes, {g.n_edges} edges "
                     f"(leaf boxes grey)")
    fig.tight_layout()
    paths = save_figure(fig, out / "fig2")
    plt.close(fig)
    return paths
