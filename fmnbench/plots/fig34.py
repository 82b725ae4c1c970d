"""Figures 3 and 4 from saved data: two restricted graphs of the scenario side by side."""

from __future__ import annotations

from pathlib import Path

from ..graph import Graph
from ..trialdata import load_npz
from .drawing import draw_graph
from .style import FAMILY_COLORS, save_figure, use_agg

#: Prefix of the saved arrays -> family name.
LABELS = {"rgg": "RGG", "rd": "RD", "rg": "RG", "rfmn": "RFMN"}


def plot_pair(out, name: str, prefixes) -> list[str]:
    plt = use_agg()

    out = Path(out)
    d = load_npz(out / f"{name}_data.npz")
    r, thr = float(d["r"]), float(d["threshold"])
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.4))
    for ax, p in zip(axes, prefixes, strict=True):
        g = Graph.from_arrays(d, p, d["robots"], LABELS[p])
        # one colour per family, as in the paper
        draw_graph(ax, g, edge_color=FAMILY_COLORS[LABELS[p]], by_kind=False, node_size=4,
                   linewidth=0.5,
                   title=f"{LABELS[p]}(r = {r:.3f}): {g.n_edges} edges")
    fig.suptitle(f"Scenario robots (N = {len(d['robots'])}); r = {r / thr:.2f} x connectivity "
                 f"threshold {thr:.3f} (paper: r = 0.135)", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / name)
