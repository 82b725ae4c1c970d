"""Figures of ``fmnbench routing`` from its saved files (``wide_area.npz``, ``.json``):

(a) ``wide_area_delivery``: per F, the CDF over source robots (every failure set pooled) of
    the fraction of their pairs delivered: hierarchical + R3 (solid) and GPSR (dashed), per
    family;
(b) ``wide_area_stretch``: CDFs of the hop and length stretch of delivered pairs against flat
    shortest paths on the same surviving graph (all failure sets, first F);
(c) ``wide_area_state``: routing entries per robot (hierarchical, + R3's split ratios, flat,
    GPSR) and the reconfiguration time (each domain's local update after a failure set: median
    and 95th percentile over the domains with work; after one inter-domain link failure, the
    incremental border-graph and exit-table update: median and max; after a whole set's
    inter-domain failures: incremental and rebuilt from scratch, medians; the flat all-pairs
    recompute: median).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .style import FAMILY_COLORS, save_figure, use_agg

_EXTRA = {"FMN-star": "tab:cyan"}


def _color(fam: str) -> str:
    return FAMILY_COLORS.get(fam, _EXTRA.get(fam, "0.4"))


def plot(out) -> list[str]:
    out = Path(out)
    summary = json.loads((out / "wide_area.json").read_text())
    with np.load(out / "wide_area.npz") as f:
        data = {k: f[k] for k in f.files}
    plt = use_agg()
    fams = [str(f) for f in data["families"]]
    Fs = [int(F) for F in data["F"]]
    files = []
    files += _delivery(plt, out, data, fams, Fs)
    files += _stretch(plt, out, data, fams, Fs[0])
    files += _state(plt, out, summary, data, fams, Fs)
    return files


def _cdf(ax, values, **kw):
    v = np.sort(np.asarray(values, float))
    v = v[np.isfinite(v)]
    if v.size:
        ax.step(np.r_[v[0], v], np.r_[0.0, np.arange(1, v.size + 1) / v.size], where="post",
                **kw)


def _per_source(ok, reach, pairs):
    """Fraction of each source's reachable pairs delivered, pooled over the failure sets."""
    src = np.tile(pairs[:, 0], ok.shape[0])
    ok, reach = ok.ravel().astype(float), reach.ravel()
    got = np.bincount(src[reach], weights=ok[reach])
    tot = np.bincount(src[reach])
    keep = tot > 0
    return got[keep] / tot[keep]


def _delivery(plt, out, data, fams, Fs):
    fig, axes = plt.subplots(1, len(Fs), figsize=(4.6 * len(Fs), 3.6), squeeze=False)
    pairs = data["pairs"]
    for ax, F in zip(axes[0], Fs):
        for fam in fams:
            p = f"{fam}_F{F}_"
            _cdf(ax, _per_source(data[p + "h_ok"], np.isfinite(data[p + "f_hops"]), pairs),
                 color=_color(fam), lw=1.6, label=f"{fam} hierarchical + R3")
            _cdf(ax, _per_source(data[p + "g_ok"], np.isfinite(data[p + "gf_hops"]), pairs),
                 color=_color(fam), lw=1.0, ls="--", label=f"{fam} GPSR")
        full = all(_per_source(data[f"{f}_F{F}_h_ok"], np.isfinite(data[f"{f}_F{F}_f_hops"]),
                               pairs).min() == 1.0 for f in fams)
        if full:
            ax.text(0.97, 0.5, "hierarchical + R3:\nevery source at 100 %\n(solid curves overlap)",
                    ha="right", va="center", fontsize=7, transform=ax.transAxes)
        n_sets = data[f"{fams[0]}_F{F}_h_ok"].shape[0] - 1
        ax.set_title(f"F = {F}: no failure + {n_sets} sets of F failures per domain and pair",
                     fontsize=8)
        ax.set_xlabel("fraction of a source's pairs delivered")
        ax.set_ylabel("fraction of sources (CDF)")
        ax.set_xlim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=6, loc="upper left")
    fig.suptitle("End-to-end delivery: hierarchical routing with R3 in each domain vs GPSR",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "wide_area_delivery")


def _stretch(plt, out, data, fams, F):
    fig, axes = plt.subplots(1, 2, figsize=(9.2, 3.6))
    for fam in fams:
        p = f"{fam}_F{F}_"
        ok, gok = data[p + "h_ok"].astype(bool), data[p + "g_ok"].astype(bool)
        for ax, (num, den, gnum, gden) in zip(axes, (("h_hops", "f_hops", "g_hops", "gf_hops"),
                                                      ("h_len", "f_len", "g_len", "gf_len"))):
            _cdf(ax, (data[p + num] / data[p + den])[ok], color=_color(fam), lw=1.6,
                 label=f"{fam} hierarchical + R3")
            _cdf(ax, (data[p + gnum] / data[p + gden])[gok], color=_color(fam), lw=1.0,
                 ls="--", label=f"{fam} GPSR")
    for ax, what in zip(axes, ("hop", "length")):
        ax.set_xscale("log")
        ax.set_xlabel(f"{what} stretch (route / flat shortest {what}s on the same graph)")
        ax.set_ylabel("fraction of delivered pairs (CDF)")
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=6, loc="lower right")
    fig.suptitle(f"Stretch against flat shortest paths (F = {F}, every failure set)",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "wide_area_stretch")


def _ms(rows, key) -> np.ndarray:
    """A summary field of each row in ms (NaN where undefined)."""
    return np.array([np.nan if r.get(key) is None else r[key] for r in rows], float) * 1e3


def _state(plt, out, summary, data, fams, Fs):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4), width_ratios=(1, 1.5))
    x = np.arange(len(fams))
    w = 0.2
    F = Fs[0]
    ent = [data[f"{f}_F{F}_entries"] for f in fams]
    prot = [data[f"{f}_F{F}_protection"] for f in fams]
    n = len(data["points"])
    ax = axes[0]
    ax.bar(x - 1.5 * w, [e.mean() for e in ent], w, color="tab:blue",
           label="hierarchical: |domain| - 1 + K - 1")
    ax.bar(x - 0.5 * w, [(e + p).mean() for e, p in zip(ent, prot)], w, color="tab:cyan",
           label=f"+ R3 split ratios (F = {F})")
    ax.bar(x + 0.5 * w, [n - 1] * len(fams), w, color="0.5", label="flat: N - 1")
    ax.bar(x + 1.5 * w, [data[f"{f}_F{F}_gpsr_entries"].mean() for f in fams], w,
           color="tab:orange", label="GPSR: neighbours")
    ax.set_yscale("log")
    ax.set_xticks(x, fams)
    ax.set_ylabel("entries per robot (mean)")
    ax.set_title(f"Routing state, {n} robots", fontsize=9)
    ax.legend(fontsize=6)
    ax = axes[1]
    w = 0.84 / (5 * len(Fs))
    for i, F in enumerate(Fs):
        rows = [summary["families"][f][f"F{F}"][0] for f in fams]
        off = (i - (len(Fs) - 1) / 2) * 5 * w
        alpha = 1 - 0.35 * i


        for k, (mid, top, color, hatch, label) in enumerate((
                ("reconfig_local_s_median", "reconfig_local_s_p95", "tab:green", None,
                 "local per domain (median, bar to p95)"),
                ("reconfig_inter_single_s_median", "reconfig_inter_single_s_max",
                 "tab:purple", None, "one inter-domain link, incremental (median, bar to max)"),
                ("reconfig_inter_set_s_median", None, "tab:pink", None,
                 "whole failure set's inter-domain links, incremental (median)"),
                ("reconfig_inter_set_scratch_s_median", None, "tab:pink", "///",
                 "the same set, border graph rebuilt (median)"),
                ("flat_recompute_s_median", None, "0.4", None, "flat all-pairs recompute"))):
            med = _ms(rows, mid)
            err = None if top is None else [np.zeros_like(med), np.maximum(_ms(rows, top) - med, 0)]
            ax.bar(x + off + (k - 2) * w, med, w, yerr=err, color=color, alpha=alpha,
                   hatch=hatch, edgecolor="k" if hatch else None, linewidth=0.3, capsize=2,
                   label=f"{label}, F = {F}")
    ax.axhline(1.0, color="r", lw=0.8, ls=":", label="1 ms")
    ax.set_yscale("log")
    ax.set_xticks(x, fams)
    ax.set_ylabel("reconfiguration time (ms)")
    ax.set_title("Reconfiguration time (wall clock of the run that made these data)", fontsize=9)
    ax.legend(fontsize=6, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.09))
    fig.tight_layout()
    return save_figure(fig, out / "wide_area_state")
