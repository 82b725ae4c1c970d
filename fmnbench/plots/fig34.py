"""Figures 3 and 4 from saved data: two restricted graphs of the scenario side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np

LABELS = {"rgg": "RGG", "rd": "RD", "rg": "RG", "rfmn": "RFMN"}
COLORS = {"rgg": "black", "rd": "red", "rg": "magenta", "rfmn": "blue"}


def plot_pair(out, name: str, prefixes) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..experiments.common import graph_from_arrays
    from .drawing import draw_graph, save_figure

    out = Path(out)
    d = dict(np.load(out / f"{name}_data.npz"))
    r, thr = float(d["r"]), float(d["threshold"])
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.4))
    for ax, p in zip(axes, prefixes, strict=True):
        g = graph_from_arrays(d, p, d["robots"], LABELS[p])
        g.kinds = None  # one colour per family, as in the paper
        draw_graph(ax, g, edge_color=COLORS[p], node_size=4, linewidth=0.5,
                   title=f"{LABELS[p]}(r = {r:.3f}): {g.n_edges} edges")
    fig.suptitle(f"Scenario robots (N = {len(d['robots'])}); r = {r / thr:.2f} x connectivity "
                 f"threshold {thr:.3f} (paper: r = 0.135)", fontsize=11)
    fig.tight_layout()
    paths = save_figure(fig, out / name)
    plt.close(fig)
    return paths
