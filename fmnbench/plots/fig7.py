"""Figure 7 from saved data (``dynamics.npz``, ``summary.json``): networks in motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.trialdata import load_npz
from .style import FAMILY_COLORS, save_figure, use_agg

PANELS = (("survival", "links kept from the previous step"),
          ("predictability", "Jaccard(graph on x + v dt, next graph)"),
          ("range_violation", "share of links longer than the range"),
          ("eff_per_edge", "hop efficiency per edge"),
          ("build_s", "build time per step (s)"))


def _style(name: str, i: int):
    """Colour and line style: the paper's FMN blue, stable FMNs in teal shades, G, D."""
    if name.startswith("FMN(h="):
        return {"color": ("teal", "darkcyan", "cadetblue", "slategray")[i % 4], "ls": "--"}
    return {"color": FAMILY_COLORS[name], "ls": "-"}


def plot(out) -> list[str]:
    plt = use_agg()
    out = Path(out)
    d = load_npz(out / "dynamics.npz")
    summary = json.loads((out / "summary.json").read_text())
    families = summary["families"]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    steps = np.arange(len(d[f"edges_{families[0]}"]))
    for ax, (q, label) in zip(axes.ravel()[[0, 2, 3, 4, 5]], PANELS, strict=True):
        for i, f in enumerate(families):
            ax.plot(steps, d[f"{q}_{f}"], lw=1.1, label=f, **_style(f, i))
        ax.set_xlabel("step")
        ax.set_ylabel(label)
        if q == "build_s":
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    ax = axes[0, 1]
    for i, f in enumerate(families):
        t, s = d[f"km_t_{f}"], d[f"km_s_{f}"]
        med = summary["mean_over_runs"][f"median_lifetime_{f}"]  # null: no link ended
        med = "beyond the run" if med is None else f"{med:.3g} steps"
        ax.step(np.concatenate([[0], t]), np.concatenate([[1.0], s]), where="post", lw=1.1,
                label=f"{f} (median {med}, mean over runs)", **_style(f, i))
    ax.set_xlabel("link lifetime (steps)")
    ax.set_ylabel("share of links living at least this long")
    ax.set_title("lifetimes (Kaplan-Meier; links alive at the end censored)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Networks in motion: {summary['robots']} robots of the toy scenario, "
                 f"{summary['steps']} steps of dt = {summary['dt']} (first of "
                 f"{summary['runs']} runs); range r = {summary['range_r']}", fontsize=11)
    fig.tight_layout()
    paths = save_figure(fig, out / "fig7")
    if summary.get("kinds"):
        paths += plot_kinds(out, summary)
    return paths


def plot_kinds(out, summary) -> list[str]:
    """``fig7_kinds``: mean link survival per family on every kind of motion, with the paired
    95 % interval of stable FMN - FMN written under each group."""
    plt = use_agg()
    kinds = summary["kinds"]
    names = list(kinds)
    fams = list(next(iter(kinds.values()))["survival_mean"])
    colors = {"fmn": FAMILY_COLORS["FMN"], "gabriel": FAMILY_COLORS["G"]}
    fig, ax = plt.subplots(figsize=(2 + 1.6 * len(names), 4.8))
    width = 0.8 / len(fams)
    for i, f in enumerate(fams):
        ax.bar(np.arange(len(names)) + (i - (len(fams) - 1) / 2) * width,
               [kinds[k]["survival_mean"][f] for k in names], width,
               color=colors.get(f, "teal"), label=f)
    ax.axhline(0.9, color="k", ls=":", lw=0.8, label="0.90 (the stable FMN's target)")
    labels = []
    for k in names:
        lo, hi = kinds[k]["paired"][0]["ci95"]
        labels.append(f"{k} ({kinds[k].get('agents_mean', summary['robots']):.0f} agents)\n"
                      f"stable - fmn\n[{lo:+.3f}, {hi:+.3f}]")
    ax.set_xticks(np.arange(len(names)), labels, fontsize=8)
    ax.set_ylim(0.5, 1.1)
    ax.set_ylabel("links kept from the previous step (mean over runs)")
    ax.set_title(f"Link survival on every kind of motion: {summary['steps']} steps, "
                 f"{next(iter(kinds.values()))['runs']} runs each "
                 "(95 % paired bootstrap interval below)", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", ncol=len(fams) + 1)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return save_figure(fig, Path(out) / "fig7_kinds")
