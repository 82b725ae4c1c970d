"""Plot of ``fmnbench scale``: log-log wall time vs N for every stage (PNG + PDF)."""

from __future__ import annotations

import textwrap
from pathlib import Path

from .style import save_figure, use_agg

LABELS = {"tree": "quad-tree", "fmm": "FMM (ours)", "fmn": "FMN assembly",
          "delaunay": "Delaunay (scipy)", "gabriel": "Gabriel", "rgg": "RGG",
          "direct": "direct sum", "pyfmmlib": "pyfmmlib FMM",
          "gabriel_kernel": "Gabriel (Qhull + kernel)",
          "delaunay_triangle": "Delaunay (Triangle)",
          "gabriel_triangle": "Gabriel (Triangle + kernel)",
          "physical_degree": "physical degree (Gabriel)",
          "interference": "interference, both kinds (Gabriel)",
          "crossings": "crossings (Gabriel)", "stretch": "stretch, sampled sources (RG vs RGG)",
          # topology control
          "emst": "EMST", "rng": "RNG", "xtc": "XTC", "yao6": "Yao6", "theta6": "Θ6",
          "knn6": "kNN6", "lmst": "LMST(r)", "cbtc": "CBTC(r)"}

FIELD_STAGES = ("physical_degree", "interference", "crossings", "stretch")

PEER_STAGES = ("gabriel_kernel", "delaunay_triangle", "gabriel_triangle")


def plot(out) -> list[str]:
    """Draw ``out/scale.json`` (written by the scaling study, `fmnbench scale`) to
    ``out/scale.png`` and ``.pdf``; returns the paths."""
    import json

    out = Path(out)
    summary = json.loads((out / "scale.json").read_text())
    plt = use_agg()

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(15, 5.2), width_ratios=(3, 2))
    fits = summary.get("slope_fits", {})
    # one colour per stage (20 of them) and a marker per kind: more stages than a cycle has
    # colours, and a legend over the curves hid them
    tab20 = plt.get_cmap("tab20").colors
    colours = tab20[0::2] + tab20[1::2] + plt.get_cmap("Dark2").colors  # 28 distinct
    for i, stage in enumerate(summary["stages"]):
        pts = [(r["n"], r["median_s"][stage]) for r in summary["results"]
               if r["median_s"].get(stage, 0) > 0]
        if not pts:
            continue
        n, t = zip(*pts)
        label = LABELS.get(stage, stage)
        if stage in fits:
            mark = "" if fits[stage]["asymptotic"] else "*"
            label += f" (slope {fits[stage]['slope']:.2f}{mark})"
        # the optional peers and the field's measures dashed: more stages than the colour
        # cycle has colours
        style = "s--" if stage in FIELD_STAGES else "^--" if stage in PEER_STAGES else "o-"
        ax.loglog(n, t, style, label=label, ms=4, color=colours[i % len(colours)])
    ax.set_xlabel("N")
    ax.set_ylabel("median wall time (s)")
    dist = summary.get("config", {}).get("distribution", "")
    runs = summary.get("config", {}).get("repeats", "")
    ns = summary.get("ns") or [r["n"] for r in summary["results"]]
    span = f", N = {min(ns):g}-{max(ns):g}" if ns else ""
    ax.set_title(f"Scaling, {dist} points{span} (median of {runs} runs per N)" if dist
                 else f"Scaling{span}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    note = summary.get("slope_note")  # saved by the study with the fits
    if note:
        ax.text(0.0, -0.16, "\n".join(textwrap.wrap(note, 95)), transform=ax.transAxes,
                fontsize=7, va="top", color="darkred")
    _cold_panel(bx, summary)
    fig.tight_layout()
    return save_figure(fig, out / "scale")


def _cold_panel(ax, summary):
    """Each stage's first call in the process against its second, on the warm-up problem."""
    import numpy as np

    cold, warm = summary.get("cold_s", {}), summary.get("warm_up_warm_s", {})
    stages = [s for s in summary["stages"] if cold.get(s, 0) > 0 and warm.get(s, 0) > 0]
    if not stages:
        ax.set_axis_off()
        return
    y = np.arange(len(stages))
    ax.barh(y + 0.2, [cold[s] for s in stages], 0.4, label="first call (cold)",
            color="tab:red")
    ax.barh(y - 0.2, [warm[s] for s in stages], 0.4, label="second call (warm)",
            color="tab:blue")
    ax.set_yticks(y, [LABELS.get(s, s) for s in stages], fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("wall time (s)")
    fresh = "" if summary.get("cold_fresh", True) else " (Taichi started earlier)"
    ax.set_title(f"First call in the process, N = {summary.get('warm_up_n', '?')}{fresh}",
                 fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
