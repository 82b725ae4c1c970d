"""Figures of ``fmnbench track`` from its saved files (``track.npz``, ``summary.json``): fig7's
panels for the recorded data (``track.png``/``.pdf``) and an animation (``track.gif``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.trialdata import load_npz
from .style import save_figure, use_agg

PANELS = (("survival", "links kept from the previous frame\n(among agents in both)"),
          ("edges", "links"),
          ("range_violation", "share of links longer than the range"),
          ("eff_per_edge", "hop efficiency per link"),
          ("build_s", "build time per frame (s; the first frames compile)"))
_COLORS = {"fmn": "blue", "gabriel": "magenta", "delaunay": "red", "rgg": "black",
           "rfmn": "navy", "rd": "darkred", "rg": "purple"}


def _style(name: str, i: int) -> dict:
    if name.startswith("fmn(h="):
        return {"color": "teal", "ls": "--"}
    return {"color": _COLORS.get(name, f"C{i % 10}"), "ls": "-"}


def plot(out) -> list[str]:
    out = Path(out)
    paths = plot_panels(out)
    d = load_npz(out / "track.npz")
    if "anim_frame" in d and len(d["anim_frame"]):
        paths += animate(out)
    return paths


def plot_panels(out) -> list[str]:
    plt = use_agg()
    out = Path(out)
    d = load_npz(out / "track.npz")
    summary = json.loads((out / "summary.json").read_text())
    fams = summary["families"]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    for ax, (q, label) in zip(axes.ravel()[[0, 2, 3, 4, 5]], PANELS, strict=True):
        for i, f in enumerate(fams):
            ax.plot(d[f"frame_{f}"], d[f"{q}_{f}"], lw=1.1, label=f, **_style(f, i))
        ax.set_xlabel("frame")
        ax.set_ylabel(label)
        if q == "build_s":
            ax.set_yscale("log")
        if q == "range_violation" and summary["range_r"] is None:
            ax.text(0.5, 0.5, "no --range given", ha="center", transform=ax.transAxes)
        ax.grid(alpha=0.3)
    ax = axes[0, 1]
    for i, f in enumerate(fams):
        t, s = d[f"km_t_{f}"], d[f"km_s_{f}"]
        med = summary["per_family"][f]["median_lifetime_frames"]
        ax.step(np.concatenate([[0], t]), np.concatenate([[1.0], s]), where="post", lw=1.1,
                label=f"{f} (median {med:.3g} frames)" if med is not None
                else f"{f} (median beyond the data)", **_style(f, i))
    ax.set_xlabel("link lifetime (processed frames)")
    ax.set_ylabel("share of links living at least this long")
    ax.set_title("lifetimes (Kaplan-Meier; links alive at the end or losing an agent "
                 "censored)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Networks on recorded motion: {Path(summary['file']).name}, "
                 f"{summary['frames']} frames, {summary['agents_seen']} agents"
                 + (f", range R = {summary['range_r']:g}" if summary["range_r"] else ""),
                 fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / "track")


def animate(out, fps: int = 8) -> list[str]:
    """``track.gif``: the kept frames' agents and the first family's links."""
    from matplotlib import animation
    from matplotlib.collections import LineCollection

    plt = use_agg()
    out = Path(out)
    d = load_npz(out / "track.npz")
    summary = json.loads((out / "summary.json").read_text())
    ptr, eptr = d["anim_ptr"], d["anim_edge_ptr"]
    xy = d["anim_xy"]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 1e-9)
    span = (hi - lo) + 2 * pad
    aspect = float(np.clip(span[0] / max(span[1], 1e-12), 0.5, 4.0))  # the frame fits the data
    width = 9.0 if aspect > 1 else 6.0
    fig, ax = plt.subplots(figsize=(width, max(2.5, width / aspect + 0.6)), dpi=90,
                           constrained_layout=True)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (file units x --scale)", fontsize=8)
    ax.set_ylabel("y", fontsize=8)
    lc = LineCollection([], colors="tab:blue", linewidths=0.5, alpha=0.7, zorder=1)
    ax.add_collection(lc)
    n_max = int(np.diff(ptr).max())
    sc = ax.scatter(xy[:1, 0], xy[:1, 1], s=max(1.0, min(12.0, 6000.0 / n_max)), c="k",
                    zorder=2, linewidths=0)
    ttl = ax.set_title("", fontsize=9)
    family = summary["animation_family"]

    def draw(i):
        p = xy[ptr[i]:ptr[i + 1]]
        e = d["anim_edges"][eptr[i]:eptr[i + 1]]
        sc.set_offsets(p)
        lc.set_segments(p[e])
        ttl.set_text(f"frame {int(d['anim_frame'][i])}: {len(p)} agents, {family} "
                     f"{len(e)} links")
        return sc, lc, ttl

    anim = animation.FuncAnimation(fig, draw, frames=len(d["anim_frame"]), blit=False)
    path = out / "track.gif"
    anim.save(path, writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return [str(path)]
