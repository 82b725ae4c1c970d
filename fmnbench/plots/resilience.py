"""Figures of ``fmnbench resilience`` from its saved files (``resilience.npz``, ``.json``):

(a) ``resilience_domains``: the domains of the first trial drawn on the robots, one panel per
    family, each domain's box coloured by its local subgraph's edge connectivity λ;
(b) ``resilience_connected``: fraction of (F+1)-edge-connected domains per family, F = 1, 2, 3;
(c) ``resilience_failures``: post-failure MLU of R3 and of the re-solved optimum, and the
    delivered fraction without protection, per family and capacity model;
(d) ``resilience_timing``: LP (build + solve) and reconfiguration time against domain size, per F.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .style import FAMILY_COLORS, save_figure, use_agg

LAMBDA_COLORS = ("#d73027", "#fc8d59", "#fee08b", "#91cf60", "#1a9850")


def _lambda_color(lam: int) -> str:
    return LAMBDA_COLORS[min(int(lam), len(LAMBDA_COLORS) - 1)]


def plot(out) -> list[str]:
    out = Path(out)
    summary = json.loads((out / "resilience.json").read_text())
    with np.load(out / "resilience.npz") as f:
        data = {k: f[k] for k in f.files}
    plt = use_agg()
    files = []
    files += _domains(plt, out, data)
    files += _connected(plt, out, summary)
    files += _failures(plt, out, summary, data)
    files += _timing(plt, out, summary)
    return files


def _domains(plt, out, data):
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch, Rectangle

    fams = [str(f) for f in data["families"]]
    pts = data["points"]
    fig, axes = plt.subplots(1, len(fams), figsize=(3.3 * len(fams), 3.6), squeeze=False)
    for ax, fam in zip(axes[0], fams):
        lam = data[f"lambda0_{fam}"]
        for (x0, y0, x1, y1), lv in zip(data["rects"], lam):
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=_lambda_color(lv),
                                   edgecolor="0.3", lw=0.4, alpha=0.55))
        e = data[f"edges_{fam}"]
        if len(e):
            ax.add_collection(LineCollection(pts[e], colors=FAMILY_COLORS.get(fam, "k"),
                                             linewidths=0.25, alpha=0.6))
        ax.plot(pts[:, 0], pts[:, 1], ".", color="k", ms=1.2)
        ax.set_title(f"{fam}: local subgraphs", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    handles = [Patch(color=c, alpha=0.55, label=f"λ = {i}" if i < 4 else "λ ≥ 4")
               for i, c in enumerate(LAMBDA_COLORS)]
    fig.legend(handles=handles, loc="lower center", ncol=5, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, -0.02))
    fig.suptitle("Domains (maximal quad-tree boxes) coloured by edge connectivity λ of the "
                 "induced subgraph", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, out / "resilience_domains")


def _connected(plt, out, summary):
    fams = list(summary["families"])
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    w = 0.8 / 3
    x = np.arange(len(fams))
    for j, key in enumerate(("fraction_connected", "robot_fraction_connected")):
        ax = axes[j]
        for i, F in enumerate((1, 2, 3)):
            vals = [summary["families"][f][f"{key}_F{F}"] for f in fams]
            bars = ax.bar(x + (i - 1) * w, vals, w, label=f"F = {F} (λ ≥ {F + 1})",
                          color=("#4575b4", "#91bfdb", "#fc8d59")[i])
            for b, v in zip(bars, vals):
                ax.text(b.get_x() + b.get_width() / 2, v + 0.01, f"{v:.0%}", ha="center",
                        fontsize=6)
        ax.set_xticks(x, fams)
        ax.set_ylim(0, 1.1)
        ax.set_ylabel("fraction of domains" if j == 0 else "fraction of robots")
        ax.set_title("domains (F+1)-edge-connected" if j == 0 else
                     "robots in an (F+1)-edge-connected domain", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{summary['robots']} robots, domains of ≤ {summary['domain_size']}, "
                 f"{summary['trials']} trial(s)", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "resilience_connected")


def _failures(plt, out, summary, data):
    fams = [str(f) for f in data["families"]]
    caps = [str(c) for c in data["capacity_models"]]
    R = data["failures"]
    fig, axes = plt.subplots(len(caps), 2, figsize=(10, 3.4 * len(caps)), squeeze=False)
    for ci, cap in enumerate(caps):
        ax, ax2 = axes[ci]
        pos, groups, colors = [], [], []
        for fi, fam in enumerate(fams):
            rows = R[(R[:, 0] == fi) & (R[:, 1] == ci)]
            rec = rows[~np.isnan(rows[:, 9])]
            for k, (vals, c) in enumerate(((rows[:, 5], FAMILY_COLORS.get(fam, "k")),
                                           (rec[:, 9], "0.6"))):
                if len(vals):
                    groups.append(vals)
                    pos.append(fi * 3 + k)
                    colors.append(c)
        if groups:
            bp = ax.boxplot(groups, positions=pos, widths=0.8, patch_artist=True,
                            showfliers=True, flierprops={"ms": 2})
            for patch, c in zip(bp["boxes"], colors):
                patch.set_facecolor(c)
                patch.set_alpha(0.5)
        ax.set_xticks([fi * 3 + 0.5 for fi in range(len(fams))], fams)
        ax.set_ylabel("post-failure MLU")
        ax.set_title(f"{cap} capacity: R3 (coloured) vs re-solved optimum (grey)", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
        for fi, fam in enumerate(fams):
            rows = R[(R[:, 0] == fi) & (R[:, 1] == ci)]
            if len(rows):
                v = np.sort(rows[:, 8])
                ax2.step(v, np.arange(1, v.size + 1) / v.size, where="post",
                         color=FAMILY_COLORS.get(fam, "k"), label=fam,
                         ls=("-", "--", "-.", ":", "-")[fi % 5])
        ax2.axvline(1.0, color="k", lw=0.8)
        ax2.set_xlabel("delivered fraction (1 = all)")
        ax2.set_ylabel("fraction of failure sets ≤ x")
        ax2.set_title(f"{cap} capacity: no protection (R3 delivers 1)", fontsize=9)
        ax2.legend(fontsize=7, loc="upper left")
        ax2.grid(True, alpha=0.3)
    fig.suptitle(f"Failures of ≤ F = {summary['F']} links in every protected local subgraph",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "resilience_failures")


def _timing(plt, out, summary):
    rows = [r for r in summary["timing"] if "lp_s" in r]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for F, marker in zip((1, 2, 3), "osd"):
        rr = sorted((r for r in rows if r["F"] == F), key=lambda r: r["size"])
        if not rr:
            continue
        n = [r["size"] for r in rr]
        axes[0].loglog(n, [r["lp_s"] for r in rr], marker + "-", label=f"R3 LP, F = {F}")
        axes[1].loglog(n, [r["reconfig_s"] * 1e3 for r in rr], marker + "-",
                       label=f"R3 reconfiguration, F = {F}")
        axes[1].loglog(n, [r["recompute_s"] * 1e3 for r in rr], marker + ":", color="0.5",
                       label="re-solve optimum" if F == 1 else None)
    axes[0].axhline(1.0, color="k", lw=0.7, ls="--")
    axes[0].set_ylabel("LP build + solve (s)")
    axes[1].axhline(1.0, color="k", lw=0.7, ls="--")
    axes[1].set_ylabel("after one link failure (ms)")
    skipped_F = {}
    for r in summary["timing"]:
        if "skipped" in r:
            skipped_F.setdefault(r["size"], []).append(str(r["F"]))
    skipped = [f"{size} (F = {', '.join(Fs)})" for size, Fs in sorted(skipped_F.items())]
    from matplotlib.ticker import NullLocator

    ticks = sorted({r["size"] for r in rows})
    for ax in axes:
        if ticks:
            ax.set_xticks(ticks, [str(t) for t in ticks])
            ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel("robots in the FMN subgraph")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    title = "R3 offline LP and online failover vs subgraph size"
    if skipped:
        title += f"\nskipped, LP too large: {'; '.join(skipped)}"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "resilience_timing")
