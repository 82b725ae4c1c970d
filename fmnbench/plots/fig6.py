"""Figure 6 from saved data (``sweep.npz``): degree distributions at the connectivity threshold,
total energy, hop and Euclidean efficiency per unit energy."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..trialdata import BAND_LABEL, FAMILIES, band, derived, load_npz
from .fig5 import saved_summary
from .style import FAMILY_COLORS, save_figure, use_agg


def plot(out) -> list[str]:
    plt = use_agg()
    out = Path(out)
    data = load_npz(out / "sweep.npz")
    summary = saved_summary(out)
    kind, degree_max = summary["band"], summary["degree_max"]
    thr = float(data["threshold"].mean())
    rs = data["radii"][0]
    n = len(data["threshold"])
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    # (top left) degree distributions at r = each trial's own connectivity threshold
    ax = axes[0, 0]
    for name in FAMILIES:
        m = data[f"degree_{name}"]
        frac = m / m.sum(axis=1, keepdims=True)
        mean = frac.mean(axis=0)
        deg = np.arange(len(mean))
        ax.plot(deg, mean, marker="o", ms=3, color=FAMILY_COLORS[name], lw=1.2, label=f"{name}(r)")
    ax.set_xlim(-0.5, min(degree_max, max(len(data[f"degree_{k}"][0]) for k in FAMILIES)))
    ax.set_xlabel("degree")
    ax.set_ylabel("fraction of nodes (mean over trials)")
    ax.set_title("degree distribution at r = connectivity threshold (per trial)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    # (top right) energies
    ax = axes[0, 1]
    for name in FAMILIES:
        for en, ls in (("uni", "-"), ("omni", "--")):
            mean, lo, hi = band(derived(data, name, f"energy_{en}"), kind)
            ax.plot(rs, mean, color=FAMILY_COLORS[name], ls=ls, lw=1.3,
                    label=name if en == "uni" else None)
            ax.fill_between(rs, lo, hi, color=FAMILY_COLORS[name], alpha=0.15, lw=0)
    ax.axvline(thr, color="0.4", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("r (range, units of the square [-1, 1]²)")
    ax.set_ylabel("total energy (arbitrary units; — uni, -- omni)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    # (bottom right) hop efficiency per unit energy; (bottom left) Euclidean (clockwise order)
    for ax, m in ((axes[1, 1], "hop"), (axes[1, 0], "euclidean")):
        for name in FAMILIES:
            for en, ls in (("uni", "-"), ("omni", "--")):
                mean, lo, hi = band(derived(data, name, f"eff_per_energy_{en}_{m}"), kind)
                ax.plot(rs, mean, color=FAMILY_COLORS[name], ls=ls, lw=1.3,
                        label=f"{name}" if en == "uni" else None)
                ax.fill_between(rs, lo, hi, color=FAMILY_COLORS[name], alpha=0.12, lw=0)
        ax.axvline(thr, color="0.4", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("r (range, units of the square [-1, 1]²)")
        ax.set_ylabel(f"{m} efficiency per unit energy (— uni, -- omni)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Degree and energy over {n} trials (mean and {BAND_LABEL[kind]}); "
                 f"clockwise from top left", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / "fig6")
