"""Figures 3 and 4 from saved data: two restricted graphs of the scenario side by side."""

from __future__ import annotations

from pathlib import Path

from ..core.graph import Graph
from ..core.trialdata import load_npz
from .drawing import draw_graph
from .style import FAMILY_COLORS, save_figure, use_agg

#: Prefix of the saved arrays -> family name.
LABELS = {"rgg": "RGG", "rd": "RD", "rg": "RG", "rfmn": "RFMN"}


def plot_pair(out, name: str, prefixes) -> list[str]:
    plt = use_agg()

    out = Path(out)
    d = load_npz(out / f"{name}_data.npz")
    r, thr, paper_r = float(d["r"]), float(d["threshold"]), float(d["paper_r"])
    fig, axes = plt.subplots(2, 2, figsize=(13, 12.8))
    for row, (radius, suffix, what) in enumerate((
            (r, "", f"{r / thr:.2f} x this draw's connectivity threshold"),
            (paper_r, "_paper", f"the paper's r = {paper_r:g} ({paper_r / thr:.2f} x threshold)"))):
        for ax, p in zip(axes[row], prefixes, strict=True):
            g = Graph.from_arrays(d, p + suffix, d["robots"], LABELS[p])
            comps = int(d[f"{p}{suffix}_components"])
            # one colour per family, as in the paper
            draw_graph(ax, g, edge_color=FAMILY_COLORS[LABELS[p]], by_kind=False, node_size=4,
                       linewidth=0.5, title=f"{LABELS[p]}(r = {radius:.3f}), {what}: "
                                            f"{g.n_edges} edges, {comps} component(s)")
    fig.suptitle(f"Scenario robots (N = {len(d['robots'])}), connectivity threshold {thr:.3f}",
                 fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / name)
