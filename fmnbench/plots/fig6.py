"""Figure 6 from saved data (``sweep.npz``): degree distributions at the connectivity threshold,
total energy, hop and Euclidean efficiency per unit energy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from ..core.trialdata import BAND_LABEL, band, derived, families_of, load_npz
from .fig5 import saved_summary
from .style import FAMILY_COLORS, R_LABEL, save_figure, use_agg


def plot(out) -> list[str]:
    plt = use_agg()
    out = Path(out)
    data = load_npz(out / "sweep.npz")
    summary = saved_summary(out)
    kind, degree_max = summary["band"], summary["degree_max"]
    thr = float(data["threshold"].mean())
    rs = data["radii"][0]
    families = families_of(data)
    n = len(data["threshold"])
    fig = plt.figure(figsize=(12, 9.5))
    outer = fig.add_gridspec(2, 2, hspace=0.32, wspace=0.25)
    # (top left) degree distributions at r = each trial's own threshold: one small panel each
    cols = 2 if len(families) <= 4 else 3
    rows = -(-len(families) // cols)
    # more than the paper's four families: three columns, titles on two lines
    inner = outer[0, 0].subgridspec(rows, cols, hspace=0.55 if cols == 2 else 0.95, wspace=0.3)
    sep = ": " if cols == 2 else "\n"
    width = min(degree_max, max(len(data[f"degree_{k}"][0]) for k in families))
    for j, name in enumerate(families):
        ax = fig.add_subplot(inner[j // cols, j % cols])
        m = data[f"degree_{name}"]
        mean = (m / m.sum(axis=1, keepdims=True)).mean(axis=0)
        ax.bar(np.arange(len(mean)), mean, width=0.8, color=FAMILY_COLORS[name])
        ax.set_xlim(-0.5, width)
        ax.set_title(f"{name}(r){sep}mean degree {np.dot(np.arange(len(mean)), mean):.2f}",
                     fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, axis="y")
        if j >= len(families) - cols:
            ax.set_xlabel("degree", fontsize=8)
        if j % cols == 0:
            ax.set_ylabel("fraction of nodes", fontsize=8)
    style_key = [Line2D([], [], color="0.2", ls="-", label="uni-directional"),
                 Line2D([], [], color="0.2", ls="--", label="omni-directional"),
                 Line2D([], [], color="0.4", ls=":", label=f"mean connectivity threshold "
                                                           f"{thr:.3f}")]

    def finish(ax, ylabel):
        ax.axvline(thr, color="0.4", ls=":", lw=1.0)
        ax.set_yscale("log")
        ax.set_xlabel(R_LABEL)
        ax.set_ylabel(ylabel)
        keys = [Line2D([], [], color=FAMILY_COLORS[f], label=f"{f}(r)") for f in families]
        ax.legend(handles=keys + style_key, fontsize=7, ncol=2)
        ax.grid(alpha=0.3)

    # (top right) energies
    ax = fig.add_subplot(outer[0, 1])
    for name in families:
        for en, ls in (("uni", "-"), ("omni", "--")):
            mean, lo, hi = band(derived(data, name, f"energy_{en}"), kind)
            ax.plot(rs, mean, color=FAMILY_COLORS[name], ls=ls, lw=1.3)
            ax.fill_between(rs, lo, hi, color=FAMILY_COLORS[name], alpha=0.15, lw=0)
    finish(ax, "total energy Σ d² (uni) or Σ max d² (omni)")
    # (bottom right) hop efficiency per unit energy; (bottom left) Euclidean (clockwise order)
    for pos, m in ((outer[1, 1], "hop"), (outer[1, 0], "euclidean")):
        ax = fig.add_subplot(pos)
        for name in families:
            for en, ls in (("uni", "-"), ("omni", "--")):
                mean, lo, hi = band(derived(data, name, f"eff_per_energy_{en}_{m}"), kind)
                ax.plot(rs, mean, color=FAMILY_COLORS[name], ls=ls, lw=1.3)
                ax.fill_between(rs, lo, hi, color=FAMILY_COLORS[name], alpha=0.12, lw=0)
        finish(ax, f"{m} efficiency per unit energy")
    fig.suptitle(f"Degree and energy over {n} trials (mean and {BAND_LABEL[kind]}); clockwise "
                 "from top left: degrees at r = each trial's connectivity threshold, energy, "
                 "hop and Euclidean efficiency per unit energy", fontsize=10)
    return save_figure(fig, out / "fig6")
