"""Drawing a geometric graph: edges coloured by FMN rule, leaf boxes in grey, nodes optionally
coloured by a value (e.g. betweenness) with a colour bar."""

from __future__ import annotations

import numpy as np

from ..core.graph import Kind
from .style import KIND_COLORS


def draw_graph(ax, graph, tree=None, node_values=None, node_label=None, edge_color="black",
               node_size=6, title=None, linewidth=0.5, colorbar=True, by_kind=True):
    """Draw ``graph`` on ``ax``: edges coloured by FMN rule when it has kinds and ``by_kind``
    (else all ``edge_color``), ``tree``'s leaf boxes (anything with ``leaf_rectangles()``,
    ``root_center``, ``root_side``) in grey, nodes coloured by ``node_values`` when given."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    pts = graph.points
    if tree is not None:
        rects = [Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, y0, x1, y1 in tree.leaf_rectangles()]
        ax.add_collection(PatchCollection(rects, facecolor="none", edgecolor="0.75", linewidth=0.4,
                                          zorder=0))
    segs = pts[graph.edges] if graph.n_edges else np.zeros((0, 2, 2))
    handles = []
    if graph.kinds is not None and by_kind:
        for kind in Kind:
            sel = graph.kinds == kind
            if sel.any():
                ax.add_collection(LineCollection(segs[sel], colors=KIND_COLORS[kind],
                                                 linewidths=linewidth, zorder=1))
                handles.append(Line2D([], [], color=KIND_COLORS[kind],
                                      label=f"{kind.label} ({int(sel.sum())})"))
    else:
        ax.add_collection(LineCollection(segs, colors=edge_color, linewidths=linewidth, zorder=1))
    if node_values is not None:
        sc = ax.scatter(pts[:, 0], pts[:, 1], c=node_values, s=node_size, cmap="viridis",
                        zorder=2, linewidths=0)
        if colorbar:
            cb = plt.colorbar(sc, ax=ax, fraction=0.046, pad=0.02)
            if node_label:
                cb.set_label(node_label)
    else:
        ax.scatter(pts[:, 0], pts[:, 1], s=node_size, color="black", zorder=2, linewidths=0)
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_aspect("equal")
    if len(pts):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if tree is not None:
            lo = np.minimum(lo, tree.root_center - tree.root_side / 2)
            hi = np.maximum(hi, tree.root_center + tree.root_side / 2)
        pad = 0.02 * max(float((hi - lo).max()), 1e-12)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title, fontsize=10)
    return ax
