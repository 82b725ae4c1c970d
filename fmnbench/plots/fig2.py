"""Figure 2 from saved data: the scenario's FMN, nodes by betweenness, edges by rule, and the
scenario's charges (goals, walls, discs) that shape its tree."""

from __future__ import annotations

from pathlib import Path

import numpy as np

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
    b = np.asarray(d["betweenness"], dtype=float)
    # marker area grows with betweenness so that the few central robots stand out from
    # the edges and the colour stays readable on them
    top = b.max() if len(b) and b.max() > 0 else 1.0
    sizes = 14.0 + 110.0 * b / top
    fig, ax = plt.subplots(figsize=(9, 8))
    draw_graph(ax, g, tree=SavedTree(d["leaf_rects"], d["root"]), node_values=b,
               node_label="betweenness centrality (normalised; marker area too)",
               node_size=sizes, linewidth=0.45,
               title=f"FMN of the {d['scenario_name']} scenario: {g.n_nodes} nodes, "
                     f"{g.n_edges} edges (leaf boxes grey)")
    kinds = ax.get_legend().legend_handles
    _draw_charges(ax, d["charges_xy"], d["charge_kind"])
    # below the axes: inside, it would hide robots or goals near a corner
    ax.legend(handles=[*kinds, *ax.get_legend_handles_labels()[0]], loc="upper center",
              bbox_to_anchor=(0.5, -0.07), ncol=3, fontsize=8, markerscale=1.5)
    fig.tight_layout()
    return save_figure(fig, out / "fig2")


def _draw_charges(ax, xy, kind):
    """The charges that shape the tree: obstacles (walls, discs) as a translucent brown band
    under the edges, so that robots and links inside stay visible, goals as stars."""
    obs = xy[kind == 1]
    if len(obs):
        ax.scatter(obs[:, 0], obs[:, 1], s=10 if len(obs) <= 500 else 3, marker="s",
                   color="saddlebrown", alpha=0.35, linewidths=0, zorder=0.5,
                   label=f"obstacle charges ({len(obs)})")
    goals = xy[kind == 0]
    if len(goals):
        ax.scatter(goals[:, 0], goals[:, 1], s=110, marker="*", color="gold", edgecolors="k",
                   linewidths=0.5, zorder=4, label=f"goals ({len(goals)})")
