"""Figure 5 from saved data (``sweep.npz``): 2x2 panels of efficiency metrics vs r."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.trialdata import BAND_LABEL, band, derived, families_of, load_npz
from .style import EUCLIDEAN_EFFICIENCY_LABEL, FAMILY_COLORS, R_LABEL, save_figure, use_agg

PANELS = (("eff_hop", "hop efficiency"), ("eff_euclidean", EUCLIDEAN_EFFICIENCY_LABEL),
          ("eff_per_edge_hop", "hop efficiency per edge"),
          ("eff_per_edge_euclidean", "Euclidean efficiency per edge (1 / coordinate unit)"))


def saved_summary(out: Path) -> dict:
    """The figure's ``summary.json`` (band kind, plot options) as the experiment wrote it."""
    return json.loads((Path(out) / "summary.json").read_text())


def draw_panel(ax, data, quantity, ylabel, kind, thr, logy=False, fmn_r=None):
    rs = data["radii"][0]
    for name in families_of(data):
        vals = derived(data, name, quantity)
        mean, lo, hi = band(vals, kind)
        ax.plot(rs, mean, color=FAMILY_COLORS[name], lw=1.4, label=f"{name}(r)")
        ax.fill_between(rs, lo, hi, color=FAMILY_COLORS[name], alpha=0.18, lw=0)
    ax.axvline(thr, color="0.4", ls="--", lw=0.8, label=f"mean threshold {thr:.3f}")
    if fmn_r is not None:
        ax.axvline(fmn_r, color="blue", ls=":", lw=0.8,
                   label=f"RFMN = FMN beyond {fmn_r:.3f} (90 % of trials)")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(R_LABEL)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def plot(out) -> list[str]:
    plt = use_agg()
    out = Path(out)
    data = load_npz(out / "sweep.npz")
    kind = saved_summary(out)["band"]
    thr = float(data["threshold"].mean())
    fmn_r = float(np.percentile(data["longest_RFMN"], 90))
    n = len(data["threshold"])
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for ax, (q, label) in zip(axes.ravel(), PANELS, strict=True):
        draw_panel(ax, data, q, label, kind, thr, logy="per_edge" in q, fmn_r=fmn_r)
    axes[0, 0].legend(fontsize=8, loc="upper left")
    fig.suptitle(f"Network metrics over {n} trials (mean and {BAND_LABEL[kind]}); "
                 f"uniform points in [-1, 1]² in the scenario's ambient potential", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / "fig5")
