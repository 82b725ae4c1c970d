"""Plot of ``fmnbench reproduce topology``: the Pareto figure, efficiency against power cost
and against interference, one marker per family, at one radius (PNG + PDF)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .style import FAMILY_COLORS, save_figure, use_agg

#: x axes of the two columns: (metric, label); the y axis is the hop efficiency.
X_AXES = (("power", "power cost Σ r_u² (lower is better)"),
          ("interference_mean", "mean interference per link (lower is better)"))


def _front(x, y):
    """Indices of the Pareto-optimal points (no other point has x <= and y >= with one strict),
    sorted by x."""
    idx = []
    for i in range(len(x)):
        dominated = np.any((x <= x[i]) & (y >= y[i]) & ((x < x[i]) | (y > y[i])))
        if not dominated:
            idx.append(i)
    return sorted(idx, key=lambda i: x[i])


def plot(out) -> list[str]:
    """Draw ``out/topology.npz`` to ``out/topology.png`` and ``.pdf``; returns the paths."""
    out = Path(out)
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "topology.npz")
    values, rs = data["values"], data["r"]
    fams, metrics, dists = summary["families"], summary["metrics"], summary["distributions"]
    k = int(np.argmin(np.abs(rs - summary["r_pareto"])))
    mean = values.mean(axis=0)  # (distributions, families, radii, metrics)
    fmn = set(summary["fmn_variants"])
    plt = use_agg()
    fig, axes = plt.subplots(len(dists), 2, figsize=(11, 4.2 * len(dists)), squeeze=False)
    y_j = metrics.index("eff_hop")
    for d, dist in enumerate(dists):
        y = mean[d, :, k, y_j]
        for c, (xm, xlabel) in enumerate(X_AXES):
            ax = axes[d, c]
            x = mean[d, :, k, metrics.index(xm)]
            front = _front(x, y)
            ax.step(x[front], y[front], where="post", color="0.75", lw=1.2, zorder=1,
                    label="Pareto front")
            for f, fam in enumerate(fams):
                on = f in front
                ax.scatter(x[f], y[f], s=110 if fam in fmn else 60,
                           marker="*" if fam in fmn else "o",
                           color=FAMILY_COLORS.get(fam, "0.3"), edgecolor="black" if on else
                           "none", lw=1.0, zorder=3, label=fam)
                ax.annotate(fam, (x[f], y[f]), xytext=(4, 3), textcoords="offset points",
                            fontsize=7, color="0.2")
            if x.min() > 0 and x.max() / x.min() > 20:  # a wide range: log axis
                ax.set_xscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("hop efficiency (higher is better)")
            ax.set_title(f"{dist} points, r = {rs[k]:.3g}", fontsize=10)
            ax.grid(alpha=0.3, which="both")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8, frameon=False,
               title="★ FMN variants\nblack rim: on the front", title_fontsize=8)
    fig.suptitle(f"FMNs against topology control: N = {summary['n_points']}, "
                 f"{summary['trials']} trials (means)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 0.84, 0.96))
    paths = save_figure(fig, out / "topology")
    plt.close(fig)
    return paths + _curves(plt, out, summary, rs, mean)


#: Panels of the curves against r: (metric, label).
CURVES = (("eff_hop", "hop efficiency"), ("eff_hop_per_edge", "hop efficiency per edge"),
          ("power", "power cost Σ r_u²"))


def _curves(plt, out, summary, rs, mean) -> list[str]:
    """``topology_r.png``: fig5-style curves against r, one line per family."""
    from .style import R_LABEL

    fams, metrics, dists = summary["families"], summary["metrics"], summary["distributions"]
    fmn = set(summary["fmn_variants"])
    fig, axes = plt.subplots(len(dists), len(CURVES), figsize=(14, 4.0 * len(dists)),
                             squeeze=False)
    for d, dist in enumerate(dists):
        for c, (m, label) in enumerate(CURVES):
            ax = axes[d, c]
            for f, fam in enumerate(fams):
                ax.plot(rs, mean[d, f, :, metrics.index(m)], color=FAMILY_COLORS.get(fam, "0.3"),
                        lw=2.2 if fam in fmn else 1.1, ls="-" if fam in fmn else "--",
                        marker="*" if fam in fmn else None, ms=5, label=fam)
            ax.set_xlabel(R_LABEL, fontsize=8)
            ax.set_ylabel(label)
            ax.set_title(f"{dist} points", fontsize=10)
            ax.grid(alpha=0.3)
            if m == "power":
                ax.set_yscale("log")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8, frameon=False,
               title="solid ★: FMN variants", title_fontsize=8)
    fig.suptitle(f"Against the radio range: N = {summary['n_points']}, {summary['trials']} "
                 "trials (means)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 0.88, 0.96))
    paths = save_figure(fig, out / "topology_r")
    plt.close(fig)
    return paths
